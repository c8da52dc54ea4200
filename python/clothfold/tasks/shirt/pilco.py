"""PILCO on the sleeve fold, with and without the marker term in the state.

The shirt is not a function of the hand's state alone (the cloth's shape is hidden), so the task
is a stateful :class:`ShirtSystem`: :meth:`ShirtSystem.reset` starts an episode on the cloth and
:meth:`ShirtSystem.step` continues it. The episode loop is
:func:`clothfold.learn.pilco.run_pilco`'s (GP fits, policy optimisation, the saturating cost);
the task gives it hooks: each episode runs on the simulated cloth from the task's start, and
learning stops on the paper's criterion (``E_m < 0.15`` in five consecutive episodes) rather
than on the cost.

The cost is the paper's Eq. (5), ``1 − exp(−½ |C (x − x_target)|² / width²)``, on the whole
state, with ``C = diag(1, …, 1, yaw_weight)`` so that a yaw off by π/2 weighs like
``yaw_weight · π/2`` metres.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold.exceptions import InvalidArgumentError, ShapeError
from clothfold.learn._jax import jax, jnp, single_threaded_blas
from clothfold.learn.gp import GPConfig
from clothfold.learn.pilco import EpisodeRecord, PilcoConfig, immediate_cost, run_pilco
from clothfold.tasks.shirt.task import Episode, ShirtTask, consecutive_success

__all__ = ["ShirtPilcoConfig", "ShirtRun", "ShirtSystem", "pilco_config", "run_shirt_pilco"]


@dataclass(frozen=True)
class ShirtPilcoConfig:
    """Settings of PILCO on the shirt.

    Attributes:
        marker_term: keep ``w·d_m`` in the state (the paper's proposed method) or drop it.
        n_basis: RBF policy basis functions.
        policy_iterations: L-BFGS-B iterations per policy optimisation.
        n_initial_rollouts: random-control episodes before learning.
        max_episodes: most episodes in all (random ones included).
        cost_width: the saturating cost's width (m).
        yaw_weight: the cost's weight on the yaw.
        initial_std: standard deviation of the start-state distribution PILCO plans from.
        gp: the dynamics GPs' training.
    """

    marker_term: bool = True
    n_basis: int = 10
    policy_iterations: int = 40
    n_initial_rollouts: int = 1
    max_episodes: int = 20
    cost_width: float = 0.25
    yaw_weight: float = 0.1
    initial_std: float = 0.005
    gp: GPConfig = field(default_factory=lambda: GPConfig(max_iterations=100))

    def validate(self) -> None:
        """Raises :class:`InvalidArgumentError` naming the first invalid field."""
        for name in ("n_basis", "policy_iterations", "n_initial_rollouts", "max_episodes"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InvalidArgumentError(f"{name}: must be an int >= 1, got {v!r}", name)
        for name in ("cost_width", "yaw_weight", "initial_std"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InvalidArgumentError(f"{name}: must be > 0, got {v!r}", name)
        self.gp.validate()


class ShirtSystem:
    """The shirt task as a PILCO :class:`~clothfold.learn.pilco.System` (stateful, see the
    module docs)."""

    def __init__(self, task: ShirtTask, config: ShirtPilcoConfig) -> None:
        self.task = task
        self.marker_term = bool(config.marker_term)
        tc = task.config
        self.dt = float(tc.step_seconds)
        start = task.reset().state_vector(self.marker_term)
        d = start.shape[0]
        self.initial_mean = start
        self.initial_cov = config.initial_std**2 * np.eye(d)
        full = task.target
        self.target = full if self.marker_term else np.delete(full, 3)
        weights = np.ones(d)
        weights[-1] = config.yaw_weight
        self.cost_matrix = np.diag(weights)
        self.cost_width = float(config.cost_width)
        self.control_limit = np.array([tc.max_speed] * 3 + [1.0])
        self.angle_dims: tuple[int, ...] = ()
        self.observation_noise_std = 0.0
        self._episode: Episode | None = None
        self._last: NDArray[np.float64] | None = None

    @property
    def state_dim(self) -> int:
        """8 with the marker term, 7 without."""
        return int(self.initial_mean.shape[0])

    @property
    def control_dim(self) -> int:
        """4: the hand's velocity and the yaw signal."""
        return 4

    @property
    def episode(self) -> Episode | None:
        """The episode in progress."""
        return self._episode

    def reset(self, record_frames: bool = False) -> NDArray[np.float64]:
        """Starts an episode; returns its first state."""
        self._episode = self.task.reset(record_frames)
        self._last = self._episode.state_vector(self.marker_term)
        return self._last.copy()

    def step(self, state: ArrayLike, control: ArrayLike) -> NDArray[np.float64]:
        """One move of the episode in progress, from ``state`` (its last state: the cloth
        itself is hidden state, so no other state can be stepped from)."""
        x = np.asarray(state, dtype=np.float64)
        if x.shape != (self.state_dim,):
            raise ShapeError(f"state: expected shape ({self.state_dim},), got {x.shape}", "state")
        if self._episode is None or self._last is None or not np.array_equal(x, self._last):
            raise InvalidArgumentError(
                "state: the shirt is stateful; step() continues the episode begun by reset() from its last state",
                "state",
            )
        self._episode.move(control)
        self._last = self._episode.state_vector(self.marker_term)
        return self._last.copy()


@dataclass(frozen=True)
class ShirtRun:
    """A learning run on the shirt.

    Attributes:
        method: ``"pilco"``, ``"pilco-no-marker"`` or ``"qlearning"``.
        seed: the seed.
        e_m: ``E_m`` of every episode (random ones included), m.
        cost: each episode's summed immediate cost (PILCO's cost, on the full state).
        episodes: the 1-based episode at which the success criterion was met, or ``None``.
        seconds: wall time of each episode including learning before it.
        final_hand: ``(n_moves, 3)`` hand positions of the last episode.
        final_controls: ``(n_moves, 4)`` the controls of the last episode (replaying them gives
            the same episode).
        extra: method-specific figures.
    """

    method: str
    seed: int
    e_m: list[float]
    cost: list[float]
    episodes: int | None
    seconds: list[float]
    final_hand: list[list[float]]
    final_controls: list[list[float]]
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Whether the success criterion was met."""
        return self.episodes is not None


def _full_cost(task: ShirtTask, system: ShirtSystem, episode: Episode) -> float:
    full = ShirtSystem.__new__(ShirtSystem)
    full.__dict__.update(system.__dict__)
    states = np.array([task.state_of(m, True) for m in episode.moves])
    if not system.marker_term:
        # the no-marker learner is scored on the same full-state cost as the others
        w = np.ones(8)
        w[-1] = system.cost_matrix[-1, -1]
        full.cost_matrix = np.diag(w)
        full.target = task.target
    return float(immediate_cost(full, states).sum())


def pilco_config(config: ShirtPilcoConfig, system: ShirtSystem) -> PilcoConfig:
    """The library's :class:`~clothfold.learn.pilco.PilcoConfig` for the shirt's settings: one
    policy optimisation per episode (no restarts), episodes counted with the random ones, and
    no cost-based stop (the shirt stops on ``E_m``)."""
    n_moves = system.task.config.n_moves
    n_random = min(int(config.n_initial_rollouts), int(config.max_episodes))
    return PilcoConfig(
        horizon=n_moves * system.dt,
        policy="rbf",
        n_basis=int(config.n_basis),
        n_initial_rollouts=n_random,
        max_episodes=int(config.max_episodes) - n_random,
        policy_iterations=int(config.policy_iterations),
        gp=config.gp,
        stop_on_success=False,
        model_pad_to=int(config.gp.pad_to),
        policy_restarts=0,
        restart_episodes=0,
        restart_on_stall=False,
    )


@single_threaded_blas
def run_shirt_pilco(
    task: ShirtTask,
    config: ShirtPilcoConfig | None = None,
    seed: int = 0,
    log: Callable[[str], None] | None = None,
    on_episode: Callable[[ShirtRun], None] | None = None,
) -> ShirtRun:
    """PILCO on the sleeve fold until ``E_m < success_threshold`` in ``success_run`` consecutive
    episodes or ``max_episodes``; ``on_episode`` receives the run so far after every episode.

    The loop is :func:`clothfold.learn.pilco.run_pilco`'s; this adapter gives it the shirt's
    episodes (each on the simulated cloth, from the task's start), its starting parameters
    (drawn before the first episode) and its stop, and scores every episode by ``E_m``.
    """
    cfg = ShirtPilcoConfig() if config is None else config
    if not isinstance(cfg, ShirtPilcoConfig):
        raise InvalidArgumentError("config: must be a ShirtPilcoConfig", "config")
    cfg.validate()
    tc = task.config
    system = ShirtSystem(task, cfg)
    pcfg = pilco_config(cfg, system)
    rng = np.random.default_rng(seed)
    policy = pcfg.make_policy()
    lim = jnp.asarray(system.control_limit)
    evaluate = jax.jit(lambda p, z: lim * jnp.sin(policy(p, z)))
    e_m: list[float] = []
    cost: list[float] = []
    seconds: list[float] = []
    predicted: list[float | None] = []
    gp_seconds: list[float] = []
    opt_seconds: list[float] = []
    method = "pilco" if cfg.marker_term else "pilco-no-marker"
    params = policy.init(system.initial_mean, system.initial_cov, 4, rng)
    first: list[int | None] = [None]
    final_hand: list[list[float]] = []
    final_controls: list[list[float]] = []
    clock = [time.perf_counter()]

    def snapshot() -> ShirtRun:
        return ShirtRun(
            method,
            int(seed),
            list(e_m),
            list(cost),
            first[0],
            list(seconds),
            final_hand,
            final_controls,
            {
                "predicted_cost": list(predicted),
                "gp_seconds": list(gp_seconds),
                "optimisation_seconds": list(opt_seconds),
            },
        )

    def episode(
        shirt: ShirtSystem, n_steps: int, rng: np.random.Generator, pol: Any, p: dict[str, Any] | None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        x = shirt.reset()
        states, controls = [x], []
        for _ in range(n_steps):
            if pol is None:
                u = rng.uniform(-shirt.control_limit, shirt.control_limit)
            else:
                u = np.asarray(evaluate(p, jnp.asarray(x[None])))[0]
            x = shirt.step(x, u)
            states.append(x)
            controls.append(u)
        out = np.array(states)
        return out, out, np.array(controls)

    def scored(rec: EpisodeRecord) -> None:
        nonlocal final_hand, final_controls
        ep = system.episode
        assert ep is not None
        now = time.perf_counter()
        pred = None if rec.random else rec.predicted_cost
        if not rec.random:
            gp_seconds.append(rec.gp_seconds)
            opt_seconds.append(rec.optimisation_seconds)
        e_m.append(ep.e_m())
        cost.append(_full_cost(task, system, ep))
        predicted.append(pred)
        seconds.append(now - clock[0])
        clock[0] = now
        final_hand = [m.hand.tolist() for m in ep.moves]
        final_controls = [np.asarray(u, dtype=float).tolist() for u in rec.controls]
        first[0] = consecutive_success(e_m, tc.success_threshold, tc.success_run)
        if log is not None:
            log(
                f"{method} seed {seed} episode {rec.index + 1} {'random' if rec.random else 'policy'} "
                f"E_m {e_m[-1]:.4f} cost {cost[-1]:.3f} predicted {'-' if pred is None else f'{pred:.3f}'} "
                f"{seconds[-1]:.1f}s"
            )
        if on_episode is not None:
            on_episode(snapshot())

    run_pilco(
        system,
        pcfg,
        rng=rng,
        params=params,
        episode=episode,
        on_episode=scored,
        stop=lambda records: first[0] is not None,
    )
    return snapshot()
