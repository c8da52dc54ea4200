"""C3D reading: clothfold's reader against ezc3d, per file and on corrupted files.

Per file: the structure check alone (``c3d_format.parse``), the whole ``read_c3d`` and
``ezc3d.c3d`` (in a child process that times itself, so a file that makes ezc3d crash or spin
does not stop the bench), best of ``--repeats`` in CPU time, and the ratio read_c3d / ezc3d.
Then ``--mutants`` single-bit flips at random bytes of a file's parameter section, each read by
both: ezc3d in a child with a time limit (outcomes: read, error, crash, hang), read_c3d
in-process (read, C3DError, anything else).

    python benches/c3d_bench.py [--repeats 5] [--mutants 100] [--flip-file data/c3d/ezc3d/Vicon.c3d]

Files: the repository's data/c3d and data/captures, and every .c3d under the directory named
by $CLOTHFOLD_C3D_CORPUS when it is set.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from clothfold.mocap import C3DError, read_c3d
from clothfold.mocap.c3d_format import parse

ROOT = Path(__file__).resolve().parents[1]
CHILD = """
import sys, time, ezc3d
best = float("inf")
for _ in range(int(sys.argv[2])):
    t = time.process_time(); ezc3d.c3d(sys.argv[1]); best = min(best, time.process_time() - t)
print(best)
"""


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def _ezc3d(path: Path, repeats: int, timeout: float) -> tuple[str, float]:
    try:
        run = subprocess.run(
            [sys.executable, "-c", CHILD, str(path), str(repeats)], capture_output=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return "hang", float("nan")
    if run.returncode < 0:
        return f"crash (signal {-run.returncode})", float("nan")
    if run.returncode:
        return "error", float("nan")
    return "read", float(run.stdout.decode().split()[-1])


def _ours(path: Path) -> str:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            read_c3d(path)
    except C3DError:
        return "C3DError"
    except Exception as exc:  # reported, not hidden: any other exception is a bug
        return f"{type(exc).__name__}"
    return "read"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--mutants", type=int, default=100)
    parser.add_argument("--flip-file", type=Path, default=ROOT / "data/c3d/ezc3d/Vicon.c3d")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    files = sorted((ROOT / "data").rglob("*.c3d"))
    if os.environ.get("CLOTHFOLD_C3D_CORPUS"):
        files += sorted(p for p in Path(os.environ["CLOTHFOLD_C3D_CORPUS"]).rglob("*") if p.suffix.lower() == ".c3d")
    print("| file | KB | check (ms) | read_c3d (ms) | ezc3d (ms) | read_c3d / ezc3d | ours | ezc3d |")
    print("|---|---|---|---|---|---|---|---|")
    ratios = []
    for path in files:
        data = path.read_bytes()
        outcome = _ours(path)
        check = _best(lambda d=data, p=path: _try(parse, p, d), args.repeats) * 1e3
        ours = _best(lambda p=path: _ours(p), args.repeats) * 1e3
        theirs, t = _ezc3d(path, args.repeats, 60)
        ratio = ours / (t * 1e3) if theirs == "read" and t > 0 else float("nan")
        if np.isfinite(ratio):
            ratios.append(ratio)
        print(
            f"| {path.name} | {len(data) // 1024} | {check:.2f} | {ours:.2f} | {t * 1e3:.2f} | {ratio:.2f} "
            f"| {outcome} | {theirs} |"
        )
    print(f"\nread_c3d / ezc3d over {len(ratios)} files both read: median {np.median(ratios):.2f}")
    _flips(args)


def _try(fn, *a):
    try:
        fn(*a)
    except C3DError:
        pass


def _flips(args) -> None:
    data = args.flip_file.read_bytes()
    lay = parse(args.flip_file, data)
    start = (data[0] - 1) * 512
    rng = np.random.default_rng(args.seed)
    ours: dict[str, int] = {}
    theirs: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as d:
        for i in range(args.mutants):
            pos = int(rng.integers(start, lay.data_offset))
            bit = 1 << int(rng.integers(8))
            mutant = Path(d) / f"m{i}.c3d"
            mutant.write_bytes(data[:pos] + bytes([data[pos] ^ bit]) + data[pos + 1 :])
            o = _ours(mutant)
            e = _ezc3d(mutant, 1, 20)[0]
            ours[o] = ours.get(o, 0) + 1
            theirs[e] = theirs.get(e, 0) + 1
            mutant.unlink()
    print(f"\n{args.mutants} single-bit flips in the parameter section of {args.flip_file.name} (seed {args.seed}):")
    print(f"  read_c3d: {dict(sorted(ours.items()))}")
    print(f"  ezc3d:    {dict(sorted(theirs.items()))}")


if __name__ == "__main__":
    main()
