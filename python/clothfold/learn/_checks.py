"""Argument checks shared by the learning algorithms."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from clothfold._arrays import as_float_array
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError

__all__ = ["matrix", "positive"]


def matrix(name: str, value: Any, *, min_rows: int = 1, cols: int | None = None) -> NDArray[np.float64]:
    """A finite 2-D float array with at least ``min_rows`` rows (and ``cols`` columns if given)."""
    x = as_float_array(name, value)
    if x.ndim != 2 or (cols is not None and x.shape[1] != cols):
        want = f"(N, {cols})" if cols is not None else "(N, D)"
        raise ShapeError(f"{name}: expected shape {want}, got {x.shape}", name)
    if x.shape[0] < min_rows:
        raise InvalidArgumentError(f"{name}: needs at least {min_rows} rows, got {x.shape[0]}", name)
    if not np.all(np.isfinite(x)):
        raise NonFiniteError(f"{name}: non-finite value", name)
    return x


def positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """``value`` as a finite float > 0 (or >= 0)."""
    v = float(value)
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise InvalidArgumentError(f"{name}: must be {'>=' if allow_zero else '>'} 0, got {value!r}", name)
    return v
