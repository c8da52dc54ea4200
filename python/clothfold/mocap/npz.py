"""``.npz`` archives of recordings and of fixed-length datasets."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap.recording import Recording
from clothfold.trajectory import Dataset

__all__ = ["from_npz", "to_npz"]


def to_npz(path: str | Path, data: Recording | Dataset) -> None:
    """Writes a :class:`Recording` or a fixed-length :class:`~clothfold.trajectory.Dataset`."""
    if isinstance(data, Recording | Dataset):
        data.to_npz(path)
    else:
        raise InvalidArgumentError(f"data: must be a Recording or a Dataset, got {type(data).__name__}", "data")


def from_npz(path: str | Path) -> Recording | Dataset:
    """Reads what :func:`to_npz` wrote."""
    p = Path(path)
    if not p.is_file():
        raise InvalidArgumentError(f"path: no such file: {p}", "path")
    try:
        with np.load(p, allow_pickle=False) as f:
            kind = str(f["kind"])
            if kind == "recording":
                return Recording.from_arrays(f)
            if kind == "dataset":
                return Dataset.from_arrays(f)
    except (OSError, ValueError, KeyError) as exc:
        raise InvalidArgumentError(f"path: {p} is not a clothfold .npz archive ({exc})", "path") from exc
    raise InvalidArgumentError(f"path: {p} holds an unknown kind {kind!r}", "path")
