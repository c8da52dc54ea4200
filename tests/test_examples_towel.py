"""The towel examples run as scripts and end with their summary line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_demonstrate(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples/towel/demonstrate.py"), "--n", "2", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    last = out.stdout.strip().splitlines()[-1]
    fields = dict(item.split("=") for item in last.split())
    assert int(fields["demonstrations"]) == 2
    assert float(fields["quality_min"]) >= 0.9
    assert (tmp_path / "demo_strip.png").exists()
