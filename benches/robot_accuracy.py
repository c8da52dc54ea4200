"""IK accuracy on random reachable targets: forward kinematics of random in-limit configurations.

For each robot, N random configurations of both arms give grip targets; the IK solves them
from the neutral seed with random restarts (position only, then full pose), and the fraction
within 1 mm (and 0.01 rad) is printed with the error percentiles.

Then smooth paths: random smooth joint paths of both arms (2 s at 120 Hz, joint speeds below
half their limits), their forward kinematics as targets, tracked frame by frame.

    python benches/robot_accuracy.py [--n 500] [--paths 10]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from clothfold.robot import Robot, baxter, wam_torso
from clothfold.robot.joint_trajectory import solve_trajectory


def smooth_joint_path(robot: Robot, rng: np.random.Generator, frames: int = 241, duration: float = 2.0) -> np.ndarray:
    """A smooth in-limit joint path of both arms, speeds below half the limits."""
    lo, hi = robot.joint_limits.T
    t = np.linspace(0.0, duration, frames)[:, None]
    centre = robot.neutral + rng.uniform(-0.3, 0.3, 14)
    amp = rng.uniform(0.1, 0.4, 14)
    omega = np.minimum(2 * np.pi / duration, 0.5 * robot.velocity_limits / amp)
    return np.clip(centre + amp * np.sin(omega * t + rng.uniform(0, 2 * np.pi, 14)), lo + 0.05, hi - 0.05)


def paths(n: int) -> None:
    print(f"\n{'robot':10s} {'paths':>6s} {'kind':>22s} {'frames <= 1 mm':>15s} {'max mm':>9s} {'slowed':>7s}")
    for name, build in (("wam_torso", wam_torso), ("baxter", baxter)):
        with Robot(build()) as robot:
            cases = [("position, numerical", None, "numerical"), ("pose, numerical", "pose", "numerical")]
            if name == "wam_torso":
                cases.append(("pose, closed form", "pose", "analytic"))
            for label, kind, method in cases:
                rng = np.random.default_rng(7)
                ok, worst, slowed, total = 0, 0.0, 0, 0
                for _ in range(n):
                    q_path = smooth_joint_path(robot, rng)
                    times = np.linspace(0.0, 2.0, len(q_path))
                    poses = np.array([robot.grip_poses(q) for q in q_path])
                    result = solve_trajectory(
                        robot, poses[:, :, :3], times, orientation=None if kind is None else poses[:, :, 3:],
                        method=method, seed=q_path[0], check_collisions=False,
                    )  # fmt: skip
                    ok += int(result.reachable.sum())
                    total += result.reachable.size
                    worst = max(worst, float(result.error.max()))
                    slowed += int(result.slowed.sum())
                print(f"{name:10s} {n:6d} {label:>22s} {100 * ok / total:14.2f}% {1e3 * worst:9.3f} {slowed:7d}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=500, help="random configurations per robot")
    parser.add_argument("--paths", type=int, default=10, help="random smooth paths per robot and solver")
    args = parser.parse_args()
    print(
        f"{'robot':10s} {'targets':>8s} {'kind':>9s} {'<= 1 mm':>8s} {'median mm':>10s} {'p99 mm':>8s}"
        f" {'max mm':>8s} {'ms/frame':>9s}"
    )
    for name, build in (("wam_torso", wam_torso), ("baxter", baxter)):
        with Robot(build()) as robot:
            rng = np.random.default_rng(2026)
            for kind in ("position", "pose"):
                errors, angles = [], []
                t0 = time.perf_counter()
                for _ in range(args.n):
                    q_true = robot.random_configuration(rng)
                    poses = robot.grip_poses(q_true)
                    orientation = poses[:, 3:] if kind == "pose" else None
                    q, err = robot.inverse(poses[:, :3], orientation, rng=rng)
                    errors.extend(err)
                    if kind == "pose":
                        got = robot.grip_poses(q)[:, 3:]
                        angles.extend(2 * np.arccos(np.clip(np.abs(np.sum(got * poses[:, 3:], axis=1)), 0, 1)))
                elapsed = time.perf_counter() - t0
                e = np.array(errors)
                ok = e <= 1e-3
                if kind == "pose":
                    ok &= np.array(angles) <= robot.ik.angle_tolerance
                print(
                    f"{name:10s} {len(e):8d} {kind:>9s} {100 * ok.mean():7.2f}% {1e3 * np.median(e):10.5f}"
                    f" {1e3 * np.percentile(e, 99):8.4f} {1e3 * e.max():8.3f} {1e3 * elapsed / args.n:9.2f}"
                )

    paths(args.paths)


if __name__ == "__main__":
    main()
