"""Mutates C3D files byte by byte and reads each mutant with read_c3d (run as a script).

    python tests/c3d_fuzz_worker.py OUT_DIR SEED DATA_STRIDE KINDS FILE...

For every byte of each file's header and parameter section, and every DATA_STRIDE-th byte of
its data section (at a random offset), mutants: one bit flipped, the byte replaced by another,
and with KINDS = "one", only one of the two, chosen at random. Each mutant must give a
C3DError naming its path or a Recording; a mutant of a data byte must read as the original
except in the one sample holding that byte. Prints one JSON line of counts and the failures;
a crash or hang shows as the process dying or timing out.
"""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np

from clothfold.mocap import C3DError, Recording, read_c3d
from clothfold.mocap.c3d_format import parse


def _sample_of(lay, pos: int) -> tuple[int, int] | None:
    """(frame, point) holding byte ``pos`` of the data section, or None (analog or padding)."""
    word = 4 if lay.floating else 2
    frame, rest = divmod(pos - lay.data_offset, lay.frame_words * word)
    point = rest // (4 * word)
    return (frame, point) if frame < lay.frames and point < lay.points else None


def _check_data_mutant(orig: Recording, got: Recording, where: tuple[int, int] | None) -> str | None:
    if got.points.shape != orig.points.shape or got.labels != orig.labels:
        return "shape or labels changed"
    same = (got.points == orig.points) | (np.isnan(got.points) & np.isnan(orig.points))
    changed = {tuple(i) for i in np.argwhere(~same.all(axis=2))}
    if changed - ({where} if where else set()):
        return f"samples {sorted(changed)[:3]} changed, byte holds {where}"
    return None


def main() -> None:
    out, seed, stride, kinds = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    files = sys.argv[5:]
    rng = np.random.default_rng(seed)
    counts = {"mutants": 0, "read": 0, "refused": 0}
    failures: list[str] = []
    warnings.simplefilter("ignore")
    for name in files:
        data = Path(name).read_bytes()
        lay = parse(Path(name), data)
        orig = read_c3d(name)
        data_pos = np.arange(lay.data_offset + int(rng.integers(stride)), len(data), stride)
        for pos in [*range(lay.data_offset), *data_pos.tolist()]:
            flip = data[pos] ^ (1 << int(rng.integers(8)))
            other = (data[pos] + int(rng.integers(1, 256))) % 256
            both = (("flip", flip), ("byte", other))
            for kind, byte in both if kinds == "both" else (both[int(rng.integers(2))],):
                mutant = out / f"{Path(name).stem}_{pos}_{kind}.c3d"
                mutant.write_bytes(data[:pos] + bytes([byte]) + data[pos + 1 :])
                counts["mutants"] += 1
                try:
                    got = read_c3d(mutant)
                except C3DError as exc:
                    counts["refused"] += 1
                    if str(mutant) not in str(exc):
                        failures.append(f"{mutant.name}: error does not name the file: {exc}")
                except Exception as exc:  # every other exception is a failure
                    failures.append(f"{mutant.name}: {type(exc).__name__}: {exc}")
                else:
                    counts["read"] += 1
                    if pos >= lay.data_offset:
                        why = _check_data_mutant(orig, got, _sample_of(lay, pos))
                        if why:
                            failures.append(f"{mutant.name}: {why}")
                mutant.unlink()
    print(json.dumps({**counts, "failures": failures[:20], "n_failures": len(failures)}))


if __name__ == "__main__":
    main()
