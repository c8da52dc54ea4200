"""Learning the momentum fold under the robot's execution noise.

Every execution runs under :class:`~clothfold.tasks.towel.noise.ExecutionNoise` and counts, in
every method. The methods:

- ``full``: the paper's layers with value estimates (:mod:`~clothfold.tasks.towel.values`).
  Each explored or expanded action is screened by one execution; contenders are executed again
  (up to ``confirm`` times) until only θ_top can still be the best; θ_best of the exploration
  and θ_top are chosen by their lower bound R̄ − σ/√n. The modified PoWER update uses the
  estimates, each reinforcement action is executed ``rl_executions`` times, θ_top is kept at
  ``top_executions`` or more, and the search stops by the statistical rule of
  :func:`~clothfold.tasks.towel.values.stalled`.
- ``paper``: the paper's Algorithm 2 literally: one execution per action, θ_top the single best
  reward, until the last three rewards lie within 0.001 (or ``power.max_rollouts``).
- ``explore``: the exploration layer alone, with the same value estimates and the remaining
  budget spent on its contenders.
- ``replay``: the demonstrations executed directly, once each, in a seeded random order up to
  the budget; the best single reward is returned (no learning).

Every run ends by re-executing its returned action ``returned_executions`` times on a random
stream of its own: the ``returned`` block of the summary.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.learn import ActionNoise, KMeansConfig, PowerConfig, RBFRegressor, expand, explore, fit_pca
from clothfold.learn.power import converged, modified_update
from clothfold.robot import Robot, wam_torso
from clothfold.robot.acceleration import WAM_ACCELERATION
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.execution import Executor
from clothfold.tasks.towel.learning import SUCCESS_QUALITY, TrainingSet
from clothfold.tasks.towel.noise import ExecutionNoise
from clothfold.tasks.towel.rollout import RolloutConfig
from clothfold.tasks.towel.values import ValueBook, stalled
from clothfold.trajectory import FIXED_FRAMES

__all__ = ["NOISY_METHODS", "NoisyLearnConfig", "add_returned", "learn_noisy"]

NOISY_METHODS: tuple[str, ...] = ("full", "paper", "explore", "replay")


@dataclass(frozen=True)
class NoisyLearnConfig:
    """A learning run under noise.

    Attributes:
        method: one of :data:`NOISY_METHODS`.
        noise: the execution noise of every execution.
        budget: learning executions at most (every method).
        confirm: executions at most of a contender in the imitation layers.
        rivals: contenders confirmed beside θ_top.
        confirm_spend: executions at most spent confirming after each imitation layer.
        rl_executions: executions of each reinforcement action (``full``).
        top_executions: executions θ_top must have before the search may stop (``full``).
        returned_executions: re-executions of the returned action after learning.
        prior_sigma: the reward's noise σ assumed until it can be pooled.
        acceleration: the arms' joint acceleration limits, rad/s² (``None``: speed limits only).
        exploration_decay: factor on the reinforcement's exploration noise after each action
            (``full``; the paper's literal method keeps ``power.noise_decay``): each action is
            executed several times, so the search takes fewer, and needs them to explore longer.
    """

    method: str = "full"
    noise: ExecutionNoise = field(default_factory=ExecutionNoise)
    budget: int = 60
    confirm: int = 3
    rivals: int = 2
    confirm_spend: int = 6
    rl_executions: int = 2
    top_executions: int = 4
    returned_executions: int = 10
    prior_sigma: float = 0.05
    exploration_decay: float = 0.8
    acceleration: tuple[float, ...] | None = WAM_ACCELERATION
    clusters: int = 10
    variance: float = 0.99
    epsilon: float = 0.2
    expansions: int = 5
    power: PowerConfig = field(default_factory=PowerConfig)
    noise_components: int = 10
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    task: TowelTask = field(default_factory=TowelTask)

    def __post_init__(self) -> None:
        if self.method not in NOISY_METHODS:
            raise InvalidArgumentError(f"method: unknown {self.method!r}, expected one of {NOISY_METHODS}", "method")
        for name in (
            "budget",
            "confirm",
            "rivals",
            "confirm_spend",
            "rl_executions",
            "top_executions",
            "returned_executions",
        ):
            v = getattr(self, name)
            if not isinstance(v, int | np.integer) or v < 1:
                raise InvalidArgumentError(f"{name}: must be an integer >= 1, got {v!r}", name)
        if not (np.isfinite(self.prior_sigma) and self.prior_sigma > 0):
            raise InvalidArgumentError(f"prior_sigma: must be > 0, got {self.prior_sigma!r}", "prior_sigma")


class _Run:
    """One run's state: the value book, the executor and the budget."""

    def __init__(self, config: NoisyLearnConfig, execute: Executor) -> None:
        self.config = config
        self.execute = execute
        self.book = ValueBook(prior_sigma=config.prior_sigma)
        self.converged_at: int | None = None

    @property
    def left(self) -> int:
        return self.config.budget - self.execute.count

    def run(self, i: int) -> None:
        e = self.book.entries[i]
        r, q = self.execute(e.action, e.phase, i)
        self.book.record(i, r, q)

    def screen(self, actions: list[NDArray[np.float64]], phase: str) -> list[int]:
        ids = []
        for a in actions:
            if self.left <= 0:
                break
            ids.append(self.book.add(a, phase))
            self.run(ids[-1])
        return ids

    def confirm(self, max_n: int, spend: int) -> None:
        """Executes contenders again (θ_top and its ``rivals`` strongest rivals, the one with the
        fewest executions first) until only θ_top can be the best, each has ``max_n``
        executions, or ``spend`` executions are spent."""
        stop = min(self.config.budget, self.execute.count + spend)
        while self.execute.count < stop:
            top = self.book.top
            pool = [top] + [i for i in self.book.contenders(10**9) if i != top][: self.config.rivals]
            if len(pool) == 1:
                return
            open_ = [i for i in pool if self.book.entries[i].n < max_n]
            if not open_:
                return
            self.run(min(open_, key=lambda i: (self.book.entries[i].n, -self.book.upper(i, self.book.z))))


def _imitation(run: _Run, training: TrainingSet, rng: np.random.Generator, *, layers: str) -> dict[str, Any]:
    """Exploration (and expansion when ``layers == "both"``), screened and confirmed."""
    c = run.config
    m = min(c.clusters, len(training.names))
    clusters = explore(training.actions, KMeansConfig(n_clusters=m), rng=rng)
    run.screen([training.actions[i] for i in clusters.representatives], "explore")
    if layers == "both":
        run.confirm(c.confirm, c.confirm_spend)
    else:
        run.confirm(c.budget, c.budget)
    info: dict[str, Any] = {"pca_components": None, "expansion_draws": None}
    if layers != "both" or run.left <= 0:
        return info
    best = run.book.entries[run.book.top].action.reshape(FIXED_FRAMES, -1)
    pca = fit_pca(training.observations, c.variance)
    reduced = pca.transform(training.observations)
    rbf = RBFRegressor().fit(reduced, training.actions)
    t_index = (FIXED_FRAMES - 1) * (training.observations.shape[1] // FIXED_FRAMES)
    grown = expand(
        reduced,
        rbf.predict,
        lambda z: pca.inverse(z)[:, t_index],
        float(best[-1, 0]),
        n=c.expansions,
        epsilon=c.epsilon,
        rng=rng,
    )
    run.screen(list(grown.actions), "expand")
    run.confirm(c.confirm, c.confirm_spend)
    return {"pca_components": pca.n_components, "expansion_draws": grown.draws}


def _reinforce(run: _Run, noise: ActionNoise, rng: np.random.Generator) -> None:
    """The modified PoWER on value estimates, until the rule of ``values.stalled``."""
    c = run.config
    book = run.book
    rl: list[int] = []
    while run.left > 0:
        top = book.top
        while book.entries[top].n < c.top_executions and run.left > 0:
            run.run(top)
            top = book.top
        if rl and stalled([book.entries[i].mean for i in rl], c.rl_executions, book.sigma):
            run.converged_at = run.execute.count
            return
        if run.left <= 0:
            return
        theta_top, r_top = book.entries[top].action, book.entries[top].mean
        theta_n, r_n = (book.entries[rl[-1]].action, book.entries[rl[-1]].mean) if rl else (theta_top, r_top)
        scale = c.power.noise_scale * c.exploration_decay ** len(rl)
        action = modified_update(theta_n, theta_top, r_top, r_n) + noise.sample(rng, scale)
        rl.append(book.add(action, "rl"))
        for _ in range(c.rl_executions):
            if run.left > 0:
                run.run(rl[-1])


def _paper(run: _Run, training: TrainingSet, noise: ActionNoise, rng: np.random.Generator) -> None:
    """Algorithm 2 and the modified PoWER literally: one execution each, single rewards."""
    c = run.config
    book = run.book
    m = min(c.clusters, len(training.names))
    clusters = explore(training.actions, KMeansConfig(n_clusters=m), rng=rng)
    ids = run.screen([training.actions[i] for i in clusters.representatives], "explore")

    def best() -> int:
        done = book.executed()
        return max(done, key=lambda i: (book.entries[i].mean, -i))

    pca = fit_pca(training.observations, c.variance)
    reduced = pca.transform(training.observations)
    rbf = RBFRegressor().fit(reduced, training.actions)
    t_index = (FIXED_FRAMES - 1) * (training.observations.shape[1] // FIXED_FRAMES)
    if ids and run.left > 0:
        grown = expand(
            reduced,
            rbf.predict,
            lambda z: pca.inverse(z)[:, t_index],
            float(book.entries[best()].action.reshape(FIXED_FRAMES, -1)[-1, 0]),
            n=c.expansions,
            epsilon=c.epsilon,
            rng=rng,
        )
        run.screen(list(grown.actions), "expand")
    rewards: list[float] = []
    while run.left > 0 and len(rewards) < c.power.max_rollouts:
        top = best()
        theta_n, r_n = (
            (book.entries[-1].action, rewards[-1]) if rewards else (book.entries[top].action, book.entries[top].mean)
        )
        a = modified_update(theta_n, book.entries[top].action, book.entries[top].mean, r_n)
        a = a + noise.sample(rng, c.power.noise_scale * c.power.noise_decay ** len(rewards))
        run.screen([a], "rl")
        rewards.append(book.entries[-1].mean)
        if converged(rewards, c.power.window, c.power.tolerance):
            run.converged_at = run.execute.count
            return


def learn_noisy(
    training: TrainingSet, *, seed: int, out: str | Path, config: NoisyLearnConfig | None = None
) -> dict[str, Any]:
    """Runs ``config.method`` under the execution noise; writes ``out/summary.json``, every
    execution (``out/executions.jsonl``, ``out/exec_KKKK.npz``) and the returned action's
    re-executions (``out/returned_executions.jsonl``); resumes an interrupted run in ``out``.
    Returns the summary (the fields of :func:`clothfold.tasks.towel.learning.learn` plus
    ``executions``, ``converged_at`` counted in executions, ``values`` and ``returned``)."""
    config = config or NoisyLearnConfig()
    root = Path(out)
    rng = np.random.default_rng(seed)
    with Robot(wam_torso()) as robot:
        executor = Executor(
            config.task,
            robot,
            training.finals,
            config.noise,
            config.rollout,
            seed,
            root,
            acceleration=config.acceleration,
        )
        run = _Run(config, executor)
        info: dict[str, Any] = {"pca_components": None, "expansion_draws": None}
        if config.method == "replay":
            order = rng.permutation(len(training.names))[: config.budget]
            run.screen([training.actions[i] for i in order], "replay")
        elif config.method == "paper":
            _paper(run, training, ActionNoise.from_actions(training.actions, config.noise_components), rng)
        else:
            info = _imitation(run, training, rng, layers="both" if config.method == "full" else "explore")
            if config.method == "full":
                _reinforce(run, ActionNoise.from_actions(training.actions, config.noise_components), rng)
        book = run.book
        if config.method in ("paper", "replay"):
            result = max(book.executed(), key=lambda i: (book.entries[i].mean, -i))
        else:
            result = book.top
        again = Executor(
            config.task,
            robot,
            training.finals,
            config.noise,
            config.rollout,
            seed,
            root,
            stream=0x7E7,
            prefix="returned_exec",
            acceleration=config.acceleration,
        )
        returned = [again(book.entries[result].action, "returned", result) for _ in range(config.returned_executions)]
    return _summary(config, seed, root, training, run, result, returned, info)


def add_returned(
    summary: dict[str, Any],
    training: TrainingSet,
    out: str | Path,
    *,
    noise: ExecutionNoise | None = None,
    executions: int = 10,
    rollout: RolloutConfig | None = None,
    task: TowelTask | None = None,
) -> dict[str, Any]:
    """Gives a run of :func:`clothfold.tasks.towel.learning.learn` (the baselines executed
    without noise, one execution per action) its ``returned`` block: its returned action
    (``out/rollout_RRR.npz`` of ``result_rollout``) re-executed ``executions`` times under
    ``noise``, and ``executions`` (its rollouts plus those). Rewrites ``out/summary.json``."""
    if not isinstance(executions, int | np.integer) or executions < 1:
        raise InvalidArgumentError(f"executions: must be an integer >= 1, got {executions!r}", "executions")
    root = Path(out)
    action = np.load(root / f"rollout_{summary['result_rollout']:03d}.npz")["action"].ravel()
    with Robot(wam_torso()) as robot:
        again = Executor(
            task or TowelTask(),
            robot,
            training.finals,
            noise or ExecutionNoise(),
            rollout or RolloutConfig(),
            int(summary["seed"]),
            root,
            stream=0x7E7,
            prefix="returned_exec",
        )
        returned = [again(action, "returned", int(summary["result_rollout"])) for _ in range(executions)]
    q = np.array([b for _, b in returned])
    summary = {
        **summary,
        "executions": len(summary["rollouts"]) + executions,
        "learning_executions": len(summary["rollouts"]),
        "returned": {
            "executions": [{"reward": r, "fold_quality": b} for r, b in returned],
            "fold_rate": float(np.mean(q >= SUCCESS_QUALITY)),
        },
    }
    (root / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def _summary(
    config: NoisyLearnConfig,
    seed: int,
    root: Path,
    training: TrainingSet,
    run: _Run,
    result: int,
    returned: list[tuple[float, float]],
    info: dict[str, Any],
) -> dict[str, Any]:
    book = run.book
    records = run.execute.records
    first = next((k + 1 for k, r in enumerate(records) if r["fold_quality"] >= SUCCESS_QUALITY), None)
    entry = book.entries[result]
    q = np.array([b for _, b in returned])
    summary = {
        "seed": seed,
        "method": config.method,
        "rollouts": records,
        "executions": len(records) + len(returned),
        "learning_executions": len(records),
        "converged_at": run.converged_at,
        "first_success_at": first,
        "final_rollout": len(records) - 1,
        "final_reward": records[-1]["reward"],
        "final_fold_quality": records[-1]["fold_quality"],
        "best_reward": max(r["reward"] for r in records),
        "result_rollout": next(k for k, r in enumerate(records) if r["entry"] == result),
        "result_entry": result,
        "result_reward": entry.mean,
        "result_reward_sem": book.sem(result),
        "result_executions": entry.n,
        "result_fold_quality": float(np.mean(entry.qualities)),
        "sigma": book.sigma,
        "values": [
            {
                "phase": e.phase,
                "n": e.n,
                "mean": e.mean,
                "sem": book.sem(i),
                "fold_rate": float(np.mean(np.array(e.qualities) >= SUCCESS_QUALITY)),
            }
            for i, e in enumerate(book.entries)
            if e.n
        ],
        "returned": {
            "executions": [{"reward": r, "fold_quality": b} for r, b in returned],
            "fold_rate": float(np.mean(q >= SUCCESS_QUALITY)),
        },
        "evaluation": None,
        **info,
        "demonstrations": len(training.names),
        "skipped_demonstrations": training.skipped,
        "notes": [],
        "config": {
            "method": config.method,
            "noise": asdict(config.noise),
            "budget": config.budget,
            "confirm": config.confirm,
            "rl_executions": config.rl_executions,
            "top_executions": config.top_executions,
            "returned_executions": config.returned_executions,
            "power": asdict(config.power),
            "observe": config.rollout.observe,
            "orientation": config.rollout.orientation,
            "ik_method": config.rollout.ik_method,
            "acceleration": config.acceleration,
        },
    }
    (root / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary
