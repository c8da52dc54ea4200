"""A run's ``summary.json``: written atomically, read back to decide what a resumed sweep skips.

A summary is replaced in one step (written to a temporary file in the same directory, flushed to
disk, then renamed over the old one), so a reader sees either the previous summary or the new one,
never half of one, whatever dies when. A run is *complete* when its summary parses and says
``"complete": true``; anything else (no file, a file that does not parse, ``complete`` false or
absent) is a run to redo.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["SUMMARY", "is_complete", "jsonable", "read_summary", "write_json"]

#: The file name of a run's summary inside its run directory.
SUMMARY = "summary.json"


def jsonable(value: Any) -> Any:
    """``value`` as plain JSON types: dataclasses as dicts, paths as strings, NumPy scalars and
    arrays as numbers and lists, tuples as lists."""
    if is_dataclass(value) and not isinstance(value, type):
        return jsonable(asdict(value))
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_json(path: str | Path, data: Any, *, indent: int | None = 1) -> None:
    """Writes ``data`` as JSON to ``path`` atomically: a temporary file beside it, flushed and
    synced, then renamed over ``path``."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(jsonable(data), f, indent=indent)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_summary(run_dir: str | Path) -> dict[str, Any] | None:
    """The summary in ``run_dir``, or None when there is none or it does not parse as a JSON
    object."""
    path = Path(run_dir) / SUMMARY
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def is_complete(summary: dict[str, Any] | None) -> bool:
    """Whether ``summary`` is a finished run's (``"complete": true``)."""
    return summary is not None and summary.get("complete") is True
