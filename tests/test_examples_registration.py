"""Every registration example runs as a script and ends with its summary line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_example(relative: str) -> str:
    out = subprocess.run(
        [sys.executable, str(ROOT / relative)], capture_output=True, text=True, check=True, timeout=300
    )
    return out.stdout.strip().splitlines()[-1]


def test_align_towel() -> None:
    last = run_example("examples/registration/align_towel.py")
    assert last.startswith("reward ")
    reward = float(last.split()[1])
    assert 0.95 < reward <= 1.0


def test_cli_demo_runs_the_main_job(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "clothfold", "demo", "--n", "12", "--max-rollouts", "2", "--out", str(tmp_path), "-q"],
        capture_output=True,
        text=True,
        check=True,
        timeout=900,
    )
    assert out.stdout.strip().splitlines()[-1].startswith("main job: 12 demonstrations")
    assert (tmp_path / "run" / "summary.json").exists()
    for name in ("fig6_rewards.png", "fig4_components.png", "best_rollout.gif", "main_job.json"):
        assert (tmp_path / name).exists()
