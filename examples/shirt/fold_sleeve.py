"""The sleeve fold on Baxter's chest learnt by PILCO with the marker term (small, fixed seed).

Builds the scene and the teacher's demonstration, runs PILCO for at most six episodes (one random,
then learnt), writes the E_m-per-episode plot and an animation of the last episode, and prints
one line per episode, then a summary line:
``episodes <N or none> success <bool> final_E_m <m> best_E_m <m> teacher_replay_E_m <m>``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from clothfold.learn.gp import GPConfig
from clothfold.tasks.shirt.pilco import ShirtPilcoConfig, run_shirt_pilco
from clothfold.tasks.shirt.task import TRACKED_FRONT, default_task, teacher_controls
from clothfold.viz.shirt import e_m_figure, fold_animation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/fold_sleeve"))
    args = parser.parse_args()
    task = default_task()
    replay = task.reset()
    for u in teacher_controls(task.config):
        replay.move(u)
    config = ShirtPilcoConfig(max_episodes=6, policy_iterations=20, n_basis=5, gp=GPConfig(max_iterations=60))
    run = run_shirt_pilco(task, config, seed=3, log=print)
    summary = {"method": run.method, "seed": run.seed, "E_m": run.e_m}
    e_m_figure([summary], args.out / "e_m.png", task.config.success_threshold)
    last = task.reset(record_frames=True)
    for u in run.final_controls:
        last.move(u)
    g = task.scene.garment
    frames = np.array(last.frames)
    tri = g.triangles[g.markers.triangles]
    markers = np.einsum("kj,tkjd->tkd", g.markers.weights, frames[:, tri])
    fold_animation(frames, g.triangles, args.out / "fold_sleeve.gif", markers, task.goal_markers[TRACKED_FRONT])
    n = run.episodes
    print(
        f"episodes {n if n is not None else 'none'} success {n is not None} final_E_m {run.e_m[-1]:.4f} "
        f"best_E_m {min(run.e_m):.4f} teacher_replay_E_m {replay.e_m():.4f}"
    )


if __name__ == "__main__":
    main()
