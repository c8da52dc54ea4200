"""Figures of the shirt on the chest: E_m per episode (the paper's Fig. 4) and an animation."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

__all__ = ["e_m_figure", "fold_animation"]

_COLOURS = {"pilco": "tab:blue", "pilco-no-marker": "tab:orange", "qlearning": "tab:green"}
_LABELS = {
    "pilco": "PILCO (with marker term)",
    "pilco-no-marker": "PILCO without marker term",
    "qlearning": "Q-learning",
}


def e_m_figure(summaries: Sequence[dict[str, Any]], path: Path | str, threshold: float = 0.15) -> Path:
    """E_m per episode for every run (thin lines) and each method's mean over the seeds still
    running at that episode (thick), with the success threshold; log-scaled episode axis when
    Q-learning's hundreds of episodes are in it. Writes ``path`` (PNG)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    longest = 1
    for method in _COLOURS:
        runs = [np.asarray(s["E_m"], dtype=float) for s in summaries if s["method"] == method]
        if not runs:
            continue
        colour = _COLOURS[method]
        for e in runs:
            ax.plot(np.arange(1, len(e) + 1), e, color=colour, alpha=0.25, lw=0.8)
        n = max(len(e) for e in runs)
        longest = max(longest, n)
        mean = [np.mean([e[k] for e in runs if len(e) > k]) for k in range(n)]
        ax.plot(np.arange(1, n + 1), mean, color=colour, lw=2.0, label=f"{_LABELS[method]} ({len(runs)} seeds)")
    ax.axhline(threshold, color="k", ls="--", lw=1.0, label=f"success threshold {threshold}")
    if longest > 40:
        ax.set_xscale("log")
    ax.set_xlabel("episode")
    ax.set_ylabel("E_m (m)")
    ax.set_title("Sleeve fold: marker error per episode")
    ax.legend(fontsize=7)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return out


def fold_animation(
    frames: Sequence[NDArray[np.float64]] | NDArray[np.float64],
    triangles: NDArray[np.int64],
    path: Path | str,
    markers: NDArray[np.float64] | None = None,
    goal: NDArray[np.float64] | None = None,
    every: int = 4,
    fps: int = 15,
) -> Path:
    """A GIF of the cloth seen from in front of the robot (looking along -x): ``frames`` of
    ``(N, 3)`` positions, every ``every``-th drawn; ``markers (T, K, 3)`` and the ``goal (3,)``
    of the tracked marker drawn on top."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    pos = np.asarray(frames, dtype=np.float64)
    idx = list(range(0, len(pos), every))
    if idx[-1] != len(pos) - 1:
        idx.append(len(pos) - 1)
    fig, ax = plt.subplots(figsize=(4.0, 4.4))
    lo, hi = pos.reshape(-1, 3).min(0), pos.reshape(-1, 3).max(0)

    def draw(k: int) -> list[Any]:
        ax.clear()
        x = pos[idx[k]]
        # depth order: draw the farthest (lowest x) triangles first
        depth = x[triangles, 0].mean(1)
        order = np.argsort(depth)
        shade = 0.45 + 0.5 * (depth[order] - lo[0]) / max(hi[0] - lo[0], 1e-9)
        ax.tripcolor(x[:, 1], x[:, 2], triangles[order], facecolors=shade, cmap="Blues", vmin=0, vmax=1.2)
        ax.triplot(x[:, 1], x[:, 2], triangles, color="k", lw=0.15)
        if markers is not None:
            m = markers[min(idx[k], len(markers) - 1)]
            ax.plot(m[:, 1], m[:, 2], "o", color="gold", ms=4)
        if goal is not None:
            ax.plot(goal[1], goal[2], "x", color="red", ms=8, mew=2)
        ax.set_xlim(lo[1] - 0.05, hi[1] + 0.05)  # seen from the front: +y is on the viewer's right
        ax.set_ylim(lo[2] - 0.05, hi[2] + 0.05)
        ax.set_aspect("equal")
        ax.set_title(f"frame {idx[k]}", fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
        return []

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out
