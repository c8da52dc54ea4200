"""The implicit integrators, projective dynamics (``integrator="pd"``) and implicit Euler with
conjugate gradients (``integrator="implicit"``), against the same physics as the others (the
hanging chain's frequency, the fold's layers and bit-identical batching are tested for every
integrator in ``test_sim_physics.py``)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError
from clothfold.sim import Air, Cloth, Grasp, Material, Scene, Table, simulate, simulate_many

G = 9.81
SOFT = Material(areal_density=0.2, stretch=300.0, shear=30.0, bending=1e-6, damping_time=0.0, thickness=0.004)
METHODS = ["pd", "implicit"]


def settings(integrator: str, pd: dict[str, Any], implicit: dict[str, Any]) -> dict[str, Any]:
    """The integrator and its settings for one scene."""
    return {"integrator": integrator, **(pd if integrator == "pd" else implicit)}


@pytest.mark.parametrize("integrator", METHODS)
def test_free_fall_matches_the_parabola(integrator: str) -> None:
    """At 20 substeps (h = 1/2400 s) the schemes' own first-order error is h/t ≤ 8.3e-4 for t ≥ 0.5 s."""
    cloth = Cloth.grid(0.3, 0.2, 4, 3, mass=0.05, origin=(0, 0, 50.0))
    r = simulate(cloth, Scene(), duration=2.0, integrator=integrator, substeps=20, record=("positions",))  # type: ignore[arg-type]
    assert r.positions is not None
    t = r.times
    fall = 50.0 - r.positions[:, :, 2].mean(1)
    exact = 0.5 * G * t**2
    late = t >= 0.5
    assert (np.abs(fall[late] - exact[late]) / exact[late]).max() <= 1e-3
    np.testing.assert_allclose(r.positions[-1, :, :2], cloth.positions[:, :2], atol=1e-9)


@pytest.mark.parametrize("integrator", METHODS)
def test_flat_sheet_reaches_the_terminal_speed(integrator: str) -> None:
    m, side = 0.02, 0.5
    cloth = Cloth.grid(side, side, 8, 8, mass=m, origin=(0, 0, 100.0))
    air = Air(density=1.2, drag=1.2)
    how = settings(integrator, {"substeps": 8, "iterations": 40}, {"substeps": 4})
    r = simulate(cloth, Scene(air=air), duration=3.0, record=("velocities",), **how)
    assert r.velocities is not None
    vz = r.velocities[:, :, 2].mean(1)
    terminal = np.sqrt(2 * m * G / (air.density * air.drag * side * side))
    assert abs(-vz[r.times >= 2.5].mean() - terminal) / terminal <= 0.05
    assert np.all(-vz[1:] <= terminal * 1.05)


@pytest.mark.parametrize("integrator", METHODS)
def test_energy_never_grows(integrator: str) -> None:
    """Spring damping, drag and contact off: the implicit steps only dissipate."""
    cloth = Cloth.grid(0.3, 0.3, 6, 6, material=SOFT, origin=(0, 0, 1.0), markers=None)
    r = simulate(
        cloth,
        Scene(),
        [Grasp(particles=[0], path=cloth.positions[[0]])],
        duration=2.0,
        integrator=integrator,  # type: ignore[arg-type]
        substeps=2,
        record=("positions", "velocities"),
    )
    assert r.positions is not None and r.velocities is not None
    m, s = cloth.masses, cloth.springs()
    i, j = s["pairs"].T
    stretch = np.linalg.norm(r.positions[:, j] - r.positions[:, i], axis=2) - s["rest"]
    e = (
        0.5 * (m * (r.velocities**2).sum(2)).sum(1)
        + G * (m * r.positions[:, :, 2]).sum(1)
        + 0.5 * (s["stiffness"] * stretch**2).sum(1)
    )
    scale = cloth.mass * G * 0.3 * np.sqrt(2)
    assert np.all(e - e[0] <= 1e-3 * scale)
    # Implicit Euler's energy falls at every frame; PD's may rise between frames (by up to 0.11 %
    # of the scale here, measured), never above the start.
    rise = 0.0 if integrator == "implicit" else 2e-3
    assert np.all(np.diff(e) <= rise * scale)
    assert e[-1] < e[0] - 0.1 * scale  # implicit Euler dissipates


@pytest.mark.parametrize("integrator", METHODS)
def test_dropped_cloth_comes_to_rest_on_the_table_and_grasps_hold(integrator: Any) -> None:
    cloth = Cloth.grid(0.4, 0.4, 12, 12, mass=0.04, origin=(0, 0, 0.15))
    table = Table(top=0.1, friction=0.5)
    r = simulate(
        cloth, Scene(table=table, air=Air()), duration=2.0, integrator=integrator, record=("positions", "velocities")
    )
    assert r.positions is not None
    radius = cloth.material.thickness / 2
    assert r.positions[:, :, 2].min() >= table.top + radius - 1e-9
    assert np.abs(r.final.velocities).max() < 1e-3
    np.testing.assert_allclose(r.final.positions[:, 2], table.top + radius, atol=1e-4)
    # A held corner follows its path exactly (PD refactors its system on release; implicit
    # Euler's CG filter never moves a held particle), and falls once released.
    path = np.linspace(cloth.positions[[0]], cloth.positions[[0]] + [0.1, 0.0, 0.2], 61)
    r = simulate(
        cloth, Scene(), [Grasp([0], path, release=0.75)], duration=1.0, integrator=integrator, record=("positions",)
    )
    assert r.positions is not None
    np.testing.assert_allclose(r.positions[1:61, 0], path[1:61, 0], atol=1e-12)
    assert r.positions[-1, 0, 2] < path[-1, 0, 2] - 0.05


@pytest.mark.parametrize("iterations", [0, -1, 1.5, True])
def test_bad_iterations_are_refused(iterations: object) -> None:
    cloth = Cloth.grid(0.2, 0.2, 3, 3, mass=0.01)
    with pytest.raises(InvalidArgumentError, match="iterations"):
        simulate(cloth, integrator="pd", duration=0.1, iterations=iterations)  # type: ignore[arg-type]


def test_cg_settings_are_used_and_reported() -> None:
    cloth = Cloth.grid(0.3, 0.3, 8, 8, mass=0.02, origin=(0, 0, 0.3))
    hold = [Grasp([0, 7], cloth.positions[[0, 7]])]
    capped = simulate(cloth, Scene(), hold, duration=0.2, integrator="implicit", substeps=2, cg_max_iterations=3)
    assert 0 < capped.stats.cg_iterations <= 3 * capped.stats.substeps
    loose = simulate(cloth, Scene(), hold, duration=0.2, integrator="implicit", substeps=2, cg_tolerance=0.1)
    tight = simulate(cloth, Scene(), hold, duration=0.2, integrator="implicit", substeps=2, cg_tolerance=1e-6)
    assert loose.stats.cg_iterations < tight.stats.cg_iterations
    assert simulate(cloth, Scene(), hold, duration=0.2).stats.cg_iterations == 0


@pytest.mark.parametrize("tolerance", [0.0, -1e-3, float("nan"), 1.0, "0.01", True])
def test_bad_cg_tolerance_is_refused(tolerance: object) -> None:
    cloth = Cloth.grid(0.2, 0.2, 3, 3, mass=0.01)
    with pytest.raises(InvalidArgumentError, match="cg_tolerance") as info:
        simulate(cloth, integrator="implicit", duration=0.1, cg_tolerance=tolerance)  # type: ignore[arg-type]
    assert info.value.argument == "cg_tolerance"
    with pytest.raises(InvalidArgumentError, match="cg_tolerance"):
        simulate_many([{"cloth": cloth, "integrator": "implicit", "duration": 0.1, "cg_tolerance": tolerance}])


@pytest.mark.parametrize("cap", [0, -1, 1.5, True, 10**6])
def test_bad_cg_max_iterations_are_refused(cap: object) -> None:
    cloth = Cloth.grid(0.2, 0.2, 3, 3, mass=0.01)
    with pytest.raises(InvalidArgumentError, match="cg_max_iterations") as info:
        simulate(cloth, integrator="implicit", duration=0.1, cg_max_iterations=cap)  # type: ignore[arg-type]
    assert info.value.argument == "cg_max_iterations"
