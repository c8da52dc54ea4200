"""Collision bodies: the contract between the robot model and the cloth simulator.

:func:`clothfold.robot.Robot.collision_bodies` produces them from link poses over time;
:meth:`clothfold.sim.Scene.with_robot` turns them into the simulator's obstacles. Both sides use
the same primitive shapes as the generated URDFs, so the model and the simulated body agree.

Shapes, in the body's own frame:

- ``"capsule"``: ``size = (radius, length)``, the segment of the sphere centres (of that length,
  as URDF's ``<capsule length>``) along the local z axis, centred at the origin;
- ``"box"``: ``size = (hx, hy, hz)``, half extents along the local axes;
- ``"sphere"``: ``size = (radius,)``.

``poses`` are the shape frames in the world, ``(T, 7)`` as xyz + quaternion (x, y, z, w), one row
per output frame (a fixed body repeats its row, or passes ``(1, 7)``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from clothfold._checks import as_float_array
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError

__all__ = ["SHAPE_SIZES", "CollisionBody"]

Kind = Literal["capsule", "box", "sphere"]

#: Number of size parameters of each shape.
SHAPE_SIZES: dict[str, int] = {"capsule": 2, "box": 3, "sphere": 1}


@dataclass(frozen=True)
class CollisionBody:
    """One primitive collision shape moving through the scene.

    Attributes:
        name: which link (or fixed obstacle) it belongs to, for reports.
        kind: ``"capsule"``, ``"box"`` or ``"sphere"``.
        size: the shape's parameters (see the module docs), metres, all positive.
        poses: ``(T, 7)`` world poses of the shape frame, xyz + quaternion (x, y, z, w).
        friction: Coulomb friction coefficient of the cloth against this body.
    """

    name: str
    kind: Kind
    size: tuple[float, ...]
    poses: NDArray[np.float64] = field(repr=False)
    friction: float = 0.5

    def __post_init__(self) -> None:
        if self.kind not in SHAPE_SIZES:
            raise InvalidArgumentError(f"kind: must be one of {sorted(SHAPE_SIZES)}, got {self.kind!r}", "kind")
        size = tuple(float(s) for s in self.size)
        if len(size) != SHAPE_SIZES[self.kind] or not all(np.isfinite(s) and s > 0 for s in size):
            raise InvalidArgumentError(
                f"size: a {self.kind} takes {SHAPE_SIZES[self.kind]} positive values, got {self.size!r}", "size"
            )
        object.__setattr__(self, "size", size)
        poses = as_float_array("poses", self.poses)
        if poses.ndim == 1:
            poses = poses[None]
        if poses.ndim != 2 or poses.shape[1] != 7 or poses.shape[0] == 0:
            raise ShapeError(f"poses: expected shape (T, 7), got {poses.shape}", "poses")
        if not np.all(np.isfinite(poses)):
            raise NonFiniteError("poses: non-finite value", "poses")
        norms = np.linalg.norm(poses[:, 3:], axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-6):
            raise InvalidArgumentError("poses: quaternions (columns 3-6) must have unit norm", "poses")
        if not (np.isfinite(self.friction) and self.friction >= 0):
            raise InvalidArgumentError(f"friction: must be >= 0, got {self.friction}", "friction")
        poses.setflags(write=False)
        object.__setattr__(self, "poses", poses)
