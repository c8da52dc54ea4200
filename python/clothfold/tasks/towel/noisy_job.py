"""The main job under execution noise (``clothfold demo``, ``make demo``): the person's
demonstrations, their direct replay on the robot (the gap), the full method learning under the
noise, Fig. 6 with each action's estimated value and its uncertainty, and the returned action's
noisy re-executions."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from clothfold.tasks.towel.dataset import load_training_set, record_demonstrations
from clothfold.tasks.towel.figures import values_figure
from clothfold.tasks.towel.replay import replay_demonstrations
from clothfold.tasks.towel.robust import NoisyLearnConfig, learn_noisy

__all__ = ["run_noisy_job"]


def run_noisy_job(
    out: str | Path = "runs/demo",
    *,
    n_demos: int = 24,
    seed: int = 0,
    budget: int = 40,
    returned_executions: int = 10,
    progress: bool = True,
) -> dict[str, Any]:
    """Records ``n_demos`` demonstrations (``out/demos``), replays each once on the robot
    (``out/replay``), learns with the full method under noise (``out/run``, at most ``budget``
    executions), writes ``out/fig6_values.png`` and ``out/main_job.json`` (returned)."""
    root = Path(out)
    t0 = time.perf_counter()
    seconds: dict[str, float] = {}

    def lap(name: str, since: list[float] = [t0]) -> None:  # noqa: B006 - the running clock
        now = time.perf_counter()
        seconds[name] = now - since[0]
        since[0] = now

    rec = record_demonstrations(root / "demos", n_demos, seed=seed, progress=progress)
    lap("demos")
    replay = replay_demonstrations(root / "demos", root / "replay", seed=seed)
    lap("replay")
    training = load_training_set(root / "demos")
    config = NoisyLearnConfig(method="full", budget=budget, returned_executions=returned_executions)
    summary = learn_noisy(training, seed=seed, out=root / "run", config=config)
    values_figure(summary).savefig(root / "fig6_values.png", dpi=110)
    lap("learn")
    result = {
        "demonstrations": len(rec.names),
        "motions_performed": rec.attempts,
        "person_success_rate": len(rec.names) / rec.attempts if rec.attempts else None,
        "usable_after_cleaning": len(training.names),
        "replay_fold_rate": replay["fold_rate"],
        "replay_fold_rate_95ci": replay["fold_rate_95ci"],
        "executions": summary["executions"],
        "converged_at": summary["converged_at"],
        "sigma": summary["sigma"],
        "returned_value": summary["result_reward"],
        "returned_value_sem": summary["result_reward_sem"],
        "returned_fold_rate": summary["returned"]["fold_rate"],
        "returned_reexecutions": len(summary["returned"]["executions"]),
        "seconds": {**seconds, "total": time.perf_counter() - t0},
    }
    (root / "main_job.json").write_text(json.dumps(result, indent=1))
    return result
