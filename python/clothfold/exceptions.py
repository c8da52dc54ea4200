"""The clothfold exception tree.

Every error clothfold raises on purpose is a :class:`ClothfoldError`. Errors caused by a bad
argument also subclass :class:`ValueError` and carry the argument's name in ``.argument``, so a
caller can catch them either way. The native core raises these same classes (its errors are
mapped onto them in one place, ``rust/clothfold-py/src/errors.rs``).
"""

from __future__ import annotations

__all__ = [
    "ClothfoldError",
    "DegenerateInputError",
    "InternalError",
    "InvalidArgumentError",
    "NonFiniteError",
    "ShapeError",
    "SimulationError",
]


class ClothfoldError(Exception):
    """Root of every error clothfold raises."""


class InvalidArgumentError(ClothfoldError, ValueError):
    """An argument has an invalid value; ``.argument`` names it."""

    def __init__(self, message: str, argument: str | None = None) -> None:
        super().__init__(message)
        self.argument = argument


class ShapeError(InvalidArgumentError):
    """An array argument has the wrong shape or length."""


class NonFiniteError(InvalidArgumentError):
    """An array argument holds NaN or an infinite value where finite numbers are required."""


class DegenerateInputError(InvalidArgumentError):
    """A geometric input is degenerate (coincident points, zero area, ...)."""


class SimulationError(ClothfoldError):
    """A simulation went unstable; ``.frame`` is the output frame where it was detected."""

    def __init__(self, message: str, frame: int | None = None) -> None:
        super().__init__(message)
        self.frame = frame


class InternalError(ClothfoldError):
    """A fault inside the native core (a Rust panic caught at the boundary): a bug, never a
    crash; the message says where it happened."""
