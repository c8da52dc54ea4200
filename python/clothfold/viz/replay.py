"""What one episode shows in 3-D, on one time base: :class:`Replay`.

A replay is plain arrays, built from a rollout, a demonstration, a capture or a shirt episode
(:mod:`clothfold.viz.loaders`) and drawn by both the rerun recording
(:mod:`clothfold.viz.rerun_log`) and the video (:mod:`clothfold.viz.video`), so the two always
show the same thing. Everything but ``times`` is optional: a C3D file alone has no cloth mesh
and no robot.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.viz.primitives import Primitive, compose_poses

__all__ = ["Replay"]


def _frames(name: str, value: NDArray | None, n: int, tail: tuple[int | None, ...]) -> None:
    if value is None:
        return
    shape = value.shape
    ok = (
        len(shape) == 1 + len(tail)
        and shape[0] == n
        and all(t is None or s == t for s, t in zip(shape[1:], tail, strict=False))
    )
    if not ok:
        want = ", ".join(["T"] + ["*" if t is None else str(t) for t in tail])
        raise ShapeError(f"{name}: expected shape ({want}) with T = {n}, got {shape}", name)


@dataclass(frozen=True, eq=False)
class Replay:
    """One episode's scene over time. Points are ``(T, K, 3)`` with NaN for a missing sample.

    Attributes:
        name: a title (e.g. ``"rollout 7"``).
        times: ``(T,)`` s from the episode's start.
        triangles: ``(F, 3)`` the cloth mesh; ``positions (T, N, 3)`` its vertices.
        markers: ``(T, K, 3)`` the true markers.
        captured: ``(T, P, 3)`` the raw capture's points (unlabelled slots); ``ghosts (T, P)``
            which of them the cleaning discarded as ghost points.
        cleaned: ``(T, K, 3)`` the cleaned markers; ``filled (T, K)`` the cleaning's method per
            sample (an index into :data:`clothfold.mocap.METHOD_NAMES`: 0 observed, >0 a gap
            filled by that method, 4 still missing).
        targets: ``(T, H, 3)`` where the grippers (or hands) were asked to go; ``achieved`` where
            they went.
        link_names: the robot's link names, in ``link_poses`` order; ``link_poses (T, L, 7)``.
        robot: the robot's collision primitives, fixed to those links.
        obstacles: fixed primitives (the table, the chest pad), ``local_pose`` their world pose.
        series: per-frame time series, name -> ``(T,)`` (e.g. each arm's IK error).
        values: the episode's scalar results (reward, fold quality), name -> value.
        report: a text report (the IK's, the cleaning's).
        camera: the video's view, (elevation, azimuth) in degrees.
    """

    name: str
    times: NDArray[np.float64]
    triangles: NDArray[np.int64] | None = None
    positions: NDArray[np.float64] | None = field(default=None, repr=False)
    markers: NDArray[np.float64] | None = field(default=None, repr=False)
    captured: NDArray[np.float64] | None = field(default=None, repr=False)
    ghosts: NDArray[np.bool_] | None = field(default=None, repr=False)
    cleaned: NDArray[np.float64] | None = field(default=None, repr=False)
    filled: NDArray[np.uint8] | None = field(default=None, repr=False)
    targets: NDArray[np.float64] | None = field(default=None, repr=False)
    achieved: NDArray[np.float64] | None = field(default=None, repr=False)
    link_names: tuple[str, ...] = ()
    link_poses: NDArray[np.float64] | None = field(default=None, repr=False)
    robot: tuple[Primitive, ...] = ()
    obstacles: tuple[Primitive, ...] = ()
    series: Mapping[str, NDArray[np.float64]] = field(default_factory=dict, repr=False)
    values: Mapping[str, float] = field(default_factory=dict)
    report: str = ""
    camera: tuple[float, float] = (16.0, -72.0)

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=np.float64)
        if t.ndim != 1 or t.size < 1:
            raise ShapeError(f"times: expected a non-empty (T,) array, got shape {t.shape}", "times")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise InvalidArgumentError("times: must be finite and increasing", "times")
        n = t.size
        _frames("positions", self.positions, n, (None, 3))
        for name in ("markers", "captured", "cleaned"):
            _frames(name, getattr(self, name), n, (None, 3))
        _frames("targets", self.targets, n, (None, 3))
        _frames("achieved", self.achieved, n, (None, 3))
        if self.positions is not None:
            if self.triangles is None:
                raise InvalidArgumentError("triangles: needed with positions", "triangles")
            tri = np.asarray(self.triangles)
            if tri.ndim != 2 or tri.shape[1] != 3 or tri.min() < 0 or tri.max() >= self.positions.shape[1]:
                raise ShapeError("triangles: expected (F, 3) indices into positions", "triangles")
            if not np.all(np.isfinite(self.positions)):
                raise NonFiniteError("positions: non-finite cloth vertex", "positions")
        if self.captured is not None:
            _frames("ghosts", self.ghosts, n, (self.captured.shape[1],))
        if self.cleaned is not None:
            _frames("filled", self.filled, n, (self.cleaned.shape[1],))
        if self.link_poses is not None:
            _frames("link_poses", self.link_poses, n, (len(self.link_names), 7))
            known = set(self.link_names)
            missing = sorted({p.link for p in self.robot} - known)
            if missing:
                raise InvalidArgumentError(f"robot: primitives on unknown links {missing}", "robot")
        elif self.robot:
            raise InvalidArgumentError("robot: primitives need link_poses", "robot")
        for key, value in self.series.items():
            _frames(f"series[{key!r}]", np.asarray(value), n, ())

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.times.size)

    @property
    def duration(self) -> float:
        """Seconds from the first frame to the last."""
        return float(self.times[-1] - self.times[0])

    def primitive_poses(self, frame: int) -> list[tuple[Primitive, NDArray[np.float64]]]:
        """Every primitive (robot and obstacles) with its world pose ``(7,)`` at ``frame``."""
        out = [(p, p.local_pose) for p in self.obstacles]
        if self.link_poses is not None:
            index = {name: i for i, name in enumerate(self.link_names)}
            for p in self.robot:
                out.append((p, compose_poses(self.link_poses[frame, index[p.link]], p.local_pose)))
        return out
