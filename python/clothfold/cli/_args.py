"""Argument types of the command line: every number checked for type and range, every output
path checked for writability while the arguments are parsed, before any work starts.

Each factory returns a callable for ``argparse``'s ``type=``; a bad value raises
``argparse.ArgumentTypeError``, which the parser reports as a usage error (exit code 2, one
line on stderr).

Example:
    >>> count(1)("3"), real(0.0, strict=True)("0.5")
    (3, 0.5)
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path

__all__ = ["MAX_COUNT", "OneLineParser", "count", "input_path", "out_dir", "out_file", "real"]

#: The largest count any option takes (episodes, seeds, demonstrations, iterations...).
MAX_COUNT = 1_000_000


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line on stderr and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def count(minimum: int = 0, maximum: int = MAX_COUNT) -> Callable[[str], int]:
    """An integer option in ``[minimum, maximum]``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(f"must be in [{minimum}, {maximum}], got {value}")
        return value

    parse.__name__ = "integer"
    return parse


def real(minimum: float = -math.inf, maximum: float = math.inf, *, strict: bool = False) -> Callable[[str], float]:
    """A finite float option in ``[minimum, maximum]`` (``(minimum, maximum]`` when ``strict``)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        low_ok = value > minimum if strict else value >= minimum
        if not (math.isfinite(value) and low_ok and value <= maximum):
            low = "(" if strict else "["
            raise argparse.ArgumentTypeError(f"must be a finite number in {low}{minimum}, {maximum}], got {text}")
        return value

    parse.__name__ = "number"
    return parse


def _writable_parent(path: Path) -> None:
    parent = path.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{path}: cannot be created ({parent} is not a writable folder)")


def out_dir(text: str) -> Path:
    """An output folder: an existing writable folder, or one that can be created."""
    path = Path(text)
    if path.exists():
        if not path.is_dir():
            raise argparse.ArgumentTypeError(f"{path}: exists and is not a folder")
        if not os.access(path, os.W_OK | os.X_OK):
            raise argparse.ArgumentTypeError(f"{path}: folder is not writable")
    else:
        _writable_parent(path)
    return path


def out_file(text: str) -> Path:
    """An output file whose folder exists and is writable (an existing file is replaced)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{path}: is a folder, not a file")
    parent = path.absolute().parent
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"{path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise argparse.ArgumentTypeError(f"{path}: cannot be written")
    return path


def input_path(text: str) -> Path:
    """An existing file or folder to read."""
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"{path}: does not exist")
    return path
