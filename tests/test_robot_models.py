"""Robot models: the generated URDFs against the published tables, PyBullet against plain numpy.

PyBullet's pip build computes and returns link states in single precision (a joint set to 0.3
rad reads back positions rounded to float32, ~1e-7 m at 2 m), so PyBullet-versus-numpy
agreement is checked at 5e-7 m; the generated URDF text itself is checked against the DH table
in double precision at 1e-12 m.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from clothfold.exceptions import ClothfoldError, InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.robot import Robot, WamMount, baxter, wam_torso
from clothfold.robot._geometry import quat_to_matrix
from clothfold.robot.models import WAM_DH, WAM_GRASP_OFFSET, WAM_SHOULDER_HEIGHT
from urdf_numpy import UrdfChain, dh_standard, homogeneous, rot_z

FLOAT32_TOL = 5e-7

# The published 7-DoF WAM table, restated from the manual for an independent check of WAM_DH.
MANUAL_DH = [
    (0, -np.pi / 2, 0),
    (0, np.pi / 2, 0),
    (0.045, -np.pi / 2, 0.55),
    (-0.045, np.pi / 2, 0),
    (0, -np.pi / 2, 0.3),
    (0, np.pi / 2, 0),
    (0, 0, 0.06),
]


def wam_dh_grip(q7: np.ndarray, base: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Grip frame and DH frames 0..7 of one WAM by the standard DH product."""
    m = base @ homogeneous(np.eye(3), np.array([0, 0, WAM_SHOULDER_HEIGHT]))
    frames = [m]
    for theta, (a, alpha, d) in zip(q7, MANUAL_DH, strict=True):
        m = m @ dh_standard(theta, a, alpha, d)
        frames.append(m)
    return m @ homogeneous(np.eye(3), np.array([0, 0, WAM_GRASP_OFFSET])), frames


def wam_bases(mount: WamMount) -> list[np.ndarray]:
    return [
        homogeneous(rot_z(s * mount.yaw), np.array([0, s * mount.separation / 2, mount.height])) for s in (1.0, -1.0)
    ]


def test_wam_table_is_the_manuals() -> None:
    np.testing.assert_allclose(np.array(WAM_DH), np.array(MANUAL_DH), atol=0)
    _, frames = wam_dh_grip(np.zeros(7), np.eye(4))
    assert frames[-1][2, 3] == pytest.approx(1.256, abs=1e-12)  # the manual: tool plate 1.256 m up at q = 0
    np.testing.assert_allclose(frames[-1][:3, 2], [0, 0, 1], atol=1e-12)


@pytest.mark.parametrize("mount", [WamMount(), WamMount(separation=0.8, height=0.5, yaw=0.3)])
def test_wam_urdf_text_matches_the_dh_table_in_double_precision(mount: WamMount, rng: np.random.Generator) -> None:
    model = wam_torso(mount)
    chain = UrdfChain(model.urdf)
    limits = np.array(
        [[model.joint(n).lower, model.joint(n).upper] for s in ("left", "right") for n in model.arm_joints[s]]
    )
    worst = 0.0
    for _ in range(300):
        q = rng.uniform(limits[:, 0], limits[:, 1])
        names = model.arm_joints["left"] + model.arm_joints["right"]
        frames = chain.frames(dict(zip(names, q, strict=True)))
        for k, (side, base) in enumerate(zip(("left", "right"), wam_bases(mount), strict=True)):
            grip, dh = wam_dh_grip(q[7 * k : 7 * k + 7], base)
            worst = max(worst, np.abs(frames[f"{side}_grip"] - grip).max())
            worst = max(worst, np.abs(frames[f"{side}_hand"] - dh[7]).max())
            # URDF link i (i >= 2) shares its origin with DH frame i-1.
            for i in range(2, 8):
                worst = max(worst, np.abs(frames[f"{side}_link{i}"][:3, 3] - dh[i - 1][:3, 3]).max())
    assert worst < 1e-12


def _pybullet_vs_chain(robot: Robot, chain: UrdfChain, q: np.ndarray) -> tuple[float, float]:
    names = robot.model.arm_joints["left"] + robot.model.arm_joints["right"]
    frames = chain.frames(dict(zip(names, q, strict=True)))
    poses = robot.link_poses(q)
    pos = max(np.abs(poses[i, :3] - frames[name][:3, 3]).max() for i, name in enumerate(robot.link_names))
    rot = max(
        np.abs(quat_to_matrix(poses[i, 3:]) - frames[name][:3, :3]).max() for i, name in enumerate(robot.link_names)
    )
    return pos, rot


def test_pybullet_fk_of_the_wam_matches_the_dh_product(rng: np.random.Generator) -> None:
    mount = WamMount()
    with Robot(wam_torso(mount)) as robot:
        worst = 0.0
        for _ in range(300):
            q = robot.random_configuration(rng)
            grips = robot.forward(q)
            for k, base in enumerate(wam_bases(mount)):
                grip, _ = wam_dh_grip(q[7 * k : 7 * k + 7], base)
                worst = max(worst, np.abs(grips[k] - grip[:3, 3]).max())
        assert worst < FLOAT32_TOL
        chain = UrdfChain(robot.model.urdf)
        for _ in range(50):
            pos, rot = _pybullet_vs_chain(robot, chain, robot.random_configuration(rng))
            assert pos < FLOAT32_TOL and rot < 5e-6


def test_pybullet_fk_of_baxter_matches_the_urdf_joint_chain(rng: np.random.Generator) -> None:
    with Robot(baxter()) as robot:
        chain = UrdfChain(robot.model.urdf)
        for _ in range(300):
            pos, rot = _pybullet_vs_chain(robot, chain, robot.random_configuration(rng))
            assert pos < FLOAT32_TOL and rot < 5e-6


def test_baxter_zero_pose_matches_the_published_hand_position() -> None:
    model = baxter()
    frames = UrdfChain(model.urdf).frames({n: 0.0 for s in ("left", "right") for n in model.arm_joints[s]})
    torso = frames["torso"]
    left = np.linalg.solve(torso, frames["left_hand"])[:3, 3]
    right = np.linalg.solve(torso, frames["right_hand"])[:3, 3]
    np.testing.assert_allclose(left, [0.798, 0.993, 0.321], atol=1e-3)
    np.testing.assert_allclose(right, [0.798, -0.993, 0.321], atol=1e-3)
    assert torso[2, 3] == pytest.approx(0.92)


def test_baxter_keeps_the_official_names_limits_and_speeds() -> None:
    model = baxter()
    for side in ("left", "right"):
        assert model.arm_joints[side] == [f"{side}_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]
    with Robot(model) as robot:
        lim = robot.joint_limits
        assert lim.shape == (14, 2)
        np.testing.assert_allclose(lim[:7], lim[7:])
        np.testing.assert_allclose(lim[1], [-2.147, 1.047])
        np.testing.assert_allclose(lim[5], [-np.pi / 2, 2.094])
        np.testing.assert_allclose(robot.velocity_limits[:7], [1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0])


def test_urdf_collision_shapes_are_the_python_description() -> None:
    kinds = {pb.GEOM_CAPSULE: "capsule", pb.GEOM_BOX: "box", pb.GEOM_SPHERE: "sphere"}
    for model in (wam_torso(), baxter()):
        with Robot(model) as robot:
            for i, name in enumerate(robot.link_names):
                shapes = model.link(name).shapes
                data = pb.getCollisionShapeData(robot.body, i - 1, physicsClientId=robot.client)
                assert len(data) == len(shapes), name
                for row, shape in zip(data, shapes, strict=True):
                    assert kinds[row[2]] == shape.kind
                    dims = np.array(row[3])
                    if shape.kind == "capsule":  # PyBullet reports (length, radius)
                        np.testing.assert_allclose(dims[:2], [shape.size[1], shape.size[0]], atol=1e-6)
                    elif shape.kind == "box":
                        np.testing.assert_allclose(dims, 2 * np.array(shape.size), atol=1e-6)
                    else:
                        assert dims[0] == pytest.approx(shape.size[0], abs=1e-6)
                    np.testing.assert_allclose(row[5], shape.xyz, atol=1e-6)


def test_model_interface(tmp_path) -> None:
    model = wam_torso()
    assert model.arm_joints["right"] == [f"right_j{i}" for i in range(1, 8)]
    assert model.grip_links == {"left": "left_grip", "right": "right_grip"}
    path = model.write(tmp_path / "wam.urdf")
    assert path.read_text() == model.urdf
    with pytest.raises(InvalidArgumentError) as info:
        wam_torso(WamMount(separation=-1.0))
    assert info.value.argument == "mount"
    with pytest.raises(InvalidArgumentError):
        baxter(torso_height=float("nan"))


def test_several_clients_coexist_and_close_cleanly() -> None:
    robots = [Robot(wam_torso()), Robot(baxter()), Robot(wam_torso())]
    assert len({r.client for r in robots}) == 3
    q = robots[0].neutral
    first = robots[0].forward(q)
    robots[1].close()
    np.testing.assert_array_equal(robots[2].forward(q), first)
    robots[1].close()  # idempotent
    with pytest.raises(ClothfoldError):
        robots[1].forward(q)
    for r in robots:
        r.close()


def test_bad_configurations_are_rejected() -> None:
    with Robot(wam_torso()) as robot:
        with pytest.raises(ShapeError) as info:
            robot.forward(np.zeros(13))
        assert info.value.argument == "q"
        with pytest.raises(NonFiniteError):
            robot.forward(np.full(14, np.nan))
        with pytest.raises(ShapeError):
            robot.link_poses(np.zeros((3, 12)))
        with pytest.raises(InvalidArgumentError):
            Robot("wam")  # type: ignore[arg-type]


def test_a_model_with_other_moving_joints_is_refused() -> None:
    import dataclasses

    from clothfold.robot import Joint

    model = baxter()
    joints = tuple(
        Joint(j.name, j.parent, j.child, "revolute", j.xyz, j.rpy, (0, 0, 1), -1.0, 1.0, 1.0)
        if j.name == "head_pan"
        else j
        for j in model.joints
    )
    with pytest.raises(InvalidArgumentError) as info:
        Robot(dataclasses.replace(model, joints=joints))
    assert info.value.argument == "model"
    with pytest.raises(InvalidArgumentError):
        dataclasses.replace(model, neutral=(0.0,) * 13)
