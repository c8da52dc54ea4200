"""Trajectory inverse kinematics: a Cartesian path of both grippers to joint motion.

Every frame is solved for both arms, seeded from the previous frame's solution; joint velocity
limits are then enforced (a step too fast for some joint is scaled down as a whole, so the arm
lags behind the path), and every frame is verified by forward kinematics. The result says, per
frame and arm, how far the gripper really is from its target, whether that counts as reached,
what was slowed, and which body parts collide, so a caller can see why a demonstrated motion
could not be followed.

Example:
    >>> import numpy as np
    >>> from clothfold.robot import Robot, wam_torso
    >>> from clothfold.robot.joint_trajectory import solve_trajectory
    >>> with Robot(wam_torso()) as robot:
    ...     start = robot.forward(robot.neutral)
    ...     times = np.linspace(0.0, 1.0, 61)
    ...     path = start + 0.1 * np.sin(np.pi * times)[:, None, None] * [0.0, 0.0, 1.0]
    ...     result = solve_trajectory(robot, path, times, orientation=None)
    >>> bool(result.reachable.all()), bool(result.error.max() < 1e-3)
    (True, True)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold._checks import as_float_array
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.robot._geometry import quat_angle
from clothfold.robot.collisions import Collision
from clothfold.robot.description import SIDES
from clothfold.robot.ik import resolve_orientation
from clothfold.robot.kinematics import Robot
from clothfold.robot.wam_ik import WamAnalyticIk

__all__ = ["JointTrajectory", "solve_trajectory"]

Method = Literal["numerical", "analytic"]


@dataclass(frozen=True)
class JointTrajectory:
    """Joint motion of both arms and how well it follows the asked-for gripper path.

    Attributes:
        times: ``(T,)`` the frame times, s.
        q: ``(T, 14)`` joint angles, left arm then right, always within the joint limits.
        targets: ``(T, 2, 3)`` the asked-for grip positions.
        achieved: ``(T, 2, 3)`` the grips' real positions: forward kinematics of ``q``.
        error: ``(T, 2)`` position error ``|achieved - targets|``, m.
        orientation_error: ``(T, 2)`` grip orientation error, rad (zeros when solved for
            position only).
        reachable: ``(T, 2)`` whether each arm reached its target within the tolerances.
        slowed: ``(T, 2)`` frames where an arm's step was scaled down to respect the joint
            velocity limits (the arm lags behind the path there).
        speed_ratio: ``(T, 2)`` the solved step's largest joint speed over its limit, before
            slowing (> 1 where slowed).
        limiting_joint: ``(T, 2)`` index (0-13) of the joint whose speed limit slowed the arm
            there, -1 where not slowed.
        joint_names: the 14 joint names, for reports.
        link_poses: ``(T, L, 7)`` link frame poses (xyz + quaternion x, y, z, w), in
            :attr:`Robot.link_names` order.
        collisions: contacts between the arms or between an arm and the torso (distance below
            the margin), from PyBullet's ``getClosestPoints``.
        method: ``"numerical"`` (PyBullet IK) or ``"analytic"`` (closed-form WAM IK).
    """

    times: NDArray[np.float64]
    q: NDArray[np.float64]
    targets: NDArray[np.float64]
    achieved: NDArray[np.float64]
    error: NDArray[np.float64]
    orientation_error: NDArray[np.float64]
    reachable: NDArray[np.bool_]
    slowed: NDArray[np.bool_]
    speed_ratio: NDArray[np.float64]
    limiting_joint: NDArray[np.int64]
    link_poses: NDArray[np.float64] = field(repr=False)
    collisions: list[Collision] = field(default_factory=list)
    method: str = "numerical"
    joint_names: tuple[str, ...] = ()

    def _limiting_names(self, k: int) -> str:
        joints = self.limiting_joint[:, k]
        joints = joints[joints >= 0]
        if not len(joints) or not self.joint_names:
            return ""
        counts = np.bincount(joints, minlength=14)
        order = [j for j in np.argsort(-counts, kind="stable") if counts[j]][:3]
        return ", mostly " + ", ".join(f"{self.joint_names[j]} ({counts[j]})" for j in order)

    def report(self) -> str:
        """A short text summary: reach, errors, slowed frames and collisions per arm."""
        lines = []
        for k, side in enumerate(SIDES):
            bad = np.flatnonzero(~self.reachable[:, k])
            lines.append(
                f"{side}: {len(bad)}/{len(self.times)} frames unreachable"
                + (f" (first at t={self.times[bad[0]]:.3f} s)" if len(bad) else "")
                + f", max error {1e3 * self.error[:, k].max():.3f} mm,"
                f" {int(self.slowed[:, k].sum())} frames slowed by velocity limits"
                f" (peak {self.speed_ratio[:, k].max():.2f} x the limit)" + self._limiting_names(k)
            )
        frames = sorted({c.frame for c in self.collisions})
        lines.append(
            f"collisions: {len(self.collisions)} contacts in {len(frames)} frames"
            + (f" (first at t={self.times[frames[0]]:.3f} s)" if frames else "")
        )
        return "\n".join(lines)


def _check_inputs(targets: ArrayLike, times: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    pts = as_float_array("targets", targets)
    if pts.ndim != 3 or pts.shape[1:] != (2, 3) or pts.shape[0] == 0:
        raise ShapeError(f"targets: expected shape (T, 2, 3) with T >= 1, got {pts.shape}", "targets")
    if not np.all(np.isfinite(pts)):
        frame = int(np.flatnonzero(~np.isfinite(pts).all(axis=(1, 2)))[0])
        raise NonFiniteError(f"targets: non-finite value at frame {frame}", "targets")
    ts = as_float_array("times", times)
    if ts.shape != (pts.shape[0],):
        raise ShapeError(f"times: expected shape ({pts.shape[0]},) to match targets, got {ts.shape}", "times")
    if not np.all(np.isfinite(ts)):
        raise NonFiniteError("times: non-finite value", "times")
    if np.any(np.diff(ts) <= 0):
        frame = int(np.flatnonzero(np.diff(ts) <= 0)[0]) + 1
        raise InvalidArgumentError(f"times: must be strictly increasing (frame {frame} is not)", "times")
    return pts, ts


def solve_trajectory(
    robot: Robot,
    targets: ArrayLike,
    times: ArrayLike,
    orientation: ArrayLike | str | None = "down",
    method: Method = "numerical",
    seed: ArrayLike | None = None,
    check_collisions: bool = True,
    collision_margin: float = 0.0,
    rng: np.random.Generator | None = None,
) -> JointTrajectory:
    """Inverse kinematics of both arms along a gripper path.

    Args:
        robot: the :class:`Robot` to move.
        targets: ``(T, 2, 3)`` grip positions, left then right, in the world frame.
        times: ``(T,)`` strictly increasing frame times, s.
        orientation: ``"down"`` (default: the pinch pointing down, fingers' x axis along the
            towel edge, see :data:`clothfold.robot.DOWN`), quaternions ``(4,)``, ``(2, 4)`` or
            ``(T, 2, 4)``, or ``None`` to solve for position only.
        method: ``"numerical"`` (PyBullet IK tracking the previous frame) or ``"analytic"``
            (closed-form six-joint WAM IK with J3 sampled; WAM models only, and it needs an
            orientation: it solves full grip poses).
        seed: ``(14,)`` configuration to start the first frame from (default the neutral
            pose, with random restarts when it fails). The first frame is not velocity-limited:
            the robot is assumed to move there beforehand.
        check_collisions: compute :attr:`JointTrajectory.collisions` (one PyBullet query a frame).
        collision_margin: report pairs closer than this, m (0: touching or interpenetrating).
        rng: generator for the first frame's restarts (default: seeded with 0).

    Returns:
        A :class:`JointTrajectory`. Unreachable targets are not errors: they are marked in
        ``reachable`` with their real ``error``.
    """
    pts, ts = _check_inputs(targets, times)
    pts, ts = pts.copy(), ts.copy()  # the result keeps them, read-only: never the caller's arrays
    if method not in ("numerical", "analytic"):
        raise InvalidArgumentError(f"method: must be 'numerical' or 'analytic', got {method!r}", "method")
    if not (np.isfinite(collision_margin) and collision_margin >= 0):
        raise InvalidArgumentError(f"collision_margin: must be >= 0, got {collision_margin}", "collision_margin")
    quats = resolve_orientation(orientation, len(ts))
    n = len(ts)
    lo, hi = robot.joint_limits.T
    vmax = robot.velocity_limits
    ik = robot.ik
    rng = np.random.default_rng(0) if rng is None else rng
    solver = None
    if method == "analytic":
        if quats is None:
            raise InvalidArgumentError(
                "orientation: the closed-form WAM IK solves full grip poses; give an orientation "
                "or use method='numerical' for position-only targets",
                "orientation",
            )
        solver = WamAnalyticIk(robot)

    q = np.empty((n, 14))
    slowed = np.zeros((n, 2), dtype=bool)
    ratio = np.zeros((n, 2))
    limiting = np.full((n, 2), -1, dtype=np.int64)
    frame_q, _ = robot.inverse(pts[0], None if quats is None else quats[0], seed, rng)
    if solver is not None and quats is not None:
        frame_q = solver.solve_frame(pts[0], quats[0], frame_q, first=True)
    q[0] = frame_q
    for t in range(1, n):
        prev = q[t - 1]
        if solver is not None and quats is not None:
            cand = solver.solve_frame(pts[t], quats[t], prev, dt=ts[t] - ts[t - 1])
        else:
            cand = prev.copy()
            for k, side in enumerate(SIDES):
                quat = None if quats is None else quats[t, k]
                sol, _ = robot.solve_arm(side, pts[t, k], quat, cand)
                arm = robot.arm_slice(side)
                cand[arm] = sol[arm]
        step = cand - prev
        allowed = vmax * (ts[t] - ts[t - 1])
        for k, side in enumerate(SIDES):
            arm = robot.arm_slice(side)
            ratios = np.abs(step[arm]) / allowed[arm]
            r = float(np.max(ratios))
            ratio[t, k] = r
            if r > 1.0:
                limiting[t, k] = arm.start + int(np.argmax(ratios))
                # Scale the whole step (the same direction in joint space, slower): the arm lags.
                step[arm] /= r * (1.0 + 1e-12)
                slowed[t, k] = True
        q[t] = np.clip(prev + step, lo, hi)

    link_poses = robot.link_poses(q)
    grip_index = [robot.link_names.index(robot.model.grip_links[side]) for side in SIDES]
    achieved = link_poses[:, grip_index, :3]
    error = np.linalg.norm(achieved - pts, axis=2)
    if quats is None:
        orientation_error = np.zeros((n, 2))
    else:
        orientation_error = quat_angle(link_poses[:, grip_index, 3:], quats)
    reachable = (error <= ik.tolerance) & (orientation_error <= ik.angle_tolerance)
    collisions = robot.collisions_along(q, collision_margin) if check_collisions else []
    for arr in (ts, pts, q, achieved, error, orientation_error, reachable, slowed, ratio, limiting, link_poses):
        arr.setflags(write=False)
    return JointTrajectory(
        times=ts,
        q=q,
        targets=pts,
        achieved=achieved,
        error=error,
        orientation_error=orientation_error,
        reachable=reachable,
        slowed=slowed,
        speed_ratio=ratio,
        limiting_joint=limiting,
        joint_names=tuple(robot.model.arm_joints["left"] + robot.model.arm_joints["right"]),
        link_poses=link_poses,
        collisions=collisions,
        method=method,
    )
