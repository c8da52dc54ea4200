"""Argument checks shared by the package: conversion of user input to the arrays the native
core takes (float64, C-contiguous) and the checks of numbers, counts and matrices.

Each check returns the value in the form the caller works with and raises a
:class:`~clothfold.exceptions.InvalidArgumentError` (or its :class:`ShapeError` /
:class:`NonFiniteError` subclasses) naming the argument.

Example:
    >>> from clothfold._checks import integer, positive
    >>> integer("n", 3, minimum=1), positive("width", "0.5")
    (3, 0.5)
    >>> integer("n", 0, minimum=1)
    Traceback (most recent call last):
    ...
    clothfold.exceptions.InvalidArgumentError: n: must be >= 1, got 0
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError

__all__ = [
    "MAX_COUNT",
    "MAX_ELEMENTS",
    "MAX_ITERATIONS",
    "MAX_RESTARTS",
    "MAX_STEPS",
    "as_float_array",
    "bounded",
    "finite_array",
    "finite_result",
    "grid_size",
    "indices",
    "integer",
    "matrix",
    "number",
    "positive",
    "real_array",
]

#: The most values any one array argument may ask the package to allocate (2^27 float64s,
#: 1 GiB); the native core refuses the same limit (``validate::MAX_ELEMENTS``).
MAX_ELEMENTS = 1 << 27

#: The largest count (of frames, points, basis functions, episodes...) an argument may give.
MAX_COUNT = 1 << 24

#: The most ICP starts (``validate::MAX_RESTARTS`` in the core).
MAX_RESTARTS = 10_000

#: The most ICP transform updates per start (``validate::MAX_ITERATIONS`` in the core).
MAX_ITERATIONS = 1_000_000

#: The most time steps one rollout or simulation may ask for.
MAX_STEPS = 10_000_000


def as_float_array(name: str, value: Any) -> NDArray[np.float64]:
    """``value`` as a C-contiguous float64 array, copying only when needed.

    Raises :class:`InvalidArgumentError` naming ``name`` when it cannot be read as numbers.
    """
    if np.iscomplexobj(value):
        raise InvalidArgumentError(f"{name}: must be real, got a complex array", name)
    try:
        return np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidArgumentError(f"{name}: cannot be read as a float64 array ({exc})", name) from exc


def integer(name: str, value: Any, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an ``int`` (a Python or NumPy integer, not a bool or a float), in
    ``[minimum, maximum]`` where given."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise InvalidArgumentError(f"{name}: must be an int, got {value!r}", name)
    if minimum is not None and value < minimum:
        raise InvalidArgumentError(f"{name}: must be >= {minimum}, got {value}", name)
    if maximum is not None and value > maximum:
        raise InvalidArgumentError(f"{name}: must be <= {maximum}, got {value}", name)
    return int(value)


def real_array(name: str, value: Any) -> NDArray[Any]:
    """``value`` as a NumPy array, refusing complex numbers (which would lose their imaginary
    part silently) and object arrays that are not numbers."""
    if np.iscomplexobj(value):
        raise InvalidArgumentError(f"{name}: must be real, got a complex array", name)
    return as_float_array(name, value)


def indices(name: str, value: Any, size: int) -> NDArray[np.int64]:
    """``value`` as a 1-D int64 array of indices into ``size`` items: integers only (no floats,
    which would truncate, and no boolean masks, which would become 0/1), each in
    ``[0, size)``."""
    a = np.asarray(value)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1 or (a.size and (a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer))):
        raise InvalidArgumentError(f"{name}: must be integer indices, got {a.dtype} of shape {a.shape}", name)
    out = a.astype(np.int64)
    bad = (out < 0) | (out >= size)
    if np.any(bad):
        raise InvalidArgumentError(f"{name}: index {int(out[bad][0])} is out of range for {size} items", name)
    return out


def grid_size(names: tuple[str, str], nx: Any, ny: Any) -> tuple[int, int]:
    """Two grid extents (each an int >= 2) whose product of vertices fits in :data:`MAX_COUNT`."""
    a = integer(names[0], nx, minimum=2, maximum=MAX_COUNT)
    b = integer(names[1], ny, minimum=2, maximum=MAX_COUNT)
    if a * b > MAX_COUNT:
        raise InvalidArgumentError(f"{names[0]}: a {a} x {b} grid has more than {MAX_COUNT} vertices", names[0])
    return a, b


def finite_result(name: str, value: Any, argument: str) -> Any:
    """``value`` unchanged when all its entries are finite; otherwise a
    :class:`NonFiniteError` saying that ``name`` came out non-finite for this ``argument``."""
    if not np.all(np.isfinite(np.asarray(value, dtype=np.float64))):
        raise NonFiniteError(f"{argument}: gives a non-finite {name} (out of floating-point range)", argument)
    return value


def _float(name: str, value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidArgumentError(f"{name}: must be a number, got {value!r}", name) from exc


def number(name: str, value: Any) -> float:
    """``value`` as a ``float`` that is not NaN (infinities pass)."""
    out = _float(name, value)
    if math.isnan(out):
        raise InvalidArgumentError(f"{name}: must not be NaN", name)
    return out


def positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """``value`` as a finite ``float`` > 0 (or >= 0 with ``allow_zero``)."""
    v = number(name, value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise InvalidArgumentError(f"{name}: must be {'>=' if allow_zero else '>'} 0, got {value!r}", name)
    return v


def matrix(name: str, value: Any, *, min_rows: int = 1, cols: int | None = None) -> NDArray[np.float64]:
    """A finite 2-D float array with at least ``min_rows`` rows (and ``cols`` columns if given)."""
    x = as_float_array(name, value)
    if x.ndim != 2 or (cols is not None and x.shape[1] != cols):
        want = f"(N, {cols})" if cols is not None else "(N, D)"
        raise ShapeError(f"{name}: expected shape {want}, got {x.shape}", name)
    if x.shape[1] < 1:
        raise ShapeError(f"{name}: needs at least one column, got shape {x.shape}", name)
    if x.shape[0] < min_rows:
        raise InvalidArgumentError(f"{name}: needs at least {min_rows} rows, got {x.shape[0]}", name)
    if not np.all(np.isfinite(x)):
        raise NonFiniteError(f"{name}: non-finite value", name)
    return x


def bounded(name: str, value: Any, *, minimum: float | None = 0.0, positive: bool = False) -> float:
    """``value`` as a finite ``float``, at least ``minimum`` (``None``: no bound), > 0 if ``positive``."""
    out = _float(name, value)
    if not math.isfinite(out) or (minimum is not None and out < minimum) or (positive and out <= 0):
        bound = "> 0" if positive else f">= {minimum}" if minimum is not None else "finite"
        raise InvalidArgumentError(f"{name}: must be finite and {bound}, got {value!r}", name)
    return out


def finite_array(name: str, value: Any, shape: tuple[int | None, ...], label: str) -> NDArray[np.float64]:
    """A read-only finite float64 array of ``shape`` (``None``: any extent), ``label`` in errors."""
    a = as_float_array(name, value)
    if a.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, a.shape, strict=False)):
        raise ShapeError(f"{name}: expected shape {label}, got {a.shape}", name)
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name}: non-finite value", name)
    a.setflags(write=False)
    return a
