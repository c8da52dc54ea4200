"""The cloth simulator against physics: analytic results, not its own output."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.special import j0

from clothfold.sim import Air, Cloth, Grasp, Material, Obstacle, Scene, SimState, Table, simulate, simulate_many

G = 9.81
SOFT = Material(areal_density=0.2, stretch=300.0, shear=30.0, bending=1e-6, damping_time=0.0, thickness=0.004)


def energy(cloth: Cloth, x: np.ndarray, v: np.ndarray, g: float = G) -> np.ndarray:
    """Kinetic + gravitational + spring energy for (T, N, 3) positions and velocities."""
    m = cloth.masses
    s = cloth.springs()
    i, j = s["pairs"].T
    stretch = np.linalg.norm(x[:, j] - x[:, i], axis=2) - s["rest"]
    return 0.5 * (m * (v**2).sum(2)).sum(1) + g * (m * x[:, :, 2]).sum(1) + 0.5 * (s["stiffness"] * stretch**2).sum(1)


@pytest.mark.parametrize("integrator,substeps", [("xpbd", 20), ("symplectic_euler", 20)])
def test_free_fall_matches_the_parabola(integrator: str, substeps: int) -> None:
    cloth = Cloth.grid(0.3, 0.2, 4, 3, mass=0.05, origin=(0, 0, 50.0))
    r = simulate(cloth, Scene(), duration=2.0, integrator=integrator, substeps=substeps, record=("positions",))
    assert r.positions is not None
    t = r.times
    fall = 50.0 - r.positions[:, :, 2].mean(1)
    exact = 0.5 * G * t**2
    late = t >= 0.5
    rel = np.abs(fall[late] - exact[late]) / exact[late]
    assert rel.max() <= 1e-3
    # The sheet falls as a body: no strain, no drift sideways.
    np.testing.assert_allclose(r.positions[-1, :, :2], cloth.positions[:, :2], atol=1e-9)


def test_flat_sheet_reaches_the_terminal_speed() -> None:
    m, side = 0.02, 0.5
    cloth = Cloth.grid(side, side, 8, 8, mass=m, origin=(0, 0, 100.0))
    air = Air(density=1.2, drag=1.2)
    r = simulate(cloth, Scene(air=air), duration=3.0, record=("velocities",))
    assert r.velocities is not None
    vz = r.velocities[:, :, 2].mean(1)
    terminal = np.sqrt(2 * m * G / (air.density * air.drag * side * side))
    measured = -vz[r.times >= 2.5].mean()
    assert abs(measured - terminal) / terminal <= 0.05
    assert np.all(-vz[1:] <= terminal * 1.05)  # approached from below, never overshooting


@pytest.mark.parametrize(
    "how",
    [
        {"integrator": "xpbd", "substeps": 16},
        {"integrator": "pd", "substeps": 4, "iterations": 10},
        {"integrator": "implicit", "substeps": 4},
    ],
    ids=lambda how: how["integrator"],
)
def test_hanging_strip_swings_at_the_chain_frequency(how: dict[str, Any]) -> None:
    """A 1 m strip started in the first mode's shape swings at ω₁ = 1.2024 √(g/L), every integrator."""
    length, rows = 1.0, 41
    chain = Material(areal_density=0.2, stretch=2e4, shear=0.0, bending=0.0, damping_time=0.0, thickness=0.002)
    strip = Cloth.grid(0.01, length, 2, rows, material=chain, origin=(0, 0, 1.5), plane="xz", markers=None)
    top = [2 * (rows - 1), 2 * rows - 1]
    x0 = strip.positions.copy()
    s = x0[:, 2] - x0[:, 2].min()  # distance from the free end
    x0[:, 1] += 0.02 * j0(2.4048 * np.sqrt(s / length))  # the first mode's shape, across the strip's face
    hold = Grasp(particles=top, path=x0[top][None])
    r = simulate(
        strip, Scene(), [hold], duration=8.0, record=("positions",), state=SimState(x0, np.zeros_like(x0)), **how
    )
    assert r.positions is not None
    bottom = r.positions[:, :2, 1].mean(1)
    crossings = np.nonzero(np.diff(np.sign(bottom)) != 0)[0]
    # Linear interpolation of the zero crossings; half a period apart.
    tc = r.times[crossings] - bottom[crossings] * (r.times[1] - r.times[0]) / (
        bottom[crossings + 1] - bottom[crossings]
    )
    omega = 2 * np.pi / (2 * np.mean(np.diff(tc)))
    expected = 1.2024 * np.sqrt(G / length)
    assert len(crossings) >= 8
    assert abs(omega - expected) / expected <= 0.05


def _pendulum(integrator: str, substeps: int) -> tuple[Cloth, np.ndarray]:
    cloth = Cloth.grid(0.3, 0.3, 6, 6, material=SOFT, origin=(0, 0, 1.0), markers=None)
    hold = Grasp(particles=[0], path=cloth.positions[[0]])
    r = simulate(
        cloth,
        Scene(),
        [hold],
        duration=2.0,
        integrator=integrator,
        substeps=substeps,
        record=("positions", "velocities"),
        long_range_attachments=False,
    )
    assert r.positions is not None and r.velocities is not None
    return cloth, energy(cloth, r.positions, r.velocities)


def test_symplectic_reference_conserves_energy() -> None:
    cloth, e = _pendulum("symplectic_euler", 400)
    scale = cloth.mass * G * 0.3 * np.sqrt(2)  # the potential energy the swing releases
    assert np.abs(e - e[0]).max() <= 0.01 * scale


def test_production_integrator_never_gains_energy() -> None:
    cloth, e = _pendulum("xpbd", 8)
    scale = cloth.mass * G * 0.3 * np.sqrt(2)
    assert np.all(e - e[0] <= 1e-3 * scale)
    assert e[-1] < e[0]  # XPBD dissipates (stiff springs, implicit in the constraint solve)


def test_dropped_cloth_comes_to_rest_on_the_table() -> None:
    cloth = Cloth.grid(0.4, 0.4, 12, 12, mass=0.04, origin=(0, 0, 0.15))
    table = Table(top=0.1, friction=0.5)
    r = simulate(cloth, Scene(table=table, air=Air()), duration=2.0, record=("positions", "velocities"))
    assert r.positions is not None and r.velocities is not None
    radius = cloth.material.thickness / 2
    assert r.positions[:, :, 2].min() >= table.top + radius - 1e-9
    assert np.abs(r.final.velocities).max() < 1e-3
    np.testing.assert_allclose(r.final.positions[:, 2], table.top + radius, atol=1e-4)


@pytest.mark.parametrize("angle_deg", [15.0, 22.0, 32.0, 40.0])
def test_coulomb_friction_on_a_slope(angle_deg: float) -> None:
    mu_s, mu_k = 0.5, 0.4  # friction angle atan(0.5) = 26.6 degrees
    a = np.radians(angle_deg)
    # A slope is a horizontal table under tilted gravity.
    scene = Scene(
        table=Table(top=0.0, friction=mu_s, kinetic_friction=mu_k), gravity=(G * np.sin(a), 0.0, -G * np.cos(a))
    )
    cloth = Cloth.grid(0.2, 0.2, 6, 6, mass=0.01, origin=(0, 0, 0.002))
    r = simulate(cloth, scene, duration=1.0)
    moved = (r.final.positions[:, 0] - cloth.positions[:, 0]).mean()
    if np.tan(a) < mu_s:
        assert abs(moved) < 1e-9
    else:
        expected = 0.5 * G * (np.sin(a) - mu_k * np.cos(a)) * 1.0**2
        assert abs(moved - expected) / expected < 0.02


def _capsule_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _box_signed_distance(p: np.ndarray, centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    q = np.abs(p - centre) - half
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    inside = np.minimum(q.max(-1), 0.0)
    return outside + inside


def test_cloth_draped_over_a_capsule_never_enters_it() -> None:
    radius, length = 0.05, 0.6
    q = [0.0, np.sin(np.pi / 4), 0.0, np.cos(np.pi / 4)]  # local z onto world x
    capsule = Obstacle("capsule", poses=[0.0, 0.0, 0.3, *q], size=(radius, length), friction=0.5)
    cloth = Cloth.grid(0.4, 0.4, 16, 16, mass=0.04, origin=(0.0, 0.0, 0.4))
    r = simulate(cloth, Scene(obstacles=[capsule], air=Air()), duration=1.5, record=("positions",))
    assert r.positions is not None
    d = _capsule_distance(r.positions, np.array([-0.3, 0, 0.3]), np.array([0.3, 0, 0.3]))
    assert d.min() >= radius + cloth.material.thickness / 2 - 1e-6
    assert r.final.positions[:, 2].min() < 0.2  # it did drape round, not stop above
    assert r.stats.contacts > 0


def test_cloth_draped_over_a_moving_box_never_enters_it_and_is_carried() -> None:
    half = np.array([0.1, 0.1, 0.1])
    t = np.arange(0, 241) / 120
    poses = np.zeros((241, 7))
    poses[:, 0] = 0.1 * np.clip(t - 1.0, 0.0, None)  # still, then 0.1 m/s along x
    poses[:, 2] = 0.2
    poses[:, 6] = 1.0
    box = Obstacle("box", poses=poses, size=tuple(half), friction=1.0)
    cloth = Cloth.grid(0.3, 0.3, 12, 12, mass=0.03, origin=(0.0, 0.0, 0.35))
    r = simulate(cloth, Scene(obstacles=[box]), duration=2.0, record=("positions",))
    assert r.positions is not None
    centres = poses[:, :3][: len(r.times)]
    d = _box_signed_distance(r.positions, centres[:, None, :], half)
    assert d.min() >= cloth.material.thickness / 2 - 1e-6
    carried = r.final.positions[:, 0].mean() - r.positions[120, :, 0].mean()
    assert abs(carried - 0.1) < 0.01


def fold_over(nx: int = 25, ny: int = 7) -> tuple[Cloth, list[int], np.ndarray]:
    """A 1 x 0.3 m strip lying on the table, its x = +0.5 edge, and that edge's path folding it
    over onto the other half in 2 s (a half circle, ending half a thickness above the table)."""
    cloth = Cloth.grid(1.0, 0.3, nx, ny, mass=0.06, origin=(0, 0, 0.002), markers=None)
    h = cloth.material.thickness
    edge = [nx - 1 + nx * j for j in range(ny)]
    t = np.arange(0, 241) / 120
    theta = np.clip(t / 2.0, 0, 1) * (np.pi - 0.04)
    path = np.empty((len(t), ny, 3))
    path[:, :, 0] = 0.5 * np.cos(theta)[:, None]
    path[:, :, 1] = cloth.positions[edge, 1]
    path[:, :, 2] = h / 2 + 0.5 * np.sin(theta)[:, None]
    return cloth, edge, path


@pytest.mark.parametrize(
    "how",
    [
        {"integrator": "xpbd"},
        # PD at 8 substeps x 40 iterations (at 8 x 10 its unconverged springs let layers through)
        {"integrator": "pd", "substeps": 8, "iterations": 40},
        {"integrator": "implicit", "substeps": 8},  # its default CG settings
    ],
    ids=lambda how: how["integrator"],
)
def test_folded_cloth_keeps_its_layers_apart(how: dict[str, Any]) -> None:
    cloth, edge, path = fold_over()
    h = cloth.material.thickness
    fold = Grasp(particles=edge, path=path, release=2.0)
    scene = Scene(table=Table(top=0.0, friction=0.6), self_collision=True)
    r = simulate(cloth, scene, [fold], duration=3.0, record=("positions",), **how)
    assert r.positions is not None
    top = cloth.positions[:, 0] > 0.05
    bottom = cloth.positions[:, 0] < -0.05
    for frame in range(240, len(r.times)):
        x = r.positions[frame]
        # top-layer particles inside the bottom layer's footprint
        over = top & (x[:, 0] < -0.06) & (x[:, 0] > -0.46) & (np.abs(x[:, 1]) < 0.13)
        assert over.sum() > 20
        # the nearest bottom particle in the plane, and its height
        d = np.linalg.norm(x[over, None, :2] - x[None, bottom, :2], axis=2)
        below = x[bottom][np.argmin(d, axis=1), 2]
        assert (x[over, 2] - below).min() >= h / 2


def test_self_collision_is_what_keeps_the_layers_apart() -> None:
    """The fold test's check fails without self-collision, so it can fail."""
    cloth, edge, path = fold_over()
    r = simulate(cloth, Scene(table=Table()), [Grasp(edge, path, release=2.0)], duration=3.0)
    x = r.final.positions
    over = (cloth.positions[:, 0] > 0.05) & (x[:, 0] < -0.06)
    assert over.sum() > 20
    assert np.median(np.abs(x[over, 2] - 0.002)) < 1e-3  # both layers on the table: interpenetrating


@pytest.mark.parametrize(
    "integrator,duration,release",
    [("xpbd", 1.0, 0.8), ("pd", 0.5, 0.4), ("implicit", 0.5, 0.4)],
)
def test_same_inputs_give_bit_identical_results_alone_or_batched(
    integrator: str, duration: float, release: float
) -> None:
    cloth = Cloth.grid(0.5, 0.5, 10, 10, mass=0.05, origin=(0, 0, 0.3))
    path = np.linspace(cloth.positions[[0, 9]], cloth.positions[[0, 9]] + [0.2, 0, 0.1], 60)
    run = {
        "cloth": cloth,
        "scene": Scene(table=Table(), air=Air(velocity=(0.5, 0, 0)), self_collision=True),
        "grasps": [Grasp([0, 9], path, release=release)],
        "duration": duration,
        "integrator": integrator,
        "record": ("markers", "positions"),
    }
    other = {**run, "duration": duration / 2}
    alone = simulate(**run)  # type: ignore[arg-type]
    again = simulate(**run)  # type: ignore[arg-type]
    batch = simulate_many([other, run, other, run])
    for r in (again, batch[1], batch[3]):
        assert np.array_equal(r.markers, alone.markers)
        assert r.positions is not None and alone.positions is not None
        assert np.array_equal(r.positions, alone.positions)
        assert np.array_equal(r.final.velocities, alone.final.velocities)
        assert r.stats.cg_iterations == alone.stats.cg_iterations
