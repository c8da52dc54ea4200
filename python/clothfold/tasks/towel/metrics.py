"""Ground-truth fold metrics, beyond the paper's reward.

- **Fold quality**: the fraction (0-1) of a region's rest area lying flat on the table: a
  triangle counts when each of its vertices is within ``height_tolerance`` of the table top and
  its normal is within ``max_tilt`` of vertical.
- **Fold error**: the mean distance between each particle of the folded-over half and its mirror
  particle on the other half, as SoftGym's ClothFold measures it (0 for a perfect fold).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold._checks import as_float_array
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError

__all__ = ["fold_error", "fold_quality", "grid_mirror_pairs"]


def _points(name: str, value: ArrayLike) -> NDArray[np.float64]:
    p = as_float_array(name, value)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ShapeError(f"{name}: expected shape (N, 3), got {p.shape}", name)
    if not np.all(np.isfinite(p)):
        raise NonFiniteError(f"{name}: non-finite value", name)
    return p


def _triangles(value: ArrayLike, n: int) -> NDArray[np.int64]:
    t = np.asarray(value)
    if t.ndim != 2 or t.shape[1] != 3 or not np.issubdtype(t.dtype, np.integer):
        raise ShapeError(f"triangles: expected an integer array (F, 3), got {t.dtype} {t.shape}", "triangles")
    if t.size and (t.min() < 0 or t.max() >= n):
        raise InvalidArgumentError("triangles: index out of range of the positions", "triangles")
    return t.astype(np.int64)


def fold_quality(
    positions: ArrayLike,
    triangles: ArrayLike,
    region: ArrayLike,
    table_top: float,
    *,
    rest: ArrayLike | None = None,
    height_tolerance: float = 0.01,
    max_tilt: float = np.radians(15.0),
) -> float:
    """Fraction of the region's rest area lying flat on the table.

    Args:
        positions: ``(N, 3)`` particle positions at the end of the swing.
        triangles: ``(F, 3)`` particle indices.
        region: ``(N,)`` boolean mask of the particles of the half that should lie on the table;
            a triangle belongs to it when all three of its particles do.
        table_top: height of the table top (metres).
        rest: ``(N, 3)`` rest positions for the area weights (default: ``positions``).
        height_tolerance: how far above (or below) the top a vertex may be.
        max_tilt: largest angle between a flat triangle's normal and the vertical, radians.
    """
    x = _points("positions", positions)
    t = _triangles(triangles, x.shape[0])
    mask = np.asarray(region, dtype=bool)
    if mask.shape != (x.shape[0],):
        raise ShapeError(f"region: expected shape ({x.shape[0]},), got {mask.shape}", "region")
    r = x if rest is None else _points("rest", rest)
    if r.shape != x.shape:
        raise ShapeError(f"rest: expected shape {x.shape}, got {r.shape}", "rest")
    inside = mask[t].all(axis=1)
    if not inside.any():
        raise InvalidArgumentError("region: contains no whole triangle", "region")
    tri = t[inside]

    def areas_normals(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        c = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
        n = np.linalg.norm(c, axis=1)
        return 0.5 * n, c / np.maximum(n, 1e-300)[:, None]

    rest_area, _ = areas_normals(r)
    _, normals = areas_normals(x)
    low = np.abs(x[tri, 2] - float(table_top)).max(axis=1) <= height_tolerance
    level = np.abs(normals[:, 2]) >= np.cos(max_tilt)
    return float(rest_area[low & level].sum() / rest_area.sum())


def grid_mirror_pairs(nx: int, ny: int, axis: int = 1) -> NDArray[np.int64]:
    """Particle pairs mirrored across the middle of a grid sheet (particle ``i + nx * j``).

    ``axis = 1`` folds across the second grid axis (row ``j`` pairs with row ``ny - 1 - j``),
    ``axis = 0`` across the first. The first column of the result is the half with the lower
    index along the folded axis. A middle row (odd count) has no partner and is left out.
    """
    if nx < 1 or ny < 1:
        raise InvalidArgumentError(f"nx, ny: must be >= 1, got {nx}, {ny}", "nx")
    if axis not in (0, 1):
        raise InvalidArgumentError(f"axis: must be 0 or 1, got {axis}", "axis")
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    if axis == 1:
        keep = j < ny // 2
        a, b = i[keep] + nx * j[keep], i[keep] + nx * (ny - 1 - j[keep])
    else:
        keep = i < nx // 2
        a, b = i[keep] + nx * j[keep], (nx - 1 - i[keep]) + nx * j[keep]
    return np.column_stack([a, b]).astype(np.int64)


def fold_error(positions: ArrayLike, pairs: ArrayLike) -> float:
    """Mean distance (metres) between the particles of each mirror pair ``(P, 2)``."""
    x = _points("positions", positions)
    p = np.asarray(pairs)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] == 0 or not np.issubdtype(p.dtype, np.integer):
        raise ShapeError(f"pairs: expected a non-empty integer array (P, 2), got {p.dtype} {p.shape}", "pairs")
    if p.min() < 0 or p.max() >= x.shape[0]:
        raise InvalidArgumentError("pairs: index out of range of the positions", "pairs")
    return float(np.linalg.norm(x[p[:, 0]] - x[p[:, 1]], axis=1).mean())
