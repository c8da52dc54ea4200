"""Where the towel pipeline spends its time: the demonstrations (simulated in parallel batches),
their cleaning, the imitation layers' fits (k-means, PCA, RBF, the Gaussian expansion), and one
robot rollout broken into its stages (IK, cloth simulation, capture, cleaning, reward), each
the median of ``--repeats`` runs on this machine.

    python benches/towel_bench.py [--demos 16] [--repeats 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from clothfold.learn import KMeansConfig, RBFRegressor, expand, explore, fit_pca
from clothfold.mocap import clean
from clothfold.mocap.capture import capture
from clothfold.registration import reward
from clothfold.robot import Robot, wam_torso
from clothfold.robot.joint_trajectory import solve_trajectory
from clothfold.tasks.towel.demonstrator import TOWEL_CAPTURE, TowelTask
from clothfold.tasks.towel.learning import load_training_set
from clothfold.tasks.towel.record import record_demonstrations
from clothfold.tasks.towel.rollout import RolloutConfig, action_hands, execute, simulate_towel
from clothfold.trajectory import FIXED_FRAMES, to_fixed


def timed(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demos", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    task = TowelTask()
    rows: list[tuple[str, float, str]] = []
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        rec = record_demonstrations(Path(tmp), args.demos, seed=0, task=task, progress=False)
        dt = time.perf_counter() - t0
        rows.append(
            ("demonstrations (simulate + capture + C3D)", dt / len(rec.names), f"per kept demo, {rec.attempts} tried")
        )
        dt, ts = timed(lambda: load_training_set(tmp), 1)
        rows.append(("cleaning + fixed-length vectors", dt / len(rec.names), "per demonstration"))
    rng = np.random.default_rng(0)
    dt, _ = timed(lambda: explore(ts.actions, KMeansConfig(n_clusters=min(10, len(ts.names))), rng=rng), args.repeats)
    rows.append(("k-means (M = 10) on theta", dt, f"{len(ts.names)} actions"))
    dt, pca = timed(lambda: fit_pca(ts.observations, 0.99), args.repeats)
    rows.append(("PCA 99 % of O", dt, f"{pca.n_components} components"))
    z = pca.transform(ts.observations)
    dt, rbf = timed(lambda: RBFRegressor().fit(z, ts.actions), args.repeats)
    rows.append(("RBF fit O -> theta", dt, ""))
    t_index = (FIXED_FRAMES - 1) * (ts.observations.shape[1] // FIXED_FRAMES)
    dt, _ = timed(
        lambda: expand(
            z, rbf.predict, lambda q: pca.inverse(q)[:, t_index], float(ts.durations[0]), n=5, epsilon=0.2, rng=rng
        ),
        args.repeats,
    )
    rows.append(("Gaussian expansion, l = 5", dt, ""))

    action = ts.actions[0]
    with Robot(wam_torso()) as robot:
        times, targets = action_hands(action, task.frame_rate)
        dt, traj = timed(lambda: solve_trajectory(robot, targets, times, orientation=None, rng=rng), args.repeats)
        rows.append(("rollout: IK (both arms, 120 Hz)", dt, f"{len(times)} frames"))
        cloth = task.cloth()
        dt, result = timed(lambda: simulate_towel(task, cloth, robot, traj, float(times[-1])), args.repeats)
        rows.append(("rollout: cloth simulation (robot colliders)", dt, f"{cloth.positions.shape[0]} particles"))
        dt, cap = timed(
            lambda: capture(
                result.times,
                result.markers,
                vertices=result.positions,
                triangles=cloth.triangles,
                config=TOWEL_CAPTURE,
                rng=rng,
            ),
            args.repeats,
        )
        rows.append(("rollout: simulated capture", dt, "8 cameras"))
        dt, _ = timed(lambda: clean(cap.recording, n_markers=28, max_jump=0.04), args.repeats)
        rows.append(("rollout: cleaning", dt, ""))
        final = to_fixed(result.times, result.markers)[-1, 1:].reshape(-1, 3)
        dt, _ = timed(lambda: reward(ts.finals, final), args.repeats)
        rows.append(("rollout: reward (ICP against every final frame)", dt, f"{len(ts.names)} frames"))
        dt, _ = timed(lambda: execute(task, robot, action, ts.finals, rng=rng, config=RolloutConfig()), args.repeats)
        rows.append(("rollout: all of it (execute)", dt, "captured"))
    print("| stage | seconds | |\n|---|---|---|")
    for name, seconds, note in rows:
        print(f"| {name} | {seconds:.3f} | {note} |")


if __name__ == "__main__":
    main()
