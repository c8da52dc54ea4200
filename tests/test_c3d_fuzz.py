"""Fuzzing C3D reading: single-bit flips and byte substitutions over every byte of the header
and parameter section of two real captures and of a file we write, and over their data.

The mutants are read in a child process (tests/c3d_fuzz_worker.py) so that a crash or a hang
fails the test instead of taking pytest down: 0 crashes, 0 hangs, and each mutant gives a
C3DError naming its path or a reading that differs from the original only where the mutated
byte lies.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from clothfold.mocap import Recording, write_c3d

ROOT = Path(__file__).resolve().parents[1]
WORKER = Path(__file__).with_name("c3d_fuzz_worker.py")
REAL = [ROOT / "data/c3d/ezc3d/Optotrak.c3d", ROOT / "data/c3d/c3d_org/sample_02/dec_int.c3d"]


def _ours(directory: Path) -> Path:
    rng = np.random.default_rng(7)
    pts = rng.normal(size=(40, 6, 3))
    pts[rng.random((40, 6)) < 0.1] = np.nan
    path = directory / "ours.c3d"
    write_c3d(path, Recording(2 + np.arange(40) / 120, pts, [f"m{i}" for i in range(6)], 120.0))
    return path


def _fuzz(tmp_path: Path, files: list[Path], stride: int, kinds: str, timeout: float) -> dict:
    work = tmp_path / "mutants"
    work.mkdir()
    args = [sys.executable, str(WORKER), str(work), "0", str(stride), kinds, *map(str, files)]
    run = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    assert run.returncode == 0, f"the reader died (code {run.returncode}): {run.stderr[-2000:]}"
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_every_header_and_parameter_byte_mutated(tmp_path: Path) -> None:
    result = _fuzz(tmp_path, [*REAL, _ours(tmp_path)], stride=97, kinds="one", timeout=900)
    assert result["n_failures"] == 0, result["failures"]
    assert result["mutants"] > 10_000 and result["refused"] > 100 and result["read"] > 1000


@pytest.mark.slow
def test_every_byte_mutated_both_ways(tmp_path: Path) -> None:
    files = [*REAL, ROOT / "data/captures/85_02.c3d", ROOT / "data/c3d/c3d_org/sample_02/sgi_real.c3d"]
    result = _fuzz(tmp_path, [*files, _ours(tmp_path)], stride=31, kinds="both", timeout=7200)
    assert result["n_failures"] == 0, result["failures"]
