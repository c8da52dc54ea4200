"""Inverse kinematics of one frame: PyBullet's damped least squares, clamped to the joint
limits and verified by forward kinematics, with random restarts while a target is not reached.

The functions take a :class:`~clothfold.robot.kinematics.Robot` and work on its PyBullet body
through the robot package's internal attributes (its joint indices and its state setter); the
robot's methods :meth:`Robot.inverse` and :meth:`Robot.solve_arm` call them.

Example:
    >>> import numpy as np
    >>> from clothfold.robot import Robot, baxter
    >>> from clothfold.robot.ik import inverse
    >>> with Robot(baxter()) as robot:
    ...     goal = robot.forward(robot.neutral) + [0.0, 0.0, 0.05]
    ...     q, errors = inverse(robot, goal)
    >>> bool(errors.max() < 1e-3)
    True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pybullet as pb
from numpy.typing import ArrayLike, NDArray

from clothfold._checks import as_float_array
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.robot._geometry import quat_angle_between
from clothfold.robot.description import SIDES

if TYPE_CHECKING:
    from clothfold.robot.kinematics import Robot

__all__ = ["DOWN", "IkConfig", "inverse", "resolve_orientation", "solve_arm"]


@dataclass(frozen=True)
class IkConfig:
    """Settings of the numerical (PyBullet) inverse kinematics of one frame.

    Attributes:
        nullspace_iterations: iterations of the first solve, with null-space rest poses (the
            neutral pose) and the joint limits; 0 skips it.
        refine_iterations: iterations of each refining solve, without null-space terms (they
            cost accuracy); PyBullet stops early at ``residual``.
        refine_rounds: refining solves at most, each clamped to the limits and checked by
            forward kinematics, until within ``tolerance``.
        residual: PyBullet's residual threshold of the refining solve, m.
        tolerance: position error (m) that counts as reached.
        angle_tolerance: orientation error (rad) that counts as reached, when an orientation
            is asked for.
        restarts: random in-limit seeds tried after the given seed fails (single-frame solves).
        damping: PyBullet's joint damping of the solve.
    """

    nullspace_iterations: int = 5
    refine_iterations: int = 30
    refine_rounds: int = 4
    residual: float = 1e-6
    tolerance: float = 1e-3
    angle_tolerance: float = 1e-2
    restarts: int = 30
    damping: float = 0.01

    def __post_init__(self) -> None:
        for name in ("nullspace_iterations", "refine_iterations", "refine_rounds", "restarts"):
            value = getattr(self, name)
            if not isinstance(value, int | np.integer) or value < 0:
                raise InvalidArgumentError(f"{name}: must be an int >= 0, got {value!r}", name)
        if self.refine_rounds < 1 or self.refine_iterations < 1:
            raise InvalidArgumentError("refine_rounds: at least one refining solve is needed", "refine_rounds")
        for name in ("residual", "tolerance", "angle_tolerance", "damping"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidArgumentError(f"{name}: must be > 0, got {value!r}", name)


#: The default grip orientation: the pinch pointing down (grip z along world -z) with the grip
#: x axis along world +y, the towel edge between the two hands. Quaternion (x, y, z, w).
DOWN = np.array([np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0])


def _error(
    robot: Robot, q: NDArray[np.float64], k: int, target: NDArray[np.float64], orientation: NDArray[np.float64] | None
) -> tuple[float, float]:
    robot._set(q)
    state = pb.getLinkState(robot._body, robot._grip[k], computeForwardKinematics=1, physicsClientId=robot.client)
    (px, py, pz), orn = state[4], state[5]
    dist = math.sqrt((px - target[0]) ** 2 + (py - target[1]) ** 2 + (pz - target[2]) ** 2)
    return dist, 0.0 if orientation is None else quat_angle_between(orn, orientation)


def _score(robot: Robot, err: tuple[float, float]) -> float:
    """One number to compare solutions: errors in units of their tolerances."""
    return max(err[0] / robot.ik.tolerance, err[1] / robot.ik.angle_tolerance)


def _pb_ik(
    robot: Robot,
    k: int,
    q: NDArray[np.float64],
    target: NDArray[np.float64],
    orientation: NDArray[np.float64] | None,
    iterations: int,
    residual: float,
    nullspace: bool,
) -> NDArray[np.float64]:
    current = np.empty(14)
    current[robot._ik_slot] = q
    kwargs: dict[str, Any] = {
        "currentPositions": current.tolist(),
        "maxNumIterations": int(iterations),
        "residualThreshold": float(residual),
        "jointDamping": [robot.ik.damping] * 14,
        "physicsClientId": robot.client,
    }
    if orientation is not None:
        kwargs["targetOrientation"] = orientation.tolist()
    if nullspace:
        lo, hi = np.empty(14), np.empty(14)
        lo[robot._ik_slot], hi[robot._ik_slot] = robot._limits[:, 0], robot._limits[:, 1]
        rest = np.empty(14)
        rest[robot._ik_slot] = robot._neutral
        kwargs.update(lowerLimits=lo.tolist(), upperLimits=hi.tolist(), jointRanges=(hi - lo).tolist())
        kwargs["restPoses"] = rest.tolist()
    # Never solver=IK_SDLS: it crashes the process (ROBOTS.md); the default is damped least squares.
    sol = np.array(pb.calculateInverseKinematics(robot._body, robot._grip[k], target.tolist(), **kwargs))
    out = q.copy()
    arm = robot.arm_slice(SIDES[k])
    out[arm] = sol[robot._ik_slot][arm]
    return out


def solve_arm(
    robot: Robot,
    side: str,
    target: NDArray[np.float64],
    orientation: NDArray[np.float64] | None,
    seed: NDArray[np.float64],
) -> tuple[NDArray[np.float64], tuple[float, float]]:
    """Numerical IK of one arm from ``seed (14,)``; returns the clamped ``q`` and its
    ``(position error m, orientation error rad)`` by forward kinematics.

    Null-space rest poses first, then refining solves without them, each clamped to the
    joint limits and verified by forward kinematics. Only ``side``'s joints change.
    """
    k = SIDES.index(side)
    lo, hi = robot._limits[:, 0], robot._limits[:, 1]
    q = seed.copy()
    if robot.ik.nullspace_iterations:
        q = np.clip(_pb_ik(robot, k, q, target, orientation, robot.ik.nullspace_iterations, 1e-5, True), lo, hi)
    best, best_err = q, _error(robot, q, k, target, orientation)
    for _ in range(robot.ik.refine_rounds):
        if best_err[0] <= 0.01 * robot.ik.tolerance and best_err[1] <= 0.01 * robot.ik.angle_tolerance:
            break
        q = np.clip(
            _pb_ik(robot, k, q, target, orientation, robot.ik.refine_iterations, robot.ik.residual, False), lo, hi
        )
        err = _error(robot, q, k, target, orientation)
        if _score(robot, err) < _score(robot, best_err):
            best, best_err = q, err
    return best, best_err


def inverse(
    robot: Robot,
    targets: ArrayLike,
    orientation: ArrayLike | str | None = None,
    seed: ArrayLike | None = None,
    rng: np.random.Generator | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """IK of one frame for both arms, from ``seed`` (default the neutral pose) with up to
    :attr:`IkConfig.restarts` random restarts per arm while the target is not reached.

    Args:
        robot: the robot to solve for, with its settings :attr:`Robot.ik`.
        targets: ``(2, 3)`` grip positions, left then right.
        orientation: ``None`` (position only), ``"down"`` or quaternions ``(4,)``/``(2, 4)``.
        seed: ``(14,)`` starting configuration.
        rng: generator for the restarts (default: seeded with 0).

    Returns:
        ``q (14,)`` in the limits and ``errors (2,)``, the position errors by forward kinematics.
    """
    pts = as_float_array("targets", targets)
    if pts.shape != (2, 3):
        raise ShapeError(f"targets: expected shape (2, 3), got {pts.shape}", "targets")
    if not np.all(np.isfinite(pts)):
        raise NonFiniteError("targets: non-finite value", "targets")
    quats = resolve_orientation(orientation, 1)
    q = robot._neutral.copy() if seed is None else np.clip(robot._q(seed, "seed"), *robot._limits.T)
    rng = np.random.default_rng(0) if rng is None else rng
    errors = np.empty(2)
    for k, side in enumerate(SIDES):
        arm = robot.arm_slice(side)
        quat = None if quats is None else quats[0, k]
        best, err = solve_arm(robot, side, pts[k], quat, q)
        for _ in range(robot.ik.restarts):
            if err[0] <= robot.ik.tolerance and err[1] <= robot.ik.angle_tolerance:
                break
            start = q.copy()
            start[arm] = robot.random_configuration(rng)[arm]
            cand, cerr = solve_arm(robot, side, pts[k], quat, start)
            if _score(robot, cerr) < _score(robot, err):
                best, err = cand, cerr
        q[arm] = best[arm]
        errors[k] = err[0]
    return q, errors


def resolve_orientation(orientation: ArrayLike | str | None, frames: int) -> NDArray[np.float64] | None:
    """Grip orientations as ``(frames, 2, 4)`` unit quaternions, or ``None`` for position only.

    Accepts ``None``, ``"down"`` (:data:`DOWN` for both hands), a quaternion ``(4,)``, one per
    hand ``(2, 4)`` or one per frame and hand ``(frames, 2, 4)``.
    """
    if orientation is None:
        return None
    if isinstance(orientation, str):
        if orientation != "down":
            raise InvalidArgumentError(
                f"orientation: unknown preset {orientation!r} (use 'down' or None)", "orientation"
            )
        return np.broadcast_to(DOWN, (frames, 2, 4)).copy()
    quats = as_float_array("orientation", orientation)
    if quats.shape not in ((4,), (2, 4), (frames, 2, 4)):
        raise ShapeError(f"orientation: expected (4,), (2, 4) or ({frames}, 2, 4), got {quats.shape}", "orientation")
    if not np.all(np.isfinite(quats)):
        raise NonFiniteError("orientation: non-finite value", "orientation")
    norms = np.linalg.norm(quats, axis=-1, keepdims=True)
    if np.any(norms < 1e-9):
        raise InvalidArgumentError("orientation: zero quaternion", "orientation")
    return np.broadcast_to(quats / norms, (frames, 2, 4)).copy()
