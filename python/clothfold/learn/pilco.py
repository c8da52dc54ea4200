"""PILCO: probabilistic inference for learning control (Deisenroth & Rasmussen 2011), as a library.

To use it on a system, implement :class:`System` (or build an
:class:`clothfold.learn.systems.OdeSystem`) and call :func:`run_pilco`:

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
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np
import scipy.optimize
from jax.flatten_util import ravel_pytree
from numpy.typing import ArrayLike, NDArray

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.learn._jax import jax, jnp, single_threaded_blas, use_double_precision
from clothfold.learn.gp import GPArrays, GPConfig, GPModel, fit_gp
from clothfold.learn.moments import (
    extend_joint,
    gp_moments_with_weights,
    gp_pair_weights,
    saturating_cost_moments,
    select,
    sin_moments,
    trig_moments,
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


@runtime_checkable
class System(Protocol):
    """What PILCO needs of a system: its sampled dynamics and its task.

    ``step(state, control)`` returns the state ``dt`` seconds later under the held control;
    ``cost_matrix (k, D + 2A)`` acts on the augmented state (the state followed by ``sin, cos``
    of each of the ``A`` angle dimensions ``angle_dims``); the cost of a state is
    ``1 − exp(−½ |C (z − z_target)|² / cost_width²)``; ``control_limit (F,)`` bounds ``|u|``.
    """

    dt: float
    initial_mean: NDArray[np.float64]
    initial_cov: NDArray[np.float64]
    target: NDArray[np.float64]
    cost_matrix: NDArray[np.float64]
    cost_width: float
    control_limit: NDArray[np.float64]
    angle_dims: tuple[int, ...]
    observation_noise_std: float

    @property
    def state_dim(self) -> int: ...

    @property
    def control_dim(self) -> int: ...

    def step(self, state: ArrayLike, control: ArrayLike) -> NDArray[np.float64]: ...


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
        if int(self.policy_restarts) < 0 or int(self.restart_episodes) < 0:
            raise InvalidArgumentError("policy_restarts: must be >= 0", "policy_restarts")
        if self.restart_iterations is not None and int(self.restart_iterations) < 1:
            raise InvalidArgumentError("restart_iterations: must be >= 1 or None", "restart_iterations")
        for name in ("n_basis", "n_initial_rollouts", "policy_iterations", "model_pad_to"):
            if int(getattr(self, name)) < 1:
                raise InvalidArgumentError(f"{name}: must be >= 1, got {getattr(self, name)!r}", name)
        if int(self.max_episodes) < 0:
            raise InvalidArgumentError(f"max_episodes: must be >= 0, got {self.max_episodes!r}", "max_episodes")
        if self.success_distance is not None and not self.success_distance > 0:
            raise InvalidArgumentError("success_distance: must be > 0", "success_distance")
        if not self.success_window >= 0:
            raise InvalidArgumentError("success_window: must be >= 0", "success_window")
        self.gp.validate()

    def make_policy(self) -> RbfPolicy | LinearPolicy:
        """The policy object this configuration asks for."""
        return RbfPolicy(n_basis=int(self.n_basis)) if self.policy == "rbf" else LinearPolicy()


@dataclass(frozen=True)
class Layout:
    """Index bookkeeping of a system's joint state distribution during propagation.

    The augmented state is ``[x (D), sin x_a, cos x_a for each angle a]``; policy and dynamics
    model see the augmented state without the raw angles (``input_dims``).
    """

    state_dim: int
    control_dim: int
    angle_dims: tuple[int, ...]

    @property
    def augmented_dim(self) -> int:
        """``D + 2A``."""
        return self.state_dim + 2 * len(self.angle_dims)

    @property
    def input_dims(self) -> tuple[int, ...]:
        """Augmented-state dimensions fed to the policy and the dynamics model."""
        plain = tuple(i for i in range(self.state_dim) if i not in self.angle_dims)
        return plain + tuple(range(self.state_dim, self.augmented_dim))

    @classmethod
    def of(cls, system: System) -> Layout:
        """The layout of ``system``."""
        return cls(int(system.state_dim), int(system.control_dim), tuple(int(a) for a in system.angle_dims))


def augment(states: ArrayLike, angle_dims: tuple[int, ...]) -> NDArray[np.float64]:
    """States ``(N, D)`` followed by interleaved ``sin, cos`` of each angle: ``(N, D + 2A)``."""
    x = np.atleast_2d(np.asarray(states, dtype=np.float64))
    trig = [f(x[:, a]) for a in angle_dims for f in (np.sin, np.cos)]
    return np.concatenate([x, np.stack(trig, axis=1)], axis=1) if trig else x


def _augment_moments(layout: Layout, m: Any, s: Any) -> tuple[Any, Any]:
    if not layout.angle_dims:
        return m, s
    mt, vt, ct = trig_moments(m, s, layout.angle_dims)
    return extend_joint(m, s, np.arange(layout.state_dim), mt, vt, ct)


def propagate(
    policy: RbfPolicy | LinearPolicy,
    params: dict[str, Any],
    dynamics: GPArrays,
    layout: Layout,
    control_limit: Any,
    m: Any,
    s: Any,
) -> tuple[Any, Any]:
    """One step of the state distribution ``N(m, s) → N(m', s')`` through the policy, its
    saturation and the GP dynamics model, by exact moment matching."""
    weights = gp_pair_weights(dynamics.beta, dynamics.inv_gram)
    return _propagate(policy, _prepare(policy, params), dynamics, weights, layout, control_limit, m, s)


def _propagate(
    policy: Any,
    params: dict[str, Any],
    dynamics: GPArrays,
    weights: Any,
    layout: Layout,
    control_limit: Any,
    m: Any,
    s: Any,
) -> tuple[Any, Any]:
    d, f = layout.state_dim, layout.control_dim
    ma, sa = _augment_moments(layout, m, s)
    inp = np.asarray(layout.input_dims)
    mu, vu, cu = policy.moments(params, select(ma, inp), select(select(sa, inp, 0), inp, 1))
    ma, sa = extend_joint(ma, sa, inp, mu, vu, cu)
    raw = np.arange(layout.augmented_dim, layout.augmented_dim + f)
    ms, vs, cs = sin_moments(select(ma, raw), select(select(sa, raw, 0), raw, 1), control_limit)
    ma, sa = extend_joint(ma, sa, raw, ms, vs, cs)
    gin = np.concatenate([inp, np.arange(layout.augmented_dim + f, layout.augmented_dim + 2 * f)])
    md, vd, cd = gp_moments_with_weights(
        dynamics.inputs,
        dynamics.beta,
        weights,
        dynamics.log_lengthscales,
        dynamics.log_signal_std,
        select(ma, gin),
        select(select(sa, gin, 0), gin, 1),
    )
    cross = select(sa[:d], gin, 1) @ cd
    s_next = s + vd + cross + cross.T
    return m + md, 0.5 * (s_next + s_next.T)


def _prepare(policy: Any, params: dict[str, Any]) -> dict[str, Any]:
    # What a policy can compute once per parameter set rather than once per step (a user's
    # policy without ``prepare`` is evaluated as it is).
    prepare = getattr(policy, "prepare", None)
    return params if prepare is None else prepare(params)


def long_term_cost(
    policy: RbfPolicy | LinearPolicy,
    params: dict[str, Any],
    dynamics: GPArrays,
    layout: Layout,
    control_limit: Any,
    cost_target: Any,
    cost_weight: Any,
    m0: Any,
    s0: Any,
    n_steps: int,
) -> tuple[Any, Any]:
    """``J = Σ_{t=1..T} E[c(x_t)]`` over ``n_steps`` predicted steps from ``N(m0, s0)``; returns
    ``(J, per-step expected costs)``. ``cost_target`` and ``cost_weight = CᵀC / width²`` live in
    the augmented state."""
    if int(n_steps) < 1:
        raise InvalidArgumentError(f"n_steps: must be >= 1, got {n_steps!r}", "n_steps")

    prepared = _prepare(policy, params)
    weights = gp_pair_weights(dynamics.beta, dynamics.inv_gram)

    @jax.checkpoint
    def body(carry: tuple[Any, Any], _: Any) -> tuple[tuple[Any, Any], Any]:
        m, s = _propagate(policy, prepared, dynamics, weights, layout, control_limit, *carry)
        ma, sa = _augment_moments(layout, m, s)
        return (m, s), saturating_cost_moments(ma, sa, cost_target, cost_weight)

    _, costs = jax.lax.scan(body, (m0, s0), None, length=int(n_steps))
    return costs.sum(), costs


def immediate_cost(system: System, states: ArrayLike) -> NDArray[np.float64]:
    """The saturating cost of each state ``(N, D)``."""
    z = augment(states, tuple(system.angle_dims))
    zt = augment(np.asarray(system.target)[None], tuple(system.angle_dims))
    d2 = (((z - zt) @ np.asarray(system.cost_matrix).T) ** 2).sum(1)
    return 1.0 - np.exp(-0.5 * d2 / float(system.cost_width) ** 2)


def _cost_distance(system: System, states: NDArray[np.float64]) -> NDArray[np.float64]:
    z = augment(states, tuple(system.angle_dims))
    zt = augment(np.asarray(system.target)[None], tuple(system.angle_dims))
    return np.sqrt((((z - zt) @ np.asarray(system.cost_matrix).T) ** 2).sum(1))


def transitions(
    layout: Layout, observed: NDArray[np.float64], controls: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """GP training pairs of one trajectory: inputs ``[input_dims of z_t, u_t]`` and targets
    ``x_{t+1} − x_t``."""
    z = augment(observed[:-1], layout.angle_dims)[:, list(layout.input_dims)]
    return np.concatenate([z, controls], axis=1), observed[1:] - observed[:-1]


def _check_system(system: System) -> Layout:
    if not isinstance(system, System):
        raise InvalidArgumentError("system: does not implement clothfold.learn.pilco.System", "system")
    layout = Layout.of(system)
    d = layout.state_dim
    if np.asarray(system.initial_mean).shape != (d,):
        raise ShapeError(f"initial_mean: expected shape ({d},)", "initial_mean")
    if np.asarray(system.initial_cov).shape != (d, d):
        raise ShapeError(f"initial_cov: expected shape ({d}, {d})", "initial_cov")
    if np.asarray(system.target).shape != (d,):
        raise ShapeError(f"target: expected shape ({d},)", "target")
    c = np.asarray(system.cost_matrix)
    if c.ndim != 2 or c.shape[1] != layout.augmented_dim:
        raise ShapeError(f"cost_matrix: expected (k, {layout.augmented_dim}) columns", "cost_matrix")
    if any(not 0 <= a < d for a in layout.angle_dims):
        raise InvalidArgumentError("angle_dims: index out of range", "angle_dims")
    lim = np.asarray(system.control_limit, dtype=np.float64)
    if lim.shape != (layout.control_dim,) or not np.all(lim > 0):
        raise InvalidArgumentError("control_limit: must be positive, one per control", "control_limit")
    if not float(system.cost_width) > 0:
        raise InvalidArgumentError("cost_width: must be > 0", "cost_width")
    if not float(system.dt) > 0:
        raise InvalidArgumentError("dt: must be > 0", "dt")
    for name in ("initial_mean", "initial_cov", "target", "cost_matrix"):
        if not np.all(np.isfinite(np.asarray(getattr(system, name), dtype=np.float64))):
            raise NonFiniteError(f"{name}: non-finite value", name)
    return layout


def _n_steps(config: PilcoConfig, system: System) -> int:
    n = round(float(config.horizon) / float(system.dt))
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


def _task_cost(
    params: dict[str, Any], dyn: GPArrays, task: tuple[Any, ...], policy: Any, layout: Layout, n_steps: int
) -> Any:
    limit, target, weight, m0, s0 = task
    return long_term_cost(policy, params, dyn, layout, limit, target, weight, m0, s0, n_steps)[0]


_cost_value_and_grad = jax.jit(jax.value_and_grad(_task_cost), static_argnames=("policy", "layout", "n_steps"))


@single_threaded_blas
def optimise_policy(
    system: System,
    model: GPModel,
    policy: RbfPolicy | LinearPolicy,
    params: dict[str, Any],
    n_steps: int,
    iterations: int = 150,
    pad_to: int | None = 100,
) -> tuple[dict[str, Any], float, int]:
    """Minimises the predicted long-term cost by L-BFGS-B from ``params``; returns the best
    parameters, their predicted cost and the number of cost evaluations. The model is padded to
    a multiple of ``pad_to`` points (exactly, see :meth:`GPModel.arrays`) so that successive
    episodes reuse JAX's compilation."""
    layout = _check_system(system)
    if int(n_steps) < 1:
        raise InvalidArgumentError(f"n_steps: must be >= 1, got {n_steps!r}", "n_steps")
    if model.output_dim != layout.state_dim or model.input_dim != len(layout.input_dims) + layout.control_dim:
        raise ShapeError("model: its inputs/outputs do not match the system", "model")
    flat0, unravel = ravel_pytree(params)
    zt = augment(np.asarray(system.target)[None], layout.angle_dims)[0]
    c = np.asarray(system.cost_matrix, dtype=np.float64)
    task = (
        jnp.asarray(np.asarray(system.control_limit, dtype=np.float64)),
        jnp.asarray(zt),
        jnp.asarray(c.T @ c / float(system.cost_width) ** 2),
        jnp.asarray(np.asarray(system.initial_mean, dtype=np.float64)),
        jnp.asarray(np.asarray(system.initial_cov, dtype=np.float64)),
    )
    dyn = model.arrays(pad_to)
    best: dict[str, Any] = {"value": np.inf, "theta": np.asarray(flat0)}
    count = [0]

    def fun(theta: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        count[0] += 1
        v, g = _cost_value_and_grad(unravel(jnp.asarray(theta)), dyn, task, policy, layout, int(n_steps))
        v, g = float(v), np.asarray(ravel_pytree(g)[0], dtype=np.float64)
        if not (np.isfinite(v) and np.all(np.isfinite(g))):
            return 1e10, np.zeros_like(theta)
        if v < best["value"]:
            best["value"], best["theta"] = v, np.array(theta)
        return v, g

    scipy.optimize.minimize(
        fun,
        np.asarray(flat0, dtype=np.float64),
        jac=True,
        method="L-BFGS-B",
        options={"maxiter": int(iterations), "maxfun": 2 * int(iterations)},
    )
    return unravel(jnp.asarray(best["theta"])), float(best["value"]), count[0]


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


@single_threaded_blas
def run_pilco(
    system: System,
    config: PilcoConfig | None = None,
    seed: int = 0,
    log: Any = None,
    on_episode: Any = None,
) -> PilcoResult:
    """Runs PILCO on ``system``; ``log`` (e.g. ``print``) receives one line per episode and
    ``on_episode`` (if given) each :class:`EpisodeRecord` as soon as it is recorded."""
    use_double_precision()
    cfg = config or PilcoConfig()
    cfg.validate()
    layout = _check_system(system)
    n_steps = _n_steps(cfg, system)
    rng = np.random.default_rng(seed)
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

    for _ in range(int(cfg.n_initial_rollouts)):
        record(*rollout(system, n_steps, rng), True, float("nan"), 0.0, 0.0)

    m0, s0 = _augment_moments(
        layout, jnp.asarray(np.asarray(system.initial_mean, float)), jnp.asarray(np.asarray(system.initial_cov, float))
    )
    inp = list(layout.input_dims)
    m_in, s_in = np.asarray(m0)[inp], np.asarray(s0)[np.ix_(inp, inp)]
    params = policy.init(m_in, s_in, layout.control_dim, rng)
    model: GPModel | None = None
    first_success: int | None = None
    for k in range(int(cfg.max_episodes)):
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
            *rollout(system, n_steps, rng, policy, params),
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
    return PilcoResult(records, policy, params, model, first_success)
