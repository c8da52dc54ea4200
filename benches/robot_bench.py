"""Benchmark: a 5 s dual-arm path at 120 Hz (600 frames, both arms) through inverse kinematics.

Compares clothfold's PyBullet tracking IK and the closed-form WAM IK (J3 sampled) with ikpy
(the peer: scipy-optimised IK on the same URDF chain, one arm at a time, seeded from the previous
frame). Prints the wall time of the whole path, per arm-frame, the errors, and the ratios.

    python benches/robot_bench.py [--ikpy-frames N]

The floor is the whole 600-frame two-arm path in <= 0.5 s.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from clothfold.robot import Robot, wam_torso
from clothfold.robot.joint_trajectory import solve_trajectory

FRAMES, DURATION = 600, 5.0


def swing_path(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Both hands swing forward and down and back, as when laying a towel (a smooth path)."""
    times = np.linspace(0.0, DURATION, FRAMES)
    phase = 2 * np.pi * times / DURATION
    start = np.array([[0.6, 0.3, 1.3], [0.6, -0.3, 1.3]])
    offset = np.stack([0.2 * np.sin(phase), 0.03 * np.sin(2 * phase), -0.15 * (1 - np.cos(phase))], -1)
    return start + offset[:, None, :], times


def timed(fn, repeats: int = 3):
    """Best of ``repeats``: (wall seconds, CPU seconds of this process, result)."""
    best, best_cpu, out = np.inf, np.inf, None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best, best_cpu, out


def ikpy_path(robot: Robot, targets: np.ndarray, frames: int) -> tuple[float, float, np.ndarray]:
    """ikpy on the first ``frames`` frames, both arms, position only, seeded from the previous frame."""
    from ikpy.chain import Chain

    with tempfile.TemporaryDirectory() as tmp:
        path = robot.model.write(Path(tmp) / "wam.urdf")
        chains = []
        for side in ("left", "right"):
            base = ["world", "world_torso", "torso", f"{side}_base_mount", f"{side}_base"]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                probe = Chain.from_urdf_file(str(path), base_elements=base)
                mask = [link.joint_type == "revolute" for link in probe.links]
                chains.append((Chain.from_urdf_file(str(path), base_elements=base, active_links_mask=mask), mask))
    seeds = [np.zeros(len(mask)) for _, mask in chains]
    q0 = robot.inverse(targets[0])[0]
    for k, (_, mask) in enumerate(chains):
        seeds[k][np.array(mask)] = q0[7 * k : 7 * k + 7]
    t0, c0 = time.perf_counter(), time.process_time()
    for t in range(frames):
        for k, (chain, _) in enumerate(chains):
            seeds[k] = chain.inverse_kinematics(targets[t, k], initial_position=seeds[k])
    elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
    q = robot.neutral
    for k, (_, mask) in enumerate(chains):
        q[7 * k : 7 * k + 7] = seeds[k][np.array(mask)]
    errors = np.linalg.norm(robot.forward(q) - targets[frames - 1], axis=1)
    return elapsed, cpu, errors


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ikpy-frames", type=int, default=FRAMES, help="frames solved by ikpy (time scaled to 600)")
    args = parser.parse_args()
    with Robot(wam_torso()) as robot:
        targets, times = swing_path(robot)
        rows = []
        for label, method, orientation in (
            ("pybullet IK, position", "numerical", None),
            ("pybullet IK, pinch down", "numerical", "down"),
            ("closed-form WAM IK, pinch down", "analytic", "down"),
        ):
            secs, cpu, result = timed(
                lambda m=method, o=orientation: solve_trajectory(
                    robot, targets, times, orientation=o, method=m, check_collisions=False
                )
            )
            rows.append((label, secs, cpu, float(np.median(result.error)), float(result.error.max())))
        secs_col, cpu_col, _ = timed(lambda: solve_trajectory(robot, targets, times, orientation="down"))
        n = max(1, min(args.ikpy_frames, FRAMES))
        ikpy_secs, ikpy_cpu, ikpy_err = ikpy_path(robot, targets, n)
        ikpy_full, ikpy_cpu_full = ikpy_secs * FRAMES / n, ikpy_cpu * FRAMES / n
        load = os.getloadavg()[0]
        print(f"path: {FRAMES} frames at {FRAMES / DURATION:.0f} Hz, both arms of the dual-WAM torso")
        print(f"machine: {os.cpu_count()} cores, load average {load:.2f} (wall time inflates when it exceeds them)")
        print(
            f"{'solver':34s} {'wall s':>7s} {'cpu s':>7s} {'cpu us/arm-frame':>17s} {'median mm':>10s}"
            f" {'max mm':>8s} {'ikpy/this (cpu)':>16s}"
        )
        for label, secs, cpu, med, worst in rows:
            print(
                f"{label:34s} {secs:7.3f} {cpu:7.3f} {1e6 * cpu / (2 * FRAMES):17.1f} {1e3 * med:10.4f}"
                f" {1e3 * worst:8.4f} {ikpy_cpu_full / cpu:16.1f}"
            )
        print(
            f"{'ikpy 4.2.1, position' + (f' ({n} frames, scaled)' if n < FRAMES else ''):34s} {ikpy_full:7.2f}"
            f" {ikpy_cpu_full:7.2f} {1e6 * ikpy_cpu_full / (2 * FRAMES):17.1f} {'':>10s} {1e3 * ikpy_err.max():8.4f}"
            f" {1.0:16.1f}   (max = last frame)"
        )
        print(
            f"pybullet IK pinch down incl. collision checks of every frame: {secs_col:.3f} s wall, {cpu_col:.3f} s cpu"
        )
        for label, secs, cpu, _, _ in rows:
            verdict = "met" if cpu <= 0.5 else "NOT met"
            print(f"floor (whole path <= 0.5 s), {label}: {verdict} ({cpu:.3f} s cpu, {secs:.3f} s wall)")


if __name__ == "__main__":
    main()
