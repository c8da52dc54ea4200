"""Fig. 5 of the towel paper from recorded demonstrations (``clothfold towel regressors``): the
regressors of the expansion compared. The main job (``clothfold demo``) is
:mod:`clothfold.tasks.towel.noisy_job`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["regressor_figure_job"]


def regressor_figure_job(demos: str | Path, out: str | Path, *, seed: int = 0) -> list[dict[str, Any]]:
    """Fig. 5 from recorded demonstrations: writes ``out`` (PNG) and ``out`` with ``.json``."""
    from clothfold.tasks.towel.analysis import compare_regressors
    from clothfold.tasks.towel.dataset import load_training_set as load_session
    from clothfold.tasks.towel.figures import regressors_figure

    training = load_session(demos)
    scores = compare_regressors(training.observations, training.actions, rng=np.random.default_rng(seed))
    path = Path(out)
    regressors_figure(scores).savefig(path, dpi=110)
    rows = [s.__dict__ for s in scores]
    path.with_suffix(".json").write_text(json.dumps(rows, indent=1))
    return rows
