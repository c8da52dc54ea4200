"""Conversion of user input to the arrays the native core takes (float64, C-contiguous)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError

__all__ = ["as_float_array"]


def as_float_array(name: str, value: Any) -> NDArray[np.float64]:
    """``value`` as a C-contiguous float64 array, copying only when needed.

    Raises :class:`InvalidArgumentError` naming ``name`` when it cannot be read as numbers.
    """
    try:
        return np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(f"{name}: cannot be read as a float64 array ({exc})", name) from exc
