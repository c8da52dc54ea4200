"""Videos of a replay (matplotlib, Agg): MP4 through matplotlib's ffmpeg writer where ffmpeg is
installed, GIF (Pillow) otherwise.

Each frame is one 3-D view of the scene: the cloth as shaded triangles (two-sided Lambert
shading under a fixed light), the robot's collision primitives placed by its link poses, the
table and other obstacles, the grippers' target (red, dashed) and achieved (green) paths, the
true markers (black), the cleaned markers coloured by the cleaning's method and the ghost
points (red crosses); beside it, the replay's time series with a cursor at the current time.
The cloth and the robot go into one polygon collection, so matplotlib's depth sort orders them
against each other; the fixed obstacles are drawn beneath them, the markers and paths above.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import animation
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.viz.primitives import primitive_mesh, transform_points
from clothfold.viz.replay import Replay
from clothfold.viz.rerun_log import METHOD_COLOURS

__all__ = ["VideoResult", "ffmpeg_available", "frame_indices", "write_video"]

Format = Literal["auto", "mp4", "gif"]
_LIGHT = np.array([0.4, -0.5, 0.77]) / np.linalg.norm([0.4, -0.5, 0.77])
_CLOTH_RGB = np.array([0.95, 0.82, 0.45])


@dataclass(frozen=True)
class VideoResult:
    """A written video: where, how many frames, the frame size (pixels) and the format."""

    path: Path
    frames: int
    size: tuple[int, int]
    format: str


def ffmpeg_available() -> bool:
    """Whether matplotlib's ffmpeg writer can run here (ffmpeg on the PATH)."""
    return bool(animation.writers.is_available("ffmpeg"))


def frame_indices(times: NDArray[np.float64], fps: float) -> NDArray[np.int64]:
    """The replay frame shown at each video frame: ``floor(duration · fps) + 1`` frames at
    ``1 / fps`` from the first, each the latest replay frame at or before its time."""
    t = np.asarray(times, dtype=np.float64)
    n = int(np.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    at = t[0] + np.arange(n) / fps
    return np.clip(np.searchsorted(t, at + 1e-9, side="right") - 1, 0, t.size - 1)


def _shade(normals: NDArray[np.float64], rgb: NDArray[np.float64], two_sided: bool) -> NDArray[np.float64]:
    lit = normals @ _LIGHT
    lit = np.abs(lit) if two_sided else np.clip(lit, 0.0, None)
    out = np.empty((len(normals), 4))
    out[:, :3] = np.clip(rgb * (0.35 + 0.65 * lit[:, None]), 0.0, 1.0)
    out[:, 3] = 1.0
    return out


def _faces(vertices: NDArray[np.float64], triangles: NDArray[np.int64]) -> tuple[NDArray, NDArray]:
    """Triangle corners ``(F, 3, 3)`` and unit face normals ``(F, 3)``."""
    p = vertices[triangles]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return p, n / np.where(length > 0, length, 1.0)


class _Scene:
    """The polygons of one frame: cloth, robot primitives, obstacles."""

    def __init__(self, replay: Replay, segments: int) -> None:
        self.replay = replay
        self.meshes = {}
        for prim, _ in replay.primitive_poses(0):
            self.meshes[prim.name] = primitive_mesh(prim.kind, prim.size, segments, max_edge=0.12)

    def polygons(self, k: int, fixed: bool = False) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The moving surfaces at frame ``k`` (cloth and robot), or with ``fixed`` the obstacles."""
        rp = self.replay
        verts, colours = [], []
        if not fixed and rp.positions is not None and rp.triangles is not None:
            p, n = _faces(rp.positions[k], np.asarray(rp.triangles))
            verts.append(p)
            colours.append(_shade(n, _CLOTH_RGB, two_sided=True))
        for prim, pose in rp.primitive_poses(k):
            if (prim.link == "") != fixed:
                continue
            v, tri = self.meshes[prim.name]
            p, n = _faces(transform_points(pose, v), tri)
            verts.append(p)
            colours.append(_shade(n, np.asarray(prim.rgba[:3]), two_sided=False))
        if not verts:
            return np.zeros((0, 3, 3)), np.zeros((0, 4))
        return np.concatenate(verts), np.concatenate(colours)

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The box holding the cloth, the grippers and every primitive over all frames."""
        rp = self.replay
        pts = [a.reshape(-1, 3) for a in (rp.positions, rp.targets, rp.achieved, rp.markers) if a is not None]
        for k in np.unique(np.linspace(0, rp.n_frames - 1, 12).astype(int)):
            pts.append(self.polygons(int(k))[0].reshape(-1, 3))
        pts.append(self.polygons(0, fixed=True)[0].reshape(-1, 3))
        if rp.cleaned is not None:
            pts.append(rp.cleaned.reshape(-1, 3))
        allp = np.concatenate(pts) if pts else np.zeros((1, 3))
        allp = allp[np.isfinite(allp).all(axis=1)]
        if not len(allp):
            allp = np.zeros((1, 3))
        return allp.min(axis=0), allp.max(axis=0)


def _series_axes(fig: Any, replay: Replay) -> tuple[Any, Any] | None:
    if not replay.series:
        return None
    ax = fig.add_axes((0.74, 0.1, 0.24, 0.3))
    for name, values in replay.series.items():
        ax.plot(replay.times, values, lw=1, label=name)
    ax.set(xlabel="time (s)", title="time series")
    ax.legend(fontsize=7)
    cursor = ax.axvline(replay.times[0], color="k", lw=0.8)
    return ax, cursor


def write_video(
    replay: Replay,
    path: str | Path,
    *,
    size: tuple[int, int] = (1280, 720),
    fps: float = 24.0,
    format: Format = "auto",
    view: tuple[float, float] | None = None,
    segments: int = 8,
) -> VideoResult:
    """Writes a video of ``replay`` to ``path`` (module docs). ``format="auto"`` writes MP4
    where ffmpeg is installed and GIF otherwise (the suffix of ``path`` is changed to match);
    ``"mp4"`` without ffmpeg is an error. ``size`` is (width, height) in pixels, ``view`` the
    camera's (elevation, azimuth) in degrees (default: the replay's :attr:`Replay.camera`)."""
    if not isinstance(replay, Replay):
        raise InvalidArgumentError(f"replay: expected a Replay, got {type(replay).__name__}", "replay")
    if format not in ("auto", "mp4", "gif"):
        raise InvalidArgumentError(f"format: must be auto, mp4 or gif, got {format!r}", "format")
    w, h = size
    if not (isinstance(w, int) and isinstance(h, int) and 16 <= w <= 7680 and 16 <= h <= 4320 and w % 2 == h % 2 == 0):
        raise InvalidArgumentError(f"size: must be even ints in 16..7680 x 16..4320, got {size}", "size")
    if not (np.isfinite(fps) and 1 <= fps <= 240):
        raise InvalidArgumentError(f"fps: must be in 1..240, got {fps}", "fps")
    if format == "mp4" and not ffmpeg_available():
        raise InvalidArgumentError("format: mp4 needs ffmpeg on the PATH (apt-get install ffmpeg)", "format")
    kind = "mp4" if format == "mp4" or (format == "auto" and ffmpeg_available()) else "gif"
    out = Path(path).with_suffix(f".{kind}")
    out.parent.mkdir(parents=True, exist_ok=True)

    dpi = 100
    fig = plt.figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    side = _series_axes(fig, replay)
    ax = fig.add_axes((0.0, 0.0, 0.72, 0.93) if side else (0.0, 0.0, 1.0, 0.93), projection="3d")
    scene = _Scene(replay, segments)
    lo, hi = scene.bounds()
    centre, half = (lo + hi) / 2, np.maximum((hi - lo) / 2, 0.05) + 0.03
    ax.set(xlim=(centre[0] - half[0], centre[0] + half[0]), ylim=(centre[1] - half[1], centre[1] + half[1]))
    ax.set(zlim=(centre[2] - half[2], centre[2] + half[2]), xlabel="x (m)", ylabel="y (m)", zlabel="z (m)")
    ax.set_box_aspect(tuple(half))
    elev, azim = replay.camera if view is None else view
    ax.view_init(elev=elev, azim=azim)
    ax.tick_params(labelsize=7)
    # Drawn in this order (obstacles, then cloth and robot depth-sorted together, then markers and
    # paths): a cloth lying on the table or the chest pad is never hidden by it.
    ax.computed_zorder = False
    verts, colours = scene.polygons(0, fixed=True)
    fixed = Poly3DCollection(verts, facecolors=colours, linewidths=0.1, edgecolors=(0, 0, 0, 0.15), zorder=1)
    ax.add_collection3d(fixed)
    surfaces = Poly3DCollection(np.zeros((0, 3, 3)), linewidths=0.1, edgecolors=(0, 0, 0, 0.15), zorder=2)
    ax.add_collection3d(surfaces)
    for kind_name, style in (("targets", "r--"), ("achieved", "g-")):
        path_k = getattr(replay, kind_name)
        if path_k is not None:
            for j in range(path_k.shape[1]):
                ax.plot(*path_k[:, j].T, style, lw=0.8, zorder=3)
    grips = replay.achieved if replay.achieved is not None else replay.targets
    dots = {}
    for key, data, style, label in (
        ("true", replay.markers, ".", "true markers"),
        ("ghost", replay.ghosts, "x", "ghost points"),
        ("grip", grips, "o", "grippers (achieved)" if replay.achieved is not None else "hands"),
    ):
        if data is not None:
            colour = {"true": "k", "ghost": "red", "grip": "tab:green"}[key]
            dots[key] = ax.plot([], [], [], style, color=colour, ms=6 if key != "true" else 3, label=label, zorder=4)[0]
    cleaned = None
    if replay.cleaned is not None:
        cleaned = ax.scatter([], [], [], s=12, depthshade=False, label="cleaned markers (orange: rebuilt)", zorder=4)
    if dots or cleaned is not None:
        ax.legend(loc="upper left", fontsize=8)
    title = fig.suptitle("", fontsize=12)
    frames = frame_indices(replay.times, fps)
    values = ", ".join(f"{k} {v:.3f}" for k, v in replay.values.items())

    def draw(k: int) -> list[Any]:
        verts, colours = scene.polygons(k)
        surfaces.set_verts(verts)
        surfaces.set_facecolor(colours)
        for key, pts in (
            ("true", replay.markers),
            ("grip", replay.achieved if replay.achieved is not None else replay.targets),
        ):
            if pts is not None:
                dots[key].set_data_3d(*pts[k].T)
        if replay.captured is not None and replay.ghosts is not None:
            dots["ghost"].set_data_3d(*replay.captured[k][replay.ghosts[k]].T)
        if replay.cleaned is not None:
            ok = np.isfinite(replay.cleaned[k]).all(axis=1)
            methods = replay.filled[k][ok] if replay.filled is not None else np.zeros(int(ok.sum()), np.uint8)
            cleaned._offsets3d = tuple(replay.cleaned[k][ok].T)
            cleaned.set_facecolor(METHOD_COLOURS[methods] / 255.0)
        if side is not None:
            side[1].set_xdata([replay.times[k], replay.times[k]])
        title.set_text(f"{replay.name}   t = {replay.times[k]:.2f} s   {values}")
        return [surfaces, title]

    writer = animation.FFMpegWriter(fps=fps, codec="h264") if kind == "mp4" else animation.PillowWriter(fps=fps)
    try:
        # The writer's own loop: FuncAnimation would draw every frame twice.
        with writer.saving(fig, str(out), dpi):
            for k in frames:
                draw(int(k))
                writer.grab_frame()
    finally:
        plt.close(fig)
    return VideoResult(out, len(frames), (w, h), kind)
