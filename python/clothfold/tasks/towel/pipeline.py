"""The main job (``clothfold demo``, ``make demo``): demonstrations, cleaning, learning with one
seed, and the figures, on embedded defaults."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from clothfold.learn import PowerConfig
from clothfold.tasks.towel.learning import LearnConfig, learn, load_training_set
from clothfold.tasks.towel.record import record_demonstrations

__all__ = ["regressor_figure_job", "run_main_job"]


def run_main_job(out: str | Path = "runs/demo", *, n_demos: int = 80, seed: int = 0, progress: bool = True) -> dict:
    """Records ``n_demos`` demonstrations, learns from them with ``seed``, writes
    ``out/run/summary.json``, ``out/fig6_rewards.png`` and ``out/main_job.json`` (timings and
    headline numbers), and returns the latter. (Fig. 5, the regressor comparison, takes minutes
    because of its neural network: ``clothfold towel regressors``.)"""
    from clothfold.viz import rewards_figure

    root = Path(out)
    t0 = time.perf_counter()
    rec = record_demonstrations(root / "demos", n_demos, seed=seed, progress=progress)
    t_demos = time.perf_counter() - t0
    training = load_training_set(root / "demos")
    t_clean = time.perf_counter() - t0 - t_demos
    summary = learn(training, seed=seed, out=root / "run", config=LearnConfig(power=PowerConfig(max_rollouts=20)))
    t_learn = time.perf_counter() - t0 - t_demos - t_clean
    fig = rewards_figure(summary)
    fig.savefig(root / "fig6_rewards.png", dpi=110)
    result: dict[str, Any] = {
        "demonstrations": len(rec.names),
        "motions_tried": rec.attempts,
        "usable_after_cleaning": len(training.names),
        "rollouts": len(summary["rollouts"]),
        "best_reward": summary["best_reward"],
        "converged_at": summary["converged_at"],
        "final_fold_quality": summary["final_fold_quality"],
        "best_fold_quality": max(r["fold_quality"] for r in summary["rollouts"]),
        "pca_components": summary["pca_components"],
        "seconds": {"demos": t_demos, "clean": t_clean, "learn": t_learn, "total": time.perf_counter() - t0},
    }
    (root / "main_job.json").write_text(json.dumps(result, indent=1))
    return result


def regressor_figure_job(demos: str | Path, out: str | Path, *, seed: int = 0) -> list[dict[str, Any]]:
    """Fig. 5 from recorded demonstrations: writes ``out`` (PNG) and ``out`` with ``.json``."""
    import numpy as np

    from clothfold.tasks.towel.analysis import compare_regressors
    from clothfold.viz import regressors_figure

    training = load_training_set(demos)
    scores = compare_regressors(training.observations, training.actions, rng=np.random.default_rng(seed))
    path = Path(out)
    regressors_figure(scores).savefig(path, dpi=110)
    rows = [s.__dict__ for s in scores]
    path.with_suffix(".json").write_text(json.dumps(rows, indent=1))
    return rows
