"""The gap between the person and the robot, measured before any learning: every demonstration
executed directly on the robot (``clothfold towel replay --demos DIR --out OUT``).

Each demonstration's θ (from the capture, as the learning sees it) is executed ``executions``
times under the execution noise; ``OUT/replay.json`` holds one entry per demonstration (the
person's fold quality, the robot's mean reward and fold quality, its fold rate, reach, slowed
frames and tracking error) and the overall fold rate with its 95 % Wilson interval;
``OUT/replay.md`` the table and ``OUT/replay.png`` the figure. Every execution is kept on disk
(:class:`~clothfold.tasks.towel.execution.Executor`): an interrupted replay resumes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

import numpy as np

from clothfold.exceptions import InvalidArgumentError
from clothfold.robot import Robot, wam_torso
from clothfold.robot.acceleration import WAM_ACCELERATION
from clothfold.tasks.towel.dataset import load_training_set
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.execution import Executor
from clothfold.tasks.towel.learning import SUCCESS_QUALITY
from clothfold.tasks.towel.noise import ExecutionNoise
from clothfold.tasks.towel.rollout import RolloutConfig

__all__ = ["replay_demonstrations", "replay_markdown", "wilson"]


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % by default)."""
    if n <= 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (float(max(0.0, centre - half)), float(min(1.0, centre + half)))


def replay_demonstrations(
    demos: str | Path,
    out: str | Path,
    *,
    executions: int = 1,
    noise: ExecutionNoise | None = None,
    source: Literal["capture", "exact"] = "capture",
    seed: int = 0,
    task: TowelTask | None = None,
    rollout: RolloutConfig | None = None,
    acceleration: tuple[float, ...] | None = WAM_ACCELERATION,
    figure: bool = True,
) -> dict[str, Any]:
    """Executes every demonstration of ``demos`` directly on the robot (see the module's doc);
    returns the content of ``OUT/replay.json``."""
    if not isinstance(executions, int | np.integer) or executions < 1:
        raise InvalidArgumentError(f"executions: must be an integer >= 1, got {executions!r}", "executions")
    noise = noise or ExecutionNoise()
    task = task or TowelTask()
    rollout = rollout or RolloutConfig()
    training = load_training_set(demos, source=source)
    manifest = json.loads((Path(demos) / "manifest.json").read_text())
    person = {d["name"]: d["quality"] for d in manifest.get("demonstrations", [])}
    root = Path(out)
    entries = []
    with Robot(wam_torso()) as robot:
        run = Executor(
            task, robot, training.finals, noise, rollout, seed, root / "executions", acceleration=acceleration
        )
        for i, name in enumerate(training.names):
            for _ in range(executions):
                run(training.actions[i], "replay", i)
            mine = [r for r in run.records if r["entry"] == i]
            q = np.array([r["fold_quality"] for r in mine])
            entries.append(
                {
                    "name": name,
                    "person_fold_quality": person.get(name),
                    "reward": float(np.mean([r["reward"] for r in mine])),
                    "fold_quality": float(q.mean()),
                    "fold_rate": float(np.mean(q >= SUCCESS_QUALITY)),
                    "reach": float(np.mean([r["reachable"] for r in mine])),
                    "slowed": float(np.mean([r["slowed"] for r in mine])),
                    "tracking_error_m": float(np.mean([r["tracking_error_m"] for r in mine])),
                    "max_ik_error_m": float(np.max([r["max_ik_error_m"] for r in mine])),
                    "executions": len(mine),
                }
            )
    folds = sum(r["fold_quality"] >= SUCCESS_QUALITY for r in run.records)
    result = {
        "demos": str(demos),
        "source": source,
        "executions_per_demonstration": executions,
        "executions": len(run.records),
        "noise": noise.__dict__,
        "ik_method": rollout.ik_method,
        "orientation": rollout.orientation,
        "acceleration": acceleration,
        "skipped_demonstrations": training.skipped,
        "fold_rate": folds / len(run.records),
        "fold_rate_95ci": wilson(folds, len(run.records)),
        "median_reward": float(np.median([r["reward"] for r in run.records])),
        "median_fold_quality": float(np.median([r["fold_quality"] for r in run.records])),
        "median_reach": float(np.median([e["reach"] for e in entries])),
        "median_slowed": float(np.median([e["slowed"] for e in entries])),
        "median_tracking_error_m": float(np.median([e["tracking_error_m"] for e in entries])),
        "demonstrations": entries,
    }
    (root / "replay.json").write_text(json.dumps(result, indent=1))
    (root / "replay.md").write_text(replay_markdown(result))
    if figure:
        _figure(result, root / "replay.png")
    return result


def replay_markdown(result: dict[str, Any]) -> str:
    """The replay's summary line and per-demonstration table as markdown."""
    lo, hi = result["fold_rate_95ci"]
    head = (
        f"Direct replay of {len(result['demonstrations'])} demonstrations (θ from the {result['source']}), "
        f"{result['executions']} executions: fold rate {100 * result['fold_rate']:.0f} % "
        f"(95 % CI {100 * lo:.0f}–{100 * hi:.0f} %), median reward {result['median_reward']:.3f}, "
        f"median fold quality {result['median_fold_quality']:.2f}, median reach {100 * result['median_reach']:.1f} %, "
        f"median slowed frames {100 * result['median_slowed']:.1f} %, median tracking error "
        f"{1e3 * result['median_tracking_error_m']:.1f} mm.\n\n"
        "| demonstration | person's fold quality | robot's reward | robot's fold quality | fold rate | reach | "
        "slowed frames | tracking error (mm) |\n|---|---|---|---|---|---|---|---|\n"
    )
    rows = [
        f"| {e['name']} | {e['person_fold_quality']:.2f} | {e['reward']:.3f} | {e['fold_quality']:.2f} | "
        f"{100 * e['fold_rate']:.0f} % | {100 * e['reach']:.1f} % | {100 * e['slowed']:.1f} % | "
        f"{1e3 * e['tracking_error_m']:.1f} |"
        for e in result["demonstrations"]
    ]
    return head + "\n".join(rows) + "\n"


def _figure(result: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    e = result["demonstrations"]
    x = np.arange(len(e))
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    axes[0].bar(x - 0.2, [d["person_fold_quality"] or 0 for d in e], 0.4, label="person")
    axes[0].bar(x + 0.2, [d["fold_quality"] for d in e], 0.4, label="robot")
    axes[0].axhline(SUCCESS_QUALITY, color="k", lw=0.8, ls="--")
    axes[0].set_ylabel("fold quality")
    axes[0].legend(loc="lower right")
    axes[1].bar(x, [d["reward"] for d in e], color="tab:green")
    axes[1].set_ylabel("reward")
    axes[2].bar(x - 0.2, [100 * d["reach"] for d in e], 0.4, label="reached")
    axes[2].bar(x + 0.2, [100 * d["slowed"] for d in e], 0.4, label="slowed")
    axes[2].set_ylabel("% of frames")
    axes[2].set_xlabel("demonstration")
    axes[2].legend(loc="center right")
    lo, hi = result["fold_rate_95ci"]
    axes[0].set_title(
        f"direct replay: fold rate {100 * result['fold_rate']:.0f} % (95 % CI {100 * lo:.0f}–{100 * hi:.0f} %)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
