"""The towel paper's learning, orchestrated: the training set from cleaned captures, the
exploration layer (k-means, M = 10), the expansion layer (PCA 99 %, RBF O → θ, Gaussian samples
within 0.2 s of the best explored duration, l = 5) and the modified PoWER until the last three
rewards lie within 0.001 (or a rollout cap). Every rollout is recorded.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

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

__all__ = ["LearnConfig", "TrainingSet", "learn", "load_training_set"]


@dataclass(frozen=True)
class TrainingSet:
    """The demonstrations as the paper's fixed-length vectors.

    Attributes:
        observations: ``(S, 150 × 85)`` O from the cleaned captures.
        actions: ``(S, 150 × 7)`` θ from the hands' paths.
        names: the demonstrations' names; ``skipped`` those whose capture could not be cleaned.
    """

    observations: NDArray[np.float64] = field(repr=False)
    actions: NDArray[np.float64] = field(repr=False)
    names: list[str]
    skipped: list[str]

    @property
    def finals(self) -> NDArray[np.float64]:
        """``(S, 28, 3)`` the final frames (for the reward)."""
        o = self.observations.reshape(len(self.names), FIXED_FRAMES, -1)
        return o[:, -1, 1:].reshape(len(self.names), -1, 3)

    @property
    def durations(self) -> NDArray[np.float64]:
        return self.actions.reshape(len(self.names), FIXED_FRAMES, -1)[:, -1, 0]


def load_training_set(directory: str | Path, *, max_jump: float = 0.04) -> TrainingSet:
    """Reads ``demo_*.c3d`` (cleaned here) and ``demo_*.npz`` (the hands) from ``directory``.
    A capture that cannot be cleaned into a complete final frame is skipped and listed."""
    d = Path(directory)
    obs, acts, names, skipped = [], [], [], []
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
    if not names:
        raise InvalidArgumentError(f"directory: no usable demonstrations in {d}", "directory")
    return TrainingSet(np.stack(obs), np.stack(acts), names, skipped)


@dataclass(frozen=True)
class LearnConfig:
    """The learning run: the paper's M, variance, ε and l, and the policy search."""

    clusters: int = 10
    variance: float = 0.99
    epsilon: float = 0.2
    expansions: int = 5
    power: PowerConfig = field(default_factory=PowerConfig)
    noise_components: int = 10
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    task: TowelTask = field(default_factory=TowelTask)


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
    """Explore, expand, reinforce; writes ``out/summary.json`` and ``out/rollout_NNN.npz``."""
    config = config or LearnConfig()
    rng = np.random.default_rng(seed)
    run = Path(out)
    run.mkdir(parents=True, exist_ok=True)
    finals = training.finals
    records: list[dict[str, Any]] = []
    executed: list[tuple[NDArray[np.float64], float]] = []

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

        m = min(config.clusters, len(training.names))
        clusters = explore(training.actions, KMeansConfig(n_clusters=m), rng=rng)
        explored = [rollout("explore", training.actions[i]) for i in clusters.representatives]
        best = int(np.argmax([r.reward for r in explored]))
        best_action = explored[best].action

        pca = fit_pca(training.observations, config.variance)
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
        for a in grown.actions:
            rollout("expand", a)

        top = max(range(len(executed)), key=lambda i: executed[i][1])
        search = PowerSearch(
            config.power,
            ActionNoise.from_actions(training.actions, config.noise_components),
            seeds=[executed[top]],
        )
        while not search.done:
            a = search.propose(rng)
            r = rollout("rl", a)
            search.tell(a, r.reward)

    imitation = len(explored) + len(grown.actions)
    summary = {
        "seed": seed,
        "rollouts": records,
        "converged_at": imitation + len(search.rewards) if search.converged else None,
        "final_fold_quality": records[-1]["fold_quality"],
        "best_reward": max(r["reward"] for r in records),
        "pca_components": pca.n_components,
        "expansion_draws": grown.draws,
        "demonstrations": len(training.names),
        "skipped_demonstrations": training.skipped,
        "config": {
            "clusters": m,
            "variance": config.variance,
            "epsilon": config.epsilon,
            "expansions": config.expansions,
            "power": asdict(config.power),
            "observe": config.rollout.observe,
        },
    }
    (run / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary
