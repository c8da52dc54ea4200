"""The pendulum swing-up: a point mass ``m`` on a massless rod of length ``l`` with viscous
friction ``b``, torque ``u``: ``m l² θ̈ = u − b θ̇ − m g l sin θ``; state ``[θ̇, θ]``.

The angle is measured from the hanging-down position (θ = 0 down, θ = π up) and the cost is the
distance of the pendulum's tip to its upright position.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold.envs.ode import GRAVITY, OdeSystem
from clothfold.exceptions import InvalidArgumentError

__all__ = ["pendulum", "pendulum_energy"]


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
