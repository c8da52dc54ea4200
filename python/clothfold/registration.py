"""Rigid registration of point clouds and the towel paper's reward (its Algorithm 1).

All work runs in the native core with the GIL released; these functions only convert their
arguments and spell the options.

Example:
    >>> import numpy as np
    >>> from clothfold.registration import icp, reward
    >>> rng = np.random.default_rng(0)
    >>> towel = rng.uniform(-0.3, 0.3, size=(28, 3)) * [1.0, 0.6, 0.05]
    >>> moved = towel + [0.1, 0.0, 0.02]
    >>> result = icp(towel, moved)
    >>> bool(result.mean_error < 1e-9)
    True
    >>> round(reward(towel[None], moved), 6)
    1.0
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold import _core
from clothfold._checks import MAX_ITERATIONS, MAX_RESTARTS, as_float_array, integer, number
from clothfold._core import IcpResult
from clothfold.exceptions import InvalidArgumentError, NonFiniteError

__all__ = [
    "ERROR_SCALE_MM",
    "IcpResult",
    "icp",
    "kabsch",
    "min_icp_error",
    "min_icp_errors",
    "reward",
    "reward_from_error",
    "rewards",
    "ring_permutations",
]

#: The reward's length scale: ``R = exp(-error_mm / ERROR_SCALE_MM)``.
ERROR_SCALE_MM = 100.0

Method = Literal["icp", "labelled"]


def _restarts(restarts: int | str) -> int:
    if restarts == "auto":
        return -1
    if restarts == "all":
        return -2
    if isinstance(restarts, bool) or not isinstance(restarts, int | np.integer):
        raise InvalidArgumentError(f"restarts: must be 'auto', 'all' or an int, got {restarts!r}", "restarts")
    if not 1 <= restarts <= MAX_RESTARTS:
        raise InvalidArgumentError(
            f"restarts: must be 'auto', 'all' or in [1, {MAX_RESTARTS}], got {restarts}", "restarts"
        )
    return int(restarts)


def kabsch(source: ArrayLike, target: ArrayLike, weights: ArrayLike | None = None) -> NDArray[np.float64]:
    """The best proper rigid transform for labelled correspondences ``source[i] -> target[i]``.

    Minimises ``sum_i w_i |R source_i + t - target_i|^2`` over rotations ``R`` (determinant +1;
    the reflection case is handled) and translations ``t``.

    Args:
        source: ``(N, 3)`` points, ``N >= 3``.
        target: ``(N, 3)`` points, labelled like ``source``.
        weights: optional ``(N,)`` non-negative weights, not all zero.

    Returns:
        The ``(4, 4)`` homogeneous matrix ``[[R, t], [0, 1]]``.
    """
    src, dst = as_float_array("source", source), as_float_array("target", target)
    w = None if weights is None else as_float_array("weights", weights)
    fit = _core.kabsch(src, dst, w)
    if np.all(np.isfinite(fit)):
        return fit
    return _kabsch_scaled(src, dst, w)


def _kabsch_scaled(
    src: NDArray[np.float64], dst: NDArray[np.float64], w: NDArray[np.float64] | None
) -> NDArray[np.float64]:
    """Kabsch on coordinates divided by their largest magnitude (and weights by theirs), for
    inputs whose squares leave floating-point range; the translation is scaled back."""
    scale = max(float(np.max(np.abs(src), initial=0.0)), float(np.max(np.abs(dst), initial=0.0)))
    if w is not None:
        top = float(np.max(np.abs(w), initial=0.0))
        w = w / top if np.isfinite(top) and top > 0 else w
    if scale > 0 and np.isfinite(scale):
        fit = _core.kabsch(src / scale, dst / scale, w)
        fit[:3, 3] *= scale
        if np.all(np.isfinite(fit)):
            return fit
    argument = "weights" if w is not None and not np.all(np.isfinite(w)) else "source"
    raise NonFiniteError(f"{argument}: values too large for a finite rigid fit", argument)


def icp(
    source: ArrayLike,
    target: ArrayLike,
    *,
    max_iterations: int = 50,
    tolerance: float = 1e-6,
    trim: float = 0.0,
    restarts: int | Literal["auto", "all"] = "auto",
) -> IcpResult:
    """Point-to-point ICP of ``source`` onto ``target`` with nearest-neighbour correspondences.

    Args:
        source: ``(N, 3)`` points to move, ``N >= 3``.
        target: ``(M, 3)`` points to align to, ``M >= 3``.
        max_iterations: transform updates per start, ``>= 1``.
        tolerance: stop when the mean error changes by less than this (metres).
        trim: fraction in ``[0, 1)`` of the worst pairs left out of every fit.
        restarts: ``"auto"`` (centroid alignment plus the principal-axes rotations over the axis
            orders the principal variances leave ambiguous: 5 starts, 9 when two principal axes
            are nearly interchangeable, as on a flat near-square towel, 25 when all three are),
            ``"all"`` (all 6 axis orders: 25 starts) or a count; ``1`` is plain ICP from the
            centroid-aligned start. The start with the lowest final error wins.

    Returns:
        An :class:`IcpResult`: ``transform`` (4 x 4, ``target ~ R source + t``), ``mean_error``
        and ``rmse`` in metres over the (kept) source points' nearest neighbours,
        ``iterations``, ``converged`` and the winning ``start``.
    """
    return _core.icp(
        as_float_array("source", source),
        as_float_array("target", target),
        integer("max_iterations", max_iterations, maximum=MAX_ITERATIONS),
        number("tolerance", tolerance),
        number("trim", trim),
        _restarts(restarts),
    )


def _permutations(permutations: ArrayLike | None) -> NDArray[np.int64] | None:
    if permutations is None:
        return None
    p = np.asarray(permutations)
    if p.ndim != 2 or not np.issubdtype(p.dtype, np.integer):
        raise InvalidArgumentError(
            f"permutations: must be a 2-D integer array (P, K), got {p.dtype} of shape {p.shape}",
            "permutations",
        )
    return np.ascontiguousarray(p, dtype=np.int64)


def min_icp_error(
    training_finals: ArrayLike,
    final: ArrayLike,
    *,
    method: Method = "icp",
    permutations: ArrayLike | None = None,
    max_iterations: int = 50,
    tolerance: float = 1e-6,
    trim: float = 0.0,
    restarts: int | Literal["auto", "all"] = "auto",
) -> tuple[float, int]:
    """Algorithm 1 without its exponential: the smallest registration error (metres) between
    ``final`` and the training final frames, and the index of the frame that gave it.

    Args:
        training_finals: ``(S, K, 3)`` final frames of the training observations, ``S >= 1``.
        final: ``(K, 3)`` final frame of the current observation.
        method: ``"icp"``, the paper's: ICP of each training frame onto ``final``, mean
            nearest-neighbour error; ``"labelled"``: Kabsch on the labelled markers, the best
            over ``permutations`` (rows relabelling the current frame, e.g. from
            :func:`ring_permutations`; default: the identity only). No correspondence search.
        permutations: ``(P, K)`` relabelings for ``method="labelled"``.
        max_iterations, tolerance, trim, restarts: ICP settings, as in :func:`icp`. Except with
            ``restarts="all"``, a training frame is skipped when a lower bound on its error over
            every rigid transform already reaches the best error found; the result is exactly
            the exhaustive search's.
    """
    error, index = _core.min_icp_error(
        as_float_array("training_finals", training_finals),
        as_float_array("final", final),
        method,
        integer("max_iterations", max_iterations, maximum=MAX_ITERATIONS),
        number("tolerance", tolerance),
        number("trim", trim),
        _restarts(restarts),
        _permutations(permutations),
    )
    return error, index


def reward_from_error(error_m: float | NDArray[np.float64]) -> Any:
    """The paper's reward for a registration error in metres: ``exp(-1000 e / 100)``."""
    return np.exp(-np.asarray(error_m) * 1000.0 / ERROR_SCALE_MM)


def reward(training_finals: ArrayLike, final: ArrayLike, **options: Any) -> float:
    """The reward ``R(O^t, O^c)`` of Algorithm 1: ``exp(-min_i error_mm(O_i, O^c) / 100)``.

    Takes the final frames directly: ``training_finals (S, K, 3)`` and ``final (K, 3)``.
    Keyword options are those of :func:`min_icp_error`. The value lies in ``(0, 1]``.
    """
    error, _ = min_icp_error(training_finals, final, **options)
    return float(reward_from_error(error))


def min_icp_errors(
    training_finals: ArrayLike,
    finals: ArrayLike,
    *,
    method: Method = "icp",
    permutations: ArrayLike | None = None,
    max_iterations: int = 50,
    tolerance: float = 1e-6,
    trim: float = 0.0,
    restarts: int | Literal["auto", "all"] = "auto",
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """:func:`min_icp_error` for many current frames ``finals (C, K, 3)`` at once, in parallel
    over frames with the GIL released. Returns ``(errors_m (C,), indices (C,))``.
    """
    errors, indices = _core.min_errors(
        as_float_array("training_finals", training_finals),
        as_float_array("finals", finals),
        method,
        integer("max_iterations", max_iterations, maximum=MAX_ITERATIONS),
        number("tolerance", tolerance),
        number("trim", trim),
        _restarts(restarts),
        _permutations(permutations),
    )
    return errors, indices


def rewards(training_finals: ArrayLike, finals: ArrayLike, **options: Any) -> NDArray[np.float64]:
    """:func:`reward` for many current frames ``finals (C, K, 3)``: the ``(C,)`` rewards.

    Keyword options are those of :func:`min_icp_error`.
    """
    errors, _ = min_icp_errors(training_finals, finals, **options)
    return np.asarray(reward_from_error(errors), dtype=np.float64)


def ring_permutations(n: int, corners: ArrayLike) -> NDArray[np.int64]:
    """Relabelings of a closed ring of ``n`` markers that map it onto itself as a polygon with the
    given corner indices (cyclic shifts and reversals that send corners to corners and keep the
    count of markers along each edge): 4 for a rectangle, 8 for a square. Identity first.

    Returns:
        ``(P, n)`` int64; row ``p`` relabels marker ``i`` as ``p[i]``.
    """
    c = np.asarray(corners)
    if c.ndim != 1 or not np.issubdtype(c.dtype, np.integer):
        raise InvalidArgumentError("corners: must be a 1-D sequence of ints", "corners")
    corners_ok = [integer("corners", v, minimum=0, maximum=2**62) for v in c]
    return _core.ring_permutations(integer("n", n, maximum=2**62), corners_ok)
