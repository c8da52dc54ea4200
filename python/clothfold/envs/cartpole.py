"""The cart-pole swing-up: a cart of mass ``M`` on a rail (friction ``b``, force ``u``) carrying a
uniform rod of mass ``m`` and length ``l`` on a frictionless pivot (the system of PILCO's
cart-pole benchmark); state ``[x, ẋ, θ̇, θ]``.

Its equations of motion follow from the Lagrangian
``T = ½(M+m)ẋ² + ½ m l ẋ θ̇ cos θ + ⅙ m l² θ̇²``, ``V = −½ m g l cos θ``. The angle is measured
from the hanging-down position (θ = 0 down, θ = π up) and the cost is the distance of the
pole's tip to its upright position.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold.envs.ode import GRAVITY, OdeSystem
from clothfold.exceptions import InvalidArgumentError

__all__ = ["cartpole", "cartpole_energy"]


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
