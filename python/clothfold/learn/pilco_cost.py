"""PILCO's model-based half: what it needs of a system, the state distribution propagated through
policy, saturation and GP dynamics by exact moment matching, the long-term cost and its
minimisation over the policy parameters (gradients by JAX, L-BFGS-B).

:mod:`clothfold.learn.pilco` runs the episodes around it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
import scipy.optimize
from jax.flatten_util import ravel_pytree
from numpy.typing import ArrayLike, NDArray

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.learn._jax import jax, jnp, single_threaded_blas
from clothfold.learn.gp import GPArrays, GPModel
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
    "Layout",
    "System",
    "augment",
    "immediate_cost",
    "long_term_cost",
    "optimise_policy",
    "propagate",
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
