"""Baxter's chest with the shirt laid on it (the end of the paper's phase 1).

The chest is Baxter's torso from :func:`clothfold.robot.baxter` (its official collision boxes and
head spheres, as obstacles from :meth:`clothfold.robot.Robot.collision_bodies`), covered by a pad
of high-friction fabric (μ = ``pad_friction``). The pad's face leans back by ``pad_incline``
from the vertical, like a person's chest when they fold a shirt on it: on an exactly vertical
face gravity presses nothing against the surface, and friction could hold nothing.

The shirt lies flat on the pad, front panel against it and back panel facing out (the way a
shirt is folded on the chest: sleeves and sides go over the back so the front shows once
folded). Seen from in front of the robot, the shirt's left is on the robot's right (-y). The
left hand holds the shirt's right shoulder still; the right hand holds the shirt's left shoulder
and does the folding. The hands' arm links are not cloth obstacles (the grasp stands in for the
gripper's fingers); the torso and head are.

World frame: Baxter's (z up, the robot faces +x), the torso frame
:data:`clothfold.robot.models.BAXTER_TORSO_HEIGHT` above the floor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.sim import Air, Cloth, Grasp, Obstacle, Scene, SimState, Table, simulate
from clothfold.tasks.shirt.garment import Garment, ShirtPattern, shirt_garment

__all__ = ["ChestConfig", "ChestScene", "chest_scene", "rotate_about"]

#: The chest box's front face in the torso frame (ROBOTS.md: x up to +0.123), and its top.
CHEST_FRONT_X = 0.123
CHEST_TOP_Z = 0.55


@dataclass(frozen=True)
class ChestConfig:
    """The chest scene.

    Attributes:
        pattern: the shirt's pattern.
        pad_incline: lean of the pad's face back from the vertical (rad).
        pad_friction: Coulomb friction of the shirt on the pad (a high-friction fabric).
        pad_thickness: thickness of the pad at its top (m).
        body_friction: friction on the robot's own collision bodies.
        shoulder_drop: how far the shoulder line lies below the chest's top (m).
        grasp_radius: particles within this pattern distance of a shoulder point are held.
        frame_rate: simulation output rate (Hz).
        substeps: simulator substeps per output frame.
        settle_seconds: how long the laid shirt settles before an episode starts.
    """

    pattern: ShirtPattern = field(default_factory=ShirtPattern)
    pad_incline: float = math.radians(15.0)
    pad_friction: float = 1.2
    pad_thickness: float = 0.02
    body_friction: float = 0.5
    shoulder_drop: float = 0.03
    grasp_radius: float = 0.045
    frame_rate: float = 60.0
    substeps: int = 12
    settle_seconds: float = 1.0

    def validate(self) -> None:
        """Raises :class:`InvalidArgumentError` naming the first invalid field."""
        self.pattern.cells()
        if not (math.isfinite(self.pad_incline) and 0.0 <= self.pad_incline < math.radians(60.0)):
            raise InvalidArgumentError(f"pad_incline: must be in [0, 60 deg), got {self.pad_incline!r}", "pad_incline")
        for name in ("pad_friction", "body_friction"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise InvalidArgumentError(f"{name}: must be >= 0, got {v!r}", name)
        for name in ("pad_thickness", "grasp_radius", "frame_rate", "settle_seconds"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InvalidArgumentError(f"{name}: must be > 0, got {v!r}", name)
        if not (math.isfinite(self.shoulder_drop) and self.shoulder_drop >= 0):
            raise InvalidArgumentError(f"shoulder_drop: must be >= 0, got {self.shoulder_drop!r}", "shoulder_drop")
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, int) or self.substeps < 1:
            raise InvalidArgumentError(f"substeps: must be an int >= 1, got {self.substeps!r}", "substeps")


def rotate_about(vectors: NDArray[np.float64], axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """``vectors (..., 3)`` turned by ``angle`` about the unit ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=np.float64)
    c, s = math.cos(angle), math.sin(angle)
    v = np.asarray(vectors, dtype=np.float64)
    return v * c + np.cross(k, v) * s + np.outer(v @ k, k).reshape(v.shape) * (1.0 - c)


@dataclass(frozen=True, eq=False)
class ChestScene:
    """The built scene: garment, cloth, obstacles, the two shoulder grasps and the settled start.

    Attributes:
        config: what it was built from.
        garment: the flat shirt (pattern coordinates, panels, markers).
        cloth: the shirt placed on the pad.
        scene: pad, Baxter's torso and head, the floor, air, self-collision.
        normal: the pad face's outward unit normal (the hands' approach axis, reversed).
        across: unit vector along the shirt's width (pattern ``s``), +y.
        up: unit vector up the pad's face (pattern ``v``).
        face_point: a point on the pad's face.
        right_particles / left_particles: particles held by the right / left hand.
        right_offsets: ``(n, 3)`` held particles' offsets from the right hand at the start.
        left_positions: ``(n, 3)`` where the left hand holds its particles.
        left_anchor: ``(3,)`` the left hand's shoulder point.
        start: the settled cloth state episodes start from.
        hand_start: ``(3,)`` the right hand (the held shoulder point) at the start.
    """

    config: ChestConfig
    garment: Garment
    cloth: Cloth
    scene: Scene
    normal: NDArray[np.float64]
    across: NDArray[np.float64]
    up: NDArray[np.float64]
    face_point: NDArray[np.float64]
    right_particles: NDArray[np.int64]
    right_offsets: NDArray[np.float64]
    left_particles: NDArray[np.int64]
    left_positions: NDArray[np.float64]
    left_anchor: NDArray[np.float64]
    start: SimState
    hand_start: NDArray[np.float64]

    def face_x(self, z: float | NDArray[np.float64], y: float = 0.0) -> NDArray[np.float64]:
        """x of the pad's face at height ``z`` (the face is a plane)."""
        n, p = self.normal, self.face_point
        return np.asarray(p[0] - (n[2] * (np.asarray(z) - p[2]) + n[1] * (y - p[1])) / n[0])

    def grasps(self, hand: NDArray[np.float64], yaw: NDArray[np.float64]) -> list[Grasp]:
        """The two hands' grasps over one move: ``hand (T, 3)`` the right hand's path at the
        frame rate and ``yaw (T,)`` its yaw about the approach axis (rad)."""
        path = np.empty((len(hand), len(self.right_particles), 3))
        for k, (p, th) in enumerate(zip(hand, yaw, strict=True)):
            path[k] = p + rotate_about(self.right_offsets, self.normal, float(th))
        left = np.broadcast_to(self.left_positions, (len(hand), *self.left_positions.shape))
        return [Grasp(self.right_particles, path), Grasp(self.left_particles, np.ascontiguousarray(left))]


def _baxter_torso_obstacles(friction: float) -> list[Obstacle]:
    from clothfold.robot import Robot, baxter

    with Robot(baxter()) as robot:
        poses = robot.link_poses(robot.neutral)
        bodies = robot.collision_bodies(poses, friction=friction)
        groups = robot.model.groups
    return [Obstacle.from_body(b) for b in bodies if groups.get(b.name.split("#")[0]) == "torso"]


@lru_cache(maxsize=4)
def chest_scene(config: ChestConfig | None = None) -> ChestScene:
    """Builds the scene of ``config`` and lets the laid shirt settle (cached per config)."""
    cfg = ChestConfig() if config is None else config
    cfg.validate()
    from clothfold.robot.models import BAXTER_TORSO_HEIGHT

    a = cfg.pad_incline
    normal = np.array([math.cos(a), 0.0, math.sin(a)])
    up = np.array([-math.sin(a), 0.0, math.cos(a)])
    across = np.array([0.0, 1.0, 0.0])
    top = np.array([CHEST_FRONT_X, 0.0, BAXTER_TORSO_HEIGHT + CHEST_TOP_Z])
    face_top = top + cfg.pad_thickness * normal
    pat = cfg.pattern
    half_h = 0.5 * (pat.body_length + cfg.shoulder_drop + 0.15)
    half_w = 0.5 * pat.body_width + pat.sleeve_length + 0.05
    half_t = 0.5 * cfg.pad_thickness
    centre = face_top - half_t * normal - half_h * up
    quat = np.array([0.0, math.sin(-a / 2), 0.0, math.cos(a / 2)])
    pad = Obstacle(
        "box",
        np.concatenate([centre, quat])[None],
        size=(half_t, half_w, half_h),
        friction=cfg.pad_friction,
        name="chest_pad",
    )
    obstacles = [pad, *_baxter_torso_obstacles(cfg.body_friction)]
    scene = Scene(table=Table(top=0.0, friction=0.5), air=Air(), obstacles=obstacles, self_collision=True)

    garment = shirt_garment(pat)
    clearance = 0.5 * pat.layer_gap + 0.5 * pat.material.thickness + 5e-4
    origin = face_top - (cfg.shoulder_drop + pat.body_length) * up + clearance * normal
    cloth = garment.cloth(origin, across, up)
    rest = cloth.positions

    def held(s: float) -> NDArray[np.int64]:
        d = np.linalg.norm(garment.uv - np.array([s, pat.body_length]), axis=1)
        return np.flatnonzero(d <= cfg.grasp_radius + 1e-9).astype(np.int64)

    shoulder = 0.5 * pat.body_width
    right = held(-shoulder)  # the shirt's left shoulder, on the robot's right
    left = held(shoulder)
    seam = [i for i in right if garment.layer[i] == 0 and np.allclose(garment.uv[i], (-shoulder, pat.body_length))]
    hand0 = rest[seam[0]].copy()
    seam_left = [i for i in left if garment.layer[i] == 0 and np.allclose(garment.uv[i], (shoulder, pat.body_length))]
    anchor = rest[seam_left[0]].copy()
    n_frames = round(cfg.settle_seconds * cfg.frame_rate) + 1
    still = [
        Grasp(right, np.ascontiguousarray(np.broadcast_to(rest[right], (n_frames, len(right), 3)))),
        Grasp(left, np.ascontiguousarray(np.broadcast_to(rest[left], (n_frames, len(left), 3)))),
    ]
    settled = simulate(
        cloth,
        scene,
        still,
        duration=cfg.settle_seconds,
        frame_rate=cfg.frame_rate,
        record=(),
        substeps=cfg.substeps,
    )
    for arr in (normal, up, across, face_top, right, left, hand0, anchor):
        arr.setflags(write=False)
    return ChestScene(
        config=cfg,
        garment=garment,
        cloth=cloth,
        scene=scene,
        normal=normal,
        across=across,
        up=up,
        face_point=face_top,
        right_particles=right,
        right_offsets=rest[right] - hand0,
        left_particles=left,
        left_positions=rest[left].copy(),
        left_anchor=anchor,
        start=settled.final,
        hand_start=hand0,
    )
