"""PILCO: probabilistic inference for learning control (Deisenroth & Rasmussen 2011), as a library.

To use it on a system, implement :class:`System` (or build an
:class:`clothfold.envs.OdeSystem`) and call :func:`run_pilco`:

1. ``n_initial_rollouts`` rollouts with uniformly random controls;
2. fit one GP per state dimension to the observed state differences
   (:func:`clothfold.learn.gp.fit_gp`, inputs: the non-angle state dimensions, ``sin, cos`` of
   each angle, and the applied controls);
3. optimise the policy by L-BFGS-B on the long-term cost, the sum of the expected saturating cost
   over the horizon, with the state distribution propagated through policy, saturation and GP by
   exact moment matching (:func:`long_term_cost`; gradients by JAX);
4. apply the policy to the system, add the data, repeat from 2.

Each episode is recorded (trajectory, cost, predicted cost, optimisation time); the run stops at
the first success (the cost-space distance to the target stays below ``success_distance`` for the
last ``success_window`` seconds) or after ``max_episodes``. One seed gives the same result.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from clothfold._checks import MAX_COUNT, MAX_STEPS, integer
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.learn._jax import jax, jnp, single_threaded_blas, use_double_precision
from clothfold.learn.gp import GPConfig, GPModel, fit_gp
from clothfold.learn.pilco_cost import (
    Layout,
    System,
    _augment_moments,
    _check_system,
    _cost_distance,
    augment,
    immediate_cost,
    long_term_cost,
    optimise_policy,
    propagate,
    transitions,
)
from clothfold.learn.policies import LinearPolicy, RbfPolicy

__all__ = [
    "EpisodeRecord",
    "Layout",
    "PilcoConfig",
    "PilcoResult",
    "System",
    "augment",
    "immediate_cost",
    "long_term_cost",
    "optimise_policy",
    "propagate",
    "rollout",
    "run_pilco",
    "transitions",
]


@dataclass(frozen=True)
class PilcoConfig:
    """Settings of a PILCO run.

    Attributes:
        horizon: episode length in seconds (``round(horizon / dt)`` steps).
        policy: ``"rbf"`` or ``"linear"``.
        n_basis: basis functions of the RBF policy.
        n_initial_rollouts: random-control rollouts before learning.
        max_episodes: most learnt episodes (after the random ones).
        policy_iterations: L-BFGS-B iterations per policy optimisation.
        gp: training of the dynamics GPs.
        success_distance: cost-space distance to the target counted as reached
            (``None``: the system's ``cost_width``).
        success_window: the last seconds of an episode that must all be within it.
        stop_on_success: stop at the first successful episode.
        model_pad_to: the dynamics model is padded (exactly, by zero-weight points) to a
            multiple of this many points for the policy optimisation, so JAX compiles the
            long-term cost once per size bucket; the cost of an evaluation grows with the square
            of the padded size, so the bucket is best the points one episode adds.
        policy_restarts: extra policy optimisations from fresh random parameters, on the first
            ``restart_episodes`` learnt episodes and (``restart_on_stall``) after an episode that
            did not lower the lowest cost seen so far; the parameters of lowest predicted
            long-term cost are kept.
        restart_iterations: with restarts, every start (the current parameters and the fresh
            ones) is optimised for this many iterations and the one of lowest predicted cost
            goes on for ``policy_iterations``; ``None`` (the default): every start gets the full
            ``policy_iterations`` and the best result is kept. (Short screening was tried: a
            fresh start rarely beats a converged local optimum after a few iterations, so it
            did not free the pendulum, seed 0, from its stall.)
        restart_episodes: the first learnt episodes that get the restarts.
        restart_on_stall: restart after an episode that did not improve on the best one.
    """

    horizon: float = 4.0
    policy: Literal["rbf", "linear"] = "rbf"
    n_basis: int = 10
    n_initial_rollouts: int = 1
    max_episodes: int = 15
    policy_iterations: int = 150
    gp: GPConfig = field(default_factory=GPConfig)
    success_distance: float | None = None
    success_window: float = 1.0
    stop_on_success: bool = True
    model_pad_to: int = 40
    policy_restarts: int = 2
    restart_iterations: int | None = None
    restart_episodes: int = 1
    restart_on_stall: bool = True

    def validate(self) -> None:
        """Raises :class:`InvalidArgumentError` naming the first invalid field."""
        if not np.isfinite(self.horizon) or self.horizon <= 0:
            raise InvalidArgumentError(f"horizon: must be > 0, got {self.horizon!r}", "horizon")
        if self.policy not in ("rbf", "linear"):
            raise InvalidArgumentError(f"policy: must be 'rbf' or 'linear', got {self.policy!r}", "policy")
        for name in ("policy_restarts", "restart_episodes", "max_episodes"):
            integer(name, getattr(self, name), minimum=0, maximum=MAX_COUNT)
        if self.restart_iterations is not None:
            integer("restart_iterations", self.restart_iterations, minimum=1, maximum=MAX_COUNT)
        for name in ("n_basis", "n_initial_rollouts", "policy_iterations", "model_pad_to"):
            integer(name, getattr(self, name), minimum=1, maximum=MAX_COUNT)
        if self.success_distance is not None and not self.success_distance > 0:
            raise InvalidArgumentError("success_distance: must be > 0", "success_distance")
        if not self.success_window >= 0:
            raise InvalidArgumentError("success_window: must be >= 0", "success_window")
        self.gp.validate()

    def make_policy(self) -> RbfPolicy | LinearPolicy:
        """The policy object this configuration asks for."""
        return RbfPolicy(n_basis=int(self.n_basis)) if self.policy == "rbf" else LinearPolicy()


def _n_steps(config: PilcoConfig, system: System) -> int:
    steps = float(config.horizon) / float(system.dt)
    if not steps <= MAX_STEPS:
        raise InvalidArgumentError(
            f"horizon: {config.horizon} s is more than {MAX_STEPS} steps of {system.dt} s", "horizon"
        )
    n = round(steps)
    if n < 1:
        raise InvalidArgumentError(f"horizon: {config.horizon} s is shorter than one step", "horizon")
    return n


@single_threaded_blas
def rollout(
    system: System,
    n_steps: int,
    rng: np.random.Generator,
    policy: RbfPolicy | LinearPolicy | None = None,
    params: dict[str, Any] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """One episode on the system from a state drawn from its initial distribution.

    Controls come from ``policy`` (on the observed state) or, without one, uniformly at random
    within the control limit. Returns true states ``(T+1, D)``, observed states ``(T+1, D)``
    and the applied controls ``(T, F)``.
    """
    if int(n_steps) < 1:
        raise InvalidArgumentError(f"n_steps: must be >= 1, got {n_steps!r}", "n_steps")
    layout = Layout.of(system)
    lim = np.asarray(system.control_limit, dtype=np.float64)
    noise = float(system.observation_noise_std)
    x = rng.multivariate_normal(np.asarray(system.initial_mean), np.asarray(system.initial_cov), method="eigh")
    states, observed, controls = [x], [x + noise * rng.standard_normal(x.shape)], []
    evaluate = None
    if policy is not None:
        evaluate = jax.jit(lambda p, z: lim * jnp.sin(policy(p, z)))
    for _ in range(int(n_steps)):
        if evaluate is None:
            u = rng.uniform(-lim, lim)
        else:
            z = augment(observed[-1][None], layout.angle_dims)[:, list(layout.input_dims)]
            u = np.asarray(evaluate(params, jnp.asarray(z)))[0]
        x = np.asarray(system.step(x, u), dtype=np.float64)
        if x.shape != (layout.state_dim,):
            raise ShapeError(f"state: the system's step returned shape {x.shape}, not ({layout.state_dim},)", "state")
        if not np.all(np.isfinite(x)):
            raise NonFiniteError("state: the system produced a non-finite state", "state")
        states.append(x)
        observed.append(x + noise * rng.standard_normal(x.shape))
        controls.append(u)
    return np.array(states), np.array(observed), np.array(controls)


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode on the real system.

    Attributes:
        index: 0-based episode number (random rollouts first).
        random: whether the controls were random.
        states: true states ``(T+1, D)``; ``observed`` the noisy observations.
        controls: ``(T, F)``.
        cost: the sum of the immediate costs of states 1..T.
        predicted_cost: the long-term cost the model predicted for the policy (``nan`` if random).
        optimisation_seconds: wall time of the GP fit plus policy optimisation before it.
        success: whether the episode met the success criterion.
        restarts: how many extra random initialisations the policy optimisation tried.
        evaluations: long-term cost evaluations of the policy optimisation (all starts).
        optimisation_cpu_seconds: processor time of the policy optimisation (on a shared
            machine a steadier measure than the wall time).
    """

    index: int
    random: bool
    states: NDArray[np.float64]
    observed: NDArray[np.float64]
    controls: NDArray[np.float64]
    cost: float
    predicted_cost: float
    gp_seconds: float
    optimisation_seconds: float
    success: bool
    restarts: int = 0
    evaluations: int = 0
    optimisation_cpu_seconds: float = 0.0


@dataclass(frozen=True)
class PilcoResult:
    """A PILCO run: its episodes, the final policy and model, and when it first succeeded.

    ``episodes_to_success`` counts every rollout on the system, the random ones included, up to
    and including the first success (``None`` if none succeeded).
    """

    episodes: list[EpisodeRecord]
    policy: RbfPolicy | LinearPolicy
    params: dict[str, Any]
    model: GPModel | None
    episodes_to_success: int | None

    @property
    def costs(self) -> list[float]:
        """Cost of each episode."""
        return [e.cost for e in self.episodes]


def _success(system: System, config: PilcoConfig, states: NDArray[np.float64]) -> bool:
    radius = float(system.cost_width) if config.success_distance is None else float(config.success_distance)
    window = max(1, round(float(config.success_window) / float(system.dt)))
    return bool(np.all(_cost_distance(system, states[-window:]) < radius))


#: An episode on the system: ``(system, n_steps, rng, policy, params) -> (states, observed, controls)``,
#: random controls when ``policy`` is ``None`` (the signature of :func:`rollout`).
Rollout = Callable[..., tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]]


@single_threaded_blas
def run_pilco(
    system: System,
    config: PilcoConfig | None = None,
    seed: int = 0,
    log: Callable[[str], None] | None = None,
    on_episode: Callable[[EpisodeRecord], None] | None = None,
    *,
    rng: np.random.Generator | None = None,
    params: dict[str, Any] | None = None,
    episode: Rollout | None = None,
    stop: Callable[[list[EpisodeRecord]], bool] | None = None,
) -> PilcoResult:
    """Runs PILCO on ``system``; ``log`` (e.g. ``print``) receives one line per episode and
    ``on_episode`` (if given) each :class:`EpisodeRecord` as soon as it is recorded.

    The hooks let a task keep its own world around the same loop (fit, optimise, roll out,
    with the restarts of ``config``):

    Args:
        rng: the generator of the run (default ``numpy.random.default_rng(seed)``).
        params: the policy's starting parameters (default: drawn by the policy's ``init`` from
            the initial state distribution after the random rollouts).
        episode: runs one episode on the system, like :func:`rollout` (the default), e.g. on a
            stateful system that cannot start from a sampled state.
        stop: after every episode (random ones included), whether to stop now, given the
            episodes so far; the library's own criterion (``stop_on_success``) still applies.
    """
    use_double_precision()
    cfg = config or PilcoConfig()
    cfg.validate()
    layout = _check_system(system)
    n_steps = _n_steps(cfg, system)
    rng = np.random.default_rng(seed) if rng is None else rng
    run_episode = rollout if episode is None else episode
    policy = cfg.make_policy()
    records: list[EpisodeRecord] = []
    inputs: list[NDArray[np.float64]] = []
    targets: list[NDArray[np.float64]] = []

    def record(
        states: Any,
        observed: Any,
        controls: Any,
        random: bool,
        predicted: float,
        tg: float,
        to: float,
        restarts: int = 0,
        evaluations: int = 0,
        cpu: float = 0.0,
    ) -> None:
        zin, dx = transitions(layout, observed, controls)
        inputs.append(zin)
        targets.append(dx)
        rec = EpisodeRecord(
            index=len(records),
            random=random,
            states=states,
            observed=observed,
            controls=controls,
            cost=float(immediate_cost(system, states[1:]).sum()),
            predicted_cost=predicted,
            gp_seconds=tg,
            optimisation_seconds=to,
            success=_success(system, cfg, states),
            restarts=restarts,
            evaluations=evaluations,
            optimisation_cpu_seconds=cpu,
        )
        records.append(rec)
        if on_episode is not None:
            on_episode(rec)
        if log is not None:
            log(
                f"episode {rec.index} {'random' if random else 'policy'} cost {rec.cost:.3f} "
                f"predicted {predicted:.3f} gp {tg:.1f}s opt {to:.1f}s (cpu {cpu:.1f}s, {evaluations} evaluations, "
                f"{restarts} restarts) success {rec.success}"
            )

    stopped = False
    for _ in range(int(cfg.n_initial_rollouts)):
        record(*run_episode(system, n_steps, rng, None, None), True, float("nan"), 0.0, 0.0)
        stopped = stop is not None and stop(records)
        if stopped:
            break

    m0, s0 = _augment_moments(
        layout, jnp.asarray(np.asarray(system.initial_mean, float)), jnp.asarray(np.asarray(system.initial_cov, float))
    )
    inp = list(layout.input_dims)
    m_in, s_in = np.asarray(m0)[inp], np.asarray(s0)[np.ix_(inp, inp)]
    if params is None:
        params = policy.init(m_in, s_in, layout.control_dim, rng)
    model: GPModel | None = None
    first_success: int | None = None
    for k in range(0 if stopped else int(cfg.max_episodes)):
        t0 = time.perf_counter()
        model = fit_gp(np.concatenate(inputs), np.concatenate(targets), cfg.gp, rng)
        t1 = time.perf_counter()
        costs = [r.cost for r in records]
        stalled = bool(cfg.restart_on_stall) and k > 0 and costs[-1] >= min(costs[:-1])
        starts = [params]
        if k < int(cfg.restart_episodes) or stalled:
            starts += [policy.init(m_in, s_in, layout.control_dim, rng) for _ in range(int(cfg.policy_restarts))]
        c1 = time.process_time()
        n_restarts = len(starts) - 1
        evaluations = 0
        screening = int(cfg.policy_iterations if cfg.restart_iterations is None else cfg.restart_iterations)
        screened = []
        for start in starts if n_restarts else []:
            found, value, count = optimise_policy(
                system, model, policy, start, n_steps, screening, int(cfg.model_pad_to)
            )
            screened.append((found, value))
            evaluations += count
        # min keeps the first of equal costs: the current parameters win ties.
        best = min(screened, key=lambda fv: fv[1]) if screened else None
        if best is not None and cfg.restart_iterations is None:
            params, predicted = best
        else:
            params, predicted, count = optimise_policy(
                system,
                model,
                policy,
                params if best is None else best[0],
                n_steps,
                int(cfg.policy_iterations),
                int(cfg.model_pad_to),
            )
            evaluations += count
        t2 = time.perf_counter()
        cpu = time.process_time() - c1
        record(
            *run_episode(system, n_steps, rng, policy, params),
            False,
            predicted,
            t1 - t0,
            t2 - t1,
            n_restarts,
            evaluations,
            cpu,
        )
        if records[-1].success and first_success is None:
            first_success = len(records)
            if cfg.stop_on_success:
                break
        if stop is not None and stop(records):
            break
    return PilcoResult(records, policy, params, model, first_success)
