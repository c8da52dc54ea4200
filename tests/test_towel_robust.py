"""Learning under execution noise, on a stand-in for the robot whose value is known: the reward of
an action is a smooth function of its end point plus Gaussian noise of a known σ, so the value
estimates, the budget, the resumption and the returned block can be checked exactly."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError
from clothfold.tasks.towel import execution
from clothfold.tasks.towel.learning import TrainingSet
from clothfold.tasks.towel.noise import ExecutionNoise
from clothfold.tasks.towel.robust import NoisyLearnConfig, learn_noisy

SIGMA = 0.03


def _training(n: int = 14, seed: int = 0) -> TrainingSet:
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, 150)
    acts, obs = [], []
    for _ in range(n):
        duration = rng.uniform(3.5, 5.5)
        a = np.zeros((150, 7))
        a[:, 0] = t * duration
        a[:, 1:] = rng.normal(0, 0.05, 6) * t[:, None] + [0.2, 0.45, 1.4, 0.2, -0.45, 1.4]
        o = np.zeros((150, 85))
        o[:, 0] = a[:, 0]
        o[:, 1:] = np.repeat(a[:, 1:4], 28, axis=1)[:, :84] + rng.normal(0, 0.01, 84) * t[:, None]
        acts.append(a.ravel())
        obs.append(o.ravel())
    return TrainingSet(np.stack(obs), np.stack(acts), [f"demo_{i:03d}" for i in range(n)], [])


def _value(action: np.ndarray) -> float:
    end = action.reshape(150, 7)[-1, 1:4]
    return float(np.exp(-np.linalg.norm(end - [0.25, 0.45, 1.42]) / 0.1))


@pytest.fixture
def fake_robot(monkeypatch):
    calls = []

    def fake(task, robot, action, finals, *, draw, rng, config, acceleration):
        a = np.asarray(action, dtype=np.float64)
        r = _value(a) + SIGMA * float(rng.standard_normal())
        calls.append(r)
        traj = SimpleNamespace(slowed=np.zeros((4, 2), bool), collisions=[], error=np.zeros((4, 2)))
        return SimpleNamespace(
            reward=r,
            fold_quality=float(r > 0.75),
            reachable_fraction=1.0,
            trajectory=traj,
            leftover_samples=0,
            action=a.reshape(150, 7),
            achieved=np.zeros((4, 2, 3)),
            observation=np.zeros((150, 85)),
        )

    monkeypatch.setattr(execution, "execute_noisy", fake)
    return calls


@pytest.mark.parametrize("method", ["full", "paper", "explore", "replay"])
def test_every_execution_counts_and_the_budget_holds(tmp_path, fake_robot, method) -> None:
    config = NoisyLearnConfig(method=method, budget=30, returned_executions=5, noise=ExecutionNoise.off())
    s = learn_noisy(_training(), seed=1, out=tmp_path / method, config=config)
    assert s["learning_executions"] <= 30
    assert s["executions"] == s["learning_executions"] + 5 == len(fake_robot)
    assert len(s["returned"]["executions"]) == 5
    q = [e["fold_quality"] for e in s["returned"]["executions"]]
    assert s["returned"]["fold_rate"] == pytest.approx(np.mean(np.array(q) >= 0.9))
    assert sum(v["n"] for v in s["values"]) == s["learning_executions"]
    lines = (tmp_path / method / "executions.jsonl").read_text().splitlines()
    assert len(lines) == s["learning_executions"]
    if method == "paper" or method == "replay":
        assert all(v["n"] == 1 for v in s["values"])
    if method == "full":
        assert s["result_executions"] >= config.top_executions or s["learning_executions"] == 30
    if s["converged_at"] is not None:
        assert s["converged_at"] <= s["learning_executions"]


@pytest.mark.slow
def test_pooled_sigma_recovers_the_noise(tmp_path, fake_robot) -> None:
    config = NoisyLearnConfig(method="full", budget=60, returned_executions=1, noise=ExecutionNoise.off())
    s = learn_noisy(_training(), seed=2, out=tmp_path, config=config)
    dof = sum(v["n"] - 1 for v in s["values"] if v["n"] > 1)
    # The pooled sample σ has relative standard error ~1/√(2 dof).
    assert dof >= 8
    assert abs(s["sigma"] - SIGMA) < 3 * SIGMA / np.sqrt(2 * dof)


@pytest.mark.slow
def test_same_seed_same_run_and_an_interrupted_run_resumes(tmp_path, fake_robot, monkeypatch) -> None:
    config = NoisyLearnConfig(method="full", budget=30, returned_executions=3, noise=ExecutionNoise.off())
    a = learn_noisy(_training(), seed=3, out=tmp_path / "a", config=config)
    total = len(fake_robot)
    # Interrupt a second run after 12 executions; the finished ones stay on disk.
    real = execution.execute_noisy

    def dying(*args, **kwargs):
        if len(fake_robot) >= total + 12:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(execution, "execute_noisy", dying)
    with pytest.raises(KeyboardInterrupt):
        learn_noisy(_training(), seed=3, out=tmp_path / "b", config=config)
    assert len((tmp_path / "b" / "executions.jsonl").read_text().splitlines()) == 12
    monkeypatch.setattr(execution, "execute_noisy", real)
    before = len(fake_robot)
    b = learn_noisy(_training(), seed=3, out=tmp_path / "b", config=config)
    assert len(fake_robot) - before == a["executions"] - 12  # only the unfinished ones ran
    assert json.dumps(a["rollouts"]) == json.dumps(b["rollouts"])
    assert a["returned"] == b["returned"]


def test_bad_configuration_names_the_argument() -> None:
    with pytest.raises(InvalidArgumentError, match="budget"):
        NoisyLearnConfig(budget=0)
    with pytest.raises(InvalidArgumentError, match="returned_executions"):
        NoisyLearnConfig(returned_executions=0)
    with pytest.raises(InvalidArgumentError, match="method"):
        NoisyLearnConfig(method="magic")
    with pytest.raises(InvalidArgumentError, match="grasp_along"):
        ExecutionNoise(grasp_along=-0.01)
