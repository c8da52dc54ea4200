"""Cleaning throughput: the Rust core against a straightforward numpy/scipy version of the same
method (``benches/mocap_reference.py``), on simulated 28-marker towel captures.

Both run the paper's pipeline (labelling with ghost removal, ring order, per-edge gap
reconstruction) on the same raw capture, single-threaded; the outputs are checked to agree.
Throughput is in marker-frames per second (frames x 28 markers / seconds). Prints one row per
capture length (the native call alone, the Python `clean()` around it, the numpy version) and the
ratio `clean()` / numpy.

    python benches/mocap_clean.py [--seconds 5 20 60] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("RAYON_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from mocap_reference import clean_reference

from clothfold import _core
from clothfold.mocap import clean
from clothfold.mocap.capture import capture
from clothfold.mocap.towel import TowelMotionConfig, towel_motion


def _core_only(rec) -> None:
    """The native call alone, without the Python wrapper's checks and report."""
    _core.clean(
        rec.times, rec.points, 28, 0.01, 0.5, 0.05, True, "towel", None, ["edge"], 4, 1, 3, 4, 12, 120, 0.9999, 240, 20
    )


def _best(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, nargs="+", default=[5.0, 20.0, 60.0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    print("mocap cleaning, 28-marker towel at 120 Hz, one thread; best of", args.repeats)
    print(
        f"{'capture':>9} {'frames':>7} {'missing':>8} {'ghosts':>7} {'core Mmf/s':>11} {'clean() Mmf/s':>14} "
        f"{'numpy Mmf/s':>12} {'ratio':>7}"
    )
    for seconds in args.seconds:
        m = towel_motion(TowelMotionConfig(duration=seconds, max_curvature=5.0), seed=3)
        cap = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, seed=13)
        rec = cap.recording
        rust = clean(rec, methods=("edge",))
        ref, _, _ = clean_reference(rec.points)
        diff = np.nanmax(np.abs(ref - rust.recording.points))
        if not (diff < 1e-9 and np.array_equal(np.isnan(ref), np.isnan(rust.recording.points))):
            raise SystemExit(f"outputs disagree (max difference {diff:.3e} m)")
        t_rust = _best(lambda rec=rec: clean(rec, methods=("edge",)), args.repeats)
        t_ref = _best(lambda rec=rec: clean_reference(rec.points), max(1, args.repeats // 3))
        t_core = _best(lambda rec=rec: _core_only(rec), args.repeats)
        mf = rec.n_frames * 28
        print(
            f"{seconds:>8.0f}s {rec.n_frames:>7} {int(cap.missing.sum()):>8} {cap.n_ghosts:>7} "
            f"{mf / t_core / 1e6:>11.2f} {mf / t_rust / 1e6:>14.2f} {mf / t_ref / 1e6:>12.3f} {t_ref / t_rust:>6.0f}x"
        )


if __name__ == "__main__":
    main()
