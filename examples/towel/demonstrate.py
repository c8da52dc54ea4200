"""Synthesise a few human demonstrations of the momentum fold, capture them to C3D with the
simulated 8-camera system, clean the captures, and score the cleaning against the ground truth.

Writes ``examples/towel/out/demo_NNN.{c3d,npz}``, a side-view strip of the first demonstration
(``demo_strip.png``), and prints one summary line.

Run: python examples/towel/demonstrate.py [--n 4] [--seed 0]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from clothfold.mocap import clean, read_c3d
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.record import record_demonstrations


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "out")
    args = parser.parse_args()
    task = TowelTask()
    rec = record_demonstrations(args.out, args.n, seed=args.seed, task=task, progress=False)

    errors, filled, qualities = [], 0, []
    for name in rec.names:
        data = np.load(args.out / f"{name}.npz")
        qualities.append(float(data["quality"]))
        cleaned = clean(read_c3d(args.out / f"{name}.c3d"), n_markers=28, max_jump=0.04)
        got, truth = cleaned.recording.points, data["truth"]
        ok = np.all(np.isfinite(got), axis=2)
        errors.append(np.linalg.norm(got[ok] - truth[ok], axis=1))
        filled += sum(v for k, v in cleaned.report.samples_by_method.items() if k not in ("observed", "missing"))

    first = np.load(args.out / f"{rec.names[0]}.npz")
    fig, axes = plt.subplots(1, 6, figsize=(18, 3), sharey=True)
    for ax, f in zip(axes, np.linspace(0, first["times"].size - 1, 6).astype(int), strict=True):
        m, h = first["truth"][f], first["hands"][f]
        ax.plot(m[:, 0], m[:, 2], "o", ms=3)
        ax.plot(h[:, 0], h[:, 2], "k^")
        ax.plot([task.table_near, task.table_near + task.table_depth], [task.table_top] * 2, "k-")
        ax.set(title=f"t = {first['times'][f]:.2f} s", xlim=(0.0, 1.2), ylim=(0.6, 1.8), aspect="equal")
    fig.savefig(args.out / "demo_strip.png", dpi=70, bbox_inches="tight")
    plt.close(fig)

    e = np.concatenate(errors) * 1000
    print(
        f"demonstrations={len(rec.names)} tried={rec.attempts} quality_min={min(qualities):.3f} "
        f"ghosts={rec.ghosts} filled={filled} "
        f"clean_error_median_mm={np.median(e):.2f} p95_mm={np.percentile(e, 95):.2f}"
    )


if __name__ == "__main__":
    main()
