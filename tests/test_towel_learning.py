"""The towel learning run on a handful of coarse demonstrations: phases, records, determinism."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError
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


def test_evaluation_reexecutes_the_returned_action_without_changing_the_learning(demos, tmp_path) -> None:
    ts = load_training_set(demos)
    config = LearnConfig(method="explore", clusters=3, rollout=RolloutConfig(observe="exact"), task=TASK)
    plain = learn(ts, seed=2, out=tmp_path / "a", config=config)
    judged = learn(ts, seed=2, out=tmp_path / "b", config=replace(config, evaluations=2, evaluation_jitter=0.002))
    assert [r["reward"] for r in plain["rollouts"]] == [r["reward"] for r in judged["rollouts"]]
    assert plain["evaluation"] is None
    best = int(np.argmax([r["reward"] for r in plain["rollouts"]]))
    assert judged["result_rollout"] == best
    assert judged["result_fold_quality"] == plain["rollouts"][best]["fold_quality"]
    ev = judged["evaluation"]
    assert ev["jitter_m"] == 0.002 and len(ev["rewards"]) == len(ev["fold_qualities"]) == 2
    assert ev["success_rate"] == np.mean(np.array(ev["fold_qualities"]) >= 0.9)
    # The jitter really moves the grippers: the re-executions are not copies of the rollout.
    assert all(r != plain["rollouts"][best]["reward"] for r in ev["rewards"])
    again = learn(ts, seed=2, out=tmp_path / "c", config=replace(config, evaluations=2, evaluation_jitter=0.002))
    assert again["evaluation"] == ev


@pytest.mark.parametrize(("field", "value"), [("evaluations", -1), ("evaluations", 1.5), ("evaluation_jitter", 0.0)])
def test_bad_evaluation_settings_name_the_argument(field: str, value: float) -> None:
    with pytest.raises(InvalidArgumentError) as err:
        LearnConfig(**{field: value})
    assert err.value.argument == field


def test_cli_reports_an_empty_demo_directory(tmp_path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "clothfold", "towel", "learn", "--demos", str(tmp_path), "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
    assert "demos:" in out.stderr
    assert "Traceback" not in out.stderr
