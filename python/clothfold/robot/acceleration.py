"""The arms' joint acceleration limits, applied to a solved joint path as the robot's controller
would: each joint tracks the IK's joint path, accelerating and braking within its limit and
never faster than its speed limit, so that where the path asks for more the arm lags, then
catches up without overshooting (the time-optimal tracker: the speed towards the reference is
the reference's own speed plus at most what still lets the joint stop on it, its discrete-time √(2 a |gap|)).

Joint acceleration limits of the WAM are not among Barrett's published figures gathered in
``ROBOTS.md`` (the WAM User's Manual gives the DH table and the joint ranges; its speed limits
here are already an assumption): :data:`WAM_ACCELERATION` is a conservative choice, 10 rad/s²
for the four proximal joints and 20 rad/s² for the wrist's three, to be replaced by Barrett's
figures when known.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.robot.description import SIDES
from clothfold.robot.joint_trajectory import JointTrajectory
from clothfold.robot.kinematics import Robot
from clothfold.robot.models import WAM_ACCELERATION

__all__ = ["WAM_ACCELERATION", "limit_acceleration", "track"]


def track(
    reference: NDArray[np.float64], times: NDArray[np.float64], vmax: NDArray[np.float64], amax: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Joint path ``(T, J)`` following ``reference (T, J)`` within the speed and acceleration
    limits ``(J,)``, starting at rest on it; and ``(T, J)`` where a limit held it back."""
    q = np.empty_like(reference)
    held = np.zeros(reference.shape, dtype=bool)
    q[0] = reference[0]
    v = np.zeros(reference.shape[1])
    for t in range(1, reference.shape[0]):
        dt = times[t] - times[t - 1]
        want = (reference[t] - q[t - 1]) / dt
        # Follow the reference's own speed, and close the remaining gap no faster than still
        # lets the joint stop on it (√(2 a |gap|)): no overshoot after a lag.
        v_ref = (reference[t] - reference[t - 1]) / dt
        gap = reference[t] - q[t - 1] - v_ref * dt
        # Braking by a dt each step from speed v covers v²/(2a) + v dt/2: solved for v.
        stop = amax * (np.sqrt(dt * dt / 4.0 + 2.0 * np.abs(gap) / amax) - dt / 2.0)
        closing = np.sign(gap) * np.minimum(np.abs(gap) / dt, stop)
        desired = np.clip(v_ref + closing, -vmax, vmax)
        new = np.clip(desired, v - amax * dt, v + amax * dt)
        held[t] = np.abs(new - want) > 1e-9 * np.maximum(1.0, np.abs(want))
        v = new
        q[t] = q[t - 1] + v * dt
    return q, held


def limit_acceleration(robot: Robot, traj: JointTrajectory, acceleration: ArrayLike) -> JointTrajectory:
    """``traj`` with each arm's joints tracking its solved path within ``acceleration``
    (rad/s², one per arm joint, both arms alike) and the robot's speed limits: the grips'
    achieved paths, errors and reach recomputed by forward kinematics; frames held back are
    added to ``slowed``."""
    a = np.asarray(acceleration, dtype=np.float64)
    if a.shape != (7,) or not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise InvalidArgumentError(f"acceleration: expected 7 finite limits > 0, got {acceleration!r}", "acceleration")
    amax = np.tile(a, 2)
    q, held = track(np.asarray(traj.q), np.asarray(traj.times), robot.velocity_limits, amax)
    lo, hi = robot.joint_limits.T
    q = np.clip(q, lo, hi)
    poses = robot.link_poses(q)
    grip = [robot.link_names.index(robot.model.grip_links[side]) for side in SIDES]
    achieved = poses[:, grip, :3]
    error = np.linalg.norm(achieved - traj.targets, axis=2)
    reachable = (error <= robot.ik.tolerance) & np.asarray(traj.reachable)
    slowed = np.asarray(traj.slowed).copy()
    for k, side in enumerate(SIDES):
        slowed[:, k] |= held[:, robot.arm_slice(side)].any(axis=1)
    for arr in (q, achieved, error, reachable, slowed, poses):
        arr.setflags(write=False)
    return replace(traj, q=q, achieved=achieved, error=error, reachable=reachable, slowed=slowed, link_poses=poses)
