"""The simulator's examples run as scripts and end with their summary line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_swing_towel(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples/sim/swing_towel.py"), "--out", str(tmp_path), "--frames-every", "24"],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    )
    last = out.stdout.strip().splitlines()[-1]
    name, value = last.split("=")
    assert name == "fraction_on_table"
    assert 0.3 <= float(value) <= 1.0
    assert (tmp_path / "swing_towel.gif").stat().st_size > 0
    assert (tmp_path / "swing_towel_strip.png").stat().st_size > 0
