"""The two robots as generated URDF: the towel paper's dual-WAM torso and the shirt paper's Baxter.

Every number below comes from the makers' public documents as gathered in
``shared/ROBOTS.md``; the source of each table is written beside it. Collision geometry is
primitives only (capsules, boxes, spheres), described once here and used both in the URDF and
for the cloth simulator.

Example:
    >>> from clothfold.robot.models import baxter, wam_torso
    >>> wam = wam_torso()
    >>> wam.arm_joints["left"][0], wam.grip_links["right"]
    ('left_j1', 'right_grip')
    >>> baxter().arm_joints["right"][-1]
    'right_w2'
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from clothfold.exceptions import InvalidArgumentError
from clothfold.robot.description import SIDES, Joint, Link, RobotModel, Shape

__all__ = [
    "BAXTER_ARM",
    "BAXTER_NEUTRAL",
    "WAM_ACCELERATION",
    "WAM_DH",
    "WAM_GRASP_OFFSET",
    "WAM_LIMITS",
    "WAM_NEUTRAL",
    "WAM_SHOULDER_HEIGHT",
    "WAM_VELOCITY",
    "WamMount",
    "baxter",
    "wam_torso",
]

PI = math.pi

# --- Barrett WAM, 7-DoF ---------------------------------------------------------------------
# Source: Barrett WAM Arm User's Manual, 7-DoF DH table and joint limits (libbarrett
# config/wam7w.conf agrees to within 1 mm). Standard (Spong) DH, T_i = Rz(q_i) Tz(d_i) Tx(a_i)
# Rx(alpha_i), all theta offsets 0. Rows are (a, alpha, d) in metres and radians.
WAM_DH: tuple[tuple[float, float, float], ...] = (
    (0.0, -PI / 2, 0.0),
    (0.0, PI / 2, 0.0),
    (0.045, -PI / 2, 0.55),
    (-0.045, PI / 2, 0.0),
    (0.0, -PI / 2, 0.3),
    (0.0, PI / 2, 0.0),
    (0.0, 0.0, 0.06),
)
#: Joint limits (rad), WAM User's Manual (D1001 version AH.00, Table 6 "Joint Limits", the same
#: figures as ROBOTS.md).
WAM_LIMITS: tuple[tuple[float, float], ...] = (
    (-2.6, 2.6),
    (-2.0, 2.0),
    (-2.8, 2.8),
    (-0.9, 3.1),
    (-4.76, 1.24),
    (-1.6, 1.6),
    (-3.0, 3.0),
)
#: DH frame 0 (the shoulder) above the base plate, m (WAM User's Manual).
WAM_SHOULDER_HEIGHT = 0.346
#: The BarrettHand pinch point beyond the tool plate (DH frame 7), m (ROBOTS.md, approximate).
WAM_GRASP_OFFSET = 0.12
#: Joint speed limits, rad/s. Not in the sources gathered in ROBOTS.md: a conservative
#: assumption (slower proximal joints), to be replaced by the manual's figures when known.
WAM_VELOCITY: tuple[float, ...] = (2.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0)
#: Joint acceleration limits, rad/s². Not in the sources gathered in ROBOTS.md either: a
#: conservative assumption (10 for the four proximal joints, 20 for the wrist), used by
#: :mod:`clothfold.robot.acceleration`.
WAM_ACCELERATION: tuple[float, ...] = (10.0, 10.0, 10.0, 10.0, 20.0, 20.0, 20.0)
#: A neutral pose: hand in front of the shoulder, elbow bent, pointing down and forward.
WAM_NEUTRAL: tuple[float, ...] = (0.0, 0.6, 0.0, 1.9, 0.0, 0.6, 0.0)

# Rough collision sizes from the public barrett_model meshes (ROBOTS.md): base and shoulder
# r 0.14, upper arm r 0.055 along the 0.55 m link, forearm r 0.056, wrist r 0.05, palm box
# 0.09 x 0.11 x 0.09 m. Shapes are in the URDF link frames built below (link i = DH frame i-1
# turned by q_i; see _wam_arm).
_WAM_SHAPES: dict[str, tuple[Shape, ...]] = {
    "base": (Shape("box", (0.14, 0.14, 0.1), (0.0, 0.0, 0.1)),),
    "link1": (Shape("sphere", (0.14,)),),  # centred at the shoulder, where J1-J3 meet
    "link3": (Shape("capsule", (0.055, 0.55), (0.0, 0.0, 0.275)),),  # upper arm
    "link5": (Shape("capsule", (0.056, 0.3), (0.0, 0.0, 0.15)),),  # forearm, elbow to wrist
    "link7": (Shape("capsule", (0.05, 0.06), (0.0, 0.0, 0.03)),),  # wrist to tool plate
    "hand": (Shape("box", (0.045, 0.055, 0.045), (0.0, 0.0, 0.045)),),  # palm beyond the plate
}


@dataclass(frozen=True)
class WamMount:
    """Where the two WAM base plates sit on the static torso (not published: a parameter).

    The default puts the two bases side by side, upright, ``separation`` apart along y, on a
    pedestal box of height ``height``, both facing +x (the table): each arm's DH frame 0 has
    its x axis along +x, so bending J2 forward reaches towards the table.

    Attributes:
        separation: distance between the two base plates along y, m.
        height: base plates above the root (floor) frame, m.
        yaw: each base turned about z, rad (left by +yaw, right by -yaw: toe-in when > 0).
        pedestal_half: half extents of the pedestal box under the bases, m.
    """

    separation: float = 0.6
    height: float = 0.8
    yaw: float = 0.0
    pedestal_half: tuple[float, float, float] = (0.15, 0.45, 0.4)

    def base_pose(self, side: str) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """``(xyz, rpy)`` of ``side``'s base plate in the root frame."""
        sign = 1.0 if side == "left" else -1.0
        return (0.0, sign * self.separation / 2, self.height), (0.0, 0.0, sign * self.yaw)


_ARM_RGBA = {"left": (0.25, 0.45, 0.8, 1.0), "right": (0.8, 0.35, 0.25, 1.0)}
_TORSO_RGBA = (0.55, 0.55, 0.55, 1.0)


def _wam_arm(side: str, parent: str, xyz: tuple[float, float, float], rpy: tuple[float, float, float]):
    """Links and joints of one WAM from its DH table.

    A URDF joint is a fixed origin followed by a rotation, while a DH row is a rotation followed
    by a fixed transform; so the fixed part ``Tz(d) Tx(a) Rx(alpha)`` of row i becomes the origin
    of joint i+1 (of the tool-plate joint for row 7), and URDF link i is DH frame i-1 turned by
    q_i about its z axis.
    """
    rgba = _ARM_RGBA[side]
    links = [Link(f"{side}_base", _WAM_SHAPES["base"], rgba)]
    joints = [Joint(f"{side}_base_mount", parent, f"{side}_base", "fixed", xyz, rpy)]
    origin: tuple[tuple[float, float, float], tuple[float, float, float]] = (
        (0.0, 0.0, WAM_SHOULDER_HEIGHT),
        (0.0, 0.0, 0.0),
    )
    previous = f"{side}_base"
    for i, ((a, alpha, d), (lo, hi), vmax) in enumerate(zip(WAM_DH, WAM_LIMITS, WAM_VELOCITY, strict=True), 1):
        name = f"{side}_link{i}"
        links.append(Link(name, _WAM_SHAPES.get(f"link{i}", ()), rgba))
        joints.append(Joint(f"{side}_j{i}", previous, name, "revolute", *origin, (0.0, 0.0, 1.0), lo, hi, vmax))
        origin = ((a, 0.0, d), (alpha, 0.0, 0.0))
        previous = name
    links.append(Link(f"{side}_hand", _WAM_SHAPES["hand"], (0.3, 0.3, 0.3, 1.0)))
    joints.append(Joint(f"{side}_tool_plate", previous, f"{side}_hand", "fixed", *origin))
    links.append(Link(f"{side}_grip"))
    joints.append(Joint(f"{side}_pinch", f"{side}_hand", f"{side}_grip", "fixed", (0.0, 0.0, WAM_GRASP_OFFSET)))
    return links, joints


def wam_torso(mount: WamMount | None = None) -> RobotModel:
    """Two 7-DoF Barrett WAMs on a static torso (the towel paper's robot).

    Links per arm: ``{side}_base`` (the base plate), ``{side}_link1`` ... ``{side}_link7``,
    ``{side}_hand`` (the tool plate, DH frame 7) and ``{side}_grip`` (the pinch point,
    :data:`WAM_GRASP_OFFSET` beyond the tool plate along its z axis). Joints ``{side}_j1`` ...
    ``{side}_j7``. The root ``world`` is the floor point under the torso; ``torso`` carries the
    pedestal box.
    """
    mount = WamMount() if mount is None else mount
    if not (mount.separation > 0 and mount.height > 0 and all(h > 0 for h in mount.pedestal_half)):
        raise InvalidArgumentError("mount: separation, height and pedestal_half must be positive", "mount")
    hx, hy, hz = mount.pedestal_half
    torso = Link("torso", (Shape("box", (hx, hy, hz), (0.0, 0.0, mount.height - hz)),), _TORSO_RGBA)
    links = [Link("world"), torso]
    joints = [Joint("world_torso", "world", "torso")]
    groups = {"world": "torso", "torso": "torso"}
    arm_joints: dict[str, list[str]] = {}
    for side in SIDES:
        arm_links, arm_jnts = _wam_arm(side, "torso", *mount.base_pose(side))
        links += arm_links
        joints += arm_jnts
        groups.update({link.name: side for link in arm_links})
        arm_joints[side] = [f"{side}_j{i}" for i in range(1, 8)]
    return RobotModel(
        name="wam_torso",
        links=tuple(links),
        joints=tuple(joints),
        arm_joints=arm_joints,
        grip_links={side: f"{side}_grip" for side in SIDES},
        groups=groups,
        neutral=WAM_NEUTRAL + WAM_NEUTRAL,
        torso_exempt={side: (f"{side}_base",) for side in SIDES},
        dh=WAM_DH,
    )


# --- Rethink Robotics Baxter -----------------------------------------------------------------
# Source: the official baxter_description URDF (RethinkRobotics/baxter_common,
# baxter_description/urdf/baxter_base/baxter_base.urdf.xacro), as tabled in ROBOTS.md.
# All joint axes are z. Rows: joint suffix, child link suffix, xyz (m), rpy (rad),
# lower, upper (rad), max velocity (rad/s).
BAXTER_ARM: tuple[tuple[str, str, tuple[float, float, float], tuple[float, float, float], float, float, float], ...] = (
    ("s0", "upper_shoulder", (0.055695, 0.0, 0.011038), (0.0, 0.0, 0.0), -1.70168, 1.70168, 1.5),
    ("s1", "lower_shoulder", (0.069, 0.0, 0.27035), (-PI / 2, 0.0, 0.0), -2.147, 1.047, 1.5),
    ("e0", "upper_elbow", (0.102, 0.0, 0.0), (PI / 2, 0.0, PI / 2), -3.05418, 3.05418, 1.5),
    ("e1", "lower_elbow", (0.069, 0.0, 0.26242), (-PI / 2, -PI / 2, 0.0), -0.05, 2.618, 1.5),
    ("w0", "upper_forearm", (0.10359, 0.0, 0.0), (PI / 2, 0.0, PI / 2), -3.059, 3.059, 4.0),
    ("w1", "lower_forearm", (0.01, 0.0, 0.2707), (-PI / 2, -PI / 2, 0.0), -PI / 2, 2.094, 4.0),
    ("w2", "wrist", (0.115975, 0.0, 0.0), (PI / 2, 0.0, PI / 2), -3.059, 3.059, 4.0),
)
#: Arm mounts on the torso frame (same source): xyz, rpy.
BAXTER_MOUNTS = {
    "left": ((0.024645, 0.219645, 0.118588), (0.0, 0.0, 0.7854)),
    "right": ((0.024645, -0.219645, 0.118588), (0.0, 0.0, -0.7854)),
}
#: Hand beyond the wrist, gripper frame beyond the hand, m (same source).
BAXTER_HAND = 0.11355
BAXTER_GRIPPER = 0.025
#: The usual untucked neutral pose (s0, s1, e0, e1, w0, w1, w2) of Baxter's SDK.
BAXTER_NEUTRAL: tuple[float, ...] = (0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0)
#: Torso frame above the floor, m (ROBOTS.md: about 0.92).
BAXTER_TORSO_HEIGHT = 0.92

# Official collision primitives (same URDF): cylinders of r 0.06 become capsules on the same
# axis segment; the long upper-elbow and upper-forearm cylinders, carried there by fixed
# "_visual" links on the same joint axis, are moved into the upper_elbow / upper_forearm frames
# (their offsets 0.107 - 0.102 and 0.088 - 0.10359 lie along that axis).
_BAXTER_SHAPES: dict[str, tuple[Shape, ...]] = {
    "upper_shoulder": (Shape("capsule", (0.06, 0.2722), (0.0, 0.0, 0.1361)),),
    "lower_shoulder": (Shape("capsule", (0.06, 0.12)),),
    "upper_elbow": (
        Shape("capsule", (0.06, 0.107), (0.0, 0.0, -0.0535)),
        Shape("capsule", (0.06, 0.273), (0.0, 0.0, 0.1365 + 0.107 - 0.102)),
    ),
    "lower_elbow": (Shape("capsule", (0.06, 0.10)),),
    "upper_forearm": (
        Shape("capsule", (0.06, 0.088), (0.0, 0.0, -0.044)),
        Shape("capsule", (0.06, 0.272), (0.0, 0.0, 0.136 + 0.088 - 0.10359)),
    ),
    "lower_forearm": (Shape("capsule", (0.06, 0.10)),),
    "wrist": (Shape("capsule", (0.06, 0.165)),),
    "hand": (Shape("capsule", (0.04, 0.0464), (0.0, 0.0, -0.0232)),),
}
# Chest, from the official torso collision mesh (ROBOTS.md): a box x -0.218..0.123, y +-0.226,
# z 0..0.55 in the torso frame and a shoulder ledge to y +-0.336 at z 0.06..0.19.
_BAXTER_CHEST = (
    Shape("box", (0.1705, 0.226, 0.275), (-0.0475, 0.0, 0.275)),
    Shape("box", (0.1705, 0.336, 0.065), (-0.0475, 0.0, 0.125)),
)
# Head: the official collision spheres r 0.22 at (0.04, +-0.04, 0.75) in the torso frame; the
# head (pan) joint sits at (0.06, 0, 0.686) and is held at 0 here.
_BAXTER_HEAD_JOINT = (0.06, 0.0, 0.686)
_BAXTER_HEAD = tuple(
    Shape("sphere", (0.22,), (0.04 - _BAXTER_HEAD_JOINT[0], y, 0.75 - _BAXTER_HEAD_JOINT[2])) for y in (0.04, -0.04)
)


def _mirror(q: tuple[float, ...]) -> tuple[float, ...]:
    """The right arm's pose mirroring the left arm's ``q`` about the xz plane (s0, e0, w0, w2 flip)."""
    return tuple(-x if i in (0, 2, 4, 6) else x for i, x in enumerate(q))


def baxter(torso_height: float = BAXTER_TORSO_HEIGHT) -> RobotModel:
    """Rethink Robotics Baxter: both arms, the torso with its chest box, and the head.

    Joint and link names are the official ones (``left_s0`` ... ``right_w2``,
    ``left_upper_shoulder`` ... ``left_wrist``, ``left_hand``, ``left_gripper``); the root
    ``world`` is the floor point ``torso_height`` below the torso frame. The head pan joint is
    fixed at 0 (the head only matters here as an obstacle).
    """
    if not (math.isfinite(torso_height) and torso_height >= 0):
        raise InvalidArgumentError(f"torso_height: must be >= 0, got {torso_height}", "torso_height")
    links = [
        Link("world"),
        Link("torso", _BAXTER_CHEST, _TORSO_RGBA),
        Link("head", _BAXTER_HEAD, (0.5, 0.15, 0.15, 1.0)),
    ]
    joints = [
        Joint("world_torso", "world", "torso", "fixed", (0.0, 0.0, torso_height)),
        Joint("head_pan", "torso", "head", "fixed", _BAXTER_HEAD_JOINT),
    ]
    groups = {"world": "torso", "torso": "torso", "head": "torso"}
    arm_joints: dict[str, list[str]] = {}
    for side in SIDES:
        rgba = _ARM_RGBA[side]
        mount = f"{side}_arm_mount"
        arm = [Link(mount)]
        joints.append(Joint(f"{side}_torso_arm_mount", "torso", mount, "fixed", *BAXTER_MOUNTS[side]))
        previous = mount
        for suffix, link, xyz, rpy, lo, hi, vmax in BAXTER_ARM:
            name = f"{side}_{link}"
            arm.append(Link(name, _BAXTER_SHAPES.get(link, ()), rgba))
            joints.append(
                Joint(f"{side}_{suffix}", previous, name, "revolute", xyz, rpy, (0.0, 0.0, 1.0), lo, hi, vmax)
            )
            previous = name
        arm.append(Link(f"{side}_hand", _BAXTER_SHAPES["hand"], (0.3, 0.3, 0.3, 1.0)))
        joints.append(Joint(f"{side}_hand", previous, f"{side}_hand", "fixed", (0.0, 0.0, BAXTER_HAND)))
        arm.append(Link(f"{side}_gripper"))
        joints.append(Joint(f"{side}_endpoint", f"{side}_hand", f"{side}_gripper", "fixed", (0.0, 0.0, BAXTER_GRIPPER)))
        links += arm
        groups.update({link.name: side for link in arm})
        arm_joints[side] = [f"{side}_{row[0]}" for row in BAXTER_ARM]
    return RobotModel(
        name="baxter",
        links=tuple(links),
        joints=tuple(joints),
        arm_joints=arm_joints,
        grip_links={side: f"{side}_gripper" for side in SIDES},
        groups=groups,
        neutral=BAXTER_NEUTRAL + _mirror(BAXTER_NEUTRAL),
        torso_exempt={
            side: (f"{side}_arm_mount", f"{side}_upper_shoulder", f"{side}_lower_shoulder") for side in SIDES
        },
    )
