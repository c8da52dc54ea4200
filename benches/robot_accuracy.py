"""IK accuracy on random reachable targets: forward kinematics of random in-limit configurations.

For each robot, N random configurations of both arms give grip targets; the IK solves them
from the neutral seed with random restarts (position only, then full pose), and the fraction
within 1 mm (and 0.01 rad) is printed with the error percentiles.

    python benches/robot_accuracy.py [--n 500]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from clothfold.robot import Robot, baxter, wam_torso


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=500, help="random configurations per robot")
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


if __name__ == "__main__":
    main()
