"""The command line under hostile arguments: usage errors exit 2 with one line on stderr,
run-time failures exit 1 with one line, never a traceback; unwritable outputs are reported
before any work starts."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.cli import main

USAGE = [
    ["pilco", "pendulum", "--out", "{tmp}/r", "--episodes", "-1"],
    ["pilco", "pendulum", "--out", "{tmp}/r", "--horizon", "1e300"],
    ["pilco", "pendulum", "--out", "{tmp}/r", "--horizon", "nan"],
    ["pilco", "pendulum", "--out", "{tmp}/r", "--basis", "2.5"],
    ["pilco", "pendulum", "--out", "{tmp}/file"],
    ["demos", "--n", "-1", "--out", "{tmp}/d"],
    ["demo", "--max-rollouts", "-1", "--out", "{tmp}/d"],
    ["shirt", "sweep", "--seeds", "-1", "--out", "{tmp}/s"],
    ["shirt", "learn", "--method", "pilco", "--out", "{tmp}/s", "--iterations", "0"],
    ["shirt", "table", "{tmp}/missing"],
    ["clean", "{tmp}/missing.c3d", "-o", "{tmp}/o.c3d"],
    ["clean", "{tmp}/file", "-o", "{tmp}/o.c3d", "--report", "{tmp}/nodir/x.json"],
    ["clean", "{tmp}/file", "-o", "{tmp}", "--max-jump", "-1"],
    ["towel", "learn", "--demos", "{tmp}", "--out", "{tmp}/r", "--evaluations", "x"],
    ["towel", "sweep", "--out", "{tmp}/w", "--workers", "0"],
    ["towel", "regressors", "--demos", "{tmp}", "--out", "{tmp}"],
]


def _fill(argv: list[str], tmp: Path) -> list[str]:
    (tmp / "file").write_text("not a folder")
    return [a.format(tmp=tmp) for a in argv]


@pytest.mark.parametrize("argv", USAGE, ids=[" ".join(a[:3]) + f"-{i}" for i, a in enumerate(USAGE)])
def test_usage_errors_exit_2_with_one_line(argv: list[str], tmp_path: Path, capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(_fill(argv, tmp_path))
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root writes everywhere")
def test_a_read_only_output_folder_is_a_usage_error(tmp_path: Path, capsys) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    with pytest.raises(SystemExit) as exit_:
        main(["pilco", "pendulum", "--out", str(ro / "run")])
    assert exit_.value.code == 2


def test_bad_json_is_a_run_time_error_without_traceback(tmp_path: Path) -> None:
    (tmp_path / "pilco-0").mkdir()
    (tmp_path / "pilco-0" / "summary.json").write_text("{not json")
    out = subprocess.run(
        [sys.executable, "-m", "clothfold", "shirt", "table", str(tmp_path)], capture_output=True, text=True
    )
    assert out.returncode == 1
    assert len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr


def test_a_corrupt_capture_is_a_run_time_error(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.c3d"
    bad.write_bytes(b"\x00" * 100)
    assert main(["clean", str(bad), "-o", str(tmp_path / "o.c3d")]) == 1
    assert "Traceback" not in capsys.readouterr().err


NUMBERS = st.one_of(
    st.integers(min_value=-(2**70), max_value=-1).map(str),
    st.sampled_from(["nan", "inf", "-inf", "1e400", "", "x", "2.5", "0x10", "1e300"]),
)


@settings(max_examples=40, deadline=None)
@given(
    option=st.sampled_from(["--episodes", "--iterations", "--basis", "--horizon", "--seed", "--restarts"]),
    value=NUMBERS,
)
def test_pilco_numbers_never_reach_the_run(option: str, value: str) -> None:
    """Every value drawn is out of range or not a number for these options (none of them
    takes a negative value, an infinity or NaN): each must be a usage error, exit 2."""
    if option == "--horizon" and value == "2.5":
        return  # 2.5 s is a valid horizon
    with pytest.raises(SystemExit) as exit_:
        main(["pilco", "pendulum", "--out", "/nonexistent-dir-for-cli-test/r", option, value])
    assert exit_.value.code == 2
