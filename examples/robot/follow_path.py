"""Follow a dual-arm towel swing with the dual-WAM torso, and draw the pose at the bottom of it.

Both hands start high in front of the torso, holding the towel's two corners 0.6 m apart, swing
forward and down, and pull back a little as the towel would land, in 1.5 s at 120 Hz. The path
is solved twice, with PyBullet's numerical IK and with the closed-form WAM IK (J3 sampled),
with the pinch pointing down; the errors, the frames slowed by the joint speed limits and the
collisions are printed, and the pose at the farthest reach is rendered to a PNG with PyBullet's
software renderer.

Run: python examples/robot/follow_path.py [--out robot_follow_path.png]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from clothfold.robot import Robot, wam_torso
from clothfold.robot.joint_trajectory import solve_trajectory
from clothfold.robot.render import Camera, render_pose, save_png


def swing(rng: np.random.Generator, rate: float = 120.0, duration: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """The two grip targets ``(T, 2, 3)`` of a forward-down swing, with 0.3 mm of hand tremor."""
    times = np.arange(0.0, duration + 1e-9, 1.0 / rate)
    s = 0.5 - 0.5 * np.cos(np.pi * times / duration)  # 0 -> 1, smooth at both ends
    x = 0.5 + 0.2 * np.sin(np.pi * s) - 0.05 * s
    z = 1.35 - 0.3 * s
    y = 0.3 - 0.03 * np.sin(np.pi * s)  # the hands draw in slightly as the towel sags
    left = np.column_stack([x, y, z])
    right = left * [1.0, -1.0, 1.0]
    path = np.stack([left, right], axis=1)
    return path + rng.normal(0.0, 3e-4, path.shape), times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="robot_follow_path.png", help="PNG of the pose at the farthest reach")
    args = parser.parse_args()
    rng = np.random.default_rng(2011)
    targets, times = swing(rng)
    with Robot(wam_torso()) as robot:
        results = {}
        for method in ("numerical", "analytic"):
            t0 = time.perf_counter()
            results[method] = solve_trajectory(robot, targets, times, orientation="down", method=method)
            elapsed = time.perf_counter() - t0
            print(f"{method} IK ({elapsed:.2f} s):")
            print("  " + results[method].report().replace("\n", "\n  "))
        farthest = int(np.argmax(targets[:, 0, 0]))
        best = results["numerical"]
        camera = Camera(target=(0.45, 0.0, 1.0), distance=2.4, yaw=125.0, pitch=-18.0)
        image = render_pose(robot, best.q[farthest], camera=camera, markers=targets[farthest])
        path = save_png(image, args.out)
        print(f"pose at t = {times[farthest]:.3f} s written to {path}")
    num, ana = results["numerical"], results["analytic"]
    print(
        f"follow_path: {len(times)} frames x 2 arms, reachable {100 * num.reachable.mean():.1f} % / "
        f"{100 * ana.reachable.mean():.1f} %, max error {1e3 * num.error.max():.3f} / {1e3 * ana.error.max():.3f} mm "
        f"(numerical / closed-form), slowed frames {int(num.slowed.sum())} / {int(ana.slowed.sum())}, "
        f"collisions {len(num.collisions)} / {len(ana.collisions)}"
    )


if __name__ == "__main__":
    main()
