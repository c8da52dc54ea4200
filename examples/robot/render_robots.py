"""Render both generated robots at their neutral poses with PyBullet's software renderer.

Writes ``wam_torso.png`` and ``baxter.png`` (the README's pictures) into ``--out-dir``: the
primitive collision shapes are drawn, as they are also what the cloth simulator collides with.

Run: python examples/robot/render_robots.py [--out-dir docs/img]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from clothfold.robot import Robot, baxter, wam_torso
from clothfold.robot.render import Camera, render_pose, save_png


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", default="docs/img", help="folder for the two PNG files")
    args = parser.parse_args()
    out = Path(args.out_dir)
    written = []
    views = {
        "wam_torso": (wam_torso, Camera(target=(0.35, 0.0, 1.05), distance=2.6, yaw=125.0, pitch=-18.0)),
        "baxter": (baxter, Camera(target=(0.3, 0.0, 1.15), distance=2.6, yaw=120.0, pitch=-20.0)),
    }
    for name, (build, camera) in views.items():
        with Robot(build()) as robot:
            image = render_pose(robot, robot.neutral, camera=camera, markers=robot.forward(robot.neutral))
            written.append(save_png(image, out / f"{name}.png"))
            ink = float(np.mean(image.sum(axis=2) < 3 * 250))
            print(
                f"{name}: {len(robot.link_names)} links, {image.shape[1]}x{image.shape[0]} px, {100 * ink:.1f} % drawn"
            )
    print(f"render_robots: wrote {len(written)} PNG files to {out}")


if __name__ == "__main__":
    main()
