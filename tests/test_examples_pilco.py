"""The PILCO example and command line run as scripts and end with their summary lines."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_pendulum_swingup_example() -> None:
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples/pilco/pendulum_swingup.py")],
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    last = out.stdout.strip().splitlines()[-1].split()
    assert last[0] == "episodes" and last[2] == "success"
    assert last[3] == "True", out.stdout
    assert int(last[1]) <= 5
    assert float(last[5]) < 30.0


def test_double_integrator_example() -> None:
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples/pilco/double_integrator.py")],
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    last = out.stdout.strip().splitlines()[-1].split()
    assert last[0] == "episodes" and last[2] == "success" and last[4] == "final_distance"
    assert last[3] == "True", out.stdout
    assert float(last[5]) < 0.1


def test_cli_pilco_writes_the_summary(tmp_path: Path) -> None:
    run = tmp_path / "run"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "clothfold",
            "pilco",
            "pendulum",
            "--seed",
            "2",
            "--out",
            str(run),
            "--episodes",
            "1",
            "--iterations",
            "3",
            "--horizon",
            "1",
            "--basis",
            "3",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
        cwd=ROOT,
    )
    assert out.stdout.strip().splitlines()[-1].startswith("pendulum seed 2 episodes ")
    summary = json.loads((run / "summary.json").read_text())
    assert summary["seed"] == 2 and len(summary["cost"]) == 2 and summary["complete"]
    assert set(summary) >= {"seed", "episodes", "cost", "success"}
    assert summary["success"] == (summary["episodes"] is not None)
    assert (run / "cost.png").stat().st_size > 1000
