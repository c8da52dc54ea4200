"""The shirt and PILCO studies as sweep runs: the summaries they write per episode and at the end
(fast, with the learning replaced by a scripted run), and real short runs (slow)."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError
from clothfold.learn.pilco import EpisodeRecord
from clothfold.sweeps import PoolBackend, read_summary, run_sweep
from clothfold.sweeps.studies import pilco_run, pilco_specs, shirt_run, shirt_specs
from clothfold.tasks.shirt.pilco import ShirtRun

TABLE_FIELDS = {"method", "seed", "complete", "episodes", "success", "E_m", "final_E_m", "cost", "seconds"}


def _task() -> SimpleNamespace:
    config = SimpleNamespace(n_moves=10, step_seconds=0.5, success_threshold=0.15, success_run=5, grid_step=0.01)
    return SimpleNamespace(config=config)


def test_shirt_run_writes_its_summary_after_every_episode(tmp_path: Path, monkeypatch) -> None:
    seen: list[dict] = []

    def scripted(task, config, seed, on_episode, **_):
        e_m: list[float] = []
        for k in range(3):
            e_m.append(0.3 - 0.1 * k)
            run = ShirtRun("qlearning", seed, list(e_m), [1.0] * len(e_m), None, [0.1] * len(e_m), [], [], {})
            on_episode(run)
            seen.append(json.loads((tmp_path / "summary.json").read_text()))
        return ShirtRun("qlearning", seed, e_m, [1.0] * 3, 3, [0.1] * 3, [[0.0, 0.0, 0.0]], [[0.0] * 4], {"x": 1})

    monkeypatch.setattr("clothfold.tasks.shirt.task.default_task", _task)
    monkeypatch.setattr("clothfold.tasks.shirt.qlearning.run_shirt_qlearning", scripted)
    s = shirt_run(tmp_path, "qlearning", 4, q_episodes=3)
    assert [len(p["E_m"]) for p in seen] == [1, 2, 3] and not any(p["complete"] for p in seen)
    assert TABLE_FIELDS <= set(s) and s["complete"] and s["episodes"] == 3 and s["success"]
    assert s["final_E_m"] == pytest.approx(0.1) and s["seed"] == 4 and s["settings"]["qlearning"]["max_episodes"] == 3
    with pytest.raises(InvalidArgumentError, match="method"):
        shirt_run(tmp_path, "sarsa", 0)


def _record(k: int, cost: float, success: bool) -> EpisodeRecord:
    z = np.zeros((2, 2))
    return EpisodeRecord(k, k == 0, z, z, z[:1], cost, float("nan") if k == 0 else cost, 0.1, 0.2, success)


def test_pilco_run_writes_its_summary_and_figure(tmp_path: Path, monkeypatch) -> None:
    def scripted(system, config, seed, on_episode, **_):
        records = [_record(0, 9.0, False), _record(1, 3.0, True)]
        for r in records:
            on_episode(r)
            assert not read_summary(tmp_path)["complete"]
        return SimpleNamespace(costs=[r.cost for r in records], episodes=records)

    monkeypatch.setattr("clothfold.learn.pilco.run_pilco", scripted)
    s = pilco_run(tmp_path, "pendulum", 2, episodes=1, horizon=1.0)
    assert s["complete"] and s["episodes"] == 2 and s["interaction_seconds"] == 2.0 and s["cost"] == [9.0, 3.0]
    assert s["predicted_cost"] == [None, 3.0] and s["config"]["max_episodes"] == 1
    assert (tmp_path / "cost.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(InvalidArgumentError, match="system"):
        pilco_run(tmp_path, "acrobot", 0)


@pytest.mark.slow
def test_shirt_and_pilco_sweeps_run_for_real(tmp_path: Path) -> None:
    specs = shirt_specs(tmp_path / "shirt", ["qlearning"], [0, 1], q_episodes=3)
    specs += pilco_specs(
        tmp_path / "pilco", "pendulum", [0], episodes=1, iterations=2, restarts=0, basis=3, horizon=1.0
    )
    out = run_sweep(specs, backend=PoolBackend(2))
    assert out.complete
    for spec in specs:
        s = read_summary(spec.run_dir)
        assert s["complete"] and s["seed"] == spec.kwargs["seed"] and len(s["cost"]) >= 1
    again = run_sweep(shirt_specs(tmp_path / "again", ["qlearning"], [0], q_episodes=3), backend=PoolBackend(1))
    first = read_summary(specs[0].run_dir)
    assert next(iter(again.summaries.values()))["E_m"] == first["E_m"]  # same seed, same episodes
