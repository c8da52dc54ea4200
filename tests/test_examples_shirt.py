"""The shirt example runs as a script and ends with its summary line (slow: PILCO compiles its
10-step long-term cost with JAX, about one to two minutes here)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_fold_sleeve_example(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples/shirt/fold_sleeve.py"), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        check=True,
        timeout=1200,
    )
    last = out.stdout.strip().splitlines()[-1].split()
    assert last[0] == "episodes" and last[2] == "success" and last[4] == "final_E_m"
    best, teacher = float(last[7]), float(last[9])
    assert teacher < 0.06
    assert best < 0.15  # PILCO folds within the paper's threshold at least once in six episodes
    assert (tmp_path / "e_m.png").stat().st_size > 1000
    assert (tmp_path / "fold_sleeve.gif").stat().st_size > 10000
