"""Replays of the towel fold: a rollout (in memory, or from a run directory's
``rollout_NNN.npz``), a recorded demonstration (``demo_NNN.npz`` + ``demo_NNN.c3d``) and a bare
C3D capture.

A run directory keeps each rollout's joint angles and achieved gripper paths, not the towel, so
the towel is simulated again from them: the simulator is deterministic, so the replayed towel is
the one the rollout produced (its fold quality is checked against the recorded one and the
difference reported). A demonstration's towel is simulated again from its hands' paths, and its
true markers are checked against the recorded ones. The raw capture shown for a rollout is a
fresh simulated capture of its true markers (seeded by ``capture_seed``; a run keeps no raw
capture); a demonstration's is its own C3D file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap import clean, read_c3d
from clothfold.mocap.capture import capture
from clothfold.mocap.recording import Recording
from clothfold.viz.primitives import Primitive, robot_primitives
from clothfold.viz.replay import Replay

__all__ = [
    "cleaned_view",
    "load_c3d",
    "load_demonstration",
    "load_rollout",
    "log_rollout",
    "replay_rollout",
    "table_primitive",
]

#: Table thickness drawn below its top, m (the simulator's table is a top surface).
TABLE_THICKNESS = 0.04


def table_primitive(task: Any) -> Primitive:
    """The towel task's table as a box (its top at ``task.table_top``)."""
    x0, x1 = task.table_near, task.table_near + task.table_depth
    centre = [(x0 + x1) / 2, 0.0, task.table_top - TABLE_THICKNESS / 2]
    size = ((x1 - x0) / 2, task.table_width / 2, TABLE_THICKNESS / 2)
    return Primitive("table", "", "box", size, np.array([*centre, 0.0, 0.0, 0.0, 1.0]), (0.55, 0.42, 0.3, 1.0))


def cleaned_view(recording: Recording, *, n_markers: int = 28, max_jump: float = 0.04) -> dict[str, NDArray]:
    """A raw capture and its cleaning as a replay's fields: ``captured`` (the raw slots),
    ``ghosts`` (raw points no cleaned marker came from), ``cleaned`` and ``filled`` (the method
    per sample, :data:`clothfold.mocap.METHOD_NAMES`)."""
    cleaned = clean(recording, n_markers=n_markers, max_jump=max_jump)
    raw = recording.points
    used = np.zeros(raw.shape[:2], dtype=bool)
    rows, cols = np.nonzero(cleaned.source >= 0)
    used[rows, cleaned.source[rows, cols]] = True
    ghosts = np.isfinite(raw).all(axis=2) & ~used
    return {"captured": raw, "ghosts": ghosts, "cleaned": cleaned.recording.points, "filled": cleaned.methods}


def _fresh_capture(
    times: NDArray, markers: NDArray, positions: NDArray, triangles: NDArray, seed: int | None
) -> dict[str, NDArray]:
    """A new simulated capture of true markers (the demonstrations' capture settings), cleaned
    as a rollout's is; nothing when ``seed`` is ``None``."""
    if seed is None:
        return {}
    from clothfold.tasks.towel.demonstrator import TOWEL_CAPTURE

    cap = capture(
        times, markers, vertices=positions, triangles=triangles, config=TOWEL_CAPTURE, rng=np.random.default_rng(seed)
    )
    return cleaned_view(cap.recording, n_markers=markers.shape[1])


@dataclass(frozen=True)
class _Motion:
    """The two fields of a joint trajectory the towel simulation reads."""

    achieved: NDArray[np.float64]
    link_poses: NDArray[np.float64]


def replay_rollout(
    rollout: Any,
    *,
    task: Any,
    robot: Any,
    name: str = "rollout",
    capture_seed: int | None = 0,
    values: dict[str, float] | None = None,
) -> Replay:
    """A :class:`clothfold.tasks.towel.rollout.Rollout` (executed by ``robot`` in ``task``) as a
    replay; ``capture_seed=None`` leaves out the capture and the cleaning."""
    traj = rollout.trajectory
    cloth = task.cloth()
    fields = _fresh_capture(rollout.times, rollout.markers, rollout.positions, cloth.triangles, capture_seed)
    series = {f"ik_error_{side}_m": traj.error[:, k] for k, side in enumerate(("left", "right"))}
    series |= {f"slowed_{side}": traj.slowed[:, k].astype(float) for k, side in enumerate(("left", "right"))}
    series["reachable"] = traj.reachable.mean(axis=1)
    return Replay(
        name=name,
        times=rollout.times,
        triangles=cloth.triangles,
        positions=rollout.positions,
        markers=rollout.markers,
        targets=rollout.targets,
        achieved=rollout.achieved,
        link_names=tuple(robot.link_names),
        link_poses=traj.link_poses,
        robot=tuple(robot_primitives(robot.model)),
        obstacles=(table_primitive(task),),
        series=series,
        values={"reward": float(rollout.reward), "fold_quality": float(rollout.fold_quality), **(values or {})},
        report=traj.report(),
        **fields,
    )


def log_rollout(
    recorder: Any, rollout: Any, *, task: Any, robot: Any, phase: str = "", capture_seed: int | None = 0
) -> int:
    """Logs an executed rollout into a :class:`clothfold.viz.RunRecorder` as a run goes (the
    per-rollout call of ``towel learn --rerun``): its replay, reward, fold quality and reach.
    Returns its episode index."""
    name = f"{phase} rollout {recorder.episodes}".strip()
    replay = replay_rollout(rollout, task=task, robot=robot, name=name, capture_seed=capture_seed)
    return recorder.episode(
        replay, reward=rollout.reward, fold_quality=rollout.fold_quality, reachable=rollout.reachable_fraction
    )


def load_rollout(
    run: str | Path, index: int | None = None, *, task: Any = None, capture_seed: int | None = 0
) -> Replay:
    """Rollout ``index`` of a towel run directory (default: the best-rewarded one), its towel
    simulated again from the recorded joint angles and achieved gripper paths."""
    from clothfold.robot import Robot, wam_torso
    from clothfold.tasks.towel.demonstrator import TowelTask
    from clothfold.tasks.towel.rollout import action_hands, simulate_towel

    run = Path(run)
    summary = json.loads((run / "summary.json").read_text())
    records = summary["rollouts"]
    k = max(range(len(records)), key=lambda i: records[i]["reward"]) if index is None else index
    if not (isinstance(k, int) and 0 <= k < len(records)):
        raise InvalidArgumentError(f"index: the run has rollouts 0..{len(records) - 1}, got {index!r}", "index")
    task = task or TowelTask()
    data = np.load(run / f"rollout_{k:03d}.npz")
    times, targets = action_hands(data["action"], task.frame_rate)
    with Robot(wam_torso()) as robot:
        motion = _Motion(data["achieved"], robot.link_poses(data["q"]))
        cloth = task.cloth()
        result = simulate_towel(task, cloth, robot, motion, float(times[-1]))  # type: ignore[arg-type]
        names, prims = tuple(robot.link_names), tuple(robot_primitives(robot.model))
    assert result.positions is not None
    record = records[k]
    quality = task.quality(cloth, result.positions[-1])
    fields = _fresh_capture(result.times, result.markers, result.positions, cloth.triangles, capture_seed)
    error = np.linalg.norm(data["achieved"] - targets, axis=2)
    report = (
        f"{record['phase']} rollout {k}: reward {record['reward']:.4f}, fold quality {record['fold_quality']:.4f} "
        f"(replayed: {quality:.4f}); reachable {100 * float(np.mean(data['reachable'])):.1f} %, "
        f"max IK error {1e3 * float(error.max()):.2f} mm, {record.get('collisions', 0)} robot self-contacts"
    )
    return Replay(
        name=f"rollout {k} ({record['phase']})",
        times=result.times,
        triangles=cloth.triangles,
        positions=result.positions,
        markers=result.markers,
        targets=targets,
        achieved=data["achieved"],
        link_names=names,
        link_poses=motion.link_poses,
        robot=prims,
        obstacles=(table_primitive(task),),
        series={
            "ik_error_left_m": error[:, 0],
            "ik_error_right_m": error[:, 1],
            "reachable": data["reachable"].mean(axis=1),
        },
        values={
            "reward": float(record["reward"]),
            "fold_quality": float(record["fold_quality"]),
            "replayed_fold_quality": float(quality),
        },
        report=report,
        **fields,
    )


def load_demonstration(path: str | Path, *, task: Any = None, max_jump: float = 0.04) -> Replay:
    """A recorded demonstration (``demo_NNN.npz`` or ``.c3d``, both beside each other): the
    towel simulated again from the hands' paths, the true markers, the raw capture and its
    cleaning."""
    from clothfold.tasks.towel.demonstrator import TowelTask, simulate_swings

    path = Path(path)
    npz, c3d = path.with_suffix(".npz"), path.with_suffix(".c3d")
    if not npz.exists():
        raise InvalidArgumentError(f"path: no demonstration file {npz}", "path")
    task = task or TowelTask()
    data = np.load(npz)
    (result,) = simulate_swings(task, [data["hands"]])
    assert result.positions is not None
    drift = float(np.nanmax(np.abs(result.markers - data["truth"])))
    fields = cleaned_view(read_c3d(c3d), max_jump=max_jump) if c3d.exists() else {}
    if fields and fields["captured"].shape[0] != result.times.size:
        raise InvalidArgumentError(f"path: {c3d.name} has a different frame count from {npz.name}", "path")
    return Replay(
        name=f"demonstration {path.stem}",
        times=result.times,
        triangles=task.cloth().triangles,
        positions=result.positions,
        markers=result.markers,
        targets=data["hands"],
        obstacles=(table_primitive(task),),
        values={"fold_quality": float(data["quality"])},
        report=f"{path.stem}: fold quality {float(data['quality']):.4f}; replayed markers within {drift:.2e} m",
        **fields,
    )


def load_c3d(path: str | Path, *, n_markers: int = 28, max_jump: float = 0.04) -> Replay:
    """A bare C3D capture: its raw points, the ghosts and gaps the cleaning found, the cleaned
    markers (no cloth mesh, no robot)."""
    rec = read_c3d(path)
    fields = cleaned_view(rec, n_markers=n_markers, max_jump=max_jump)
    filled = fields["filled"]
    report = f"{Path(path).name}: {rec.n_frames} frames, {int(fields['ghosts'].sum())} ghost points removed, " + (
        f"{int(((filled > 0) & (filled < 4)).sum())} marker samples rebuilt, {int((filled == 4).sum())} still missing"
    )
    return Replay(name=Path(path).stem, times=rec.times - rec.times[0], report=report, **fields)
