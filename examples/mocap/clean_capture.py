"""Synthesise a towel motion, film it with the simulated 8-camera system, write the raw capture
to C3D, read it back, clean it and score every step against the ground truth.

    python examples/mocap/clean_capture.py [--seed 3] [--out DIR]

Ends by printing one summary line.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from clothfold.mocap import clean, read_c3d, write_c3d
from clothfold.mocap.capture import capture, score
from clothfold.mocap.towel import TowelMotionConfig, towel_motion


def _figures(where: Path, raw, cleaned) -> None:
    from clothfold.mocap import track_markers
    from clothfold.viz import edge_reconstruction_figure, gap_timeline_figure, ghosts_figure

    where.mkdir(parents=True, exist_ok=True)
    ghosts = cleaned.report.ghosts_per_frame
    frame = int(np.argmax(ghosts))
    ghosts_figure(raw, cleaned, frame).savefig(where / "mocap_fig2_ghosts.png", dpi=110)
    labelled, _, _ = track_markers(raw)
    ring = labelled.points[:, list(cleaned.order)]
    gaps = np.isnan(ring[..., 0])
    interior = gaps.any(1) & ~gaps[:, list(cleaned.report.corners or ())].any(1)
    frame = int(np.argmax(np.where(interior, gaps.sum(1), -1)))
    edge_reconstruction_figure(ring, frame).savefig(where / "mocap_fig3_edge.png", dpi=110)
    gap_timeline_figure(cleaned).savefig(where / "mocap_gap_timeline.png", dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None, help="keep raw.c3d, clean.c3d, report.json here")
    parser.add_argument("--figures", type=Path, default=None, help="write Fig. 2, Fig. 3 and the gap timeline here")
    args = parser.parse_args()

    motion = towel_motion(TowelMotionConfig(duration=5.0, max_curvature=5.0), seed=args.seed)
    cap = capture(
        motion.times, motion.markers, vertices=motion.vertices, triangles=motion.triangles, seed=args.seed + 10
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        write_c3d(out / "raw.c3d", cap.recording)
        raw = read_c3d(out / "raw.c3d")
        cleaned = clean(raw)
        write_c3d(out / "clean.c3d", cleaned.recording)
        (out / "report.json").write_text(json.dumps(cleaned.report.to_dict(), indent=1))
    if args.figures:
        _figures(args.figures, raw, cleaned)
    s = score(cap, cleaned.source, cleaned.recording.points, cleaned.methods)
    r = cleaned.report
    print(
        f"frames {raw.n_frames}, markers 28: ghosts {s.ghosts_in} removed {s.ghosts_removed_fraction:.0%} "
        f"(true markers lost {s.true_removed}), label swaps {s.label_swaps}, "
        f"gaps {len(r.gaps)} ({int(cap.occluded.sum())} occluded + {int(cap.dropped.sum())} dropped samples), "
        f"filled {s.fill_errors.size} median {np.median(s.fill_errors) * 1e3:.2f} mm "
        f"p95 {np.percentile(s.fill_errors, 95) * 1e3:.2f} mm, unfilled {s.unfilled}"
    )


if __name__ == "__main__":
    main()
