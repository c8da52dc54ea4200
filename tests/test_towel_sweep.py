"""The sweep's table, the README insertion, Fig. 4's component counts, the animation and the
finishing motion, on inputs with known answers; the baselines as learning methods."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.exceptions import InvalidArgumentError
from clothfold.learn import PowerConfig
from clothfold.sim import SimState
from clothfold.tasks.towel.analysis import components_by_rate
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.figures import components_figure, rollout_animation
from clothfold.tasks.towel.finishing import finish_fold
from clothfold.tasks.towel.learning import METHODS, LearnConfig, learn, load_training_set
from clothfold.tasks.towel.record import record_demonstrations
from clothfold.tasks.towel.rollout import RolloutConfig
from clothfold.tasks.towel.sweep import README_BEGIN, README_END, readme_table, run_sweep, sweep_table, table_markdown

TASK = TowelTask(nx=10, ny=6)


def _run(method: str, seed: int, conv: int | None, first: int | None, q: float) -> dict:
    return {
        "method": method,
        "seed": seed,
        "rollouts": 20,
        "converged_at": conv,
        "first_success_at": first,
        "final_reward": 0.5 + q / 2,
        "final_fold_quality": q,
        "best_reward": 0.9,
        "run": "x",
    }


def test_table_reports_the_returned_action_and_its_jittered_success() -> None:
    runs = [_run("full", s, None, 1, q) for s, q in enumerate([0.5, 0.95, 1.0, 0.2])]
    for r, returned, evaluated in zip(runs, [1.0, 0.95, 0.3, 1.0], [1.0, 2 / 3, 0.0, 1 / 3], strict=True):
        r["result_fold_quality"] = returned
        r["evaluated_success"] = evaluated
    row = sweep_table(runs)[0]
    assert row["success_rate"] == 0.5
    assert row["returned_success_rate"] == 0.75
    assert row["evaluated_success_rate"] == pytest.approx(0.5)
    assert "| 50 % | 75 % | 50 % |" in table_markdown([row])
    # Runs written before these fields existed, or not evaluated, show a dash, not a number.
    del runs[0]["evaluated_success"]
    row = sweep_table(runs)[0]
    assert row["evaluated_success_rate"] is None and "| 75 % | – |" in table_markdown([row])


def test_sweep_table_statistics() -> None:
    runs = [_run("full", s, c, f, q) for s, (c, f, q) in enumerate([(18, 1, 1.0), (20, 3, 0.95), (None, None, 0.5)])]
    runs += [_run("explore", 0, None, 4, 0.92)]
    rows = {r["method"]: r for r in sweep_table(runs)}
    assert list(rows) == ["full", "explore"]  # in METHODS order, absent methods left out
    full = rows["full"]
    assert full["seeds"] == 3
    assert full["converged"] == {"n": 2, "median": 19.0, "p90": pytest.approx(19.8)}
    assert full["first_success"]["n"] == 2 and full["first_success"]["median"] == 2.0
    assert full["success_rate"] == pytest.approx(2 / 3)
    assert full["final_fold_quality_median"] == 0.95
    md = table_markdown(sweep_table(runs))
    assert md.count("\n") == 4 and "| 2/3 |" in md and "67 %" in md and "n/a" in md


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=12))
def test_success_rate_counts_the_threshold(qs: list[float]) -> None:
    rows = sweep_table([_run("rl_random", k, None, None, q) for k, q in enumerate(qs)])
    assert rows[0]["success_rate"] == pytest.approx(np.mean(np.array(qs) >= 0.9))
    assert rows[0]["converged"]["median"] is None


def test_readme_table_replaces_between_markers(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep.json"
    sweep.write_text(json.dumps({"table": sweep_table([_run("full", 0, 18, 1, 1.0)])}))
    readme = tmp_path / "README.md"
    readme.write_text(f"before\n{README_BEGIN}\nold table\n{README_END}\nafter\n")
    table = readme_table(sweep, readme)
    text = readme.read_text()
    assert "old table" not in text and table in text and text.startswith("before\n") and text.endswith("after\n")
    readme_table(sweep, readme)  # idempotent
    assert readme.read_text() == text
    readme.write_text("no markers\n")
    with pytest.raises(InvalidArgumentError, match="readme"):
        readme_table(sweep, readme)


def test_sweep_rejects_bad_arguments(tmp_path: Path) -> None:
    for kwargs, name in (({"seeds": 0}, "seeds"), ({"seeds": 1, "workers": 0}, "workers")):
        with pytest.raises(InvalidArgumentError, match=name):
            run_sweep(tmp_path, **kwargs)
    with pytest.raises(InvalidArgumentError, match="methods"):
        run_sweep(tmp_path, 1, methods=["full", "nope"])


def test_components_by_rate_finds_the_rank() -> None:
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 4.0, 481)
    b1 = np.sin(np.pi * t / 4.0)[:, None, None] * rng.standard_normal((1, 28, 3))
    b2 = (t / 4.0)[:, None, None] ** 2 * rng.standard_normal((1, 28, 3))
    base = rng.standard_normal((1, 28, 3))
    recs = [(t, base + c1 * b1 + c2 * b2) for c1, c2 in rng.standard_normal((12, 2))]
    counts = components_by_rate(recs)
    assert list(counts) == [120.0, 60.0, 30.0, 15.0]
    for c in counts.values():  # two latent factors: never more than two components
        assert c[0.99] == 2 and 1 <= c[0.9] <= c[0.95] <= 2
    components_figure(counts)
    with pytest.raises(InvalidArgumentError, match="recordings"):
        components_by_rate(recs[:1])
    with pytest.raises(InvalidArgumentError, match="rates"):
        components_by_rate(recs, rates=(0.0,))


def test_rollout_animation_writes_a_gif(tmp_path: Path) -> None:
    t = np.arange(25) / 120.0
    x = np.zeros((25, 4, 3))
    x[:, :, 0] = [0.0, 0.1, 0.0, 0.1]
    x[:, :, 2] = np.array([1.0, 1.0, 0.9, 0.9]) - t[:, None]
    g = x[:, :2].copy()
    frames = rollout_animation(t, x, g, np.array([[0, 1, 2], [1, 3, 2]]), tmp_path / "a.gif", fps=40)
    assert frames == 9 and (tmp_path / "a.gif").read_bytes()[:3] == b"GIF"
    with pytest.raises(InvalidArgumentError, match="positions"):
        rollout_animation(t, x, g[:-1], np.array([[0, 1, 2]]), tmp_path / "b.gif")


def _ideal_swing_end(task: TowelTask) -> np.ndarray:
    """The momentum fold's ideal end: the lower half flat on the table, ahead of the fold line
    (the middle row), the upper half standing straight up above it."""
    nx, ny = task.nx, task.ny
    dy = task.towel_width / (nx - 1)
    dz = task.towel_height / (ny - 1)
    mid = (ny - 1) // 2
    top = task.table_top + 0.003
    x = np.zeros((nx * ny, 3))
    for j in range(ny):
        for i in range(nx):
            k = i + nx * j
            x[k, 1] = task.towel_width / 2 - (nx - 1 - i) * dy
            if j <= mid:
                x[k] = (0.6 + (mid - j) * dz, x[k, 1], top)
            else:
                x[k] = (0.6, x[k, 1], top + (j - mid) * dz)
    return x


def test_finishing_lays_the_held_half_on_top() -> None:
    task = TowelTask(nx=10, ny=7)
    x = _ideal_swing_end(task)
    f = finish_fold(task, SimState(positions=x, velocities=np.zeros_like(x)), x)
    # Before: each top-half particle stands above the fold line, its mirror lies out on the table.
    assert f.fold_error_before > 0.1
    assert f.fold_error < 0.35 * f.fold_error_before
    assert np.all(np.isfinite(f.positions)) and f.path.shape[1:] == (2, 3)
    with pytest.raises(InvalidArgumentError, match="swing_final"):
        finish_fold(task, SimState(positions=x, velocities=np.zeros_like(x)), x[:-1])


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    out = tmp_path_factory.mktemp("demos")
    record_demonstrations(out, 4, seed=2, task=TASK, progress=False)
    return out


def test_baselines_and_reports(demos, tmp_path) -> None:
    ts = load_training_set(demos)
    base = LearnConfig(
        clusters=10, expansions=1, power=PowerConfig(max_rollouts=1), rollout=RolloutConfig(observe="exact"), task=TASK
    )
    phases = {}
    for method in METHODS:
        s = learn(ts, seed=1, out=tmp_path / method, config=LearnConfig(**{**base.__dict__, "method": method}))
        phases[method] = [r["phase"] for r in s["rollouts"]]
        assert s["method"] == method and s["final_fold_quality"] == s["rollouts"][s["final_rollout"]]["fold_quality"]
        if method != "rl_random":  # fewer demonstrations than clusters: reported, not fatal
            assert any("exploration uses M = " in n for n in s["notes"])
    n = len(ts.names)
    assert phases["explore"] == ["explore"] * n
    assert phases["power_importance"] == ["explore"] * n + ["rl"]
    assert phases["full"] == ["explore"] * n + ["expand", "rl"]
    assert phases["rl_random"] == ["rl", "rl"]
    with pytest.raises(InvalidArgumentError, match="method"):
        learn(ts, seed=1, out=tmp_path / "x", config=LearnConfig(**{**base.__dict__, "method": "nope"}))


def test_sweep_runs_in_processes(demos, tmp_path) -> None:
    config = LearnConfig(
        clusters=2, power=PowerConfig(max_rollouts=1), rollout=RolloutConfig(observe="exact"), task=TASK
    )
    a = run_sweep(tmp_path / "a", 2, workers=2, demos=demos, methods=["explore", "rl_random"], config=config)
    b = run_sweep(tmp_path / "b", 2, workers=1, demos=demos, methods=["explore", "rl_random"], config=config)
    assert a["complete"] and [r["method"] for r in a["table"]] == ["rl_random", "explore"]  # METHODS order
    strip = [{k: v for k, v in r.items() if k != "run"} for r in a["runs"]]
    assert strip == [{k: v for k, v in r.items() if k != "run"} for r in b["runs"]]  # workers change nothing
    assert json.loads((tmp_path / "a" / "explore" / "seed_01" / "summary.json").read_text())["seed"] == 1
    assert (tmp_path / "a" / "sweep.md").read_text() == table_markdown(a["table"])
    # An interrupted sweep resumes: finished runs are read back, a missing one is run again.
    kept = tmp_path / "a" / "explore" / "seed_00" / "summary.json"
    stamp = kept.stat().st_mtime_ns
    (tmp_path / "a" / "rl_random" / "seed_01" / "summary.json").unlink()
    c = run_sweep(tmp_path / "a", 2, workers=1, demos=demos, methods=["explore", "rl_random"], config=config)
    assert kept.stat().st_mtime_ns == stamp
    assert c["complete"] and [{k: v for k, v in r.items() if k != "run"} for r in c["runs"]] == strip
