"""Resampling of trajectories and the paper's fixed-length vectors.

A motion of ``K`` markers becomes ``n = 150`` frames, each ``[t, x1, y1, z1, ...]`` with ``t``
the real time since the motion's start (frame-major), so ``O`` has ``150 (1 + 3 K)`` values
(12750 for 28 markers) and an action of two grippers ``150 (1 + 6) = 1050``.

Example:
    >>> import numpy as np
    >>> t = np.linspace(0.0, 4.0, 481)
    >>> markers = np.zeros((481, 28, 3))
    >>> o = to_fixed(t, markers)
    >>> o.shape, float(o[-1, 0])
    ((150, 85), 4.0)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold import _core
from clothfold._checks import MAX_ELEMENTS, as_float_array, integer
from clothfold.exceptions import InvalidArgumentError, ShapeError

__all__ = ["FIXED_FRAMES", "Dataset", "resample", "resample_at", "to_fixed"]

#: Frames of the paper's fixed-length vectors (30 Hz over a ~5 s fold).
FIXED_FRAMES = 150

Interpolation = Literal["linear", "cubic"]


def _flat(name: str, values: ArrayLike) -> tuple[NDArray[np.float64], tuple[int, ...]]:
    v = as_float_array(name, values)
    if v.ndim < 2:
        raise ShapeError(f"{name}: expected shape (T, D) or (T, K, 3), got {v.shape}", name)
    return np.ascontiguousarray(v.reshape(v.shape[0], int(np.prod(v.shape[1:])))), v.shape[1:]


def _method(method: str) -> str:
    if method not in ("linear", "cubic"):
        raise InvalidArgumentError(f"method: must be 'linear' or 'cubic', got {method!r}", "method")
    return method


def resample_at(
    times: ArrayLike, values: ArrayLike, new_times: ArrayLike, method: Interpolation = "cubic"
) -> NDArray[np.float64]:
    """``values (T, ...)`` interpolated at ``new_times (M,)`` inside the recorded span."""
    v, tail = _flat("values", values)
    out = _core.resample_at(as_float_array("times", times), v, as_float_array("new_times", new_times), _method(method))
    return out.reshape((out.shape[0], *tail))


def resample(
    times: ArrayLike, values: ArrayLike, rate: float, method: Interpolation = "cubic"
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``values (T, ...)`` resampled at ``rate`` Hz from the first time: ``(new_times, values)``."""
    v, tail = _flat("values", values)
    try:
        r = float(rate)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(f"rate: must be a number, got {rate!r}", "rate") from exc
    nt, out = _core.resample(as_float_array("times", times), v, r, _method(method))
    return nt, out.reshape((out.shape[0], *tail))


def to_fixed(
    times: ArrayLike, values: ArrayLike, n: int = FIXED_FRAMES, method: Interpolation = "cubic"
) -> NDArray[np.float64]:
    """The paper's layout ``(n, 1 + D)``: ``n`` frames evenly spaced over the motion, each
    ``[t, v1, ..., vD]`` with ``t`` the time since the start; ``values`` is ``(T, D)`` or
    ``(T, K, 3)``. ``.ravel()`` gives the frame-major vector."""
    v, _ = _flat("values", values)
    count = integer("n", n, minimum=2, maximum=MAX_ELEMENTS)
    return _core.to_fixed(as_float_array("times", times), v, count, _method(method))


@dataclass(frozen=True, eq=False)
class Dataset:
    """``S`` motions in the paper's fixed layout: observations ``O (S, n (1 + 3 K))`` and actions
    ``theta (S, n (1 + 3 G))`` (``G = 2`` grippers), frame-major."""

    observations: NDArray[np.float64]
    actions: NDArray[np.float64]
    n_frames: int = FIXED_FRAMES

    def __post_init__(self) -> None:
        for name in ("observations", "actions"):
            a = getattr(self, name)
            if a.ndim != 2 or a.shape[1] % self.n_frames or (a.shape[1] // self.n_frames - 1) % 3:
                raise ShapeError(f"{name}: expected (S, {self.n_frames} (1 + 3 K)), got {a.shape}", name)
        if self.observations.shape[0] != self.actions.shape[0]:
            raise ShapeError(
                f"actions: {self.actions.shape[0]} motions, observations have {self.observations.shape[0]}", "actions"
            )

    @classmethod
    def from_motions(
        cls,
        markers: Sequence[tuple[ArrayLike, ArrayLike]],
        grippers: Sequence[tuple[ArrayLike, ArrayLike]],
        n: int = FIXED_FRAMES,
        method: Interpolation = "cubic",
    ) -> Dataset:
        """Stacks motions given as ``(times, points (T, K, 3))`` and ``(times, grippers (T, G, 3))``."""
        if len(markers) != len(grippers) or not markers:
            raise InvalidArgumentError(
                f"grippers: need one per motion and at least one motion, got {len(markers)} and {len(grippers)}",
                "grippers",
            )
        o = np.stack([to_fixed(t, p, n, method).ravel() for t, p in markers])
        a = np.stack([to_fixed(t, g, n, method).ravel() for t, g in grippers])
        return cls(o, a, n)

    @property
    def n_motions(self) -> int:
        """Number of motions ``S``."""
        return int(self.observations.shape[0])

    @property
    def n_markers(self) -> int:
        """Markers per observation frame ``K``."""
        return (self.observations.shape[1] // self.n_frames - 1) // 3

    @property
    def n_grippers(self) -> int:
        """Control points per action frame ``G``."""
        return (self.actions.shape[1] // self.n_frames - 1) // 3

    def _frames(self, a: NDArray[np.float64], i: int) -> NDArray[np.float64]:
        if not -self.n_motions <= i < self.n_motions:
            raise InvalidArgumentError(f"i: motion {i} out of range for {self.n_motions} motions", "i")
        return a[i].reshape(self.n_frames, -1)

    def times(self, i: int) -> NDArray[np.float64]:
        """Times since the start ``(n,)`` of motion ``i``."""
        return self._frames(self.observations, i)[:, 0]

    def markers(self, i: int) -> NDArray[np.float64]:
        """Marker positions ``(n, K, 3)`` of motion ``i`` (a view)."""
        return self._frames(self.observations, i)[:, 1:].reshape(self.n_frames, -1, 3)

    def grippers(self, i: int) -> NDArray[np.float64]:
        """Gripper positions ``(n, G, 3)`` of motion ``i`` (a view)."""
        return self._frames(self.actions, i)[:, 1:].reshape(self.n_frames, -1, 3)

    def durations(self) -> NDArray[np.float64]:
        """Durations ``(S,)``: the last frame's ``t`` of each observation."""
        return self.observations.reshape(self.n_motions, self.n_frames, -1)[:, -1, 0].copy()

    def to_npz(self, path: str | Path) -> None:
        """Writes the dataset to a numpy ``.npz`` archive."""
        np.savez(
            path,
            kind=np.array("dataset"),
            observations=self.observations,
            actions=self.actions,
            n_frames=np.array(self.n_frames),
        )

    @classmethod
    def from_arrays(cls, data: Any) -> Dataset:
        """Builds a dataset from a mapping with ``observations``, ``actions``, ``n_frames``."""
        return cls(
            np.ascontiguousarray(data["observations"], dtype=np.float64),
            np.ascontiguousarray(data["actions"], dtype=np.float64),
            int(data["n_frames"]),
        )
