"""The benchmark simulations against physics: energy conservation and the small-angle period."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.envs import GRAVITY, cartpole, cartpole_energy, pendulum, pendulum_energy
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError


@settings(max_examples=20, deadline=None)
@given(theta=st.floats(-3.0, 3.0), omega=st.floats(-4.0, 4.0))
def test_frictionless_pendulum_conserves_energy(theta: float, omega: float) -> None:
    system = pendulum(friction=0.0, substeps=40)
    x = np.array([omega, theta])
    e0 = pendulum_energy(x)
    for _ in range(50):
        x = system.step(x, np.zeros(1))
    assert pendulum_energy(x) == pytest.approx(e0, abs=1e-7 * max(1.0, abs(e0)))


def test_small_angle_pendulum_period_is_2_pi_sqrt_l_over_g() -> None:
    length = 0.8
    system = pendulum(length=length, friction=0.0, dt=0.001, substeps=1)
    x = np.array([0.0, 1e-3])
    crossings = []
    prev = x[1]
    for k in range(1, 6000):
        x = system.step(x, np.zeros(1))
        if prev > 0 >= x[1]:
            # Linear interpolation of the downward zero crossing.
            crossings.append((k - 1 + prev / (prev - x[1])) * 0.001)
        prev = x[1]
    period = np.diff(crossings).mean()
    assert period == pytest.approx(2 * np.pi * np.sqrt(length / GRAVITY), rel=1e-5)


@settings(max_examples=20, deadline=None)
@given(theta=st.floats(-3.0, 3.0), omega=st.floats(-4.0, 4.0), v=st.floats(-2.0, 2.0))
def test_frictionless_cartpole_conserves_energy_and_momentum(theta: float, omega: float, v: float) -> None:
    system = cartpole(friction=0.0, substeps=40)
    x = np.array([0.0, v, omega, theta])
    e0 = cartpole_energy(x)

    def momentum(s: np.ndarray) -> float:
        # ∂T/∂ẋ: conserved without friction or force (x is cyclic).
        return 1.0 * s[1] + 0.5 * 0.5 * 0.6 * s[2] * np.cos(s[3])

    p0 = momentum(x)
    for _ in range(30):
        x = system.step(x, np.zeros(1))
    assert cartpole_energy(x) == pytest.approx(e0, abs=1e-7 * max(1.0, abs(e0)))
    assert momentum(x) == pytest.approx(p0, abs=1e-7)


def test_cartpole_force_does_the_work_it_should() -> None:
    """Pushing the cart with F from rest: the energy gained equals ∫ F ẋ dt."""
    system = cartpole(friction=0.0, dt=0.001, substeps=1)
    x = np.array([0.0, 0.0, 0.0, 0.3])
    e0, work = cartpole_energy(x), 0.0
    for _ in range(500):
        nxt = system.step(x, np.array([2.0]))
        work += 2.0 * (nxt[0] - x[0])
        x = nxt
    assert cartpole_energy(x) - e0 == pytest.approx(work, rel=1e-6)


def test_bad_input_names_the_argument() -> None:
    system = cartpole()
    with pytest.raises(ShapeError) as err:
        system.step(np.zeros(3), np.zeros(1))
    assert err.value.argument == "state"
    with pytest.raises(ShapeError) as err:
        system.step(np.zeros(4), np.zeros(2))
    assert err.value.argument == "control"
    with pytest.raises(NonFiniteError):
        system.step(np.array([0.0, np.nan, 0.0, 0.0]), np.zeros(1))
    with pytest.raises(InvalidArgumentError) as err:
        pendulum(length=0.0)
    assert err.value.argument == "length"
