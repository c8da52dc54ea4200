"""C3D files in and out with ezc3d: millimetres in the file, metres in memory."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap.recording import Recording

__all__ = ["C3DError", "read_c3d", "write_c3d"]

_TO_METRES = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


class C3DError(InvalidArgumentError):
    """A C3D file could not be read or written (missing, truncated, empty or not C3D)."""


def _ezc3d():  # imported lazily: ezc3d pulls in a sizeable native library
    import ezc3d

    return ezc3d


def _check_length(p: Path, size: int, head: bytes, param_head: bytes) -> None:
    """Compares the file's size with what its header announces (Intel byte order only: the
    byte order of the header words is given by the parameter section's processor type)."""
    if len(param_head) < 4 or param_head[3] != 84:
        return
    points, analog, first, last = np.frombuffer(head[2:10], dtype="<u2")
    scale = float(np.frombuffer(head[12:16], dtype="<f4")[0])
    data_start = int(np.frombuffer(head[16:18], dtype="<u2")[0])
    if last == 0xFFFF or last < first:
        return
    word = 4 if scale < 0 else 2
    frame_bytes = int(points) * 4 * word + int(analog) * word
    expected = (data_start - 1) * 512 + (int(last) - int(first) + 1) * frame_bytes
    if size < expected:
        raise C3DError(f"path: {p} is truncated: {size} bytes, its header announces {expected}", "path")


def read_c3d(path: str | Path) -> Recording:
    """Reads the 3-D points of a C3D file.

    Samples with a negative residual (the C3D mark of an invalid sample) or NaN coordinates
    become NaN. POINT:UNITS must be mm, cm or m; coordinates are converted to metres. Times are
    ``(first_frame + i) / POINT:RATE``.

    Raises :class:`C3DError` (``argument = "path"``) for a missing, empty, truncated or non-C3D
    file.
    """
    p = Path(path)
    if not p.is_file():
        raise C3DError(f"path: no such file: {p}", "path")
    size = p.stat().st_size
    if size < 512:
        raise C3DError(f"path: {p} is not a C3D file ({size} bytes, shorter than a C3D header)", "path")
    with p.open("rb") as f:
        head = f.read(512)
        f.seek(max(head[0] - 1, 0) * 512)
        param_head = f.read(4)
    if head[1] != 0x50:
        raise C3DError(f"path: {p} is not a C3D file (no C3D signature in its header)", "path")
    _check_length(p, size, head, param_head)
    try:
        c = _ezc3d().c3d(str(p))
    except Exception as exc:
        raise C3DError(f"path: {p} could not be read as C3D ({exc})", "path") from exc
    try:
        par = c["parameters"]["POINT"]
        rate = float(par["RATE"]["value"][0])
        units = str(par["UNITS"]["value"][0]).strip().lower() if "UNITS" in par else "mm"
        labels = [str(s).strip() for s in par["LABELS"]["value"]] if "LABELS" in par else []
        data = np.asarray(c["data"]["points"], dtype=np.float64)
        residuals = np.asarray(c["data"]["meta_points"]["residuals"], dtype=np.float64)
        first = int(c["header"]["points"]["first_frame"])
    except (KeyError, IndexError, TypeError, ValueError) as exc:
        raise C3DError(f"path: {p} lacks the POINT parameters of a C3D file ({exc})", "path") from exc
    if units not in _TO_METRES:
        raise C3DError(f"path: {p} has POINT:UNITS {units!r}; expected mm, cm or m", "path")
    n_frames, n_points = data.shape[2], data.shape[1]
    expected = int(c["header"]["points"]["last_frame"]) - first + 1
    if n_frames == 0 or n_frames < expected:
        raise C3DError(f"path: {p} is truncated or empty: {n_frames} of {expected} frames of point data", "path")
    pts = np.ascontiguousarray(np.transpose(data[:3], (2, 1, 0))) * _TO_METRES[units]
    invalid = np.transpose(residuals[0], (1, 0)) < 0
    pts[invalid] = np.nan
    pts[np.isnan(pts).any(axis=2)] = np.nan
    if len(labels) < n_points:
        labels += [f"M{i:02d}" for i in range(len(labels), n_points)]
    times = (first + np.arange(n_frames)) / rate
    return Recording(times, pts, labels[:n_points], rate)


def write_c3d(path: str | Path, recording: Recording) -> None:
    """Writes a recording's points to a C3D file (floating point, millimetres).

    POINT:RATE is the recording's rate and its times must be evenly spaced at that rate (C3D
    stores frame numbers, not times); absent samples get residual -1. POINT:SCALE is negative
    (floating-point storage) with magnitude ``max |x| / 32000`` mm, the resolution the data
    would have in the integer format.
    """
    if not isinstance(recording, Recording):
        raise InvalidArgumentError(f"recording: must be a Recording, got {type(recording).__name__}", "recording")
    t = recording.times
    if t.size > 1 and not np.allclose(np.diff(t), 1.0 / recording.rate, rtol=1e-6, atol=1e-9):
        raise InvalidArgumentError(
            "recording: times are not evenly spaced at its rate; C3D needs a constant rate", "recording"
        )
    first = round(t[0] * recording.rate)
    if abs(first - t[0] * recording.rate) > 1e-6 or first < 0:
        raise InvalidArgumentError(
            "recording: times[0] must be a non-negative whole number of frames at its rate", "recording"
        )
    ezc3d = _ezc3d()
    c = ezc3d.c3d()
    mm = recording.points * 1000.0
    valid = ~np.isnan(mm[..., 0])
    peak = float(np.nanmax(np.abs(mm))) if valid.any() else 1.0
    c["parameters"]["POINT"]["RATE"]["value"] = [float(recording.rate)]
    c["parameters"]["POINT"]["LABELS"]["value"] = list(recording.labels)
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c["parameters"]["POINT"]["SCALE"]["value"] = [-max(peak, 1e-9) / 32000.0]
    data = np.ones((4, recording.n_points, recording.n_frames))
    data[:3] = np.transpose(np.where(valid[..., None], mm, 0.0), (2, 1, 0))
    c["data"]["points"] = data
    residual = np.where(valid, 0.0, -1.0).T[None]
    c["data"]["meta_points"]["residuals"] = residual
    c["data"]["meta_points"]["camera_masks"] = np.zeros((7, recording.n_points, recording.n_frames), dtype=bool)
    if first:
        c["header"]["points"]["first_frame"] = int(first)
    try:
        c.write(str(path))
    except Exception as exc:
        raise C3DError(f"path: could not write {path} ({exc})", "path") from exc
