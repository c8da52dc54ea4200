"""Collisions between a robot's body parts: which link pairs are checked (an arm against the
other arm, an arm against the torso), the contacts at one configuration, and along a joint path
with the queries skipped where a bound on the motion proves the parts still apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pybullet as pb
from numpy.typing import ArrayLike, NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.robot.description import RobotModel

if TYPE_CHECKING:
    from clothfold.robot.kinematics import Robot

__all__ = ["CLEARANCE_QUERY", "Collision", "collision_pairs", "collisions", "collisions_along", "reach_bound"]


@dataclass(frozen=True)
class Collision:
    """Two body parts closer than the margin at one frame (``distance < 0``: interpenetrating)."""

    frame: int
    link_a: str
    link_b: str
    distance: float


#: How far beyond the margin collision queries look, m: they measure the clearance up to there
#: (and at a zero threshold PyBullet misses shallow box-box overlaps).
CLEARANCE_QUERY = 0.15


def reach_bound(model: RobotModel) -> float:
    """An upper bound on the distance of any point of a moving shape from any joint axis of
    its arm (m): the chain of joint offsets from the arm's first joint plus the shape's extent.

    So when the joints change by ``dq``, no point of the body moves farther than
    ``reach * sum |dq|``.
    """
    along: dict[str, float] = {}
    for joint in model.joints:
        if joint.parent in along:
            along[joint.child] = along[joint.parent] + float(np.linalg.norm(joint.xyz))
        elif joint.kind == "revolute":
            along[joint.child] = 0.0
    reach = 0.0
    for name, d in along.items():
        for shape in model.link(name).shapes:
            if shape.kind == "capsule":
                extent = shape.size[1] / 2 + shape.size[0]
            else:
                extent = float(np.linalg.norm(shape.size)) if shape.kind == "box" else shape.size[0]
            reach = max(reach, d + float(np.linalg.norm(shape.xyz)) + extent)
    return reach


def collision_pairs(
    model: RobotModel, moving_links: tuple[str, ...], link_index: dict[str, int]
) -> set[tuple[int, int]]:
    """PyBullet link-index pairs checked: arm against the other arm, arm against the torso.

    ``link_index`` maps a link name to its PyBullet index (-1 for the root).
    """
    groups = model.groups
    moving = set(moving_links)
    shaped = [link.name for link in model.links if link.shapes]
    pairs = set()
    for i, a in enumerate(shaped):
        for b in shaped[i + 1 :]:
            ga, gb = groups[a], groups[b]
            if ga == gb or (a not in moving and b not in moving):
                continue
            if "torso" in (ga, gb):
                arm_link, side = (b, gb) if ga == "torso" else (a, ga)
                if arm_link in model.torso_exempt.get(side, ()):
                    continue
            ia, ib = link_index[a], link_index[b]
            pairs.add((min(ia, ib), max(ia, ib)))
    return pairs


def _current_collisions(robot: Robot, frame: int, margin: float, reach: float = 0.0) -> tuple[list[Collision], float]:
    """Checked pairs closer than ``margin`` at the current joint state, and the clearance:
    the smallest distance of a checked pair, measured up to ``margin + reach``."""
    found: dict[tuple[int, int], float] = {}
    clearance = margin + reach
    for point in pb.getClosestPoints(robot._body, robot._body, margin + reach, physicsClientId=robot.client):
        pair = (min(point[3], point[4]), max(point[3], point[4]))
        if pair in robot._pairs:
            d = float(point[8])
            clearance = min(clearance, d)
            if d <= margin:
                found[pair] = min(found.get(pair, np.inf), d)
    contacts = [
        Collision(frame, robot.link_names[a + 1], robot.link_names[b + 1], d) for (a, b), d in sorted(found.items())
    ]
    return contacts, clearance


def collisions_along(robot: Robot, q: NDArray[np.float64], margin: float = 0.0) -> list[Collision]:
    """Contacts closer than ``margin`` at every row of ``q (T, 14)``.

    One PyBullet query measures the clearance (up to ``margin +`` :data:`CLEARANCE_QUERY`); no point of the
    body moves farther than :attr:`reach` times the summed joint changes, so frames whose
    bound since the last query stays below that clearance minus the margin cannot hold a
    contact and are not queried.
    """
    contacts: list[Collision] = []
    checked: NDArray[np.float64] | None = None
    clearance = 0.0
    for t, row in enumerate(q):
        if checked is not None and robot.reach * float(np.abs(row - checked).sum()) < clearance - margin:
            continue
        robot._set(row)
        found, clearance = _current_collisions(robot, t, margin, CLEARANCE_QUERY)
        contacts += found
        checked = row
    return contacts


def collisions(robot: Robot, q: ArrayLike, margin: float = 0.0) -> list[Collision]:
    """Pairs of body parts (arm-arm, arm-torso) closer than ``margin`` at ``q (14,)``."""
    if not (np.isfinite(margin) and margin >= 0):
        raise InvalidArgumentError(f"margin: must be >= 0, got {margin}", "margin")
    robot._set(robot._q(q))
    # Queried beyond the margin: at a zero threshold PyBullet misses shallow box-box overlaps.
    return _current_collisions(robot, 0, margin, CLEARANCE_QUERY)[0]
