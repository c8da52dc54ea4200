"""Cleaning of a raw capture in the native core: labels, ghost removal, gap filling, report.

Every step runs in Rust with the GIL released; :func:`clean` runs them all in one call, and
:func:`track_markers`, :func:`towel_edges`, :func:`fill_edges`, :func:`fill_spline` and
:func:`fill_pca` run one each.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold import _core
from clothfold._checks import as_float_array, integer, positive
from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap.recording import Recording, check_times

__all__ = [
    "METHOD_NAMES",
    "Cleaned",
    "CleaningReport",
    "CleaningSteps",
    "Gap",
    "clean",
    "clean_steps",
    "fill_edges",
    "fill_pca",
    "fill_spline",
    "initial_methods",
    "towel_edges",
    "track_markers",
]

#: Names of the per-sample method codes (``Cleaned.methods`` values).
METHOD_NAMES = ("observed", "edge", "spline", "pca", "missing")
_OBSERVED, _MISSING = 0, 4

Method = Literal["edge", "spline", "pca"]


def initial_methods(points: ArrayLike) -> NDArray[np.uint8]:
    """``(T, K)`` method codes of labelled points ``(T, K, 3)``: observed or missing."""
    p = as_float_array("points", points)
    return np.where(np.isnan(p).any(axis=-1), _MISSING, _OBSERVED).astype(np.uint8)


@dataclass(frozen=True)
class Gap:
    """One gap of one marker before filling: where it starts, how long it is, how it was filled."""

    marker: int
    start: int
    length: int
    filled_by: dict[str, int]

    def to_dict(self) -> dict[str, Any]:
        """Plain-type mapping for JSON."""
        return {"marker": self.marker, "start": self.start, "length": self.length, "filled_by": dict(self.filled_by)}


@dataclass(frozen=True)
class CleaningReport:
    """What cleaning did, like a gaps panel: ghosts, gaps per marker, fills and failures."""

    n_frames: int
    n_markers: int
    ghosts_removed: int
    ghosts_per_frame: NDArray[np.int64]
    gaps: tuple[Gap, ...]
    samples_by_method: dict[str, int]
    edge_failures: int
    edge_attempts: int
    unfilled_samples: int
    corners: tuple[int, ...] | None

    @property
    def edge_failure_rate(self) -> float:
        """Fraction of (frame, edge) reconstructions that failed (the paper reports 11.11 %)."""
        return self.edge_failures / self.edge_attempts if self.edge_attempts else 0.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-type mapping for JSON (``json.dumps(report.to_dict())``)."""
        return {
            "n_frames": self.n_frames,
            "n_markers": self.n_markers,
            "ghosts_removed": self.ghosts_removed,
            "gaps": [g.to_dict() for g in self.gaps],
            "samples_by_method": dict(self.samples_by_method),
            "edge_failures": self.edge_failures,
            "edge_attempts": self.edge_attempts,
            "edge_failure_rate": self.edge_failure_rate,
            "unfilled_samples": self.unfilled_samples,
            "corners": list(self.corners) if self.corners is not None else None,
        }


def _report(
    missing_before: NDArray[np.bool_],
    methods: NDArray[np.uint8],
    ghosts: NDArray[np.int64],
    edge_failures: int,
    edge_attempts: int,
    corners: Sequence[int] | None,
) -> CleaningReport:
    t, k = methods.shape
    gaps: list[Gap] = []
    padded = np.zeros((t + 2, k), dtype=np.int8)
    padded[1:-1] = missing_before
    steps = np.diff(padded, axis=0)
    cum = np.zeros((t + 1, k, len(METHOD_NAMES)), dtype=np.int64)
    cum[1:] = np.cumsum(np.eye(len(METHOD_NAMES), dtype=np.int64)[methods], axis=0)
    for m in range(k):
        starts, ends = np.flatnonzero(steps[:, m] == 1), np.flatnonzero(steps[:, m] == -1)
        counts = cum[ends, m] - cum[starts, m]
        for s, e, c in zip(starts.tolist(), ends.tolist(), counts.tolist(), strict=True):
            gaps.append(Gap(m, s, e - s, {METHOD_NAMES[i]: n for i, n in enumerate(c) if n}))
    codes, counts = np.unique(methods, return_counts=True)
    by_method = {name: 0 for name in METHOD_NAMES}
    by_method.update({METHOD_NAMES[c]: int(n) for c, n in zip(codes, counts, strict=True)})
    return CleaningReport(
        n_frames=t,
        n_markers=k,
        ghosts_removed=int(ghosts.sum()),
        ghosts_per_frame=ghosts,
        gaps=tuple(gaps),
        samples_by_method=by_method,
        edge_failures=int(edge_failures),
        edge_attempts=int(edge_attempts),
        unfilled_samples=by_method["missing"],
        corners=tuple(int(c) for c in corners) if corners else None,
    )


@dataclass(frozen=True, eq=False)
class Cleaned:
    """A cleaned capture: the labelled recording, per-sample methods and the report.

    ``methods[t, k]`` is an index into :data:`METHOD_NAMES`; ``source[t, k]`` the raw slot the
    sample came from (-1 if not observed); ``order[r]`` the frame-0 label of marker ``r``.
    """

    recording: Recording
    report: CleaningReport
    methods: NDArray[np.uint8]
    source: NDArray[np.int64]
    order: tuple[int, ...]


def track_markers(
    recording: Recording,
    *,
    n_markers: int = 28,
    max_jump: float = 0.01,
    gate_growth: float = 0.5,
    max_gate: float = 0.05,
    predict_velocity: bool = True,
) -> tuple[Recording, NDArray[np.int64], NDArray[np.int64]]:
    """Labels a raw capture and removes its false positives (the paper's ε test, as an assignment).

    Returns the labelled recording ``(T, K, 3)`` (labels in frame-0 order), the raw slot of each
    sample ``(T, K)`` (-1 = missing) and the ghosts removed per frame ``(T,)``.
    """
    _check_recording(recording)
    pts, source, ghosts = _core.track_markers(
        recording.points,
        integer("n_markers", n_markers, 1),
        positive("max_jump", max_jump),
        float(gate_growth),
        positive("max_gate", max_gate),
        bool(predict_velocity),
    )
    labels = [f"M{i:02d}" for i in range(pts.shape[1])]
    return Recording(recording.times, pts, labels, recording.rate), source, ghosts


def towel_edges(frame: ArrayLike) -> tuple[list[int], list[int]]:
    """Ring order and corner ring positions of a towel's markers from one complete frame ``(K, 3)``.

    ``order[r]`` is the row of ``frame`` at ring position ``r`` (conventions in
    ``docs/conventions.md``).
    """
    return _core.towel_edges(as_float_array("frame", frame))


def fill_edges(
    points: ArrayLike,
    methods: ArrayLike | None = None,
    *,
    corners: Sequence[int] = (0, 9, 14, 23),
    min_edge_points: int = 4,
    max_extrapolation: int | None = 1,
) -> tuple[NDArray[np.float64], NDArray[np.uint8], int, int]:
    """The paper's per-edge reconstruction of ring-ordered points ``(T, K, 3)``.

    Markers more than ``max_extrapolation`` ring positions beyond the outermost present marker
    of their edge stay missing (``None``: no limit, as in the paper). Returns the filled
    points, the methods, the failed and the attempted (frame, edge) counts.
    """
    p = as_float_array("points", points)
    m = initial_methods(p) if methods is None else np.ascontiguousarray(methods, dtype=np.uint8)
    x = 2**62 if max_extrapolation is None else integer("max_extrapolation", max_extrapolation, 0)
    return _core.fill_edges(p, m, [int(c) for c in corners], integer("min_edge_points", min_edge_points, 0), x)


def fill_spline(
    times: ArrayLike,
    points: ArrayLike,
    methods: ArrayLike | None = None,
    *,
    degree: int = 3,
    context: int = 4,
    max_gap: int = 120,
) -> tuple[NDArray[np.float64], NDArray[np.uint8], int]:
    """Temporal fill of labelled points ``(T, K, 3)``: a cubic or quintic least-squares
    polynomial in time through ``context`` frames either side of each gap of at most
    ``max_gap`` frames. Returns the points, the methods and the number of samples filled."""
    t = check_times(times, min_frames=2)
    p = as_float_array("points", points)
    m = initial_methods(p) if methods is None else np.ascontiguousarray(methods, dtype=np.uint8)
    return _core.fill_spline(
        t, p, m, integer("degree", degree, 0), integer("context", context, 0), integer("max_gap", max_gap, 0)
    )


def fill_pca(
    points: ArrayLike,
    methods: ArrayLike | None = None,
    *,
    variance: float = 0.9999,
    max_gap: int = 120,
    window: int = 240,
    min_complete: int = 20,
) -> tuple[NDArray[np.float64], NDArray[np.uint8], int]:
    """Fill from the other markers through distance-weighted principal components (after
    Gløersen & Federolf 2016). Returns the points, the methods and the number filled."""
    p = as_float_array("points", points)
    m = initial_methods(p) if methods is None else np.ascontiguousarray(methods, dtype=np.uint8)
    return _core.fill_pca(
        p,
        m,
        float(variance),
        integer("max_gap", max_gap, 0),
        integer("window", window, 0),
        integer("min_complete", min_complete, 0),
    )


def _labels(recording: Recording, source: NDArray[np.int64], layout: str) -> list[str]:
    """Ring labels ``M00``... for a towel; otherwise the labels of the frame-0 slots."""
    if layout == "towel":
        return [f"M{i:02d}" for i in range(source.shape[1])]
    return [recording.labels[int(s)] for s in source[0]]


def _check_recording(recording: Any) -> None:
    if not isinstance(recording, Recording):
        raise InvalidArgumentError(f"recording: must be a Recording, got {type(recording).__name__}", "recording")


def clean(
    recording: Recording,
    *,
    n_markers: int = 28,
    max_jump: float = 0.01,
    gate_growth: float = 0.5,
    max_gate: float = 0.05,
    predict_velocity: bool = True,
    layout: Literal["towel", "free"] = "towel",
    corners: Sequence[int] | None = None,
    methods: Sequence[Method] | None = None,
    min_edge_points: int = 4,
    max_extrapolation: int | None = 1,
    degree: int = 3,
    context: int = 4,
    spline_max_gap: int = 12,
    max_gap: int = 120,
    pca_variance: float = 0.9999,
    pca_window: int = 240,
    pca_min_complete: int = 20,
) -> Cleaned:
    """Cleans a raw capture: labels ``n_markers`` markers, removes ghosts, fills gaps.

    Frame 0 must show exactly ``n_markers`` points. With ``layout="towel"`` the markers come
    out in ring order (corners detected at frame 0 unless given) and the default methods are
    ``("spline", "pca", "edge")``; with ``layout="free"`` they keep frame-0 order and the
    default is ``("spline", "pca")``. Each method fills what is still missing: ``"spline"``
    gaps of at most ``spline_max_gap`` frames, ``"pca"`` gaps of at most ``max_gap`` frames,
    ``"edge"`` (the paper's per-frame reconstruction) any frame whose edge keeps at least
    ``min_edge_points`` markers, up to ``max_extrapolation`` positions beyond its outermost
    present marker (``None``: no limit). ``methods=("edge", "spline", "pca")`` is the paper's order;
    The README (motion capture section) compares the orders on simulated captures.

    Example:
        >>> import numpy as np
        >>> from clothfold.mocap import Recording, clean
        >>> t = np.arange(50) / 120
        >>> pts = np.stack([np.column_stack([t, np.full(50, y), np.zeros(50)]) for y in (0, .1, .2)], 1)
        >>> pts[20:25, 1] = np.nan
        >>> c = clean(Recording(t, pts), n_markers=3, layout="free")
        >>> c.report.samples_by_method["spline"], c.report.unfilled_samples
        (5, 0)
    """
    _check_recording(recording)
    if layout not in ("towel", "free"):
        raise InvalidArgumentError(f"layout: must be 'towel' or 'free', got {layout!r}", "layout")
    if methods is None:
        methods = ("spline", "pca", "edge") if layout == "towel" else ("spline", "pca")
    if isinstance(methods, str):
        raise InvalidArgumentError("methods: must be a sequence of method names, not one string", "methods")
    check_times(recording.times, min_frames=2)
    if degree not in (3, 5):
        raise InvalidArgumentError(f"degree: must be 3 or 5, got {degree!r}", "degree")
    integer("min_edge_points", min_edge_points, 4)
    variance = float(pca_variance)
    if not 0.0 < variance <= 1.0:
        raise InvalidArgumentError(f"pca_variance: must be in (0, 1], got {pca_variance}", "pca_variance")
    pts, codes, source, ghosts, order, found_corners, failures, attempts = _core.clean(
        recording.times,
        recording.points,
        integer("n_markers", n_markers, 1),
        positive("max_jump", max_jump),
        float(gate_growth),
        positive("max_gate", max_gate),
        bool(predict_velocity),
        layout,
        None if corners is None else [integer("corners", c, 0) for c in corners],
        [str(m) for m in methods],
        integer("min_edge_points", min_edge_points, 0),
        2**62 if max_extrapolation is None else integer("max_extrapolation", max_extrapolation, 0),
        integer("degree", degree, 0),
        integer("context", context, 0),
        integer("spline_max_gap", spline_max_gap, 0),
        integer("max_gap", max_gap, 0),
        variance,
        integer("pca_window", pca_window, 0),
        integer("pca_min_complete", pca_min_complete, 2),
    )
    missing_before = source < 0
    report = _report(missing_before, codes, ghosts, failures, attempts, found_corners or None)
    cleaned = Recording(recording.times, pts, _labels(recording, source, layout), recording.rate)
    return Cleaned(cleaned, report, codes, source, tuple(order))


class CleaningSteps:
    """:func:`clean` run step by step, for progress reporting: iterate to run each step (the
    iterator yields the name of the step it just ran), then :meth:`result`.

    Gives exactly what :func:`clean` gives (tested); each step runs in the core over the whole
    capture.
    """

    def __init__(self, recording: Recording, **options: Any) -> None:
        _check_recording(recording)
        self._recording = recording
        self._options = options
        layout = options.get("layout", "towel")
        methods = options.get("methods") or (("spline", "pca", "edge") if layout == "towel" else ("spline", "pca"))
        self._methods = tuple(methods)
        self._layout = layout
        self.total = 1 + (layout == "towel") + len(self._methods)
        self._result: Cleaned | None = None

    def __iter__(self):
        o = self._options
        k = o.get("n_markers", 28)
        labelled, source, ghosts = track_markers(
            self._recording,
            n_markers=k,
            max_jump=o.get("max_jump", 0.01),
            gate_growth=o.get("gate_growth", 0.5),
            max_gate=o.get("max_gate", 0.05),
            predict_velocity=o.get("predict_velocity", True),
        )
        yield "track"
        pts = labelled.points
        order: list[int] = list(range(k))
        corners: list[int] | None = None
        if self._layout == "towel":
            order, found = towel_edges(pts[0])
            corners = list(o["corners"]) if o.get("corners") is not None else found
            pts, source = pts[:, order], source[:, order]
            yield "edges"
        elif self._layout != "free":
            raise InvalidArgumentError(f"layout: must be 'towel' or 'free', got {self._layout!r}", "layout")
        methods = initial_methods(pts)
        failures = attempts = 0
        max_gap = o.get("max_gap", 120)
        for name in self._methods:
            if name == "edge":
                if corners is None:
                    raise InvalidArgumentError("methods: 'edge' needs the towel layout", "methods")
                pts, methods, failures, attempts = fill_edges(
                    pts,
                    methods,
                    corners=corners,
                    min_edge_points=o.get("min_edge_points", 4),
                    max_extrapolation=o.get("max_extrapolation", 1),
                )
            elif name == "spline":
                pts, methods, _ = fill_spline(
                    self._recording.times,
                    pts,
                    methods,
                    degree=o.get("degree", 3),
                    context=o.get("context", 4),
                    max_gap=o.get("spline_max_gap", 12),
                )
            elif name == "pca":
                pts, methods, _ = fill_pca(
                    pts,
                    methods,
                    variance=o.get("pca_variance", 0.9999),
                    max_gap=max_gap,
                    window=o.get("pca_window", 240),
                    min_complete=o.get("pca_min_complete", 20),
                )
            else:
                raise InvalidArgumentError(
                    f"methods: unknown fill method {name!r}: use 'edge', 'spline' or 'pca'", "methods"
                )
            yield name
        report = _report(source < 0, methods, ghosts, failures, attempts, corners)
        rec = Recording(
            self._recording.times, pts, _labels(self._recording, source, self._layout), self._recording.rate
        )
        self._result = Cleaned(rec, report, methods, source, tuple(order))

    def result(self) -> Cleaned:
        """The cleaned capture (after iterating)."""
        if self._result is None:
            for _ in self:
                pass
        assert self._result is not None
        return self._result


def clean_steps(recording: Recording, **options: Any) -> CleaningSteps:
    """:func:`clean`'s pipeline as an iterable of steps (same options), for progress bars."""
    return CleaningSteps(recording, **options)
