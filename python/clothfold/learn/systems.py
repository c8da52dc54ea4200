"""Benchmark systems for PILCO: the pendulum and cart-pole swing-ups, simulated here.

A system is anything that satisfies :class:`clothfold.learn.pilco.System`; :class:`OdeSystem`
is the usual case, a continuous-time ODE ``ẋ = f(x, u)`` integrated by fixed-step fourth-order
Runge-Kutta at ``substeps`` inner steps per control period ``dt`` (the control is held).

Both benchmarks measure angles from the hanging-down position (θ = 0 down, θ = π up) and cost the
distance of the pendulum's tip to its upright position.

- :func:`pendulum`: a point mass ``m`` on a massless rod of length ``l`` with viscous friction
  ``b``, torque ``u``: ``m l² θ̈ = u − b θ̇ − m g l sin θ``; state ``[θ̇, θ]``.
- :func:`cartpole`: a cart of mass ``M`` on a rail (friction ``b``, force ``u``) carrying a
  uniform rod of mass ``m`` and length ``l`` on a frictionless pivot (the system of PILCO's
  cart-pole benchmark); state ``[x, ẋ, θ̇, θ]``. Its equations of motion follow from the
  Lagrangian ``T = ½(M+m)ẋ² + ½ m l ẋ θ̇ cos θ + ⅙ m l² θ̇²``, ``V = −½ m g l cos θ``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError

__all__ = [
    "OdeSystem",
    "cartpole",
    "cartpole_energy",
    "pendulum",
    "pendulum_energy",
    "rk4_step",
]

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


def _pendulum_derivatives(m: float, length: float, b: float, g: float):
    def f(x: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
        omega, theta = x
        return np.array([(u[0] - b * omega - m * g * length * np.sin(theta)) / (m * length * length), omega])

    return f


def pendulum(
    mass: float = 1.0,
    length: float = 1.0,
    friction: float = 0.05,
    max_torque: float = 5.0,
    dt: float = 0.1,
    substeps: int = 10,
    cost_width: float = 0.5,
    observation_noise_std: float = 0.01,
) -> OdeSystem:
    """Pendulum swing-up: start hanging (θ ~ N(0, 0.1²)), bring the tip upright with a torque
    below ``max_torque`` (by default half of ``m g l``, so it must swing up)."""
    for name, v in (("mass", mass), ("length", length), ("max_torque", max_torque), ("dt", dt)):
        if not np.isfinite(v) or v <= 0:
            raise InvalidArgumentError(f"{name}: must be > 0, got {v!r}", name)
    c = np.array([[0.0, 0.0, length, 0.0], [0.0, 0.0, 0.0, length]])
    return OdeSystem(
        name="pendulum",
        derivatives=_pendulum_derivatives(mass, length, friction, GRAVITY),
        dt=dt,
        substeps=substeps,
        initial_mean=np.zeros(2),
        initial_cov=np.diag([0.1, 0.1]) ** 2,
        target=np.array([0.0, np.pi]),
        cost_matrix=c,
        cost_width=cost_width,
        control_limit=np.array([max_torque]),
        angle_dims=(1,),
        observation_noise_std=observation_noise_std,
    )


def pendulum_energy(state: ArrayLike, mass: float = 1.0, length: float = 1.0) -> float:
    """Mechanical energy of the point-mass pendulum (zero at the pivot's height)."""
    omega, theta = np.asarray(state, dtype=np.float64)
    return 0.5 * mass * length**2 * omega**2 - mass * GRAVITY * length * np.cos(theta)


def _cartpole_derivatives(cart_mass: float, pole_mass: float, length: float, b: float, g: float):
    big, m, l = cart_mass, pole_mass, length  # noqa: E741

    def f(x: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
        _, v, omega, theta = x
        st, ct = np.sin(theta), np.cos(theta)
        # Mass matrix and generalised forces of the Lagrangian in (x, θ).
        a11, a12 = big + m, 0.5 * m * l * ct
        a22 = m * l * l / 3.0
        f1 = u[0] - b * v + 0.5 * m * l * omega * omega * st
        f2 = -0.5 * m * g * l * st
        det = a11 * a22 - a12 * a12
        acc = (a22 * f1 - a12 * f2) / det
        alpha = (a11 * f2 - a12 * f1) / det
        return np.array([v, acc, alpha, omega])

    return f


def cartpole(
    cart_mass: float = 0.5,
    pole_mass: float = 0.5,
    pole_length: float = 0.6,
    friction: float = 0.1,
    max_force: float = 10.0,
    dt: float = 0.1,
    substeps: int = 10,
    cost_width: float = 0.25,
    observation_noise_std: float = 0.01,
) -> OdeSystem:
    """PILCO's cart-pole swing-up: start at rest hanging down (state ~ N(0, 0.1² I)), swing the
    pole up and balance it with the cart at the origin, with a force below ``max_force``."""
    for name, v in (("cart_mass", cart_mass), ("pole_mass", pole_mass), ("pole_length", pole_length), ("dt", dt)):
        if not np.isfinite(v) or v <= 0:
            raise InvalidArgumentError(f"{name}: must be > 0, got {v!r}", name)
    l = pole_length  # noqa: E741
    # Tip = (x + l sin θ, −l cos θ); the upright tip is (0, l): |C (z − z_t)| is their distance.
    c = np.array([[1.0, 0.0, 0.0, 0.0, l, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, l]])
    return OdeSystem(
        name="cartpole",
        derivatives=_cartpole_derivatives(cart_mass, pole_mass, l, friction, GRAVITY),
        dt=dt,
        substeps=substeps,
        initial_mean=np.zeros(4),
        initial_cov=np.eye(4) * 0.1**2,
        target=np.array([0.0, 0.0, 0.0, np.pi]),
        cost_matrix=c,
        cost_width=cost_width,
        control_limit=np.array([max_force]),
        angle_dims=(3,),
        observation_noise_std=observation_noise_std,
    )


def cartpole_energy(
    state: ArrayLike, cart_mass: float = 0.5, pole_mass: float = 0.5, pole_length: float = 0.6
) -> float:
    """Mechanical energy of the cart-pole (the Lagrangian's ``T + V``)."""
    _, v, omega, theta = np.asarray(state, dtype=np.float64)
    big, m, l = cart_mass, pole_mass, pole_length  # noqa: E741
    kinetic = 0.5 * (big + m) * v * v + 0.5 * m * l * v * omega * np.cos(theta) + m * l * l * omega * omega / 6.0
    return kinetic - 0.5 * m * GRAVITY * l * np.cos(theta)
