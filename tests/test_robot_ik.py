"""Inverse kinematics, trajectories, collisions and collision bodies of the two robots."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from clothfold.bodies import CollisionBody
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.robot import Robot, baxter, wam_torso
from clothfold.robot._geometry import quat_to_matrix
from clothfold.robot.joint_trajectory import JointTrajectory, solve_trajectory

MODELS = {"wam": wam_torso, "baxter": baxter}


@pytest.fixture(scope="module", params=sorted(MODELS))
def robot(request: pytest.FixtureRequest):
    with Robot(MODELS[request.param]()) as r:
        yield r


def smooth_joint_path(
    robot: Robot, rng: np.random.Generator, frames: int, duration: float, avoid_wrist_singularity: bool = False
) -> np.ndarray:
    """A smooth in-limit joint path whose speeds stay below half the limits.

    With ``avoid_wrist_singularity``, paths that pass within 0.2 rad of the wrist singularity
    (the sixth joint of either arm at 0, where the fifth and seventh align) are redrawn: there
    full-pose IK is ill-conditioned and loses accuracy, a known limit reported by the
    trajectory (see the README section). Position-only IK does not need it.
    """
    lo, hi = robot.joint_limits.T
    t = np.linspace(0.0, duration, frames)[:, None]
    while True:
        centre = robot.neutral + rng.uniform(-0.3, 0.3, 14)
        amp = rng.uniform(0.1, 0.4, 14)
        omega = np.minimum(2 * np.pi / duration, 0.5 * robot.velocity_limits / amp)
        q = np.clip(centre + amp * np.sin(omega * t + rng.uniform(0, 2 * np.pi, 14)), lo + 0.05, hi - 0.05)
        if not avoid_wrist_singularity or np.min(np.abs(np.sin(q[:, [5, 12]]))) > np.sin(0.2):
            return q


def test_random_reachable_targets_are_reached_from_the_neutral_seed(robot: Robot) -> None:
    rng = np.random.default_rng(7)
    lo, hi = robot.joint_limits.T
    errors = []
    for _ in range(100):
        q_true = robot.random_configuration(rng)
        q, err = robot.inverse(robot.forward(q_true), None, rng=rng)
        assert np.all(q >= lo) and np.all(q <= hi)
        np.testing.assert_allclose(robot.forward(q), robot.forward(q), atol=0)
        assert np.all(np.abs(np.linalg.norm(robot.forward(q) - robot.forward(q_true), axis=1) - err) < 1e-9)
        errors.extend(err)
    assert np.mean(np.array(errors) <= 1e-3) >= 0.99


def test_smooth_paths_are_tracked_within_limits_and_speeds(robot: Robot) -> None:
    rng = np.random.default_rng(3)
    times = np.linspace(0.0, 2.0, 241)
    q_path = smooth_joint_path(robot, rng, len(times), 2.0)
    targets = np.array([robot.forward(q) for q in q_path])
    result = solve_trajectory(robot, targets, times, orientation=None, seed=q_path[0])
    assert isinstance(result, JointTrajectory)
    assert result.q.shape == (241, 14) and result.link_poses.shape == (241, len(robot.link_names), 7)
    assert np.mean(result.error <= 1e-3) >= 0.99
    lo, hi = robot.joint_limits.T
    assert np.all(result.q >= lo) and np.all(result.q <= hi)
    steps = np.abs(np.diff(result.q, axis=0))
    assert np.all(steps <= robot.velocity_limits * np.diff(times)[:, None] * (1 + 1e-9))
    # achieved is the forward kinematics of q, and error is measured from it
    for t in (0, 100, 240):
        np.testing.assert_allclose(result.achieved[t], robot.forward(result.q[t]), atol=1e-12)
    np.testing.assert_allclose(result.error, np.linalg.norm(result.achieved - targets, axis=2))
    assert np.array_equal(result.reachable, result.error <= robot.ik.tolerance)


def test_wam_follows_a_path_with_the_pinch_pointing_down() -> None:
    with Robot(wam_torso()) as robot:
        times = np.linspace(0.0, 1.0, 121)
        start = np.array([[0.55, 0.3, 1.0], [0.55, -0.3, 1.0]])
        swing = np.stack([0.15 * np.sin(np.pi * times), 0 * times, -0.2 * np.sin(np.pi * times / 2)], -1)
        result = solve_trajectory(robot, start + swing[:, None], times)
        assert result.reachable.all(), result.report()
        assert result.orientation_error.max() < robot.ik.angle_tolerance
        # the grip z axis points down, its x axis along +y
        poses = result.link_poses[:, robot.link_names.index("left_grip")]
        rot = quat_to_matrix(poses[:, 3:])
        np.testing.assert_allclose(rot[:, :, 2], np.tile([0, 0, -1.0], (121, 1)), atol=2e-2)
        np.testing.assert_allclose(rot[:, :, 0], np.tile([0, 1.0, 0], (121, 1)), atol=2e-2)


def test_far_targets_are_reported_not_returned_as_reached() -> None:
    with Robot(wam_torso()) as robot:
        times = np.linspace(0.0, 1.0, 11)
        targets = np.tile([[0.5, 0.3, 1.2], [0.5, -0.3, 1.2]], (11, 1, 1))
        targets[5:, 0] = [5.0, 0.3, 1.2]  # the left hand's target leaves the workspace
        result = solve_trajectory(robot, targets, times, orientation=None)
        assert result.reachable[:5].all()
        assert not result.reachable[5:, 0].any() and result.reachable[:, 1].all()
        assert np.all(result.error[5:, 0] > 3.0)
        assert "left: 6/11 frames unreachable" in result.report()


def test_velocity_limits_slow_a_jump_and_say_so() -> None:
    with Robot(wam_torso()) as robot:
        times = np.linspace(0.0, 1.0, 121)
        targets = np.tile([[0.5, 0.3, 1.1], [0.5, -0.3, 1.1]], (121, 1, 1))
        targets[30:, 0] = [0.3, 0.6, 1.5]  # an instantaneous 0.55 m jump of the left target
        result = solve_trajectory(robot, targets, times, orientation=None)
        assert result.slowed[30, 0] and not result.slowed[:, 1].any()
        assert result.speed_ratio[30, 0] > 1.0
        assert np.array_equal(result.limiting_joint >= 0, result.slowed)
        assert np.all(result.limiting_joint[result.slowed[:, 0], 0] < 7)  # a left-arm joint
        assert "mostly left_j" in result.report()
        steps = np.abs(np.diff(result.q, axis=0))
        assert np.all(steps <= robot.velocity_limits * np.diff(times)[:, None] * (1 + 1e-9))
        assert not result.reachable[30, 0] and result.reachable[-1, 0]  # it lags, then catches up


def test_collisions_between_arms_and_with_the_torso_are_found() -> None:
    with Robot(wam_torso()) as robot:
        assert robot.collisions(robot.neutral) == []
        q = np.zeros(14)
        q[0], q[7] = -np.pi / 2, np.pi / 2  # each arm's bending plane turned towards the other arm
        q[1], q[8] = 0.6, 0.6  # both lean inward: the elbows meet between the bases
        hits = robot.collisions(q)
        names = {(c.link_a, c.link_b) for c in hits}
        assert any(a.startswith("left") and b.startswith("right") for a, b in names), names
        assert all(c.distance <= 0.0 for c in hits)
        q = np.zeros(14)
        q[0], q[1], q[3] = -np.pi / 2, 1.6, 1.5  # left upper arm level over the pedestal, forearm down into it
        assert any("torso" in (c.link_a, c.link_b) for c in robot.collisions(q))
    with Robot(baxter()) as robot:
        assert robot.collisions(robot.neutral) == []


def test_collision_bodies_follow_the_links_as_pybullet_places_the_shapes(robot: Robot) -> None:
    rng = np.random.default_rng(11)
    qs = np.array([robot.random_configuration(rng) for _ in range(4)])
    poses = robot.link_poses(qs)
    bodies = robot.collision_bodies(poses)
    assert all(isinstance(b, CollisionBody) and b.poses.shape == (4, 7) for b in bodies)
    assert len(bodies) == sum(len(link.shapes) for link in robot.model.links)
    by_link: dict[str, list[CollisionBody]] = {}
    for b in bodies:
        by_link.setdefault(b.name.split("#")[0], []).append(b)
    for t, q in enumerate(qs):
        robot.link_poses(q)
        for i, name in enumerate(robot.link_names):
            rows = pb.getCollisionShapeData(robot.body, i - 1, physicsClientId=robot.client)
            assert len(rows) == len(by_link.get(name, []))
            if i == 0:
                pos, orn = pb.getBasePositionAndOrientation(robot.body, physicsClientId=robot.client)
            else:
                state = pb.getLinkState(robot.body, i - 1, computeForwardKinematics=1, physicsClientId=robot.client)
                pos, orn = state[0], state[1]  # the centre-of-mass frame, to which shape data refer
            for row, body in zip(rows, by_link.get(name, []), strict=True):
                world_pos, world_orn = pb.multiplyTransforms(pos, orn, row[5], row[6])
                np.testing.assert_allclose(body.poses[t, :3], world_pos, atol=1e-6)
                assert abs(abs(np.dot(body.poses[t, 3:], world_orn)) - 1.0) < 1e-6
    assert all(b.poses.shape == (1, 7) for b in robot.collision_bodies(poses[0]))
    shapes = robot.collision_shapes()
    assert [s.name for s in shapes] == [b.name for b in bodies]
    for shape, body in zip(shapes, bodies, strict=True):
        link = poses[:, robot.link_names.index(shape.link)]
        for t in range(len(qs)):
            world = pb.multiplyTransforms(link[t, :3], link[t, 3:], shape.local_pose[:3], shape.local_pose[3:])
            np.testing.assert_allclose(body.poses[t, :3], world[0], atol=1e-6)


def test_trajectory_input_errors_name_the_argument(robot: Robot) -> None:
    good = np.tile(robot.forward(robot.neutral), (5, 1, 1))
    times = np.linspace(0.0, 0.1, 5)
    cases = [
        (ShapeError, "targets", np.zeros((5, 3)), times, {}),
        (ShapeError, "targets", np.zeros((0, 2, 3)), np.zeros(0), {}),
        (NonFiniteError, "targets", np.where(np.arange(5)[:, None, None] == 2, np.nan, good), times, {}),
        (ShapeError, "times", good, times[:4], {}),
        (InvalidArgumentError, "times", good, np.array([0.0, 0.1, 0.1, 0.2, 0.3]), {}),
        (InvalidArgumentError, "times", good, times[::-1], {}),
        (NonFiniteError, "times", good, np.array([0, 0.1, np.inf, 0.3, 0.4]), {}),
        (InvalidArgumentError, "orientation", good, times, {"orientation": "up"}),
        (ShapeError, "orientation", good, times, {"orientation": np.ones(3)}),
        (InvalidArgumentError, "orientation", good, times, {"orientation": np.zeros(4)}),
        (InvalidArgumentError, "method", good, times, {"method": "magic"}),
        (InvalidArgumentError, "collision_margin", good, times, {"collision_margin": -1.0}),
    ]
    for cls, argument, targets, ts, kwargs in cases:
        with pytest.raises(cls) as info:
            solve_trajectory(robot, targets, ts, **kwargs)
        assert info.value.argument == argument, (argument, info.value)
        assert argument in str(info.value)
    with pytest.raises(ShapeError):
        robot.inverse(np.zeros(3))
    with pytest.raises(NonFiniteError):
        robot.inverse(np.full((2, 3), np.nan))
    with pytest.raises(ShapeError):
        robot.collision_bodies(np.zeros((3, 4, 7)))


def test_same_inputs_give_the_same_numbers_bit_for_bit() -> None:
    with Robot(wam_torso()) as a, Robot(wam_torso()) as b:
        times = np.linspace(0.0, 0.5, 31)
        targets = a.forward(a.neutral) + 0.1 * np.sin(4 * times)[:, None, None]
        ra = solve_trajectory(a, targets, times, orientation=None)
        rb = solve_trajectory(b, targets, times, orientation=None)
        assert np.array_equal(ra.q, rb.q) and np.array_equal(ra.link_poses, rb.link_poses)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**32 - 1))
def test_property_ik_of_a_forward_kinematics_target_reaches_it(seed: int) -> None:
    rng = np.random.default_rng(seed)
    with Robot(wam_torso()) as robot:
        q_true = robot.random_configuration(rng)
        target = robot.forward(q_true)
        q, err = robot.inverse(target, None, rng=rng)
        lo, hi = robot.joint_limits.T
        assert np.all(q >= lo) and np.all(q <= hi)
        assert np.all(np.abs(np.linalg.norm(robot.forward(q) - target, axis=1) - err) < 1e-9)
        # never claims more than it reached: the reported error is the real one
        assert err.shape == (2,)


@settings(max_examples=15, deadline=None)
@given(
    shift=st.tuples(*[st.floats(-0.1, 0.1)] * 3),
    frames=st.integers(2, 20),
)
def test_property_trajectory_stays_in_limits_and_under_speed(shift: tuple[float, float, float], frames: int) -> None:
    with Robot(baxter()) as robot:
        times = np.linspace(0.0, 0.02 * frames, frames)
        start = robot.forward(robot.neutral)
        targets = start + np.linspace(0, 1, frames)[:, None, None] * np.array(shift)
        result = solve_trajectory(robot, targets, times, orientation=None, check_collisions=False)
        lo, hi = robot.joint_limits.T
        assert np.all(result.q >= lo) and np.all(result.q <= hi)
        steps = np.abs(np.diff(result.q, axis=0))
        assert np.all(steps <= robot.velocity_limits * np.diff(times)[:, None] * (1 + 1e-9))
        assert np.array_equal(result.reachable, result.error <= robot.ik.tolerance)


def test_closed_form_wam_ik_recovers_every_configuration_exactly() -> None:
    from clothfold.robot.models import WAM_LIMITS
    from clothfold.robot.wam_ik import wam_dh_forward, wam_ik_candidates
    from urdf_numpy import dh_standard

    rng = np.random.default_rng(5)
    limits = np.array(WAM_LIMITS)
    for _ in range(300):
        q = rng.uniform(limits[:, 0], limits[:, 1])
        frame = wam_dh_forward(q[None])[0]
        # independent check of the forward map itself: the plain DH product and the grasp offset
        ref = np.eye(4)
        for theta, (a, alpha, d) in zip(q, [(0, -np.pi / 2, 0), (0, np.pi / 2, 0), (0.045, -np.pi / 2, 0.55),
                                            (-0.045, np.pi / 2, 0), (0, -np.pi / 2, 0.3), (0, np.pi / 2, 0),
                                            (0, 0, 0.06)], strict=True):  # fmt: skip
            ref = ref @ dh_standard(theta, a, alpha, d)
        ref[:3, 3] += 0.12 * ref[:3, 2]
        np.testing.assert_allclose(frame, ref, atol=1e-12)
        cand = wam_ik_candidates(frame[:3, 3], frame[:3, :3], np.array([q[2], q[2] + 0.1]), limits)
        assert len(cand) > 0
        assert np.min(np.abs(cand - q).max(axis=1)) < 1e-8  # the true configuration is among them
        assert np.all((cand >= limits[:, 0]) & (cand <= limits[:, 1]))
        np.testing.assert_allclose(wam_dh_forward(cand), np.broadcast_to(frame, (len(cand), 4, 4)), atol=1e-9)


def test_closed_form_trajectory_tracks_a_smooth_path_and_is_checked_by_pybullet() -> None:
    with Robot(wam_torso()) as robot:
        rng = np.random.default_rng(9)
        times = np.linspace(0.0, 2.0, 241)
        q_path = smooth_joint_path(robot, rng, len(times), 2.0, avoid_wrist_singularity=True)
        poses = np.array([robot.grip_poses(q) for q in q_path])
        result = solve_trajectory(robot, poses[:, :, :3], times, orientation=poses[:, :, 3:], method="analytic")
        assert result.method == "analytic"
        assert np.mean(result.reachable) >= 0.99, result.report()
        lo, hi = robot.joint_limits.T
        assert np.all(result.q >= lo) and np.all(result.q <= hi)
        steps = np.abs(np.diff(result.q, axis=0))
        assert np.all(steps <= robot.velocity_limits * np.diff(times)[:, None] * (1 + 1e-9))
        for t in (0, 120, 240):
            np.testing.assert_allclose(result.achieved[t], robot.forward(result.q[t]), atol=1e-12)
        with pytest.raises(InvalidArgumentError) as info:
            solve_trajectory(robot, poses[:, :, :3], times, orientation=None, method="analytic")
        assert info.value.argument == "orientation"


def test_closed_form_collision_test_agrees_with_the_collision_report() -> None:
    from clothfold.robot.wam_ik import WamAnalyticIk

    with Robot(wam_torso()) as robot:
        ik = WamAnalyticIk(robot)
        rng = np.random.default_rng(13)
        hits = 0
        for _ in range(60):
            q = robot.random_configuration(rng)
            report = robot.collisions(q)
            moving_left = {n for n in robot.moving_links if n.startswith("left")}
            left = any(c.link_a in moving_left or c.link_b in moving_left for c in report)
            assert ik._collides(q, 0) == left
            hits += left
        assert hits > 0  # the random poses include some collisions
        # the cached clearance never calls a colliding configuration free, along small random walks
        q = robot.neutral
        for _ in range(300):
            q = np.clip(q + rng.normal(0.0, 0.03, 14), *robot.joint_limits.T)
            assert ik._clear(q) == (robot.collisions(q) == [])


def test_closed_form_ik_needs_a_wam() -> None:
    with Robot(baxter()) as robot:
        targets = np.tile(robot.forward(robot.neutral), (3, 1, 1))
        with pytest.raises(InvalidArgumentError) as info:
            solve_trajectory(robot, targets, np.arange(3.0), method="analytic")
        assert info.value.argument == "robot"


def test_rotation_helpers_match_scipy() -> None:
    """The hand-written rotation helpers against scipy's :class:`Rotation` (an independent
    implementation). They stay hand-written: scipy's formulas differ in the last bits (up to
    about 1e-15), and the collision bodies and orientation errors they compute are outputs."""
    from scipy.spatial.transform import Rotation

    from clothfold.robot._geometry import (
        matrix_to_quat,
        quat_angle,
        quat_angle_between,
        quat_multiply,
        quat_to_matrix,
        rpy_to_matrix,
    )

    rng = np.random.default_rng(17)
    for _ in range(200):
        a, b = Rotation.random(2, random_state=rng)
        ref = (a.inv() * b).magnitude()
        assert quat_angle_between(a.as_quat(), b.as_quat()) == pytest.approx(ref, abs=1e-9)
        assert float(quat_angle(a.as_quat(), b.as_quat())) == pytest.approx(ref, abs=1e-9)
        np.testing.assert_allclose(quat_to_matrix(a.as_quat()), a.as_matrix(), atol=1e-12)
        product = quat_multiply(a.as_quat(), b.as_quat())
        assert (Rotation.from_quat(product).inv() * (a * b)).magnitude() < 1e-9
        rpy = rng.uniform(-np.pi, np.pi, 3)
        np.testing.assert_allclose(rpy_to_matrix(rpy), Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-12)
        q = matrix_to_quat(a.as_matrix())
        assert (Rotation.from_quat(q).inv() * a).magnitude() < 1e-9 and np.linalg.norm(q) == pytest.approx(1.0)


def test_a_path_that_crosses_the_hands_reports_arm_arm_collisions() -> None:
    with Robot(wam_torso()) as robot:
        times = np.linspace(0.0, 2.0, 121)
        s = np.linspace(0.0, 1.0, 121)[:, None]
        left = np.array([0.5, 0.3, 1.1]) + s * [0.0, -0.4, 0.0]
        right = np.array([0.5, -0.3, 1.1]) + s * [0.0, 0.4, 0.0]
        result = solve_trajectory(robot, np.stack([left, right], 1), times, orientation=None)
        assert result.collisions, result.report()
        first = min(c.frame for c in result.collisions)
        assert first > 0 and not any(c.frame == 0 for c in result.collisions)
        assert all({c.link_a.split("_")[0], c.link_b.split("_")[0]} == {"left", "right"} for c in result.collisions)
        assert all(c.distance <= 0.0 for c in result.collisions)
        assert "collisions: " in result.report()
        # skipping frames by the clearance bound finds exactly what querying every frame finds
        for margin in (0.0, 0.02):
            brute = [(t, c.link_a, c.link_b) for t, q in enumerate(result.q) for c in robot.collisions(q, margin)]
            fast = [(c.frame, c.link_a, c.link_b) for c in robot.collisions_along(result.q, margin)]
            assert fast == brute


def test_zero_margin_queries_do_not_miss_shallow_box_overlaps() -> None:
    """Regression: getClosestPoints with a zero threshold missed a 1.8 mm overlap of the two
    palm boxes that a 2 cm threshold reports; contacts are now queried beyond the margin."""
    with Robot(wam_torso()) as robot:
        times = np.linspace(0.0, 2.0, 121)
        s = np.linspace(0.0, 1.0, 121)[:, None]
        left = np.array([0.5, 0.3, 1.1]) + s * [0.0, -0.4, 0.0]
        right = np.array([0.5, -0.3, 1.1]) + s * [0.0, 0.4, 0.0]
        result = solve_trajectory(robot, np.stack([left, right], 1), times, orientation=None)
        touching = {(c.frame, c.link_a, c.link_b) for c in robot.collisions_along(result.q, 0.0)}
        wider = {(c.frame, c.link_a, c.link_b) for c in robot.collisions_along(result.q, 0.02) if c.distance <= 0.0}
        assert wider and touching == wider
        assert any(a == "left_hand" and b == "right_hand" for _, a, b in touching)


def test_robot_methods_are_the_functions_and_render_draws_the_robot() -> None:
    from clothfold.robot import collisions, ik, shapes
    from clothfold.robot.render import render_pose

    with Robot(baxter()) as robot:
        goal = robot.forward(robot.neutral) + [0.0, 0.05, 0.0]
        a, b = robot.inverse(goal), ik.inverse(robot, goal)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
        q = np.tile(robot.neutral, (3, 1))
        assert robot.collisions_along(q, 0.05) == collisions.collisions_along(robot, q, 0.05)
        mine, theirs = robot.collision_shapes(), shapes.collision_shapes(robot.model)
        assert [s.name for s in mine] == [s.name for s in theirs]
        assert all(np.array_equal(s.local_pose, t.local_pose) for s, t in zip(mine, theirs, strict=True))
        image = render_pose(robot, robot.neutral, width=80, height=60)
        assert image.shape == (60, 80, 3) and image.dtype == np.uint8
        drawn = image.sum(axis=2) < 3 * 250
        assert 0.01 < drawn.mean() < 0.9  # the robot is in view, not the whole frame
        with pytest.raises(InvalidArgumentError):
            render_pose(robot, robot.neutral, width=0)
        with pytest.raises(ShapeError):
            render_pose(robot, np.zeros(3))


def test_the_callers_arrays_are_neither_kept_nor_frozen() -> None:
    with Robot(wam_torso()) as robot:
        times = np.linspace(0.0, 0.1, 5)
        targets = np.tile(robot.forward(robot.neutral), (5, 1, 1))
        result = solve_trajectory(robot, targets, times, orientation=None)
        times[0] = -1.0  # still writable
        targets[0] = 0.0
        assert result.times[0] == 0.0 and result.targets[0, 0, 2] > 0.5
        assert not result.q.flags.writeable and not result.times.flags.writeable
