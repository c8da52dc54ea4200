"""The main job's video: the best rollout, then the scripted finishing motion, as one replay.

The finishing motion is scripted for the held corners in Cartesian space; here the robot
follows it (the trajectory IK, seeded from the rollout's last pose, position only), so the arms
are drawn through it too, and how well they follow is in the replay's series and report.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from clothfold.tasks.towel.viz_replay import replay_rollout
from clothfold.viz.replay import Replay
from clothfold.viz.video import VideoResult, write_video

__all__ = ["finishing_replay", "write_demo_video"]


def _markers(cloth: Any, positions: np.ndarray) -> np.ndarray:
    """The cloth's markers ``(T, K, 3)`` on its particles ``(T, N, 3)`` (barycentric points)."""
    tri = cloth.triangles[cloth.markers.triangles]
    return np.einsum("kj,tkjd->tkd", cloth.markers.weights, positions[:, tri])


def finishing_replay(rollout: Any, finish: Any, *, task: Any, robot: Any, name: str = "best rollout") -> Replay:
    """A towel rollout followed by its finishing motion (:func:`clothfold.tasks.towel.finishing.finish_fold`
    run from the rollout's final state), the robot following the finishing path."""
    from clothfold.robot import solve_trajectory

    first = replay_rollout(rollout, task=task, robot=robot, name=name, capture_seed=None)
    rate = task.frame_rate
    extra = finish.positions[1:]  # its frame 0 is the rollout's last
    n = len(extra)
    held = np.concatenate([finish.path[1:], np.repeat(finish.path[-1:], max(n - len(finish.path) + 1, 0), axis=0)])
    grips = held[:n] - finish.path[0] + rollout.achieved[-1]  # the corners' path moved onto the grippers
    times = rollout.times[-1] + np.arange(1, n + 1) / rate
    traj = solve_trajectory(
        robot, grips, times, orientation=None, seed=rollout.trajectory.q[-1], rng=np.random.default_rng(0)
    )
    cloth = task.cloth()
    error = np.linalg.norm(traj.achieved - grips, axis=2)
    sides = ("left", "right")
    series = {
        f"ik_error_{s}_m": np.concatenate([first.series[f"ik_error_{s}_m"], error[:, k]]) for k, s in enumerate(sides)
    }
    assert first.positions is not None and first.markers is not None and first.targets is not None
    return replace(
        first,
        name=f"{name} + finishing",
        times=np.concatenate([first.times, times]),
        positions=np.concatenate([first.positions, extra]),
        markers=np.concatenate([first.markers, _markers(cloth, extra)]),
        targets=np.concatenate([first.targets, grips]),
        achieved=np.concatenate([rollout.achieved, traj.achieved]),
        link_poses=np.concatenate([rollout.trajectory.link_poses, traj.link_poses]),
        series=series,
        values={**first.values, "fold_error_m": float(finish.fold_error)},
        report=f"rollout:\n{first.report}\nfinishing:\n{traj.report()}",
    )


def write_demo_video(
    rollout: Any,
    finish: Any,
    path: str | Path,
    *,
    task: Any,
    robot: Any = None,
    name: str = "best rollout",
    **options: Any,
) -> VideoResult:
    """Writes the 1280 × 720 video of a rollout and its finishing motion (MP4, or GIF without
    ffmpeg; ``options`` go to :func:`clothfold.viz.write_video`); opens its own robot when
    ``robot`` is ``None``."""
    if robot is None:
        from clothfold.robot import Robot, wam_torso

        with Robot(wam_torso()) as own:
            replay = finishing_replay(rollout, finish, task=task, robot=own, name=name)
    else:
        replay = finishing_replay(rollout, finish, task=task, robot=robot, name=name)
    return write_video(replay, path, **options)
