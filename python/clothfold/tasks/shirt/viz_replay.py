"""Replays of the sleeve fold on the chest: an episode's controls played again in the shirt task
(the simulator is deterministic, so the replay is the episode), and a shirt run directory's
last episode (``summary.json``'s ``final_controls``).

The scene holds the shirt, the chest pad and Baxter's torso (the obstacles the simulator has),
the right hand's path (the hand is a point that carries the held shoulder), the seven shirt
markers and the tracked marker's distance from its goal.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from clothfold.exceptions import InvalidArgumentError
from clothfold.viz.primitives import Primitive
from clothfold.viz.replay import Replay

__all__ = ["load_shirt_run", "replay_shirt_episode", "scene_obstacles"]

_COLOURS = {"chest_pad": (0.35, 0.45, 0.6, 1.0)}


def scene_obstacles(scene: Any) -> tuple[Primitive, ...]:
    """A simulator :class:`clothfold.sim.Scene`'s primitive obstacles (capsules, boxes, spheres)
    at their first pose, as fixed primitives."""
    out = []
    for i, obstacle in enumerate(scene.obstacles):
        if obstacle.kind not in ("capsule", "box", "sphere"):
            continue
        name = obstacle.name or f"obstacle_{i}"
        rgba = _COLOURS.get(name, (0.62, 0.62, 0.66, 1.0))
        out.append(Primitive(name, "", obstacle.kind, tuple(obstacle.size), np.asarray(obstacle.poses[0]), rgba))
    names = [p.name for p in out]
    return tuple(replace(p, name=f"{p.name}_{i}") if names.count(p.name) > 1 else p for i, p in enumerate(out))


def replay_shirt_episode(task: Any, controls: ArrayLike, *, name: str = "shirt episode") -> Replay:
    """Plays ``controls (n, 4)`` in ``task`` (a :class:`clothfold.tasks.shirt.ShirtTask`) and
    returns every simulated frame as a replay."""
    from clothfold.tasks.shirt.task import TRACKED_FRONT

    u = np.asarray(controls, dtype=np.float64)
    if u.ndim != 2 or u.shape[1] != 4 or not 1 <= len(u) <= task.config.n_moves:
        raise InvalidArgumentError(
            f"controls: expected (n, 4) with 1 <= n <= {task.config.n_moves}, got {u.shape}", "controls"
        )
    episode = task.reset(record_frames=True)
    hand = [episode.hand.copy()]
    per = round(task.config.step_seconds * task.config.chest.frame_rate)
    for control in u:
        start = episode.hand.copy()
        rec = episode.move(control)
        s = np.arange(1, per + 1) / per
        hand.extend(start + s[:, None] * (rec.hand - start))
    positions = np.asarray(episode.frames)
    garment = task.scene.garment
    tri = garment.triangles[garment.markers.triangles]
    markers = np.einsum("kj,tkjd->tkd", garment.markers.weights, positions[:, tri])
    goal = task.goal_markers[TRACKED_FRONT]
    distance = np.linalg.norm(markers[:, TRACKED_FRONT] - goal, axis=1)
    times = np.arange(len(positions)) / task.config.chest.frame_rate
    e_m = float(episode.e_m())
    return Replay(
        name=name,
        times=times,
        triangles=garment.triangles,
        positions=positions,
        markers=markers,
        targets=np.asarray(hand)[:, None, :],
        obstacles=scene_obstacles(task.scene.scene),
        series={"tracked_marker_to_goal_m": distance},
        values={"E_m": e_m},
        camera=(14.0, -28.0),
        report=f"{name}: {len(u)} moves, E_m {e_m:.4f} m (tracked marker to its goal at the end)",
    )


def load_shirt_run(run: str | Path) -> Replay:
    """The last episode of a shirt run directory (``summary.json`` from ``clothfold shirt
    learn``), played again in the task the run's settings describe."""
    from clothfold.tasks.shirt.task import ShirtTask, TaskConfig, default_task

    summary = json.loads((Path(run) / "summary.json").read_text())
    controls = summary.get("final_controls")
    if not controls:
        raise InvalidArgumentError(f"run: {run} holds no final_controls to replay", "run")
    settings = summary.get("settings", {}).get("task", {})
    known = {k: v for k, v in settings.items() if k in TaskConfig.__dataclass_fields__}
    config = replace(TaskConfig(), **known)
    task = default_task() if config == TaskConfig() else ShirtTask(config)
    episodes = summary.get("episodes")
    replay = replay_shirt_episode(task, controls, name=f"{summary.get('method', 'shirt')} episode {episodes}")
    recorded = summary.get("final_E_m")
    if recorded is not None:
        values = {**replay.values, "recorded_E_m": float(recorded)}
        replay = replace(replay, values=values, report=f"{replay.report}; recorded E_m {float(recorded):.4f} m")
    return replay
