"""The simulator's API: builders, markers, robot bodies, errors on bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from clothfold.bodies import CollisionBody
from clothfold.exceptions import (
    ClothfoldError,
    DegenerateInputError,
    InvalidArgumentError,
    NonFiniteError,
    ShapeError,
    SimulationError,
)
from clothfold.sim import (
    COTTON_TSHIRT,
    HAND_TOWEL,
    Air,
    Cloth,
    Grasp,
    Material,
    Obstacle,
    Scene,
    Table,
    simulate,
    simulate_many,
    towel,
    towel_markers,
)


@settings(max_examples=30, deadline=None)
@given(
    nx=st.integers(2, 30),
    ny=st.integers(2, 30),
    width=st.floats(0.05, 2.0),
    height=st.floats(0.05, 2.0),
    mass=st.floats(0.001, 1.0),
    plane=st.sampled_from(["xy", "xz", "yz"]),
)
def test_grid_layout_and_mass(nx: int, ny: int, width: float, height: float, mass: float, plane: str) -> None:
    c = Cloth.grid(width, height, nx, ny, mass=mass, origin=(1.0, -2.0, 3.0), plane=plane)  # type: ignore[arg-type]
    x = c.positions
    assert x.shape == (nx * ny, 3)
    np.testing.assert_allclose(x.mean(0), [1.0, -2.0, 3.0], atol=1e-12)
    axes = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[plane]
    np.testing.assert_allclose(x[1, axes[0]] - x[0, axes[0]], width / (nx - 1))
    np.testing.assert_allclose(x[nx, axes[1]] - x[0, axes[1]], height / (ny - 1))
    assert c.mass == pytest.approx(mass, rel=1e-12)
    assert np.all(c.masses > 0)


@settings(max_examples=30, deadline=None)
@given(n_w=st.integers(1, 12), n_h=st.integers(1, 12), nx=st.integers(2, 25), ny=st.integers(2, 25))
def test_towel_markers_ring_and_corners(n_w: int, n_h: int, nx: int, ny: int) -> None:
    c = Cloth.grid(0.9, 0.5, nx, ny, markers=None)
    m = towel_markers(c, n_w, n_h)
    assert len(m) == 2 * (n_w + n_h)
    t = c.triangles[m.triangles]
    p = (m.weights[:, :, None] * c.positions[t]).sum(1)
    corners = [0, n_w, n_w + n_h, 2 * n_w + n_h]
    np.testing.assert_allclose(p[corners], c.positions[[0, nx - 1, nx * ny - 1, nx * (ny - 1)]], atol=1e-12)
    # uniformly spaced round the perimeter
    gaps = np.linalg.norm(np.diff(np.vstack([p, p[:1]]), axis=0), axis=1)
    np.testing.assert_allclose(gaps[:n_w], 0.9 / n_w, rtol=1e-9)
    np.testing.assert_allclose(gaps[n_w : n_w + n_h], 0.5 / n_h, rtol=1e-9)
    # counter-clockwise seen from the normal (+z): positive signed area
    area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    assert area > 0


def test_default_towel_has_the_papers_28_markers_every_10_cm() -> None:
    c = towel()
    assert len(c.markers) == 28
    r = simulate(c, Scene(), duration=0.0)
    assert r.markers.shape == (1, 28, 3) and r.times.tolist() == [0.0]
    np.testing.assert_allclose(
        r.markers[0, [0, 9, 14, 23], :2], [[-0.45, -0.25], [0.45, -0.25], [0.45, 0.25], [-0.45, 0.25]]
    )
    assert len(towel_markers()) == 28


def test_presets_are_materials_with_the_right_density() -> None:
    assert isinstance(HAND_TOWEL, Material) and isinstance(COTTON_TSHIRT, Material)
    assert 0.2 < HAND_TOWEL.areal_density < 0.4
    assert 0.12 < COTTON_TSHIRT.areal_density < 0.2
    assert towel(material=COTTON_TSHIRT).mass == pytest.approx(0.45 * COTTON_TSHIRT.areal_density)


def test_from_mesh_builds_a_two_layer_garment() -> None:
    a = Cloth.grid(0.4, 0.3, 5, 4, origin=(0, 0, 0.1), markers=None)
    b = Cloth.grid(0.4, 0.3, 5, 4, origin=(0, 0, 0.11), markers=None)
    v = np.vstack([a.positions, b.positions])
    t = np.vstack([a.triangles, b.triangles + 20])
    shirt = Cloth.from_mesh(v, t, mass=0.2, material=COTTON_TSHIRT)
    assert shirt.mass == pytest.approx(0.2)
    s = shirt.springs()
    assert set(np.unique(s["kinds"])) == {0, 2}
    # no spring joins the two layers
    assert np.all((s["pairs"] < 20).all(1) | (s["pairs"] >= 20).all(1))
    markers = shirt.locate([[0.0, 0.0, 0.11]])
    r = simulate(shirt.with_markers(markers), Scene(table=Table(top=0.0), self_collision=True), duration=0.5)
    assert r.markers.shape == (61, 1, 3)


def test_grasp_offsets_and_per_particle_paths() -> None:
    c = Cloth.grid(0.5, 0.5, 6, 6, mass=0.05, origin=(0, 0, 1.0))
    lift = np.linspace([0, 0, 0], [0.1, 0.0, 0.2], 61)
    rigid = Grasp([0, 5], path=c.positions[0] + lift)  # (T, 3): both keep their offsets
    r = simulate(c, Scene(), [rigid], duration=1.0, record=("positions",))
    assert r.positions is not None
    np.testing.assert_allclose(r.positions[-1, [0, 5]], c.positions[[0, 5]] + lift[-1], atol=1e-12)
    np.testing.assert_allclose(r.positions[30, 0], c.positions[0] + lift[30], atol=1e-12)  # at a frame, on the row
    own = Grasp([0, 5], path=c.positions[[0, 5]][None] + lift[:, None])  # (T, n, 3)
    r2 = simulate(c, Scene(), [own], duration=1.5, record=("positions",))
    assert r2.positions is not None
    np.testing.assert_allclose(
        r2.positions[-1, [0, 5]], c.positions[[0, 5]] + lift[-1], atol=1e-12
    )  # holds its last row


def test_release_lets_go_and_start_takes_hold() -> None:
    c = Cloth.grid(0.2, 0.2, 4, 4, mass=0.01, origin=(0, 0, 10.0))
    held = Grasp([0], path=c.positions[[0]], release=0.5)
    r = simulate(c, Scene(), [held], duration=1.0, record=("positions",))
    assert r.positions is not None
    assert r.positions[59, 0, 2] == 10.0  # held until the release at frame 60
    assert r.positions[-1, 0, 2] < 9.9
    late = Grasp([0], path=[[0.0, 0.0, 10.0]], start=0.5)
    r = simulate(c, Scene(), [late], duration=1.0, record=("positions",))
    assert r.positions is not None
    assert r.positions[30, 0, 2] < 10.0 and r.positions[-1, 0, 2] == r.positions[61, 0, 2]


def test_scene_with_robot_takes_collision_bodies() -> None:
    poses = np.array([[0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 1.0]])
    bodies = [
        CollisionBody("torso", "box", (0.1, 0.1, 0.1), poses, friction=0.8),
        CollisionBody("arm", "capsule", (0.04, 0.3), poses + [0.3, 0, 0, 0, 0, 0, 0]),
        CollisionBody("hand", "sphere", (0.05,), poses - [0.3, 0, 0, 0, 0, 0, 0]),
    ]
    scene = Scene.with_robot(bodies)
    assert [o.kind for o in scene.obstacles] == ["box", "capsule", "sphere"]
    assert scene.obstacles[0].friction == 0.8
    more = Scene(table=Table()).with_robot(bodies[:1])
    assert more.table is not None and len(more.obstacles) == 1
    c = Cloth.grid(0.8, 0.3, 16, 6, mass=0.03, origin=(0, 0, 0.35))
    r = simulate(c, scene, duration=1.0)
    assert r.stats.contacts > 0


def test_convex_hull_and_trimesh_obstacles() -> None:
    cube = np.array([[x, y, z] for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (-0.1, 0.1)])
    faces = ConvexHull(cube).simplices.copy()
    for f in faces:  # orient every face outwards
        a, b, c = cube[f]
        if np.dot(np.cross(b - a, c - a), a) < 0:
            f[[1, 2]] = f[[2, 1]]
    pose = [0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 1.0]
    for ob in (Obstacle("convex_hull", pose, points=cube), Obstacle("trimesh", pose, points=cube, triangles=faces)):
        c = Cloth.grid(0.3, 0.3, 10, 10, mass=0.02, origin=(0, 0, 0.35))
        r = simulate(c, Scene(obstacles=[ob]), duration=1.0, record=("positions",))
        assert r.positions is not None
        inside = np.all(np.abs(r.positions - [0, 0, 0.2]) < 0.1 - 1e-6, axis=2)
        assert not inside.any(), ob.kind
        assert r.final.positions[:, 2].max() < 0.31


def test_stats_report_strain_and_substeps() -> None:
    c = Cloth.grid(0.5, 0.5, 10, 10, mass=0.05, origin=(0, 0, 1.0))
    hold = [Grasp([0, 9], c.positions[[0, 9]][None])]
    r = simulate(c, Scene(), hold, duration=1.0, substeps=5, record=("positions",))
    assert r.stats.substeps == 120 * 5
    assert 0 < r.stats.max_strain < 0.2
    # The strain is the largest over the recorded frames of the structural springs', recomputed here.
    assert r.positions is not None
    springs = c.springs()
    pairs = springs["pairs"][springs["kinds"] == 0]
    rest = springs["rest"][springs["kinds"] == 0]
    lengths = np.linalg.norm(r.positions[:, pairs[:, 0]] - r.positions[:, pairs[:, 1]], axis=2)
    assert r.stats.max_strain == pytest.approx(max(0.0, float((lengths / rest - 1.0).max())), rel=1e-12)
    # The wall time is the only figure that may differ between identical runs.
    again = simulate(c, Scene(), hold, duration=1.0, substeps=5, record=("positions",))
    assert dataclasses.replace(again.stats, wall_time=r.stats.wall_time) == r.stats
    assert np.isfinite(r.stats.wall_time) and r.stats.wall_time >= 0.0


# --- bad input ------------------------------------------------------------------------------


def test_bad_cloth_arguments() -> None:
    with pytest.raises(InvalidArgumentError) as e:
        Cloth.grid(0.5, 0.5, 4, 4, mass=-1.0)
    assert e.value.argument == "mass"
    with pytest.raises(InvalidArgumentError) as e:
        Cloth.grid(0.5, 0.5, 1, 4)
    assert e.value.argument == "nx"
    with pytest.raises(InvalidArgumentError) as e:
        Cloth.grid(0.5, 0.5, 4, 4, plane="ab")  # type: ignore[arg-type]
    assert e.value.argument == "plane"
    with pytest.raises(DegenerateInputError) as e:
        Cloth.from_mesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]])
    assert e.value.argument == "triangles"
    with pytest.raises(NonFiniteError):
        Cloth.from_mesh([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    with pytest.raises(InvalidArgumentError) as e:
        Cloth.from_mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]])
    assert e.value.argument == "triangles"
    with pytest.raises(InvalidArgumentError) as e:
        Material(areal_density=0.2, stretch=-1.0, shear=1.0, bending=0.0, damping_time=0.0, thickness=0.001)
    assert e.value.argument == "stretch"


def test_bad_markers() -> None:
    c = Cloth.grid(0.5, 0.5, 4, 4, markers=None)
    from clothfold.sim import Markers

    with pytest.raises(InvalidArgumentError):
        c.with_markers(Markers(np.array([99]), np.array([[1.0, 0.0, 0.0]])))
    bad = c.with_markers(Markers(np.array([0]), np.array([[1.5, -0.5, 0.0]])))
    with pytest.raises(InvalidArgumentError) as e:
        simulate(bad, Scene(), duration=0.1)
    assert e.value.argument == "markers"


def test_bad_grasps_scene_and_options() -> None:
    c = Cloth.grid(0.5, 0.5, 4, 4)
    with pytest.raises(InvalidArgumentError) as e:
        simulate(c, Scene(), [Grasp([16], [[0.0, 0.0, 0.0]])], duration=0.1)
    assert e.value.argument == "grasps[0].particles"
    with pytest.raises(ShapeError):
        Grasp([0, 1], np.zeros((5, 3, 3)))
    with pytest.raises(NonFiniteError):
        Grasp([0], [[0.0, np.nan, 0.0]])
    with pytest.raises(InvalidArgumentError) as e:
        simulate(c, Scene(), [Grasp([0], [[0.0] * 3]), Grasp([0], [[0.0] * 3])], duration=0.1)
    assert e.value.argument == "grasps[1].particles"
    with pytest.raises(ShapeError) as e:
        Obstacle("box", poses=np.zeros((4, 6)), size=(0.1, 0.1, 0.1))
    assert e.value.argument == "poses"
    with pytest.raises(InvalidArgumentError):
        Obstacle("box", poses=np.zeros((4, 7)), size=(0.1, 0.1, 0.1))  # zero quaternion
    with pytest.raises(InvalidArgumentError) as e:
        Obstacle("capsule", poses=[0, 0, 0, 0, 0, 0, 1], size=(0.1,))
    assert e.value.argument == "size"
    with pytest.raises(NonFiniteError):
        Scene(gravity=(0.0, 0.0, np.inf))
    with pytest.raises(InvalidArgumentError) as e:
        Table(friction=0.3, kinetic_friction=0.5)
    assert e.value.argument == "kinetic_friction"
    with pytest.raises(InvalidArgumentError) as e:
        Air(density=-1.0)
    assert e.value.argument == "density"
    for kwargs, name in [
        ({"duration": -1.0}, "duration"),
        ({"frame_rate": 0.0}, "frame_rate"),
        ({"substeps": 0}, "substeps"),
        ({"integrator": "rk4"}, "integrator"),
        ({"record": ("colour",)}, "record"),
        ({"duration": float("nan")}, "duration"),
    ]:
        with pytest.raises(InvalidArgumentError) as e:
            simulate(c, Scene(), **kwargs)  # type: ignore[arg-type]
        assert e.value.argument == name
    with pytest.raises(InvalidArgumentError):
        simulate_many([{"cloth": c, "colour": 1}])


def test_an_unstable_simulation_raises_with_the_frame() -> None:
    stiff = Material(areal_density=0.2, stretch=1e7, shear=0.0, bending=0.0, damping_time=0.0, thickness=0.001)
    c = Cloth.grid(0.5, 0.5, 8, 8, material=stiff, origin=(0, 0, 1.0))
    hold = Grasp([0], c.positions[[0]])
    with pytest.raises(SimulationError) as e:
        simulate(c, Scene(), [hold], duration=2.0, integrator="symplectic_euler", substeps=1)
    assert isinstance(e.value, ClothfoldError)
    assert e.value.frame is not None and 0 < e.value.frame <= 240
    assert f"frame {e.value.frame}" in str(e.value)
