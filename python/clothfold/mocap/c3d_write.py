"""Writing C3D files: Intel byte order, float points in millimetres, checked against the
format's limits first so that what is written reads back as it was given.

Frames and the first frame number beyond the header's 16-bit words follow the format's
convention: the header holds 65,535 and TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD hold the
32-bit numbers (POINT:FRAMES holds the count, as a float beyond 32,767). Labels go in
POINT:LABELS, LABELS2, ... (at most 255 to a parameter). The file is written beside its target
and moved onto it, so a failure leaves no half-written file and never passes without a word.
"""

from __future__ import annotations

import os
import struct
import tempfile
from pathlib import Path

import numpy as np

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap.c3d_format import BLOCK, C3DError
from clothfold.mocap.recording import Recording

__all__ = ["write_c3d"]

_F32_MAX = float(np.finfo(np.float32).max)
_F32_TINY = float(np.finfo(np.float32).tiny)
_MAX_FRAME = 2**32 - 1  # TRIAL:ACTUAL_END_FIELD holds two 16-bit words
_MAX_POINTS = 32767  # POINT:USED is a signed 16-bit parameter


def _param(gid: int, name: str, kind: int, dims: tuple[int, ...], data: bytes) -> bytes:
    body = struct.pack("<bB", kind, len(dims)) + bytes(dims) + data + b"\x00"
    return struct.pack("<bb", len(name), gid) + name.encode() + struct.pack("<h", 2 + len(body)) + body


def _group(gid: int, name: str) -> bytes:
    return struct.pack("<bb", len(name), -gid) + name.encode() + struct.pack("<h", 3) + b"\x00"


def _chars(gid: int, name: str, strings: list[str], width: int) -> bytes:
    data = b"".join(s.encode("ascii").ljust(width) for s in strings)
    return _param(gid, name, -1, (width, len(strings)), data)


def _check(recording: Recording) -> tuple[int, np.ndarray]:
    """The first frame number (1-based) and the points in mm; refuses what C3D cannot hold."""
    if not isinstance(recording, Recording):
        raise InvalidArgumentError(f"recording: must be a Recording, got {type(recording).__name__}", "recording")
    t, rate = recording.times, recording.rate
    if t.size > 1 and not np.allclose(np.diff(t), 1.0 / rate, rtol=1e-6, atol=1e-9):
        raise InvalidArgumentError(
            "recording: times are not evenly spaced at its rate; C3D needs a constant rate", "recording"
        )
    if not (_F32_TINY <= rate <= _F32_MAX):
        raise InvalidArgumentError(f"recording: rate {rate} Hz is beyond C3D's 32-bit float", "recording")
    start = round(t[0] * rate)
    if abs(start - t[0] * rate) > 1e-6 * max(1.0, abs(start)) or start < 0:
        raise InvalidArgumentError(
            "recording: times[0] must be a non-negative whole number of frames at its rate", "recording"
        )
    if start + recording.n_frames > _MAX_FRAME:
        raise InvalidArgumentError(f"recording: frames beyond frame number {_MAX_FRAME} cannot be stored", "recording")
    if recording.n_points > _MAX_POINTS:
        raise InvalidArgumentError(f"recording: C3D holds at most {_MAX_POINTS} points", "recording")
    for i, label in enumerate(recording.labels):
        if not label.isascii() or not label.isprintable() or label != label.strip() or len(label) > 255:
            raise InvalidArgumentError(
                f"recording: label {i} {label!r} cannot be stored in C3D (printable ASCII without "
                "leading or trailing spaces, at most 255 characters)",
                "recording",
            )
    mm = recording.points * 1000.0
    if np.nanmax(np.abs(mm), initial=0.0) > _F32_MAX:
        raise InvalidArgumentError("recording: a coordinate is beyond C3D's 32-bit float range", "recording")
    return start + 1, mm


def _encode(recording: Recording, first: int, mm: np.ndarray) -> bytes:
    n, k, rate = recording.n_frames, recording.n_points, float(recording.rate)
    last = first + n - 1
    valid = ~np.isnan(mm[..., 0])
    peak = float(np.nanmax(np.abs(mm))) if valid.any() else 1.0
    scale = -max(peak, 1e-9) / 32000.0
    width = max([1] + [len(s) for s in recording.labels])
    chunk = max(1, min(255, 32000 // width))
    labels = list(recording.labels)

    def section(data_start: int) -> bytes:
        recs = [_group(1, "POINT"), _group(2, "ANALOG"), _group(3, "TRIAL")]
        recs += [
            _param(1, "USED", 2, (), struct.pack("<h", k)),
            _param(1, "FRAMES", 2, (), struct.pack("<h", n))
            if n <= 32767
            else _param(1, "FRAMES", 4, (), struct.pack("<f", n)),
            _param(1, "SCALE", 4, (), struct.pack("<f", scale)),
            _param(1, "RATE", 4, (), struct.pack("<f", rate)),
            _param(1, "DATA_START", 2, (), struct.pack("<h", data_start)),
            _chars(1, "UNITS", ["mm"], 2),
        ]
        for j in range(0, max(k, 1), chunk):
            recs.append(_chars(1, "LABELS" if j == 0 else f"LABELS{j // chunk + 1}", labels[j : j + chunk], width))
        recs += [_param(2, "USED", 2, (), b"\x00\x00"), _param(2, "RATE", 4, (), struct.pack("<f", rate))]
        for name, frame in (("ACTUAL_START_FIELD", first), ("ACTUAL_END_FIELD", last)):
            recs.append(_param(3, name, 2, (2,), struct.pack("<HH", frame & 0xFFFF, frame >> 16)))
        end = bytearray(recs[-1])  # offset 0 marks the last record
        end[2 + end[0] : 4 + end[0]] = b"\x00\x00"
        return b"".join(recs[:-1]) + bytes(end)

    blocks = -(-(4 + len(section(0))) // BLOCK)
    if blocks > 255:
        raise InvalidArgumentError("recording: too many or too long labels for a C3D parameter section", "recording")
    data_start = 2 + blocks
    params = (bytes([1, 0x50, blocks, 84]) + section(data_start)).ljust(blocks * BLOCK, b"\x00")
    header = bytearray(BLOCK)
    struct.pack_into("<BBHHHHH", header, 0, 2, 0x50, k, 0, min(first, 65535), min(last, 65535), 0)
    struct.pack_into("<fHHf", header, 12, scale, data_start, 0, rate)
    frames = np.zeros((n, k, 4), dtype="<f4")
    frames[..., :3] = np.where(valid[..., None], mm, 0.0)
    frames[..., 3] = np.where(valid, 0.0, -1.0)
    body = frames.tobytes()
    return bytes(header) + params + body.ljust(-(-len(body) // BLOCK) * BLOCK, b"\x00")


def write_c3d(path: str | Path, recording: Recording) -> None:
    """Writes a recording's points to the C3D file ``path`` (used as given: no suffix is added).

    Floating-point points in millimetres, Intel byte order; POINT:RATE is the recording's rate
    and its times must be evenly spaced at that rate (C3D stores frame numbers, not times);
    absent samples get residual -1. POINT:SCALE is negative (floating-point storage) with
    magnitude ``max |x| / 32000`` mm, the resolution the data would have in the integer format.

    Raises :class:`InvalidArgumentError` (``argument = "recording"``) for what C3D cannot hold
    (uneven times, labels that are not printable ASCII or longer than 255 characters, rates or
    coordinates beyond 32-bit floats, frame numbers beyond 2**32 - 1) and :class:`C3DError`
    (``argument = "path"``) when the file cannot be written (no such directory, not a
    directory, no permission, disk full).
    """
    first, mm = _check(recording)
    blob = _encode(recording, first, mm)
    target = Path(path)
    parent = target.parent
    if not parent.is_dir():
        why = "does not exist" if not parent.exists() else "is not a directory"
        raise C3DError(f"path: cannot write {target}: its directory {parent} {why}", "path")
    if target.is_dir():
        raise C3DError(f"path: cannot write {target}: it is a directory", "path")
    try:
        fd, tmp = tempfile.mkstemp(dir=parent, prefix=f".{target.name}.", suffix=".part")
    except OSError as exc:
        raise C3DError(f"path: cannot write {target}: {exc.strerror}", "path") from exc
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(blob)
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise C3DError(f"path: cannot write {target}: {exc.strerror}", "path") from exc
