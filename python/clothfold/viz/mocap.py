"""Motion-capture figures: the paper's Fig. 2 (false positives before and after removal), its
Fig. 3 (rebuilding false negatives on an edge) and a timeline of gaps and how they were filled.

Each function returns a :class:`matplotlib.figure.Figure` drawn with the Agg backend (no
display needed); save it with ``fig.savefig(path)``.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from clothfold import _core
from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap.clean import METHOD_NAMES, Cleaned, fill_edges, initial_methods
from clothfold.mocap.recording import Recording

__all__ = ["edge_reconstruction_figure", "gap_timeline_figure", "ghosts_figure"]

_COLOURS = {"observed": "#d9d9d9", "edge": "#1f77b4", "spline": "#2ca02c", "pca": "#ff7f0e", "missing": "#d62728"}


def _frame(name: str, frame: int, n: int) -> int:
    if not 0 <= frame < n:
        raise InvalidArgumentError(f"{name}: must be in [0, {n}), got {frame}", name)
    return frame


def ghosts_figure(raw: Recording, cleaned: Cleaned, frame: int) -> Figure:
    """Fig. 2: (a) the raw points of ``frame`` (x) and the markers of the previous frame (o)
    they are matched to; (b) what is left once the false positives are removed."""
    f = _frame("frame", frame, raw.n_frames)
    if f == 0:
        raise InvalidArgumentError("frame: must be >= 1 (frame 0 has no previous frame)", "frame")
    pts = raw.points[f][~np.isnan(raw.points[f, :, 0])]
    prev = cleaned.recording.points[f - 1]
    kept_slots = cleaned.source[f][cleaned.source[f] >= 0]
    kept = raw.points[f, kept_slots]
    ghost = np.setdiff1d(np.flatnonzero(~np.isnan(raw.points[f, :, 0])), kept_slots)
    fig = plt.figure(figsize=(10, 4.5))
    for i, title in enumerate(("(a) before: frame t (x), frame t-1 (o)", "(b) after false-positive removal")):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        if i == 0:
            ax.scatter(*pts.T, marker="x", color="k", label="frame t")
            ax.scatter(*prev.T, marker="o", facecolors="none", edgecolors="tab:blue", label="frame t-1")
            if ghost.size:
                ax.scatter(*raw.points[f, ghost].T, marker="x", color="tab:red", s=60, label="false positive")
            ax.legend(loc="upper left", fontsize=7)
        else:
            ax.scatter(*kept.T, marker="x", color="k")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
    fig.suptitle(f"False positives at frame {f}: {ghost.size} removed")
    return fig


def edge_reconstruction_figure(
    tracked: NDArray[np.float64], frame: int, corners: Sequence[int] = (0, 9, 14, 23), edge: int | None = None
) -> Figure:
    """Fig. 3 for ring-ordered labelled points ``(T, K, 3)`` before filling: (a) the frame with
    its missing markers, (b) the best-fit plane of an edge with missing markers, (c) the cubic
    in that plane with the rebuilt markers, (d) the rebuilt towel. Edges 0 and 2 are drawn o,
    edges 1 and 3 x, as in the paper."""
    p = np.asarray(tracked, dtype=np.float64)
    f = _frame("frame", frame, p.shape[0])
    k = p.shape[1]
    ends = [*corners[1:], k]
    edges = [[r % k for r in range(a, b + 1)] for a, b in zip(corners, ends, strict=True)]
    missing = np.isnan(p[f, :, 0])
    if edge is None:
        with_gaps = [e for e, idx in enumerate(edges) if missing[idx].any()]
        if not with_gaps:
            raise InvalidArgumentError(f"frame: frame {f} has no missing marker", "frame")
        edge = with_gaps[0]
    idx = edges[edge]
    pos = [j for j, r in enumerate(idx) if not missing[r]]
    fit = _core.fit_edge(np.ascontiguousarray(p[f, [idx[j] for j in pos]]), pos, 4)
    if fit is None:
        raise InvalidArgumentError(f"edge: edge {edge} of frame {f} cannot be rebuilt (too few markers)", "edge")
    centre, axes, flat, (x0, h), curve, _ = fit
    centre, axes, flat = np.array(centre), np.array(axes), np.array(flat)
    filled, _, _, _ = fill_edges(p[f : f + 1], initial_methods(p[f : f + 1]), corners=list(corners))
    filled = filled[0]

    fig = plt.figure(figsize=(12, 9))
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    for e, ids in enumerate(edges):
        ok = [r for r in ids if not missing[r]]
        ax.scatter(*p[f, ok].T, marker="o" if e % 2 == 0 else "x", color="k")
    ax.set_title(f"(a) frame {f}: {int(missing.sum())} false negatives", fontsize=9)
    ax = fig.add_subplot(2, 2, 2, projection="3d")
    pts = p[f, [idx[j] for j in pos]]
    ax.scatter(*pts.T, marker="o", color="k")
    span = np.abs(flat).max() * 1.2
    g = np.linspace(-span, span, 2)
    uu, vv = np.meshgrid(g, g)
    plane = centre + uu[..., None] * axes[0] + vv[..., None] * axes[1]
    ax.plot_surface(plane[..., 0], plane[..., 1], plane[..., 2], alpha=0.3, color="tab:blue")
    ax.set_title(f"(b) best-fit plane of edge {edge} (orthogonal distance regression)", fontsize=9)
    ax = fig.add_subplot(2, 2, 3)
    rebuilt = [r for r in idx if missing[r]]
    q = (filled[rebuilt] - centre) @ axes[:2].T
    lo, hi = min(flat[:, 0].min(), q[:, 0].min()), max(flat[:, 0].max(), q[:, 0].max())
    xs = np.linspace(lo - 0.05 * h, hi + 0.05 * h, 400)
    ax.plot(xs, np.polynomial.polynomial.polyval((xs - x0) / h, curve) * h, color="tab:blue", label="cubic fit")
    ax.scatter(flat[:, 0], flat[:, 1], marker="x", color="k", label="present markers")
    ax.scatter(q[:, 0], q[:, 1], marker="o", facecolors="none", edgecolors="tab:red", s=60, label="rebuilt")
    ax.set_xlabel("along the edge (m)")
    ax.set_ylabel("across (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)
    ax.set_title("(c) polynomial fit in the plane", fontsize=9)
    ax = fig.add_subplot(2, 2, 4, projection="3d")
    for e, ids in enumerate(edges):
        ax.scatter(*filled[ids].T, marker="o" if e % 2 == 0 else "x", color="k")
    ax.scatter(*filled[missing].T, marker="o", facecolors="none", edgecolors="tab:red", s=60)
    ax.set_title("(d) rebuilt towel", fontsize=9)
    fig.suptitle("Recovering false negatives (the paper's Fig. 3)")
    return fig


def gap_timeline_figure(cleaned: Cleaned) -> Figure:
    """One row per marker, time across: observed samples grey, filled ones coloured by the
    method that filled them, samples left missing red."""
    m = cleaned.methods
    t = cleaned.recording.times
    fig, ax = plt.subplots(figsize=(11, 0.18 * m.shape[1] + 1.5))
    for code, name in enumerate(METHOD_NAMES):
        rows, cols = np.nonzero(m.T == code)
        if rows.size:
            ax.scatter(t[cols], rows, marker="|", s=40, color=_COLOURS[name], label=f"{name} ({rows.size})")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("marker")
    ax.set_ylim(-1, m.shape[1])
    ax.invert_yaxis()
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=5, fontsize=8)
    r = cleaned.report
    ax.set_title(f"{len(r.gaps)} gaps; {r.ghosts_removed} ghosts removed; {r.unfilled_samples} samples left missing")
    fig.tight_layout()
    return fig
