"""The data model of a capture: times, points (metres, NaN = absent), labels and rate."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold._checks import as_float_array
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError

__all__ = ["Recording", "check_times"]


def check_times(times: ArrayLike, *, min_frames: int = 1) -> NDArray[np.float64]:
    """``times`` as a float64 ``(T,)`` array: finite, strictly increasing, ``T >= min_frames``."""
    t = as_float_array("times", times)
    if t.ndim != 1:
        raise ShapeError(f"times: expected shape (T,), got {t.shape}", "times")
    if t.size < min_frames:
        raise InvalidArgumentError(f"times: needs at least {min_frames} frame(s), got {t.size}", "times")
    if not np.all(np.isfinite(t)):
        raise NonFiniteError(f"times: non-finite value at index {int(np.flatnonzero(~np.isfinite(t))[0])}", "times")
    d = np.diff(t)
    if np.any(d <= 0):
        i = int(np.flatnonzero(d <= 0)[0]) + 1
        raise InvalidArgumentError(
            f"times: must be strictly increasing, times[{i}] = {t[i]} follows {t[i - 1]}"
            + (" (repeated)" if d[i - 1] == 0 else " (unsorted)"),
            "times",
        )
    return t


@dataclass(frozen=True, eq=False)
class Recording:
    """A motion capture: ``times (T,)`` seconds and ``points (T, P, 3)`` metres, NaN where a
    sample is absent.

    A raw capture may be unlabelled (``P >= K`` slots holding points in no fixed order, ghosts
    among them); a cleaned one has exactly ``K`` labelled markers. ``labels`` names the ``P``
    slots (defaults ``M00``, ``M01``, ...); ``rate`` (Hz) defaults to ``1 / median(diff(times))``.

    Example:
        >>> import numpy as np
        >>> r = Recording(np.arange(3) / 120, np.zeros((3, 2, 3)))
        >>> r.n_frames, r.n_points, r.labels, r.rate
        (3, 2, ('M00', 'M01'), 120.0)
    """

    times: NDArray[np.float64]
    points: NDArray[np.float64]
    labels: tuple[str, ...] = field(default=())
    rate: float = 0.0

    def __init__(
        self,
        times: ArrayLike,
        points: ArrayLike,
        labels: Sequence[str] | None = None,
        rate: float | None = None,
    ) -> None:
        t = check_times(times)
        p = as_float_array("points", points)
        if p.ndim != 3 or p.shape[2] != 3 or p.shape[0] != t.size:
            raise ShapeError(f"points: expected shape ({t.size}, P, 3) matching times, got {p.shape}", "points")
        if np.any(np.isinf(p)):
            raise NonFiniteError("points: infinite value (use NaN for absent samples)", "points")
        # A sample is absent as a whole: any NaN coordinate makes all three NaN.
        p = p.copy()
        p[np.isnan(p).any(axis=2)] = np.nan
        if labels is None:
            names = tuple(f"M{i:02d}" for i in range(p.shape[1]))
        else:
            if isinstance(labels, str):
                raise InvalidArgumentError("labels: must be a sequence of strings, not one string", "labels")
            names = tuple(str(s) for s in labels)
            if len(names) != p.shape[1]:
                raise ShapeError(f"labels: expected {p.shape[1]} labels, got {len(names)}", "labels")
        if rate is None:
            r = float(1.0 / np.median(np.diff(t))) if t.size > 1 else 0.0
        else:
            try:
                r = float(rate)
            except (TypeError, ValueError) as exc:
                raise InvalidArgumentError(f"rate: must be a number, got {rate!r}", "rate") from exc
            if not (np.isfinite(r) and r > 0):
                raise InvalidArgumentError(f"rate: must be > 0, got {rate}", "rate")
        t.setflags(write=False)
        p.setflags(write=False)
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "labels", names)
        object.__setattr__(self, "rate", r)

    @property
    def n_frames(self) -> int:
        """Number of frames ``T``."""
        return int(self.times.size)

    @property
    def n_points(self) -> int:
        """Number of point slots ``P`` (markers, once labelled)."""
        return int(self.points.shape[1])

    @property
    def present(self) -> NDArray[np.bool_]:
        """``(T, P)`` mask of the samples that are present."""
        return ~np.isnan(self.points[..., 0])

    def __repr__(self) -> str:
        return (
            f"Recording(n_frames={self.n_frames}, n_points={self.n_points}, rate={self.rate:g}, "
            f"present={self.present.mean():.3f})"
        )

    def to_npz(self, path: str | Path) -> None:
        """Writes the recording to a numpy ``.npz`` archive."""
        np.savez(
            path,
            kind=np.array("recording"),
            times=self.times,
            points=self.points,
            labels=np.array(self.labels, dtype=str),
            rate=np.array(self.rate),
        )

    @classmethod
    def from_arrays(cls, data: Any) -> Recording:
        """Builds a recording from a mapping with ``times``, ``points``, ``labels``, ``rate``."""
        return cls(data["times"], data["points"], [str(s) for s in data["labels"]], float(data["rate"]))
