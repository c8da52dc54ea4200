"""Gap filling on real captures: cut gaps of 5-120 frames at random into the complete
recordings in the repository's ``data/captures`` and compare the fills with the truth, against linear
interpolation as the floor to beat.

    python examples/mocap/real_gaps.py [--gaps 40] [--seed 0] [--data DIR]

Prints a markdown table (median and 95th percentile of the per-sample error in mm, and the
share of gaps where the method beats linear interpolation), then one summary line.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from clothfold.mocap import fill_pca, fill_spline, initial_methods, read_c3d

BINS = ((5, 10), (11, 30), (31, 60), (61, 120))
PAD = 300  # frames kept on each side of a gap: more than the PCA window, so cropping is exact


def _linear(times, holed, m, s, n):
    out = holed.copy()
    for c in range(3):
        out[s : s + n, m, c] = np.interp(times[s : s + n], times[[s - 1, s + n]], holed[[s - 1, s + n], m, c])
    return out


def _methods():
    return {
        "linear": lambda t, p, m, s, n: _linear(t, p, m, s, n),
        "cubic": lambda t, p, m, s, n: fill_spline(t, p, initial_methods(p), degree=3, context=4, max_gap=120)[0],
        "quintic": lambda t, p, m, s, n: fill_spline(t, p, initial_methods(p), degree=5, context=6, max_gap=120)[0],
        "pca": lambda t, p, m, s, n: fill_pca(p, initial_methods(p), max_gap=120)[0],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gaps", type=int, default=40, help="gaps per length bin and file")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--data", type=Path, default=Path(__file__).resolve().parents[2] / "data" / "captures")
    args = parser.parse_args()
    files = sorted(args.data.glob("*.c3d"))
    if not files:
        raise SystemExit(f"no .c3d files in {args.data}")
    rng = np.random.default_rng(args.seed)
    methods = _methods()
    errors: dict[tuple, list] = {}
    gap_rms: dict[tuple, list] = {}
    for path in files:
        rec = read_c3d(path)
        pts, t = rec.points, rec.times
        for b in BINS:
            for _ in range(args.gaps):
                n = int(rng.integers(b[0], b[1] + 1))
                m = int(rng.integers(0, rec.n_points))
                s = int(rng.integers(10, rec.n_frames - n - 10))
                lo, hi = max(0, s - PAD), min(rec.n_frames, s + n + PAD)
                truth = pts[lo:hi]
                holed = truth.copy()
                holed[s - lo : s - lo + n, m] = np.nan
                for name, fill in methods.items():
                    out = fill(t[lo:hi], holed, m, s - lo, n)
                    e = np.linalg.norm(out[s - lo : s - lo + n, m] - truth[s - lo : s - lo + n, m], axis=1) * 1e3
                    errors.setdefault((path.name, b, name), []).append(e)
                    rms = float(np.sqrt(np.mean(e**2))) if np.all(np.isfinite(e)) else np.inf
                    gap_rms.setdefault((path.name, b, name), []).append(rms)
    names = ", ".join(p.name for p in files)
    print(f"{len(files)} captures ({names}), {args.gaps} gaps per bin and file, seed {args.seed}")
    print()
    print("| capture | gap (frames) | method | median (mm) | p95 (mm) | beats linear | unfilled |")
    print("|---|---|---|---|---|---|---|")
    wins = dict.fromkeys(methods, 0)
    for path in files:
        for b in BINS:
            lin = np.array(gap_rms[path.name, b, "linear"])
            meds = {}
            for name in methods:
                e = np.concatenate(errors[path.name, b, name])
                ok = np.isfinite(e)
                rms = np.array(gap_rms[path.name, b, name])
                beats = "" if name == "linear" else f"{np.mean(rms < lin):.0%}"
                meds[name] = np.median(e[ok])
                print(
                    f"| {path.stem} | {b[0]}-{b[1]} | {name} | {meds[name]:.1f} | {np.percentile(e[ok], 95):.1f} "
                    f"| {beats} | {int((~ok).sum())} |"
                )
            wins[min(meds, key=meds.get)] += 1
    print()
    cells = len(files) * len(BINS)
    print(
        f"real captures: best median in {cells} (capture, gap-length) cells: "
        + ", ".join(f"{k} {v}" for k, v in wins.items())
    )


if __name__ == "__main__":
    main()
