"""The main job (``clothfold demo``, ``make demo``): demonstrations, cleaning, learning with one
seed (captured and exact observations), the finishing motion, the figures and the animation, on
embedded defaults."""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from clothfold.learn import PowerConfig
from clothfold.tasks.towel.analysis import components_by_rate
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.finishing import finish_fold
from clothfold.tasks.towel.learning import LearnConfig, headline, learn, load_training_set
from clothfold.tasks.towel.record import record_demonstrations
from clothfold.tasks.towel.rollout import RolloutConfig, execute

__all__ = ["observation_spread", "regressor_figure_job", "run_main_job"]


def observation_spread(
    task: TowelTask,
    robot: Any,
    action: NDArray[np.float64],
    finals: NDArray[np.float64],
    *,
    seeds: int = 5,
) -> dict[str, Any]:
    """The reward of one action observed exactly and through ``seeds`` independent captures
    (capture noise, ghosts, occlusions, then the cleaning): how much of the reward's spread the
    observation alone makes."""
    exact = execute(task, robot, action, finals, rng=np.random.default_rng(0), config=RolloutConfig(observe="exact"))
    captured = [execute(task, robot, action, finals, rng=np.random.default_rng(1000 + s)).reward for s in range(seeds)]
    return {
        "exact_reward": exact.reward,
        "capture_rewards": captured,
        "capture_mean": float(np.mean(captured)),
        "capture_std": float(np.std(captured, ddof=1)) if seeds > 1 else 0.0,
        "capture_range": float(np.ptp(captured)),
        "fold_quality": exact.fold_quality,
    }


def run_main_job(
    out: str | Path = "runs/demo", *, n_demos: int = 80, seed: int = 0, progress: bool = True, max_rollouts: int = 20
) -> dict:
    """The main job: records ``n_demos`` demonstrations, learns from them with ``seed`` (rollouts
    observed through the capture, as in the paper, and once more with the simulator's exact
    markers for comparison), and writes into ``out``: ``run/summary.json`` (and
    ``run_exact/``), ``fig4_components.png``, ``fig6_rewards.png``, ``best_rollout.mp4``
    (1280 × 720, a GIF where ffmpeg is missing: the best rollout, the robot drawn from its link
    poses, then the scripted finishing motion), and ``main_job.json`` (timings and
    headline numbers, returned). ``max_rollouts`` caps the reinforcement rollouts. (Fig. 5, the
    regressor comparison, takes minutes because of its neural network: ``clothfold towel
    regressors``.)"""
    from clothfold.robot import Robot, wam_torso
    from clothfold.tasks.towel.demo_video import write_demo_video
    from clothfold.tasks.towel.figures import components_figure, rewards_figure

    root = Path(out)
    t0 = time.perf_counter()
    seconds: dict[str, float] = {}

    def lap(name: str, since: list[float] = [t0]) -> None:  # noqa: B006 - the running clock
        now = time.perf_counter()
        seconds[name] = now - since[0]
        since[0] = now

    rec = record_demonstrations(root / "demos", n_demos, seed=seed, progress=progress)
    lap("demos")
    training = load_training_set(root / "demos", keep_recordings=True)
    lap("clean")
    assert training.recordings is not None
    counts = components_by_rate(training.recordings)
    components_figure(counts).savefig(root / "fig4_components.png", dpi=110)
    lap("fig4")
    config = LearnConfig(power=PowerConfig(max_rollouts=max_rollouts))
    summary = learn(training, seed=seed, out=root / "run", config=config)
    rewards_figure(summary).savefig(root / "fig6_rewards.png", dpi=110)
    lap("learn")
    exact = learn(
        training, seed=seed, out=root / "run_exact", config=replace(config, rollout=RolloutConfig(observe="exact"))
    )
    lap("learn_exact")

    task = config.task
    rollouts = summary["rollouts"]
    best = max(range(len(rollouts)), key=lambda k: rollouts[k]["reward"])
    best_action = np.load(root / "run" / f"rollout_{best:03d}.npz")["action"]
    with Robot(wam_torso()) as robot:
        spread = observation_spread(task, robot, best_action, training.finals)
        r = execute(
            task,
            robot,
            best_action,
            training.finals,
            rng=np.random.default_rng(0),
            config=RolloutConfig(observe="exact"),
        )
    finish = finish_fold(task, r.final_state, r.final_positions)
    lap("compare_finish")
    video = write_demo_video(
        r,
        finish,
        root / "best_rollout.mp4",
        task=task,
        name=f"rollout {best + 1} (reward {rollouts[best]['reward']:.3f}) + finishing",
        fps=12.0,
    )
    lap("animation")

    result: dict[str, Any] = {
        "demonstrations": len(rec.names),
        "motions_tried": rec.attempts,
        "usable_after_cleaning": len(training.names),
        "pca_components": summary["pca_components"],
        "fig4_components": {
            f"{rate:g} Hz": {f"{100 * f:.0f} %": n for f, n in c.items()} for rate, c in counts.items()
        },
        "capture": headline(summary),
        "exact": headline(exact),
        "best_rollout": best + 1,
        "video": str(video.path),
        "best_fold_quality": rollouts[best]["fold_quality"],
        "observation_spread": spread,
        "fold_error_after_finishing_m": finish.fold_error,
        "fold_error_before_finishing_m": finish.fold_error_before,
        "notes": summary["notes"],
        "seconds": {**seconds, "total": time.perf_counter() - t0},
    }
    (root / "main_job.json").write_text(json.dumps(result, indent=1))
    return result


def regressor_figure_job(demos: str | Path, out: str | Path, *, seed: int = 0) -> list[dict[str, Any]]:
    """Fig. 5 from recorded demonstrations: writes ``out`` (PNG) and ``out`` with ``.json``."""
    import numpy as np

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
