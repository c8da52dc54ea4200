"""The towel paper's learning, orchestrated: the training set from cleaned captures, the
exploration layer (k-means, M = 10), the expansion layer (PCA 99 %, RBF O → θ, Gaussian samples
within 0.2 s of the best explored duration, l = 5) and the modified PoWER until the last three
rewards lie within 0.001 (or a rollout cap). Every rollout is recorded.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import ClothfoldError, InvalidArgumentError
from clothfold.learn import (
    ActionNoise,
    KMeansConfig,
    PowerConfig,
    PowerSearch,
    RBFRegressor,
    expand,
    explore,
    fit_pca,
)
from clothfold.mocap import clean, read_c3d
from clothfold.robot import Robot, wam_torso
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.rollout import Rollout, RolloutConfig, execute
from clothfold.trajectory import FIXED_FRAMES, to_fixed

__all__ = [
    "METHODS",
    "SUCCESS_QUALITY",
    "LearnConfig",
    "Method",
    "TrainingSet",
    "headline",
    "learn",
    "load_training_set",
]

#: The learning methods: the paper's full method and the three baselines.
#:
#: - ``full``: exploration (k-means), expansion (PCA + RBF + Gaussian), the modified PoWER.
#: - ``power_importance``: exploration, then PoWER with its original importance-sampling update
#:   (over the ``n_best`` best rollouts so far, the explored ones included), started from the
#:   best explored action.
#: - ``rl_random``: the modified PoWER started from one demonstration drawn at random, no
#:   exploration or expansion (that demonstration's execution is the first ``rl`` rollout).
#: - ``explore``: the exploration layer alone; its result is its best-rewarded rollout.
Method = Literal["full", "power_importance", "rl_random", "explore"]
METHODS: tuple[str, ...] = ("full", "power_importance", "rl_random", "explore")

#: The fold quality a run must end with to count as a success.
SUCCESS_QUALITY = 0.9


@dataclass(frozen=True)
class TrainingSet:
    """The demonstrations as the paper's fixed-length vectors.

    Attributes:
        observations: ``(S, 150 × 85)`` O from the cleaned captures.
        actions: ``(S, 150 × 7)`` θ from the hands' paths.
        names: the demonstrations' names; ``skipped`` those whose capture could not be cleaned.
        recordings: the cleaned captures ``(times (T,), points (T, 28, 3))`` at their own rate,
            when kept (``load_training_set(..., keep_recordings=True)``; for Fig. 4).
    """

    observations: NDArray[np.float64] = field(repr=False)
    actions: NDArray[np.float64] = field(repr=False)
    names: list[str]
    skipped: list[str]
    recordings: list[tuple[NDArray[np.float64], NDArray[np.float64]]] | None = field(default=None, repr=False)

    @property
    def finals(self) -> NDArray[np.float64]:
        """``(S, 28, 3)`` the final frames (for the reward)."""
        o = self.observations.reshape(len(self.names), FIXED_FRAMES, -1)
        return o[:, -1, 1:].reshape(len(self.names), -1, 3)

    @property
    def durations(self) -> NDArray[np.float64]:
        return self.actions.reshape(len(self.names), FIXED_FRAMES, -1)[:, -1, 0]


def load_training_set(directory: str | Path, *, max_jump: float = 0.04, keep_recordings: bool = False) -> TrainingSet:
    """Reads ``demo_*.c3d`` (cleaned here) and ``demo_*.npz`` (the hands) from ``directory``.
    A capture that cannot be cleaned completely is skipped and listed, not fatal."""
    d = Path(directory)
    obs, acts, names, skipped = [], [], [], []
    recordings: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
    for c3d in sorted(d.glob("demo_*.c3d")):
        data = np.load(c3d.with_suffix(".npz"))
        try:
            cleaned = clean(read_c3d(c3d), n_markers=28, max_jump=max_jump)
            o = to_fixed(cleaned.recording.times, cleaned.recording.points)
            if not np.all(np.isfinite(o)):
                raise ClothfoldError("gaps left unfilled")
        except ClothfoldError:
            skipped.append(c3d.stem)
            continue
        obs.append(o.ravel())
        acts.append(to_fixed(data["times"], data["hands"]).ravel())
        names.append(c3d.stem)
        if keep_recordings:
            recordings.append((cleaned.recording.times, cleaned.recording.points))
    if not names:
        raise InvalidArgumentError(f"directory: no usable demonstrations in {d}", "directory")
    return TrainingSet(np.stack(obs), np.stack(acts), names, skipped, recordings if keep_recordings else None)


@dataclass(frozen=True)
class LearnConfig:
    """The learning run: the paper's M, variance, ε and l, and the policy search.

    ``evaluations`` re-executions of the returned action (the best-rewarded rollout's, θ_top)
    after learning, each with a smooth execution error of ``evaluation_jitter`` metres (the
    standard deviation of Gaussian bumps in time on every gripper coordinate, as a robot's
    repeatability would add), drawn from their own random stream so that they do not change
    the learning. They measure how reliably the returned action folds, which one rollout in a
    chaotic swing cannot tell.
    """

    method: Method = "full"
    clusters: int = 10
    variance: float = 0.99
    epsilon: float = 0.2
    expansions: int = 5
    power: PowerConfig = field(default_factory=PowerConfig)
    noise_components: int = 10
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    task: TowelTask = field(default_factory=TowelTask)
    evaluations: int = 0
    evaluation_jitter: float = 0.001

    def __post_init__(self) -> None:
        if not isinstance(self.evaluations, int) or self.evaluations < 0:
            raise InvalidArgumentError(f"evaluations: must be an integer >= 0, got {self.evaluations!r}", "evaluations")
        if not np.isfinite(self.evaluation_jitter) or self.evaluation_jitter <= 0:
            raise InvalidArgumentError(
                f"evaluation_jitter: must be a finite number > 0, got {self.evaluation_jitter!r}", "evaluation_jitter"
            )


def _record(phase: str, r: Rollout) -> dict[str, Any]:
    return {
        "phase": phase,
        "reward": r.reward,
        "fold_quality": r.fold_quality,
        "reachable": r.reachable_fraction,
        "slowed": float(r.trajectory.slowed.mean()),
        "collisions": len(r.trajectory.collisions),
        "max_ik_error_m": float(r.trajectory.error.max()),
        "leftover_samples": r.leftover_samples,
    }


def learn(training: TrainingSet, *, seed: int, out: str | Path, config: LearnConfig | None = None) -> dict[str, Any]:
    """Runs ``config.method`` (default the paper's: explore, expand, reinforce); writes
    ``out/summary.json`` and ``out/rollout_NNN.npz``, and returns the summary.

    The summary holds ``seed``, ``method``, ``rollouts`` (``phase``, ``reward``,
    ``fold_quality`` and the robot's report, in order), ``converged_at`` (total rollouts when the
    last three reinforcement rewards first lay within the tolerance, or ``None``),
    ``first_success_at`` (total rollouts when the fold quality first reached
    :data:`SUCCESS_QUALITY`, or ``None``), ``final_reward`` and ``final_fold_quality`` (the last
    rollout's; for ``explore``, the best-rewarded one's), ``result_*`` (the returned action's: the
    best-rewarded rollout), ``evaluation`` (its jittered re-executions, or ``None``; see
    :class:`LearnConfig`) and what was reported, not fatal: fewer
    demonstrations than clusters, captures that could not be cleaned, rollouts the robot could
    not follow.
    """
    config = config or LearnConfig()
    if config.method not in METHODS:
        raise InvalidArgumentError(f"method: unknown {config.method!r}, expected one of {METHODS}", "method")
    rng = np.random.default_rng(seed)
    run = Path(out)
    run.mkdir(parents=True, exist_ok=True)
    finals = training.finals
    records: list[dict[str, Any]] = []
    executed: list[tuple[NDArray[np.float64], float]] = []
    notes: list[str] = []
    pca_components: int | None = None
    expansion_draws: int | None = None
    search: PowerSearch | None = None

    with Robot(wam_torso()) as robot:

        def rollout(phase: str, action: NDArray[np.float64]) -> Rollout:
            r = execute(config.task, robot, action, finals, rng=rng, config=config.rollout)
            k = len(records)
            np.savez_compressed(
                run / f"rollout_{k:03d}.npz",
                action=r.action,
                achieved=r.achieved,
                observation=r.observation,
                q=r.trajectory.q,
                reachable=r.trajectory.reachable,
            )
            records.append(_record(phase, r))
            executed.append((r.action.ravel(), r.reward))
            return r

        if config.method == "rl_random":
            start = int(rng.integers(len(training.names)))
            rollout("rl", training.actions[start])
            seeds = [executed[0]]
        else:
            m = min(config.clusters, len(training.names))
            if m < config.clusters:
                notes.append(
                    f"{len(training.names)} usable demonstrations: exploration uses M = {m}, not {config.clusters}"
                )
            clusters = explore(training.actions, KMeansConfig(n_clusters=m), rng=rng)
            for i in clusters.representatives:
                rollout("explore", training.actions[i])
            best = int(np.argmax([r for _, r in executed]))
            best_action = executed[best][0].reshape(FIXED_FRAMES, -1)
            seeds = [executed[best]]
            if config.method == "power_importance":
                seeds = list(executed)
            if config.method == "full":
                pca = fit_pca(training.observations, config.variance)
                pca_components = pca.n_components
                reduced = pca.transform(training.observations)
                rbf = RBFRegressor().fit(reduced, training.actions)
                t_index = (FIXED_FRAMES - 1) * (training.observations.shape[1] // FIXED_FRAMES)

                def duration_of(z: NDArray[np.float64]) -> NDArray[np.float64]:
                    return pca.inverse(z)[:, t_index]

                grown = expand(
                    reduced,
                    rbf.predict,
                    duration_of,
                    float(best_action[-1, 0]),
                    n=config.expansions,
                    epsilon=config.epsilon,
                    rng=rng,
                )
                expansion_draws = grown.draws
                for a in grown.actions:
                    rollout("expand", a)
                seeds = list(executed)

        if config.method != "explore":
            power = config.power
            if config.method == "power_importance":
                power = replace(power, update="importance")
            search = PowerSearch(
                power,
                ActionNoise.from_actions(training.actions, config.noise_components),
                seeds=seeds,
            )
            while not search.done:
                a = search.propose(rng)
                r = rollout("rl", a)
                search.tell(a, r.reward)

    unfollowed = [k for k, r in enumerate(records) if r["reachable"] < 1.0]
    if unfollowed:
        notes.append(
            f"{len(unfollowed)} of {len(records)} rollouts the robot could not follow everywhere (reach < 100 %)"
        )
    if training.skipped:
        notes.append(f"{len(training.skipped)} captures could not be cleaned and were skipped: {training.skipped}")
    # The action the method returns: the best-rewarded one it executed (θ_top; for the modified
    # PoWER also the point its update contracts to). Its re-executions start from a robot of
    # their own, as the rollouts did, so that they do not depend on the last rollout's pose.
    result = max(range(len(records)), key=lambda k: records[k]["reward"])
    evaluation = _evaluate(config, finals, executed[result][0], seed) if config.evaluations else None
    if config.method == "explore":
        final = result
        converged_at = None
    else:
        assert search is not None
        final = len(records) - 1
        converged_at = len(records) if search.converged else None
    first_success = next((k + 1 for k, r in enumerate(records) if r["fold_quality"] >= SUCCESS_QUALITY), None)
    summary = {
        "seed": seed,
        "method": config.method,
        "rollouts": records,
        "converged_at": converged_at,
        "first_success_at": first_success,
        "final_rollout": final,
        "final_reward": records[final]["reward"],
        "final_fold_quality": records[final]["fold_quality"],
        "best_reward": max(r["reward"] for r in records),
        "result_rollout": result,
        "result_reward": records[result]["reward"],
        "result_fold_quality": records[result]["fold_quality"],
        "evaluation": evaluation,
        "pca_components": pca_components,
        "expansion_draws": expansion_draws,
        "demonstrations": len(training.names),
        "skipped_demonstrations": training.skipped,
        "notes": notes,
        "config": {
            "method": config.method,
            "clusters": config.clusters,
            "variance": config.variance,
            "epsilon": config.epsilon,
            "expansions": config.expansions,
            "power": asdict(config.power),
            "noise_components": config.noise_components,
            "observe": config.rollout.observe,
            "orientation": config.rollout.orientation,
            "evaluations": config.evaluations,
            "evaluation_jitter": config.evaluation_jitter,
        },
    }
    (run / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def _evaluate(
    config: LearnConfig, finals: NDArray[np.float64], action: NDArray[np.float64], seed: int
) -> dict[str, Any]:
    """Re-executes ``action`` ``config.evaluations`` times with smooth execution jitter,
    rewarded against ``finals``."""
    rng = np.random.default_rng([seed, 0x65_76_61_6C])  # a stream of its own
    jitter = ActionNoise.time_basis(FIXED_FRAMES, amplitude=config.evaluation_jitter)
    rewards, qualities = [], []
    with Robot(wam_torso()) as robot:
        for _ in range(config.evaluations):
            r = execute(config.task, robot, action + jitter.sample(rng), finals, rng=rng, config=config.rollout)
            rewards.append(r.reward)
            qualities.append(r.fold_quality)
    q = np.array(qualities)
    return {
        "jitter_m": config.evaluation_jitter,
        "rewards": rewards,
        "fold_qualities": qualities,
        "mean_fold_quality": float(q.mean()),
        "success_rate": float(np.mean(q >= SUCCESS_QUALITY)),
    }


def headline(summary: dict[str, Any]) -> dict[str, Any]:
    """A learning run's headline numbers from its :func:`learn` summary: rollouts, convergence,
    first success, final reward and fold quality, best reward, the returned action's fold
    quality and, when evaluated, its success rate under execution jitter."""
    evaluation = summary.get("evaluation")
    return {
        "rollouts": len(summary["rollouts"]),
        "converged_at": summary["converged_at"],
        "first_success_at": summary["first_success_at"],
        "final_reward": summary["final_reward"],
        "final_fold_quality": summary["final_fold_quality"],
        "best_reward": summary["best_reward"],
        "result_fold_quality": summary.get("result_fold_quality"),
        "evaluated_success": None if evaluation is None else evaluation["success_rate"],
    }
