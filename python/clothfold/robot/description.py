"""A robot as plain data: links with primitive collision shapes, joints, and its URDF text.

One description serves three consumers, so they can never disagree: the URDF that PyBullet
loads (:attr:`RobotModel.urdf`), the numpy reference kinematics in the tests, and the collision
bodies handed to the cloth simulator (:meth:`clothfold.robot.Robot.collision_bodies`).

Every link frame is its URDF link frame; every link's inertial frame coincides with it, so the
centre-of-mass frame PyBullet reports for a link is the link frame too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal
from xml.sax.saxutils import quoteattr

from clothfold.exceptions import InvalidArgumentError

__all__ = ["Joint", "Link", "RobotModel", "Shape"]

ShapeKind = Literal["capsule", "box", "sphere"]
Side = Literal["left", "right"]
SIDES: tuple[Side, Side] = ("left", "right")


@dataclass(frozen=True)
class Shape:
    """A primitive collision shape fixed in a link frame.

    ``size`` follows :mod:`clothfold.bodies`: capsule ``(radius, length)`` with ``length`` the
    distance between the sphere centres, along the shape's local z axis; box ``(hx, hy, hz)`` half
    extents; sphere ``(radius,)``. ``xyz``/``rpy`` place the shape frame in the link frame (URDF
    ``<origin>`` convention: fixed-axis roll, pitch, yaw).
    """

    kind: ShapeKind
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def geometry_xml(self) -> str:
        """The URDF ``<geometry>`` element of this shape."""
        if self.kind == "capsule":
            r, length = self.size
            return f'<geometry><capsule radius="{r!r}" length="{length!r}"/></geometry>'
        if self.kind == "box":
            hx, hy, hz = self.size
            return f'<geometry><box size="{2 * hx!r} {2 * hy!r} {2 * hz!r}"/></geometry>'
        return f'<geometry><sphere radius="{self.size[0]!r}"/></geometry>'


@dataclass(frozen=True)
class Link:
    """A rigid link: its name, collision shapes (also drawn as its visual) and display colour."""

    name: str
    shapes: tuple[Shape, ...] = ()
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)


@dataclass(frozen=True)
class Joint:
    """A URDF joint: ``revolute`` about ``axis`` (in the child frame) or ``fixed``.

    ``xyz``/``rpy`` is the child frame at zero joint angle, in the parent link frame.
    ``velocity`` is the maximum joint speed in rad/s (0 for a fixed joint).
    """

    name: str
    parent: str
    child: str
    kind: Literal["revolute", "fixed"] = "fixed"
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    velocity: float = 0.0


def _vec(v: tuple[float, ...]) -> str:
    return " ".join(repr(float(x)) for x in v)


@dataclass(frozen=True)
class RobotModel:
    """A generated dual-arm robot.

    Attributes:
        name: the robot's name in the URDF.
        links: every link; the first is the root (fixed to the world).
        joints: every joint, parents before children.
        arm_joints: ``{"left": [7 names], "right": [7 names]}``, base to wrist.
        grip_links: ``{"left": name, "right": name}``, the pinch (grasp) frames.
        groups: link name -> ``"left"``, ``"right"`` or ``"torso"``: which body part it belongs
            to. Collisions are reported between the arms and between an arm and the torso.
        neutral: a neutral pose, 14 joint angles (left arm then right), the default IK seed.
        torso_exempt: links of each arm never checked against the torso (they sit on it).
        dh: for the WAM only, the standard DH table the arms were built from, rows
            ``(a, alpha, d)``; ``None`` otherwise.
    """

    name: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    arm_joints: dict[str, list[str]]
    grip_links: dict[str, str]
    groups: dict[str, str]
    neutral: tuple[float, ...] = ()
    torso_exempt: dict[str, tuple[str, ...]] = field(default_factory=dict)
    dh: tuple[tuple[float, float, float], ...] | None = None

    def __post_init__(self) -> None:
        names = [link.name for link in self.links]
        if len(set(names)) != len(names):
            raise InvalidArgumentError("links: duplicate link names", "links")
        known = {names[0]}
        for joint in self.joints:
            if joint.parent not in known:
                raise InvalidArgumentError(f"joints: {joint.name} comes before its parent {joint.parent}", "joints")
            if joint.child not in names or joint.child in known:
                raise InvalidArgumentError(f"joints: {joint.name} has a bad child {joint.child}", "joints")
            known.add(joint.child)
        if len(self.neutral) != 14:
            raise InvalidArgumentError("neutral: must hold 14 joint angles", "neutral")
        for side in SIDES:
            if len(self.arm_joints.get(side, [])) != 7:
                raise InvalidArgumentError(f"arm_joints: {side} arm must list 7 joints", "arm_joints")

    @property
    def root(self) -> str:
        """The root link's name."""
        return self.links[0].name

    def link(self, name: str) -> Link:
        """The link called ``name``."""
        for link in self.links:
            if link.name == name:
                return link
        raise InvalidArgumentError(f"link: no link named {name!r}", "link")

    def joint(self, name: str) -> Joint:
        """The joint called ``name``."""
        for joint in self.joints:
            if joint.name == name:
                return joint
        raise InvalidArgumentError(f"joint: no joint named {name!r}", "joint")

    @property
    def urdf(self) -> str:
        """The URDF text: every shape is both the collision and the visual geometry."""
        out = ['<?xml version="1.0"?>', f"<robot name={quoteattr(self.name)}>"]
        out.append('  <material name="default"><color rgba="0.7 0.7 0.7 1"/></material>')
        root = self.root
        for link in self.links:
            out.append(f"  <link name={quoteattr(link.name)}>")
            # The root is static (mass 0); moving links get a nominal mass, inertial frame = link frame.
            mass = 0.0 if link.name == root else 1.0
            out.append(
                f'    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{mass}"/>'
                '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>'
            )
            for shape in link.shapes:
                origin = f'<origin xyz="{_vec(shape.xyz)}" rpy="{_vec(shape.rpy)}"/>'
                geometry = shape.geometry_xml()
                colour = f'<material name="{link.name}_c"><color rgba="{_vec(link.rgba)}"/></material>'
                out.append(f"    <visual>{origin}{geometry}{colour}</visual>")
                out.append(f"    <collision>{origin}{geometry}</collision>")
            out.append("  </link>")
        for joint in self.joints:
            out.append(f"  <joint name={quoteattr(joint.name)} type={quoteattr(joint.kind)}>")
            out.append(f"    <parent link={quoteattr(joint.parent)}/><child link={quoteattr(joint.child)}/>")
            out.append(f'    <origin xyz="{_vec(joint.xyz)}" rpy="{_vec(joint.rpy)}"/>')
            if joint.kind == "revolute":
                out.append(f'    <axis xyz="{_vec(joint.axis)}"/>')
                out.append(
                    f'    <limit lower="{joint.lower!r}" upper="{joint.upper!r}" effort="100" '
                    f'velocity="{joint.velocity!r}"/>'
                )
            out.append("  </joint>")
        out.append("</robot>")
        return "\n".join(out) + "\n"

    def write(self, path: str | Path) -> Path:
        """Writes the URDF to ``path`` and returns the path."""
        path = Path(path)
        path.write_text(self.urdf)
        return path
