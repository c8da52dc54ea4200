"""Every motion-capture example runs and ends with its summary line."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "mocap"


def _last_line(script: str, *args: str) -> str:
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True, timeout=600, check=True
    )
    return out.stdout.strip().splitlines()[-1]


def test_clean_capture() -> None:
    line = _last_line("clean_capture.py")
    m = re.search(r"removed (\d+)% \(true markers lost (\d+)\), label swaps (\d+)", line)
    assert m, line
    assert m.groups() == ("100", "0", "0")
    med = float(re.search(r"median ([\d.]+) mm", line).group(1))
    p95 = float(re.search(r"p95 ([\d.]+) mm", line).group(1))
    assert med <= 3.0 and p95 <= 10.0
    assert line.endswith("unfilled 0")


def test_real_gaps() -> None:
    line = _last_line("real_gaps.py", "--gaps", "5")
    m = re.fullmatch(
        r"real captures: best median in (\d+) .*: linear (\d+), cubic (\d+), quintic (\d+), pca (\d+)", line
    )
    assert m, line
    cells, *wins = map(int, m.groups())
    assert sum(wins) == cells and wins[0] < cells


def test_compare_orders() -> None:
    line = _last_line("compare_orders.py", "--runs", "2")
    assert line.startswith("towel captures: ghosts kept 0, true markers lost 0, label swaps 0"), line
