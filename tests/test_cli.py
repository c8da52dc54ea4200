"""The ``clothfold`` command: ``python -m clothfold`` runs its subcommands, and the light entry
points (the command's parser, the simulator, registration, mocap) do not import the heavy
learning stack."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Top-level packages only the learning commands need (scikit-learn: the towel's regressors and
#: k-means; JAX: PILCO).
HEAVY = ("sklearn", "jax", "jaxlib")


def _imported_after(code: str) -> list[str]:
    """Top-level packages of :data:`HEAVY` in ``sys.modules`` after running ``code`` in a fresh
    interpreter."""
    probe = f"{code}\nimport sys\nprint(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=300)
    return json.loads(out.stdout.strip().splitlines()[-1].replace("'", '"'))


@pytest.mark.parametrize(
    "code",
    [
        "import clothfold.sim",
        "import clothfold.registration",
        "import clothfold.mocap",
        "import clothfold.robot",
        "from clothfold.cli import build_parser; build_parser().format_help()",
        "import runpy, sys\nsys.argv = ['clothfold', '--help']\ntry:\n"
        "    runpy.run_module('clothfold', run_name='__main__')\nexcept SystemExit:\n    pass",
    ],
    ids=["sim", "registration", "mocap", "robot", "parser", "help"],
)
def test_light_entry_points_do_not_import_the_learning_stack(code: str) -> None:
    assert _imported_after(code) == []


def test_the_probe_sees_the_learning_stack() -> None:
    """The probe above can fail: importing the PILCO library does bring JAX in."""
    assert "jax" in _imported_after("import clothfold.learn.pilco")


def test_python_m_clothfold_help_lists_every_command() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "clothfold", "--help"], capture_output=True, text=True, check=True, timeout=300
    )
    for command in ("demo", "demos", "towel", "clean", "pilco", "shirt"):
        assert command in out.stdout


def test_cli_demo_runs_the_main_job(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "clothfold", "demo", "--n", "6", "--budget", "12", "--returned-executions", "2"]
        + ["--out", str(tmp_path), "-q"],
        capture_output=True,
        text=True,
        check=True,
        timeout=900,
    )
    assert out.stdout.strip().splitlines()[-1].startswith("main job: 6 demonstrations")
    assert (tmp_path / "run" / "summary.json").exists()


def test_cli_pilco_writes_the_summary(tmp_path: Path) -> None:
    run = tmp_path / "run"
    args = ["pilco", "pendulum", "--seed", "2", "--out", str(run), "--episodes", "1", "--iterations", "3"]
    out = subprocess.run(
        [sys.executable, "-m", "clothfold", *args, "--horizon", "1", "--basis", "3", "--quiet"],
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
