"""Pictures of a robot pose with PyBullet's software renderer (TinyRenderer, DIRECT mode).

Example:
    >>> from clothfold.robot import Robot, wam_torso
    >>> from clothfold.robot.render import render_pose
    >>> with Robot(wam_torso()) as robot:
    ...     image = render_pose(robot, robot.neutral, width=64, height=48)
    >>> image.shape
    (48, 64, 3)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb
from numpy.typing import ArrayLike, NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.robot.kinematics import Robot

__all__ = ["Camera", "render_pose", "save_png"]


@dataclass(frozen=True)
class Camera:
    """A look-at camera: ``target`` point, ``distance`` from it, ``yaw``/``pitch`` in degrees."""

    target: tuple[float, float, float] = (0.3, 0.0, 1.0)
    distance: float = 2.6
    yaw: float = 50.0
    pitch: float = -20.0
    fov: float = 45.0


def render_pose(
    robot: Robot,
    q: ArrayLike,
    width: int = 640,
    height: int = 480,
    camera: Camera | None = None,
    markers: ArrayLike | None = None,
) -> NDArray[np.uint8]:
    """An RGB image ``(height, width, 3)`` of ``robot`` at joint angles ``q (14,)``.

    ``markers`` ``(K, 3)`` are drawn as small green spheres (e.g. the grip targets).
    """
    if not (isinstance(width, int) and isinstance(height, int) and 8 <= width <= 4096 and 8 <= height <= 4096):
        raise InvalidArgumentError(f"width, height: must be ints in 8..4096, got {width}, {height}", "width")
    camera = Camera() if camera is None else camera
    client = robot.client
    robot.link_poses(q)  # sets the joints (and checks q)
    added = []
    if markers is not None:
        pts = np.asarray(markers, dtype=np.float64).reshape(-1, 3)
        shape = pb.createVisualShape(pb.GEOM_SPHERE, radius=0.025, rgbaColor=[0.1, 0.8, 0.2, 1], physicsClientId=client)
        for p in pts:
            added.append(pb.createMultiBody(0, -1, shape, p.tolist(), physicsClientId=client))
    try:
        view = pb.computeViewMatrixFromYawPitchRoll(
            list(camera.target), camera.distance, camera.yaw, camera.pitch, 0.0, 2, physicsClientId=client
        )
        proj = pb.computeProjectionMatrixFOV(camera.fov, width / height, 0.05, 20.0, physicsClientId=client)
        _, _, rgba, _, _ = pb.getCameraImage(
            width, height, view, proj, renderer=pb.ER_TINY_RENDERER, physicsClientId=client
        )
    finally:
        for body in added:
            pb.removeBody(body, physicsClientId=client)
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()


def save_png(image: NDArray[np.uint8], path: str | Path) -> Path:
    """Writes an RGB image to a PNG file (matplotlib's writer) and returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    plt.imsave(path, image)
    return path
