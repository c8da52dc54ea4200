"""Reading C3D files: every processor type and point format, metres in memory.

The file is parsed here, not by a native library, so no file can take the process down: the
structure is checked first (:mod:`clothfold.mocap.c3d_format`), then the point frames are read
with numpy. :func:`write_c3d` lives in :mod:`clothfold.mocap.c3d_write`.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from clothfold.mocap.c3d_format import _INT16, C3DError, Layout, decode_floats, parse
from clothfold.mocap.c3d_write import write_c3d
from clothfold.mocap.recording import Recording

__all__ = ["C3DError", "C3DWarning", "read_c3d", "write_c3d"]

#: POINT:UNITS values understood, to metres (writers also use the spelt-out and cut-off forms).
UNITS = {"mm": 1e-3, "millimeter": 1e-3, "millimeters": 1e-3, "millimetre": 1e-3, "millimetres": 1e-3}
UNITS |= {"cm": 1e-2, "centimeter": 1e-2, "centimeters": 1e-2, "centimetre": 1e-2, "centimetres": 1e-2}
UNITS |= {"m": 1.0, "met": 1.0, "mete": 1.0, "meter": 1.0, "meters": 1.0, "metr": 1.0, "metre": 1.0, "metres": 1.0}


class C3DWarning(UserWarning):
    """A C3D file was read, but not all it announces was there (a note names the file)."""


def _units(path: Path, lay: Layout) -> float:
    p = lay.get("POINT", "UNITS")
    names = [s.replace("\x00", "").strip().lower() for s in p.strings()] if p is not None and p.kind == -1 else []
    unit = names[0] if names and names[0] else "mm"  # the format's default unit
    if unit not in UNITS:
        raise C3DError(f"path: {path} has POINT:UNITS {unit!r}; expected mm, cm or m", "path")
    return UNITS[unit]


def _labels(lay: Layout) -> list[str]:
    labels: list[str] = []
    for name in ["LABELS"] + [f"LABELS{i}" for i in range(2, 256)]:
        p = lay.get("POINT", name)
        if p is None or p.kind != -1:
            break
        labels += p.strings()
    labels = [s.replace("\x00", "").strip() for s in labels[: lay.points]]
    return labels + [f"M{i:02d}" for i in range(len(labels), lay.points)]


def read_c3d(path: str | Path) -> Recording:
    """Reads the 3-D points of a C3D file, whatever its processor type (Intel, DEC, SGI/MIPS)
    and point format (16-bit integers times a positive POINT:SCALE, or floats when it is
    negative).

    Samples with a negative residual word (the C3D mark of an invalid sample) or NaN coordinates
    become NaN. POINT:UNITS (mm, cm or m; mm when absent) is converted to metres. Times are
    ``(first_frame - 1 + i) / POINT:RATE``; beyond 65,535 frames the count and the first frame
    come from the parameters (see :mod:`clothfold.mocap.c3d_format`). A file that stops on a
    frame boundary before all its announced frames is read up to there with a
    :class:`C3DWarning`.

    Raises :class:`C3DError` (``argument = "path"``) naming the file for a missing, empty,
    truncated, corrupt or non-C3D file, and for one with no marker data.
    """
    p = Path(path)
    if not p.is_file():
        raise C3DError(f"path: no such file: {p}", "path")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise C3DError(f"path: {p} could not be read ({exc.strerror})", "path") from exc
    lay = parse(p, data)
    if lay.points == 0:
        held = f"only {lay.analog_words} analog samples a frame" if lay.analog_words else "nothing"
        raise C3DError(f"path: {p} has no marker data (0 points in its header; it holds {held})", "path")
    if ("POINT", "USED") not in lay.parameters:
        raise C3DError(f"path: {p} lacks the POINT parameters that describe its markers", "path")
    rate = lay.number("POINT", "RATE")
    rate = rate if rate is not None and np.isfinite(rate) and rate > 0 else lay.rate
    if not (np.isfinite(rate) and rate > 0):
        raise C3DError(f"path: {p} has no usable point rate (POINT:RATE and the header give {rate})", "path")
    n_frames = lay.frames
    if n_frames < lay.announced:
        msg = f"{p}: announces {lay.announced} frames but holds {n_frames}; the {n_frames} are read"
        warnings.warn(msg, C3DWarning, stacklevel=2)
    if n_frames == 0:
        raise C3DError(f"path: {p} holds no frames of point data", "path")
    count = n_frames * lay.frame_words
    if lay.floating:
        raw = np.frombuffer(data, dtype=np.uint8, count=4 * count, offset=lay.data_offset)
        words = decode_floats(raw, lay.processor).reshape(n_frames, lay.frame_words)
        xyzr = words[:, : 4 * lay.points].reshape(n_frames, lay.points, 4)
        xyz = xyzr[..., :3]
    else:
        ints = np.frombuffer(data, dtype=_INT16[lay.processor], count=count, offset=lay.data_offset)
        xyzr = ints.reshape(n_frames, lay.frame_words)[:, : 4 * lay.points].reshape(n_frames, lay.points, 4)
        xyz = xyzr[..., :3] * lay.scale
    pts = xyz * _units(p, lay)
    invalid = (xyzr[..., 3] < 0) | np.isnan(pts).any(axis=2)
    pts[invalid] = np.nan
    bad = np.isinf(pts).any(axis=2)
    if bad.any():
        f, m = (int(i[0]) for i in np.nonzero(bad))
        raise C3DError(f"path: {p} has a coordinate beyond float range in frame {f}, point {m}", "path")
    times = (max(lay.first_frame - 1, 0) + np.arange(n_frames)) / rate
    return Recording(times, np.ascontiguousarray(pts), _labels(lay), rate)
