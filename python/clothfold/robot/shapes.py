"""The robot's primitive collision shapes as moving bodies for the cloth simulator.

The shapes are those of the URDF (one description for both PyBullet and the simulator); each
moves with its link's frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold._checks import as_float_array
from clothfold.bodies import CollisionBody
from clothfold.exceptions import NonFiniteError, ShapeError
from clothfold.robot._geometry import matrix_to_quat, quat_multiply, quat_to_matrix, rpy_to_matrix
from clothfold.robot.description import RobotModel

if TYPE_CHECKING:
    from clothfold.robot.kinematics import Robot

__all__ = ["LinkShape", "collision_bodies", "collision_shapes"]


@dataclass(frozen=True)
class LinkShape:
    """A primitive collision shape fixed to a link: what :meth:`Robot.collision_bodies` moves.

    ``local_pose`` ``(7,)`` is the shape frame in the link frame (xyz + quaternion x, y, z, w);
    ``kind`` and ``size`` follow :mod:`clothfold.bodies`.
    """

    name: str
    link: str
    kind: str
    size: tuple[float, ...]
    local_pose: NDArray[np.float64]


def collision_shapes(model: RobotModel) -> list[LinkShape]:
    """Every primitive shape with its link and its link-to-shape transform, in model order
    (the order of :meth:`collision_bodies`)."""
    out = []
    for link in model.links:
        for i, shape in enumerate(link.shapes):
            local = np.concatenate([np.array(shape.xyz, dtype=np.float64), matrix_to_quat(rpy_to_matrix(shape.rpy))])
            local.setflags(write=False)
            name = link.name if len(link.shapes) == 1 else f"{link.name}#{i}"
            out.append(LinkShape(name, link.name, shape.kind, shape.size, local))
    return out


def collision_bodies(robot: Robot, link_poses: ArrayLike, friction: float = 0.5) -> list[CollisionBody]:
    """The robot's primitive shapes as :class:`clothfold.bodies.CollisionBody`, moving with
    ``link_poses`` (``(T, L, 7)`` or ``(L, 7)``, e.g. :attr:`JointTrajectory.link_poses`).

    The shapes are those of the URDF (one description for both); each body is named
    ``"{link}"`` or ``"{link}#{i}"`` when a link carries several shapes.
    """
    poses = as_float_array("link_poses", link_poses)
    if poses.ndim == 2:
        poses = poses[None]
    if poses.ndim != 3 or poses.shape[1:] != (len(robot.link_names), 7):
        raise ShapeError(f"link_poses: expected shape (T, {len(robot.link_names)}, 7), got {poses.shape}", "link_poses")
    if not np.all(np.isfinite(poses)):
        raise NonFiniteError("link_poses: non-finite value", "link_poses")
    bodies = []
    for shape in collision_shapes(robot.model):
        frames = poses[:, robot.link_names.index(shape.link)]
        world = np.empty((poses.shape[0], 7))
        world[:, :3] = frames[:, :3] + quat_to_matrix(frames[:, 3:]) @ shape.local_pose[:3]
        quat = quat_multiply(frames[:, 3:], np.broadcast_to(shape.local_pose[3:], (poses.shape[0], 4)))
        world[:, 3:] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        bodies.append(CollisionBody(shape.name, shape.kind, shape.size, world, friction))
    return bodies
