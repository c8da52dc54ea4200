"""Rerun recordings (``.rrd``) of replays and of whole learning runs (rerun-sdk, the ``[viz]``
extra).

One replay is logged under one entity root (``world`` by default), on the timeline ``time``
(seconds from the episode's start):

- ``{root}/cloth``: the towel or shirt as a triangle mesh, its vertices per frame;
- ``{root}/robot/{link}``: each link frame (a transform with axes, per frame), and under it
  ``{root}/robot/{link}/{shape}``: its collision primitives (capsules, boxes, spheres);
- ``{root}/obstacles/{name}``: the table, the chest pad, Baxter's torso;
- ``{root}/grippers/targets`` and ``{root}/grippers/achieved``: the paths asked for and
  followed (``paths`` the whole path, ``now`` the current point);
- ``{root}/markers/true``, ``{root}/markers/captured`` (raw points, ghosts red),
  ``{root}/markers/ghosts``, ``{root}/markers/cleaned`` (coloured by the cleaning's method) and
  ``{root}/markers/gaps`` (the rebuilt samples);
- ``{root}/series/{name}``: per-frame time series (IK error per arm, marker to goal);
- ``{root}/summary``: the results and reports as text.

:class:`RunRecorder` logs a learning run as it goes: each episode under
``episodes/{index:03d}`` on ``time`` and on ``run_time`` (seconds since the run's first
episode, episodes one after another, each cleared from ``run_time`` when it ends), and the
run's per-episode results (``run/{name}``: reward, fold quality, E_m) on the sequence timeline
``episode`` and on ``run_time``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import ClothfoldError, InvalidArgumentError
from clothfold.viz.primitives import vertex_normals
from clothfold.viz.replay import Replay

__all__ = ["METHOD_COLOURS", "RunRecorder", "import_rerun", "log_replay"]

#: Colours (RGB 0-255) of the cleaned markers by the cleaning's method, in METHOD_NAMES order.
METHOD_COLOURS = np.array([[40, 110, 220], [255, 140, 0], [170, 60, 200], [230, 200, 20], [0, 0, 0]], np.uint8)
_GRIP_COLOURS = {"targets": (230, 60, 60), "achieved": (30, 170, 90)}


def import_rerun() -> ModuleType:
    """The ``rerun`` module, or :class:`ClothfoldError` saying how to install it."""
    try:
        import rerun
    except ImportError as exc:
        raise ClothfoldError("rerun-sdk is not installed: pip install 'clothfold[viz]'") from exc
    return rerun


def _rgb(rgba: tuple[float, ...]) -> list[int]:
    return [round(255 * c) for c in rgba[:3]]


def _points(positions: NDArray[np.float64]) -> tuple[NDArray[np.float64], list[int]]:
    """The finite points of ``(T, K, 3)``, flattened, and how many each frame has."""
    ok = np.isfinite(positions).all(axis=2)
    return positions[ok], ok.sum(axis=1).tolist()


class _Logger:
    """Logs one replay into a recording stream under ``root``."""

    def __init__(self, rr: ModuleType, stream: Any, replay: Replay, root: str, offset: float | None) -> None:
        self.rr, self.stream, self.replay, self.root, self.offset = rr, stream, replay, root, offset
        times = np.asarray(replay.times, dtype=np.float64)
        self.indexes = [rr.TimeColumn("time", duration=times)]
        if offset is not None:
            self.indexes.append(rr.TimeColumn("run_time", duration=times + offset))

    def fixed(self, path: str, *components: Any) -> None:
        """Logs what does not change: static for a lone replay, else at the episode's start (so
        that :class:`RunRecorder` can clear it when the episode ends)."""
        if self.offset is None:
            self.stream.log(f"{self.root}/{path}", *components, static=True)
            return
        self.stream.set_time("time", duration=float(self.replay.times[0]))
        self.stream.set_time("run_time", duration=float(self.replay.times[0] + self.offset))
        self.stream.log(f"{self.root}/{path}", *components)

    def columns(self, path: str, columns: Any, lengths: list[int] | None = None) -> None:
        cols = columns.partition(lengths) if lengths is not None else columns
        self.stream.send_columns(f"{self.root}/{path}", indexes=self.indexes, columns=cols)

    def primitive(self, path: str, prim: Any, pose: NDArray[np.float64] | None) -> None:
        """A primitive in its link frame (``pose`` the shape frame in it, or in the world)."""
        rr = self.rr
        quat = rr.Quaternion(xyzw=pose[3:]) if pose is not None else None
        centre = pose[:3] if pose is not None else [0.0, 0.0, 0.0]
        colour = [_rgb(prim.rgba)]
        if prim.kind == "box":
            shape = rr.Boxes3D(
                half_sizes=[prim.size], centers=[centre], quaternions=[quat], colors=colour, fill_mode="solid"
            )
        elif prim.kind == "sphere":
            shape = rr.Ellipsoids3D(half_sizes=[[prim.size[0]] * 3], centers=[centre], colors=colour, fill_mode="solid")
        else:
            r, length = prim.size
            # rerun's capsule starts at its origin and runs along +z; ours is centred.
            shape = rr.Transform3D(translation=centre, quaternion=quat)
            self.fixed(path, shape)
            self.fixed(
                f"{path}/capsule",
                rr.Capsules3D(
                    lengths=[length], radii=[r], translations=[[0, 0, -length / 2]], colors=colour, fill_mode="solid"
                ),
            )
            return
        self.fixed(path, shape)

    def scene(self) -> None:
        rr, rp = self.rr, self.replay
        for prim in rp.obstacles:
            self.primitive(f"obstacles/{prim.name}", prim, np.asarray(prim.local_pose))
        if rp.link_poses is not None:
            for i, link in enumerate(rp.link_names):
                poses = rp.link_poses[:, i]
                self.columns(
                    f"robot/{link}",
                    rr.Transform3D.columns(translation=poses[:, :3], quaternion=poses[:, 3:]),
                )
                self.fixed(f"robot/{link}", rr.TransformAxes3D(axis_length=0.06))
            for prim in rp.robot:
                self.primitive(f"robot/{prim.link}/{prim.name.replace('#', '_')}", prim, np.asarray(prim.local_pose))

    def cloth(self) -> None:
        rr, rp = self.rr, self.replay
        if rp.positions is None or rp.triangles is None:
            return
        tri = np.asarray(rp.triangles, dtype=np.uint32)
        self.fixed(
            "cloth",
            rr.Mesh3D.from_fields(triangle_indices=tri, albedo_factor=[90, 150, 220], face_rendering="DoubleSided"),
        )
        t, n = rp.positions.shape[:2]
        normals = vertex_normals(rp.positions, np.asarray(rp.triangles))
        cols = rr.Mesh3D.columns(vertex_positions=rp.positions.reshape(-1, 3), vertex_normals=normals.reshape(-1, 3))
        self.columns("cloth", cols, [n] * t)

    def paths(self) -> None:
        rr, rp = self.rr, self.replay
        for kind in ("targets", "achieved"):
            path = getattr(rp, kind)
            if path is None:
                continue
            colour = _GRIP_COLOURS[kind]
            strips = [path[:, h] for h in range(path.shape[1])]
            self.fixed(f"grippers/{kind}/paths", rr.LineStrips3D(strips, radii=0.003, colors=colour))
            flat, lengths = _points(path)
            self.columns(f"grippers/{kind}/now", rr.Points3D.columns(positions=flat), lengths)
            self.fixed(f"grippers/{kind}/now", rr.Points3D.from_fields(radii=0.015, colors=colour))

    def markers(self) -> None:
        rr, rp = self.rr, self.replay
        if rp.markers is not None:
            flat, lengths = _points(rp.markers)
            self.columns("markers/true", rr.Points3D.columns(positions=flat), lengths)
            self.fixed("markers/true", rr.Points3D.from_fields(radii=0.006, colors=(20, 20, 20)))
        if rp.captured is not None:
            flat, lengths = _points(rp.captured)
            self.columns("markers/captured", rr.Points3D.columns(positions=flat), lengths)
            self.fixed("markers/captured", rr.Points3D.from_fields(radii=0.005, colors=(150, 150, 150)))
            if rp.ghosts is not None:
                ghosts = np.where(rp.ghosts[..., None], rp.captured, np.nan)
                flat, lengths = _points(ghosts)
                self.columns("markers/ghosts", rr.Points3D.columns(positions=flat), lengths)
                self.fixed("markers/ghosts", rr.Points3D.from_fields(radii=0.012, colors=(230, 30, 30)))
        if rp.cleaned is not None:
            methods = rp.filled if rp.filled is not None else np.zeros(rp.cleaned.shape[:2], np.uint8)
            ok = np.isfinite(rp.cleaned).all(axis=2)
            colours = METHOD_COLOURS[methods[ok]]
            cols = rr.Points3D.columns(positions=rp.cleaned[ok], colors=colours)
            self.columns("markers/cleaned", cols, ok.sum(axis=1).tolist())
            self.fixed("markers/cleaned", rr.Points3D.from_fields(radii=0.007))
            gap = np.where(((methods > 0) & ok)[..., None], rp.cleaned, np.nan)
            flat, lengths = _points(gap)
            self.columns("markers/gaps", rr.Points3D.columns(positions=flat), lengths)
            self.fixed("markers/gaps", rr.Points3D.from_fields(radii=0.011, colors=(255, 140, 0)))

    def series(self) -> None:
        rr, rp = self.rr, self.replay
        for name, values in rp.series.items():
            self.columns(f"series/{name}", rr.Scalars.columns(scalars=np.asarray(values, dtype=np.float64)))
        lines = [f"# {rp.name}", ""] + [f"- {k}: {v:.6g}" for k, v in rp.values.items()]
        lines += ["", "```", rp.report, "```"] if rp.report else []
        self.fixed("summary", rr.TextDocument("\n".join(lines), media_type="text/markdown"))


def log_replay(stream: Any, replay: Replay, root: str = "world", *, offset: float | None = None) -> None:
    """Logs ``replay`` into the rerun ``stream`` under ``root`` (module docs). ``offset`` (s)
    also places it on the ``run_time`` timeline, starting there."""
    if not isinstance(replay, Replay):
        raise InvalidArgumentError(f"replay: expected a Replay, got {type(replay).__name__}", "replay")
    rr = import_rerun()
    logger = _Logger(rr, stream, replay, root.strip("/") or "world", offset)
    stream.log(logger.root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    logger.scene()
    logger.cloth()
    logger.paths()
    logger.markers()
    logger.series()


class RunRecorder:
    """A recording a learning run logs into as it goes (``--rerun``): :meth:`episode` for each
    rollout or episode (its replay and results), :meth:`result` for results without a replay.
    Writes ``path`` (``.rrd``) and, with ``spawn``, also streams to a rerun viewer. Use it as a
    context manager, or call :meth:`close`.

    Example:
        >>> import numpy as np
        >>> from clothfold.viz import Replay, RunRecorder
        >>> with RunRecorder("/tmp/doctest.rrd") as rec:  # doctest: +SKIP
        ...     rec.episode(Replay("one", np.linspace(0, 1, 11)), reward=0.5)
    """

    def __init__(self, path: str | Path, *, application_id: str = "clothfold", spawn: bool = False) -> None:
        self.path = Path(path)
        if self.path.suffix != ".rrd":
            raise InvalidArgumentError(f"path: must end in .rrd, got {self.path}", "path")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        rr = import_rerun()
        self._rr = rr
        self.stream = rr.RecordingStream(application_id)
        if spawn:  # a viewer of its own, streamed to live, and the file as well
            self.stream.spawn(connect=False)
            self.stream.set_sinks(rr.FileSink(str(self.path)), rr.GrpcSink())
        else:
            self.stream.save(str(self.path))
        # Only the timelines logged here: no wall-clock log_time or log_tick columns.
        self.stream.set_log_time_enabled(False)
        self.stream.set_log_tick_enabled(False)
        self.episodes = 0
        self.run_time = 0.0
        self._closed = False

    def episode(self, replay: Replay | None = None, *, index: int | None = None, **results: float) -> int:
        """Logs one episode: its replay (under ``episodes/{index:03d}``, after the episodes
        logged before it on ``run_time``) and its results (``run/{name}`` at ``episode = index``).
        ``index`` defaults to one past the highest so far. Returns the episode's index."""
        self._check_open()
        k = self.episodes if index is None else index
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise InvalidArgumentError(f"index: must be an int >= 0, got {index!r}", "index")
        start = self.run_time
        if replay is not None:
            log_replay(self.stream, replay, f"episodes/{k:03d}", offset=start)
            self.run_time = start + replay.duration + 1.0 / max(replay.n_frames - 1, 1)
            self.stream.reset_time()
            self.stream.set_time("run_time", duration=self.run_time)
            self.stream.log(f"episodes/{k:03d}", self._rr.Clear(recursive=True))
        self._results(k, start, results)
        self.episodes = max(self.episodes, k + 1)
        return k

    def result(self, *, index: int | None = None, **results: float) -> int:
        """Logs one episode's results alone (no replay). Returns the episode's index."""
        return self.episode(None, index=index, **results)

    def _results(self, k: int, at: float, results: Mapping[str, float]) -> None:
        for name, value in results.items():
            if not np.isfinite(value):
                raise InvalidArgumentError(f"{name}: must be finite, got {value!r}", name)
            self.stream.reset_time()
            self.stream.set_time("episode", sequence=k)
            self.stream.set_time("run_time", duration=at)
            self.stream.log(f"run/{name}", self._rr.Scalars(float(value)))

    def _check_open(self) -> None:
        if self._closed:
            raise ClothfoldError(f"RunRecorder: {self.path} is closed")

    def close(self) -> Path:
        """Flushes and closes the recording; returns its path (idempotent)."""
        if not self._closed:
            self.stream.flush()
            self.stream.disconnect()
            self._closed = True
        return self.path

    def __enter__(self) -> RunRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
