"""The vendor-file example runs on files of several systems and ends with its summary line."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", ["ezc3d/Vicon.c3d", "ezc3d/BTS.c3d", "c3d_org/sample_02/sgi_int.c3d"])
def test_vendor_file_example(name: str) -> None:
    args = [sys.executable, str(ROOT / "examples/mocap/vendor_file.py"), str(ROOT / "data/c3d" / name)]
    line = subprocess.run(args, capture_output=True, text=True, timeout=300, check=True).stdout.strip().splitlines()[-1]
    m = re.search(r"(\d+) gaps, filled (\d+) by spline, (\d+) by pca, (\d+) left absent", line)
    assert m, line
    assert int(m.group(1)) > 0 and int(m.group(2)) + int(m.group(3)) > 0
    assert line.endswith("read back with the same gaps: True")
