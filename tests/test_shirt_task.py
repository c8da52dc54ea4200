"""The shirt on the chest: garment mesh, chest scene, task state, teacher and E_m."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.sim import Grasp, simulate
from clothfold.tasks.shirt.garment import MARKER_NAMES, ShirtPattern, boundary_loops, edge_counts, shirt_garment
from clothfold.tasks.shirt.scene import ChestConfig, chest_scene
from clothfold.tasks.shirt.task import (
    TRACKED_FRONT,
    ShirtTask,
    TaskConfig,
    consecutive_success,
    default_task,
    teacher_controls,
)


@pytest.fixture(scope="module")
def task() -> ShirtTask:
    return default_task()


def test_garment_seams_are_joined_and_four_openings_remain() -> None:
    g = shirt_garment()
    counts = edge_counts(g.triangles)
    assert max(counts.values()) == 2  # a manifold surface: no edge in three triangles
    loops = sorted(len(loop) for loop in boundary_loops(g.triangles))
    half, _rows, _sleeve, arm, neck = g.pattern.cells()
    # neck: 2 shared corners + (2 neck - 1) free vertices per panel; hem likewise over the body;
    # each sleeve end over its armhole
    assert loops == sorted([2 + 2 * (2 * neck - 1), 2 + 2 * (2 * half - 1), 2 + 2 * (arm - 1), 2 + 2 * (arm - 1)])
    # every seam vertex (shared by the panels) is on the outline: on the side, shoulder or sleeve lines
    s, v = g.uv[g.layer == 0].T
    w2, top = g.pattern.body_width / 2, g.pattern.body_length
    on_outline = (
        np.isclose(v, top)
        | (np.isclose(np.abs(s), w2) & (v <= top - g.pattern.armhole + 1e-9))
        | (np.isclose(v, top - g.pattern.armhole) & (np.abs(s) >= w2 - 1e-9))
        | np.isclose(np.abs(s), w2 + g.pattern.sleeve_length)
    )
    assert on_outline.all()
    # the seams carry both panels: a shoulder-seam edge belongs to one front and one back triangle
    front, back = g.triangles[: g.n_front], g.triangles[g.n_front :]
    seam_edges = [e for e, n in counts.items() if n == 2 and g.layer[e[0]] == 0 and g.layer[e[1]] == 0]
    assert seam_edges
    for a, b in seam_edges:
        in_front = np.any(np.isin(front, [a, b]).sum(1) == 2)
        in_back = np.any(np.isin(back, [a, b]).sum(1) == 2)
        assert in_front and in_back


def test_garment_triangles_have_area_and_face_outwards() -> None:
    g = shirt_garment()
    origin, across, up = np.zeros(3), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    x = g.place(origin, across, up)
    a, b, c = (x[g.triangles[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(n, axis=1)
    assert area.min() > 0.4 * 0.5 * g.pattern.spacing**2
    normal = np.cross(across, up)
    assert np.all(n[: g.n_front] @ normal < 0) and np.all(n[g.n_front :] @ normal > 0)
    cloth = g.cloth(origin, across, up)
    assert cloth.n_particles == g.n_particles
    assert cloth.mass == pytest.approx(g.pattern.material.areal_density * area.sum(), rel=1e-9)


def test_markers_sit_where_the_paper_puts_them() -> None:
    g = shirt_garment()
    x = g.place(np.zeros(3), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    tri = g.triangles[g.markers.triangles]
    m = np.einsum("kj,kjd->kd", g.markers.weights, x[tri])
    # on its own panel's side of the seams (front at -gap/2, back at +gap/2; nearer near a seam)
    assert np.all(np.sign(m[:, 0]) == g.marker_layer)
    assert np.all(np.abs(m[:, 0]) <= 0.5 * g.pattern.layer_gap + 1e-12)
    np.testing.assert_allclose(m[:, 1:], g.marker_uv, atol=1e-12)
    names = dict(zip(MARKER_NAMES, m, strict=True))
    h, top = g.pattern.spacing, g.pattern.body_length
    for name in ("front_waist_left", "back_waist_left", "front_waist_right", "back_waist_right"):
        assert names[name][2] < h  # on the hem
    for name in ("front_shoulder_left", "front_shoulder_right", "back_collar"):
        assert names[name][2] > top - h  # on the shoulder line
    assert names["front_waist_left"][1] < 0 < names["front_waist_right"][1]  # s < 0 is the shirt's left
    assert names["back_collar"][1] == 0.0
    # each marker's triangle belongs to its panel
    assert np.all((g.markers.triangles < g.n_front) == (g.marker_layer == -1))


def test_pattern_errors_name_the_argument() -> None:
    with pytest.raises(InvalidArgumentError) as err:
        shirt_garment(ShirtPattern(body_width=0.41))
    assert err.value.argument == "body_width"
    with pytest.raises(InvalidArgumentError) as err:
        shirt_garment(ShirtPattern(armhole=0.56))
    assert err.value.argument == "armhole"
    with pytest.raises(InvalidArgumentError) as err:
        shirt_garment(ShirtPattern(spacing=float("nan")))
    assert err.value.argument == "spacing"


def test_shirt_held_on_the_chest_stays_put() -> None:
    sc = chest_scene()
    n = 121
    held = [
        Grasp(
            sc.right_particles, np.ascontiguousarray(np.broadcast_to(sc.start.positions[sc.right_particles], (n, 5, 3)))
        ),
        Grasp(sc.left_particles, np.ascontiguousarray(np.broadcast_to(sc.left_positions, (n, 5, 3)))),
    ]
    r = simulate(sc.cloth, sc.scene, held, duration=2.0, frame_rate=60, record=(), substeps=12, state=sc.start)
    assert np.abs(r.final.positions - sc.start.positions).max() < 3e-3
    assert r.stats.contacts > sc.cloth.n_particles // 3  # it lies on the pad, not in the air
    # it lies on the pad's face, not inside it
    x = sc.start.positions
    assert np.all(x[:, 0] >= sc.face_x(x[:, 2]) - 1e-4)


def test_pad_friction_holds_the_unheld_cloth_back() -> None:
    """Let go of the right shoulder: the shirt slides and turns about the left hand, less on the
    high-friction pad than on a frictionless one."""
    moved = {}
    for mu in (1.2, 0.0):
        sc = chest_scene(ChestConfig(pad_friction=mu))
        n = 61
        hold = Grasp(sc.left_particles, np.ascontiguousarray(np.broadcast_to(sc.left_positions, (n, 5, 3))))
        r = simulate(sc.cloth, sc.scene, [hold], duration=1.0, frame_rate=60, record=(), substeps=12, state=sc.start)
        moved[mu] = float(np.median(np.linalg.norm(r.final.positions - sc.start.positions, axis=1)))
    assert moved[1.2] < 0.75 * moved[0.0]


def test_start_state_and_visibility(task: ShirtTask) -> None:
    ep = task.reset()
    x = ep.state_vector()
    assert x.shape == (8,) and ep.state_vector(marker_term=False).shape == (7,)
    np.testing.assert_allclose(x[:3], task.scene.hand_start)
    np.testing.assert_array_equal(x[4:], 0.0)
    vis = dict(zip(MARKER_NAMES, ep.initial.visible, strict=True))
    # front panel against the chest: its markers hidden; the back's face the camera
    assert not vis["front_waist_left"] and not vis["front_shoulder_left"] and not vis["front_shoulder_right"]
    assert vis["back_waist_left"] and vis["back_waist_right"] and vis["back_collar"]
    # hidden tracked marker: d_m from the back-side marker with the -0.1 offset
    back = np.linalg.norm(ep.initial.markers[2] - task.goal_markers[TRACKED_FRONT])
    assert x[3] == pytest.approx(back - 0.1)
    # the demonstration turns the folded side's waist over: its front marker shows at the end
    assert task.demonstration.visible[TRACKED_FRONT]


def test_teacher_fold_reaches_a_low_e_m_and_doing_nothing_does_not(task: ShirtTask) -> None:
    ep = task.reset()
    for u in teacher_controls(task.config):
        ep.move(u)
    assert ep.e_m() < 0.06  # the robot's 10-move replay of the smooth demonstration
    lazy = task.reset()
    for _ in range(task.config.n_moves):
        lazy.move(np.zeros(4))
    assert lazy.e_m() > 1.5 * task.config.success_threshold
    np.testing.assert_allclose(lazy.moves[-1].hand, task.clamp_hand(task.scene.hand_start))
    # the state follows the controls: yaw switch, velocity, position
    rec = ep.moves[3]
    assert rec.yaw == pytest.approx(-math.pi / 2) and ep.moves[2].yaw == 0.0
    np.testing.assert_allclose(ep.moves[1].velocity, teacher_controls(task.config)[1, :3])


def test_same_controls_give_the_same_episode_bit_for_bit(task: ShirtTask) -> None:
    u = np.random.default_rng(3).uniform(-0.15, 0.15, (3, 4))
    a, b = task.reset(), task.reset()
    for row in u:
        a.move(row)
        b.move(row)
    np.testing.assert_array_equal(a.state.positions, b.state.positions)
    assert a.state_vector().tobytes() == b.state_vector().tobytes()


def test_hand_stays_in_the_workspace_and_out_of_the_chest(task: ShirtTask) -> None:
    ep = task.reset()
    for _ in range(3):
        ep.move([-1.0, -1.0, -1.0, 1.0])  # speeds clipped to max_speed, then the box and the pad
    h = ep.moves[-1].hand
    assert h[0] >= float(task.scene.face_x(h[2], h[1])) + task.config.pad_clearance - 1e-12
    lo = task.scene.hand_start + np.array(task.config.workspace[0::2])
    assert np.all(h >= lo - 1e-12)


def test_bad_controls_and_configs_raise_named_errors(task: ShirtTask) -> None:
    ep = task.reset()
    with pytest.raises(ShapeError) as err:
        ep.move([0.0, 0.0, 0.0])
    assert err.value.argument == "control"
    with pytest.raises(NonFiniteError):
        ep.move([0.0, float("nan"), 0.0, 1.0])
    for _ in range(task.config.n_moves):
        ep.move(np.zeros(4))
    with pytest.raises(InvalidArgumentError, match="episode is over"):
        ep.move(np.zeros(4))
    for bad, arg in (
        (TaskConfig(n_moves=0), "n_moves"),
        (TaskConfig(step_seconds=0.41), "step_seconds"),
        (TaskConfig(marker_weight=2.0), "marker_weight"),
        (TaskConfig(chest=ChestConfig(pad_friction=-1.0)), "pad_friction"),
        (TaskConfig(workspace=(0.1, 0.2, -0.1, 0.1, -0.1, 0.1)), "workspace"),
    ):
        with pytest.raises(InvalidArgumentError) as err:
            ShirtTask(bad)
        assert err.value.argument == arg
    with pytest.raises(InvalidArgumentError) as err:
        teacher_controls(TaskConfig(n_moves=5))
    assert err.value.argument == "n_moves"


def _naive_run(e: list[float], threshold: float, run: int) -> int | None:
    for k in range(run - 1, len(e)):
        if all(v < threshold for v in e[k - run + 1 : k + 1]):
            return k + 1
    return None


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 0.3), max_size=30), st.integers(1, 6))
def test_consecutive_success_matches_a_window_scan(e: list[float], run: int) -> None:
    assert consecutive_success(e, 0.15, run) == _naive_run(e, 0.15, run)


def test_baxter_right_arm_reaches_the_teacher_path(task: ShirtTask) -> None:
    """The folding hand's path is within Baxter's reach (position IK of the right arm, the left
    hand at the shoulder it holds)."""
    from clothfold.robot import Robot, baxter

    path = [task.scene.hand_start.copy()]
    for u in teacher_controls(task.config):
        path.append(task.clamp_hand(path[-1] + u[:3] * task.config.step_seconds))
    with Robot(baxter()) as robot:
        q = None
        for p in path:
            q, err = robot.inverse(np.array([task.scene.left_anchor, p]), seed=q)
            assert err.max() < 1e-3
