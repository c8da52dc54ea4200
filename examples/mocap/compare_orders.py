"""Gap filling on simulated towel captures: the paper's edge reconstruction against the temporal
and PCA fills, over several motions and captures.

    python examples/mocap/compare_orders.py [--runs 8] [--curvature 5.0]

Prints a markdown table (per fill order: median and 95th percentile of the error of every
filled sample, over all runs; unfilled samples; ghosts kept; label swaps; edge failure rate),
then one summary line.
"""

from __future__ import annotations

import argparse

import numpy as np

from clothfold.mocap import clean
from clothfold.mocap.capture import capture, score
from clothfold.mocap.towel import TowelMotionConfig, towel_motion

ORDERS = (("edge*",), ("edge",), ("edge", "spline", "pca"), ("spline", "pca", "edge"), ("spline",), ("pca",))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=8)
    parser.add_argument("--curvature", type=float, default=5.0)
    args = parser.parse_args()
    rows = {o: {"err": [], "unf": 0, "kept": 0, "swaps": 0, "lost": 0, "fail": 0, "att": 0} for o in ORDERS}
    occluded = dropped = ghosts = 0
    for run in range(args.runs):
        m = towel_motion(TowelMotionConfig(max_curvature=args.curvature), seed=run)
        cap = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, seed=100 + run)
        occluded += int(cap.occluded.sum())
        dropped += int(cap.dropped.sum())
        ghosts += cap.n_ghosts
        for order in ORDERS:
            # "edge*": the paper's method with no limit on extrapolation beyond an edge's markers.
            unlimited = order == ("edge*",)
            c = clean(
                cap.recording, methods=("edge",) if unlimited else order, max_extrapolation=None if unlimited else 1
            )
            s = score(cap, c.source, c.recording.points, c.methods)
            r = rows[order]
            r["err"].append(s.fill_errors)
            r["unf"] += s.unfilled
            r["kept"] += s.ghosts_kept
            r["swaps"] += s.label_swaps
            r["lost"] += s.true_removed
            r["fail"] += c.report.edge_failures
            r["att"] += c.report.edge_attempts
    print(
        f"{args.runs} five-second towel motions (curvature up to {args.curvature} rad/m): "
        f"{occluded} occluded + {dropped} dropped samples, {ghosts} ghosts"
    )
    print()
    print("| methods | filled | median (mm) | p95 (mm) | max (mm) | unfilled | edge failures |")
    print("|---|---|---|---|---|---|---|")
    for order, r in rows.items():
        e = np.concatenate(r["err"]) * 1e3
        fail = f"{r['fail'] / r['att']:.1%} of {r['att']}" if r["att"] else "-"
        print(
            f"| {', '.join(order)} | {e.size} | {np.median(e):.2f} | {np.percentile(e, 95):.2f} | {e.max():.1f} "
            f"| {r['unf']} | {fail} |"
        )
    d = rows[ORDERS[3]]
    print()
    print(
        f"towel captures: ghosts kept {d['kept']}, true markers lost {d['lost']}, label swaps {d['swaps']}; "
        f"default order median {np.median(np.concatenate(d['err'])) * 1e3:.2f} mm"
    )


if __name__ == "__main__":
    main()
