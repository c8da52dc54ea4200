"""The C3D file structure: header, parameter section and the layout of the point data.

A C3D file is 512-byte blocks: a header (block 1), a parameter section (at the block the
header's first byte names) and the frames. Every word is stored in the byte order and float
format of the processor type the parameter section declares: Intel (little-endian, IEEE), DEC
(little-endian words, VAX F floats) or SGI/MIPS (big-endian, IEEE). :func:`parse` reads the
header and every parameter under the file's own processor type and checks that the structure
is sound before anything is read from the data section: each parameter record lies inside the
file and points strictly forward to the next one (so the walk ends), each value fits in its
record, and the frames the file announces fit in its size. Every fault is a :class:`C3DError`
naming the file, never an index or a memory error.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError

__all__ = ["PROCESSORS", "C3DError", "Layout", "Parameter", "decode_floats", "parse"]

BLOCK = 512
#: The processor type byte (byte 4 of the parameter section) minus 83, by name.
PROCESSORS = {1: "Intel", 2: "DEC", 3: "SGI/MIPS"}
_INT16 = {1: "<i2", 2: "<i2", 3: ">i2"}
_IEEE = {1: "<f4", 3: ">f4"}


class C3DError(InvalidArgumentError):
    """A C3D file could not be read or written (missing, truncated, empty or not C3D)."""


def decode_floats(raw: bytes | NDArray[Any], processor: int) -> NDArray[np.float64]:
    """32-bit floats of the given processor type as float64 (DEC: VAX F floats, exactly)."""
    buf = np.frombuffer(raw, dtype=np.uint8) if isinstance(raw, bytes) else raw.view(np.uint8)
    if processor != 2:
        return buf.view(_IEEE[processor]).astype(np.float64)
    words = buf.view("<u2").reshape(-1, 2).astype(np.int64)
    sign = np.where(words[:, 0] >> 15, -1.0, 1.0)
    exponent = (words[:, 0] >> 7) & 0xFF
    fraction = ((words[:, 0] & 0x7F) << 16) | words[:, 1]
    value = sign * (1.0 + fraction / 2.0**23) * np.exp2(exponent.astype(np.float64) - 129.0)
    return np.where(exponent == 0, 0.0, value)


@dataclass(frozen=True)
class Parameter:
    """One parameter: its C3D type (-1 char, 1 byte, 2 int16, 4 float), dimensions and bytes."""

    kind: int
    dims: tuple[int, ...]
    raw: bytes

    def numbers(self, processor: int) -> NDArray[np.float64]:
        """The values as float64, flattened (int16 as signed, bytes as unsigned)."""
        if self.kind == 4:
            return decode_floats(self.raw, processor)
        if self.kind == 2:
            return np.frombuffer(self.raw, dtype=_INT16[processor]).astype(np.float64)
        return np.frombuffer(self.raw, dtype=np.uint8).astype(np.float64)

    def strings(self) -> list[str]:
        """A char parameter as its strings (the first dimension is the length), right-stripped."""
        if self.kind != -1 or not self.dims:
            return [self.raw.decode("latin-1").strip()] if self.raw else []
        width = self.dims[0]
        if width == 0:
            return []
        text = self.raw.decode("latin-1")
        return [text[i : i + width].strip() for i in range(0, len(text), width)]


@dataclass(frozen=True)
class Layout:
    """What the header and the parameters say about the point data."""

    processor: int
    points: int
    analog_words: int
    first_frame: int
    frames: int
    scale: float
    data_offset: int
    rate: float
    parameters: dict[tuple[str, str], Parameter]
    #: The frames the file announces; ``frames`` is less when the file ends early on a frame.
    announced: int = 0

    @property
    def floating(self) -> bool:
        """Float storage (POINT:SCALE < 0) rather than scaled 16-bit integers."""
        return self.scale < 0

    @property
    def frame_words(self) -> int:
        """Words per frame: four per point (x, y, z, residual) and the analog samples."""
        return 4 * self.points + self.analog_words

    def get(self, group: str, name: str) -> Parameter | None:
        """The parameter ``GROUP:NAME`` or None."""
        return self.parameters.get((group, name))

    def number(self, group: str, name: str) -> float | None:
        """The first value of a numeric parameter, or None when absent, empty or char."""
        p = self.get(group, name)
        if p is None or p.kind == -1 or not p.raw:
            return None
        return float(p.numbers(self.processor)[0])


def _signed(byte: int) -> int:
    return byte - 256 if byte > 127 else byte


def _fail(path: Path, why: str) -> C3DError:
    return C3DError(f"path: {path} {why}", "path")


def _parameters(path: Path, data: bytes, start: int, end: int, processor: int) -> dict[tuple[str, str], Parameter]:
    """Walks the group and parameter records from ``start + 4`` up to ``end``."""
    int16 = _INT16[processor]
    groups: dict[int, str] = {}
    found: list[tuple[int, str, Parameter]] = []
    pos = start + 4
    while pos + 2 <= end:
        length, gid = abs(_signed(data[pos])), _signed(data[pos + 1])
        if length == 0 or gid == 0:
            break
        name_end = pos + 2 + length
        if name_end + 2 > end:
            raise _fail(path, f"has a corrupt parameter section: the record at byte {pos} runs past its end")
        name = data[pos + 2 : name_end].decode("latin-1").strip().upper()
        step = int(np.frombuffer(data, dtype=int16, count=1, offset=name_end)[0])
        after = name_end + step if step > 0 else end
        if gid < 0:
            groups[-gid] = name
        else:
            q = name_end + 2
            if q + 2 > end:
                raise _fail(path, f"has a corrupt parameter section: parameter {name!r} is cut off by its end")
            kind, ndim = _signed(data[q]), data[q + 1]
            if kind not in (-1, 1, 2, 4) or ndim > 7:
                raise _fail(
                    path, f"has a corrupt parameter section: parameter {name!r} has type {kind} and {ndim} dimensions"
                )
            dims = tuple(data[q + 2 : q + 2 + ndim])
            size = abs(kind) * int(np.prod(dims, dtype=np.int64))
            value_end = q + 2 + ndim + size
            if value_end > min(end, after if step > 0 else end):
                raise _fail(
                    path,
                    f"has a corrupt parameter section: the {size}-byte value of {name!r} runs past its record",
                )
            found.append((gid, name, Parameter(kind, dims, data[q + 2 + ndim : value_end])))
        if step <= 0:
            break
        if after <= pos:
            raise _fail(path, f"has a corrupt parameter section: the record at byte {pos} points backwards")
        pos = after
    return {(groups.get(g, f"#{g}"), n): p for g, n, p in found}


def _frame_count(lay: dict[tuple[str, str], Parameter], processor: int, first: int, last: int) -> tuple[int, int]:
    """The first frame number and the frame count. The header's 16-bit words hold them up to
    frame 65,535; when its last frame is 65,535 (or below its first) the parameters give them:
    TRIAL:ACTUAL_START_FIELD and ACTUAL_END_FIELD (each two 16-bit words, low word first), else
    POINT:FRAMES (an unsigned word, or a float beyond 32,767)."""
    if last != 65535 and last >= first:
        return first, last - first + 1
    start, end = lay.get(("TRIAL", "ACTUAL_START_FIELD")), lay.get(("TRIAL", "ACTUAL_END_FIELD"))
    if start is not None and end is not None and start.kind == 2 == end.kind:
        s = np.frombuffer(start.raw, dtype=_INT16[processor]).astype(np.int64) & 0xFFFF
        e = np.frombuffer(end.raw, dtype=_INT16[processor]).astype(np.int64) & 0xFFFF
        if s.size == 2 and e.size == 2:
            s0, e0 = int(s[0] + (s[1] << 16)), int(e[0] + (e[1] << 16))
            if 1 <= s0 <= e0:
                return s0, e0 - s0 + 1
    frames = lay.get(("POINT", "FRAMES"))
    if frames is not None and frames.kind in (2, 4) and frames.raw:
        n = float(frames.numbers(processor)[0]) % (65536 if frames.kind == 2 else np.inf)
        if np.isfinite(n) and n >= 1 and n == int(n):
            return first, int(n)
    return first, max(last - first + 1, 0)


def _analog_words(lay: Layout) -> int:
    """Analog words per frame: ANALOG:USED times the analog samples per point frame
    (ANALOG:RATE / POINT:RATE, rounded down) when those parameters are there, else the header's
    word 3. Writers disagree with the header in both directions (a channel count in place of
    the total; 17 samples a frame announced for 1000 Hz over 60 Hz, 16 stored) and the stored
    data follow the parameters; files lacking ANALOG:RATE follow the header."""
    used, a_rate, p_rate = lay.number("ANALOG", "USED"), lay.number("ANALOG", "RATE"), lay.number("POINT", "RATE")
    if used is None or a_rate is None or p_rate is None or not used > 0 or not a_rate > 0 or not p_rate > 0:
        return lay.analog_words
    per = a_rate / p_rate
    if not np.isfinite(per) or per > 65535:
        return lay.analog_words
    return int(used) % 65536 * int(per + 1e-6)


def parse(path: Path, data: bytes) -> Layout:
    """The structure of the C3D file ``path`` whose bytes are ``data``; see the module doc."""
    if len(data) < BLOCK:
        raise _fail(path, f"is not a C3D file ({len(data)} bytes, shorter than a C3D header)")
    if data[1] != 0x50 or data[0] == 0:
        raise _fail(path, "is not a C3D file (no C3D signature in its header)")
    start = (data[0] - 1) * BLOCK
    if start + 4 > len(data):
        raise _fail(path, f"is truncated: its parameter section (block {data[0]}) lies beyond its end")
    processor = data[start + 3] - 83
    if processor not in PROCESSORS:
        raise _fail(path, f"has an unknown processor type {data[start + 3]} (expected 84, 85 or 86)")
    words = np.frombuffer(data, dtype=_INT16[processor], count=256).astype(np.int64) & 0xFFFF
    points, analog_words, first, last, data_block = (int(words[i]) for i in (1, 2, 3, 4, 8))
    scale, rate = (float(v) for v in decode_floats(data[12:16] + data[20:24], processor))
    if data_block <= data[0]:
        raise _fail(path, f"has its data section (block {data_block}) before its parameters (block {data[0]})")
    if (data_block - 1) * BLOCK > len(data):
        raise _fail(path, f"is truncated: its data section (block {data_block}) lies beyond its end")
    params = _parameters(path, data, start, min(len(data), (data_block - 1) * BLOCK), processor)
    first, frames = _frame_count(params, processor, first, last)
    lay = Layout(processor, points, analog_words, first, frames, scale, (data_block - 1) * BLOCK, rate, params)
    p_scale = lay.number("POINT", "SCALE")
    if p_scale is not None and np.isfinite(p_scale) and p_scale != 0:
        lay = replace(lay, scale=p_scale)
    if not np.isfinite(lay.scale) or (lay.scale == 0 and points):
        raise _fail(path, f"has an unusable POINT:SCALE {lay.scale} (zero or not finite)")
    lay = replace(lay, analog_words=_analog_words(lay))
    frame_bytes = lay.frame_words * (4 if lay.floating else 2)
    held, rest = divmod(len(data) - lay.data_offset, frame_bytes) if frame_bytes else (frames, 0)
    if held < frames:
        if rest or held == 0:
            need = lay.data_offset + frames * frame_bytes
            raise _fail(path, f"is truncated: {len(data)} bytes, its header announces {need}")
        lay = replace(lay, frames=held)
    return replace(lay, announced=frames)
