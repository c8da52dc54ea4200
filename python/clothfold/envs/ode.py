"""Continuous-time systems sampled at a fixed control period, the usual PILCO benchmark.

A system is anything that satisfies :class:`clothfold.learn.pilco.System`; :class:`OdeSystem`
is the usual case, a continuous-time ODE ``ẋ = f(x, u)`` integrated by fixed-step fourth-order
Runge-Kutta at ``substeps`` inner steps per control period ``dt`` (the control is held).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError

__all__ = ["GRAVITY", "OdeSystem", "rk4_step"]

#: Standard gravity of the benchmarks (PILCO's value), m/s².
GRAVITY = 9.82


def rk4_step(
    f: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]],
    x: NDArray[np.float64],
    u: NDArray[np.float64],
    h: float,
) -> NDArray[np.float64]:
    """One classical Runge-Kutta step of ``ẋ = f(x, u)`` with ``u`` held, step ``h``."""
    k1 = f(x, u)
    k2 = f(x + 0.5 * h * k1, u)
    k3 = f(x + 0.5 * h * k2, u)
    k4 = f(x + h * k3, u)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@dataclass(frozen=True)
class OdeSystem:
    """A system ``ẋ = f(x, u)`` sampled every ``dt`` seconds, with its PILCO task.

    Attributes:
        name: label.
        derivatives: ``f(x, u) -> ẋ``.
        dt: control period (s).
        substeps: RK4 steps per control period.
        initial_mean, initial_cov: the initial state distribution.
        target: the goal state.
        cost_matrix: ``C (k, D + 2·len(angle_dims))``; the cost is
            ``1 − exp(−½ |C (z − z_t)|² / cost_width²)`` on the augmented state ``z``
            (the state followed by ``sin, cos`` of each angle).
        cost_width: the cost's width.
        control_limit: ``(F,)`` largest control magnitudes.
        angle_dims: which state dimensions are angles.
        observation_noise_std: standard deviation of the noise added to observed states.
    """

    name: str
    derivatives: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]
    dt: float
    substeps: int
    initial_mean: NDArray[np.float64]
    initial_cov: NDArray[np.float64]
    target: NDArray[np.float64]
    cost_matrix: NDArray[np.float64]
    cost_width: float
    control_limit: NDArray[np.float64]
    angle_dims: tuple[int, ...] = field(default=())
    observation_noise_std: float = 0.0

    @property
    def state_dim(self) -> int:
        """Number of state dimensions ``D``."""
        return int(np.asarray(self.initial_mean).shape[0])

    @property
    def control_dim(self) -> int:
        """Number of controls ``F``."""
        return int(np.asarray(self.control_limit).shape[0])

    def step(self, state: ArrayLike, control: ArrayLike) -> NDArray[np.float64]:
        """The state one control period ``dt`` after ``state`` under the held ``control``."""
        x = np.asarray(state, dtype=np.float64)
        u = np.asarray(control, dtype=np.float64)
        if x.shape != (self.state_dim,):
            raise ShapeError(f"state: expected shape ({self.state_dim},), got {x.shape}", "state")
        if u.shape != (self.control_dim,):
            raise ShapeError(f"control: expected shape ({self.control_dim},), got {u.shape}", "control")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
            raise NonFiniteError("state: non-finite state or control", "state")
        if self.substeps < 1:
            raise InvalidArgumentError("substeps: must be >= 1", "substeps")
        h = self.dt / self.substeps
        for _ in range(self.substeps):
            x = rk4_step(self.derivatives, x, u, h)
        return x
