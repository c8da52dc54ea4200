"""Learners of the sleeve fold: tabular Q-learning, the discretised task, PILCO's shirt system."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError, ShapeError
from clothfold.learn.qlearning import QConfig, QTable, epsilon_at
from clothfold.tasks.shirt.pilco import ShirtPilcoConfig, ShirtSystem, run_shirt_pilco
from clothfold.tasks.shirt.qlearning import MOVES, DiscreteShirt, ShirtQConfig, run_shirt_qlearning
from clothfold.tasks.shirt.task import ShirtTask, default_task, teacher_controls

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def task() -> ShirtTask:
    return default_task()


class Chain:
    """States 0..n-1 on a line, start 0; action 1 steps right, 0 stays; reward -1 a step until
    the last state is reached (then the episode ends)."""

    n_actions = 2

    def __init__(self, n: int = 5) -> None:
        self.n, self.s, self.t = n, 0, 0

    def reset(self) -> int:
        self.s, self.t = 0, 0
        return 0

    def step(self, a: int) -> tuple[int, float, bool]:
        self.s = min(self.s + a, self.n - 1)
        self.t += 1
        return self.s, -1.0, self.s == self.n - 1 or self.t >= 50


def test_q_learning_finds_the_chain_values() -> None:
    """With γ = 1 the optimal value of state s is -(n - 1 - s): the steps left to the end."""
    table = QTable(2, QConfig(learning_rate=0.5, discount=1.0, epsilon_start=0.3, epsilon_decay=0.99))
    rng = np.random.default_rng(0)
    env = Chain(5)
    for k in range(400):
        table.episode(env, epsilon_at(table.config, k), rng)
    for s in range(4):
        assert table.greedy(s) == 1
        assert table.row(s)[1] == pytest.approx(-(4 - s), abs=1e-6)


def test_q_learning_is_deterministic_and_checks_its_input() -> None:
    def run() -> dict:
        table = QTable(2)
        rng = np.random.default_rng(7)
        for k in range(30):
            table.episode(Chain(4), epsilon_at(table.config, k), rng)
        return {k: v.tolist() for k, v in table.values.items()}

    assert run() == run()
    with pytest.raises(InvalidArgumentError) as err:
        QTable(0)
    assert err.value.argument == "n_actions"
    with pytest.raises(InvalidArgumentError) as err:
        QTable(2, QConfig(learning_rate=0.0))
    assert err.value.argument == "learning_rate"
    with pytest.raises(InvalidArgumentError) as err:
        QTable(2).update(0, 0, float("nan"), 1, False)
    assert err.value.argument == "reward"


def test_teacher_moves_are_discrete_actions(task: ShirtTask) -> None:
    env = DiscreteShirt(task, ShirtQConfig())
    controls = [env.control(a) for a in range(env.n_actions)]
    for u in teacher_controls(task.config):
        assert any(np.array_equal(u, c) for c in controls)
    assert env.n_actions == 2 * len(MOVES) == 14
    with pytest.raises(InvalidArgumentError) as err:
        env.control(14)
    assert err.value.argument == "action"


def test_prefix_cache_gives_exactly_a_fresh_simulation(task: ShirtTask) -> None:
    env = DiscreteShirt(task, ShirtQConfig())
    first = [3, 3, 7, 1]
    env.reset()
    for a in first:
        env.step(a)
    env.reset()
    for a in [3, 3, 7, 12]:  # three moves from the cache, one simulated
        key, reward, _ = env.step(a)
    assert env.simulated_moves == 5
    fresh = task.reset()
    for a in [3, 3, 7, 12]:
        fresh.move(env.control(a))
    assert env.episode is not None
    np.testing.assert_array_equal(env.episode.state.positions, fresh.state.positions)
    assert key == env.key(fresh)
    assert reward < 0


def test_q_learning_runs_on_the_shirt_deterministically(task: ShirtTask) -> None:
    cfg = ShirtQConfig(max_episodes=3)
    a = run_shirt_qlearning(task, cfg, seed=4)
    b = run_shirt_qlearning(task, cfg, seed=4)
    assert len(a.e_m) == 3 and a.e_m == b.e_m and a.cost == b.cost
    assert a.episodes is None and not a.success
    with pytest.raises(InvalidArgumentError) as err:
        run_shirt_qlearning(task, ShirtQConfig(max_episodes=0))
    assert err.value.argument == "max_episodes"


def test_shirt_system_is_stateful_and_sized_by_the_marker_term(task: ShirtTask) -> None:
    with_marker = ShirtSystem(task, ShirtPilcoConfig())
    without = ShirtSystem(task, ShirtPilcoConfig(marker_term=False))
    assert with_marker.state_dim == 8 and without.state_dim == 7
    assert with_marker.target.shape == (8,) and without.target.shape == (7,)
    np.testing.assert_array_equal(without.target, np.delete(with_marker.target, 3))
    x = with_marker.reset()
    y = with_marker.step(x, teacher_controls(task.config)[0])
    assert y.shape == (8,) and y[0] > x[0]
    with pytest.raises(InvalidArgumentError) as err:
        with_marker.step(x, np.zeros(4))  # not the episode's last state
    assert err.value.argument == "state"
    with pytest.raises(ShapeError):
        with_marker.step(np.zeros(5), np.zeros(4))
    with pytest.raises(InvalidArgumentError) as err:
        run_shirt_pilco(task, ShirtPilcoConfig(max_episodes=0))
    assert err.value.argument == "max_episodes"


def test_cli_shirt_learn_qlearning_writes_the_summary(tmp_path: Path) -> None:
    run = tmp_path / "q"
    out = subprocess.run(
        [sys.executable, "-m", "clothfold", "shirt", "learn", "--method", "qlearning", "--seed", "1"]
        + ["--out", str(run), "--q-episodes", "2", "--quiet"],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
        cwd=ROOT,
    )
    assert out.stdout.strip().splitlines()[-1].startswith("qlearning seed 1 episodes none success False final_E_m ")
    s = json.loads((run / "summary.json").read_text())
    assert s["complete"] and s["seed"] == 1 and len(s["E_m"]) == 2 and s["episodes"] is None
    assert set(s) >= {"seed", "episodes", "E_m", "success"}


@pytest.mark.slow
def test_pilco_on_the_shirt_is_deterministic(task: ShirtTask) -> None:
    """A small PILCO run twice with one seed (slow: JAX compiles the 10-step long-term cost)."""
    cfg = ShirtPilcoConfig(max_episodes=2, policy_iterations=3, n_basis=3)
    a = run_shirt_pilco(task, cfg, seed=5)
    b = run_shirt_pilco(task, cfg, seed=5)
    assert a.e_m == b.e_m and len(a.e_m) == 2
    assert a.extra["predicted_cost"][0] is None and a.extra["predicted_cost"][1] > 0


def test_table_ii_summarises_the_runs() -> None:
    from clothfold.cli.shirt import table_ii, table_markdown

    runs = [
        {"method": "pilco", "seed": 0, "E_m": [0.3, 0.1, 0.05], "final_E_m": 0.05, "episodes": 7},
        {"method": "pilco", "seed": 1, "E_m": [0.3, 0.2], "final_E_m": 0.2, "episodes": None},
        {"method": "qlearning", "seed": 0, "E_m": [0.3] * 4, "final_E_m": 0.3, "episodes": None},
    ]
    t = table_ii(runs)
    assert t["pilco"]["seeds"] == 2 and t["pilco"]["successes"] == 1
    assert t["pilco"]["E_m_mean"] == pytest.approx(0.125) and t["pilco"]["N_mean"] == 7.0
    assert t["qlearning"]["N_mean"] is None and t["qlearning"]["paper_N"] == 200
    assert "pilco-no-marker" not in t
    md = table_markdown(t)
    assert "| pilco | 2 | 1 | 0.1250" in md and "| qlearning | 1 | 0 |" in md
