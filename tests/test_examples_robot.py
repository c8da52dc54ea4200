"""The robot examples run as scripts (subprocesses) and end with their one-line summary."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "robot"


def run(script: str, *args: str) -> list[str]:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True, timeout=300, check=False
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip().splitlines()


def test_follow_path(tmp_path: Path) -> None:
    out = tmp_path / "pose.png"
    lines = run("follow_path.py", "--out", str(out))
    assert lines[-1].startswith("follow_path: 181 frames x 2 arms, reachable ")
    assert "collisions 0 / 0" in lines[-1]
    assert out.stat().st_size > 1000


def test_follow_path_is_deterministic(tmp_path: Path) -> None:
    a = run("follow_path.py", "--out", str(tmp_path / "a.png"))[-1]
    b = run("follow_path.py", "--out", str(tmp_path / "b.png"))[-1]
    assert a == b


def test_render_robots(tmp_path: Path) -> None:
    lines = run("render_robots.py", "--out-dir", str(tmp_path))
    assert lines[-1] == f"render_robots: wrote 2 PNG files to {tmp_path}"
    assert (tmp_path / "wam_torso.png").stat().st_size > 1000 and (tmp_path / "baxter.png").stat().st_size > 1000
