"""The towel learning run on a handful of coarse demonstrations: phases, records, determinism."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from clothfold.learn import PowerConfig
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.learning import LearnConfig, learn, load_training_set
from clothfold.tasks.towel.record import record_demonstrations
from clothfold.tasks.towel.rollout import RolloutConfig

TASK = TowelTask(nx=10, ny=6)


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    out = tmp_path_factory.mktemp("demos")
    record_demonstrations(out, 6, seed=1, task=TASK, progress=False)
    return out


def test_training_set_shapes(demos) -> None:
    ts = load_training_set(demos)
    s = len(ts.names)
    assert s + len(ts.skipped) == 6 and s >= 3
    assert ts.observations.shape == (s, 150 * 85)
    assert ts.actions.shape == (s, 150 * 7)
    assert ts.finals.shape == (s, 28, 3)
    assert np.all((ts.durations > 3.4) & (ts.durations < 5.6))


def test_learning_run_records_every_phase(demos, tmp_path) -> None:
    ts = load_training_set(demos)
    config = LearnConfig(
        clusters=3, expansions=2, power=PowerConfig(max_rollouts=2), rollout=RolloutConfig(observe="exact"), task=TASK
    )
    a = learn(ts, seed=4, out=tmp_path / "a", config=config)
    b = learn(ts, seed=4, out=tmp_path / "b", config=config)
    phases = [r["phase"] for r in a["rollouts"]]
    assert phases[:3] == ["explore"] * 3
    assert phases.count("rl") == 2
    assert all(0.0 < r["reward"] <= 1.0 and 0.0 <= r["fold_quality"] <= 1.0 for r in a["rollouts"])
    assert [r["reward"] for r in a["rollouts"]] == [r["reward"] for r in b["rollouts"]]
    on_disk = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert on_disk["seed"] == 4 and on_disk["rollouts"] == a["rollouts"]
    assert len(list((tmp_path / "a").glob("rollout_*.npz"))) == len(phases)


def test_cli_reports_an_empty_demo_directory(tmp_path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "clothfold", "towel", "learn", "--demos", str(tmp_path), "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
    assert "no usable demonstrations" in out.stderr
    assert "Traceback" not in out.stderr
