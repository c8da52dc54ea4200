"""Run functions for the CLI sweep tests (no tests here): the shirt and PILCO study runs with their
learning replaced by scripted learners, importable by a spawned pool worker.

Each stand-in calls the real study function (``clothfold.sweeps.studies.shirt_run`` or
``pilco_run``, so the summaries are the ones the commands write) with the learner it would call
patched for the call's duration. It appends its run directory's name to ``ROOT/calls.txt`` (what
a resumed sweep really ran) and raises when ``ROOT/fail`` names the run.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any
from unittest import mock

import numpy as np

from clothfold.learn.pilco import EpisodeRecord
from clothfold.sweeps import studies
from clothfold.tasks.shirt.pilco import ShirtRun

__all__ = ["PILCO", "SHIRT", "pilco_run", "scripted_e_m", "shirt_run"]

SHIRT = "test_cli_sweeps_support:shirt_run"
PILCO = "test_cli_sweeps_support:pilco_run"


def scripted_e_m(seed: int, episodes: int) -> list[float]:
    """The scripted learner's E_m per episode: halving from 0.4, shifted by the seed."""
    return [0.4 * 0.5**k + 0.001 * seed for k in range(episodes)]


def _enter(out: Path) -> None:
    root = Path(out).parent
    with (root / "calls.txt").open("a") as f:
        f.write(Path(out).name + "\n")
    fail = root / "fail"
    if fail.exists() and Path(out).name in fail.read_text().split():
        raise RuntimeError(f"scripted failure of {Path(out).name}")


def _task() -> SimpleNamespace:
    config = SimpleNamespace(n_moves=10, step_seconds=0.5, success_threshold=0.15, success_run=5, grid_step=0.01)
    return SimpleNamespace(config=config)


def _shirt(task: Any, config: Any, seed: int, on_episode: Any = None, **_: Any) -> ShirtRun:
    pilco = hasattr(config, "marker_term")
    method = ("pilco" if config.marker_term else "pilco-no-marker") if pilco else "qlearning"
    e_m = scripted_e_m(seed, config.max_episodes)
    first = next((k + 1 for k in range(4, len(e_m)) if max(e_m[k - 4 : k + 1]) < 0.15), None)
    for k in range(1, len(e_m) + 1):
        run = ShirtRun(method, seed, e_m[:k], [10 * e for e in e_m[:k]], None, [0.1] * k, [], [], {})
        on_episode(run)
    hand, controls = [[0.0, 0.0, 0.0]] * 10, [[0.0] * 4] * 10
    return ShirtRun(method, seed, e_m, [10 * e for e in e_m], first, [0.1] * len(e_m), hand, controls, {})


def shirt_run(out: Path, **kwargs: Any) -> dict[str, Any]:
    """``studies.shirt_run`` with a scripted learner."""
    _enter(out)
    with (
        mock.patch("clothfold.tasks.shirt.task.default_task", _task),
        mock.patch("clothfold.tasks.shirt.qlearning.run_shirt_qlearning", _shirt),
        mock.patch("clothfold.tasks.shirt.pilco.run_shirt_pilco", _shirt),
    ):
        return studies.shirt_run(out, **kwargs)


def _pilco(system: Any, config: Any, seed: int, on_episode: Any = None, **_: Any) -> SimpleNamespace:
    z = np.zeros((2, 2))
    records = []
    for k in range(config.max_episodes + 1):
        cost = 10.0 / (k + 1) + seed
        success = cost < 4.0 + seed
        record = EpisodeRecord(k, k == 0, z, z, z[:1], cost, np.nan if k == 0 else cost, 0.1, 0.2, success)
        records.append(record)
        on_episode(record)
    return SimpleNamespace(costs=[r.cost for r in records], episodes=records)


def pilco_run(out: Path, **kwargs: Any) -> dict[str, Any]:
    """``studies.pilco_run`` with a scripted learner."""
    _enter(out)
    with mock.patch("clothfold.learn.pilco.run_pilco", _pilco):
        return studies.pilco_run(out, **kwargs)
