"""Towel-fold figures: the paper's Fig. 4 (principal components per frame rate), Fig. 5
(regressors for O → θ) and Fig. 6 (reward per rollout through exploration, expansion and
reinforcement, with fold quality beside the reward), and the animation of a rollout."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from clothfold.exceptions import InvalidArgumentError

if TYPE_CHECKING:  # only a type hint here: the analysis module pulls scikit-learn in
    from clothfold.tasks.towel.analysis import RegressorScore

__all__ = ["components_figure", "regressors_figure", "rewards_figure", "rollout_animation", "values_figure"]

_PHASE_COLOURS = {"explore": "#1f77b4", "expand": "#ff7f0e", "rl": "#2ca02c"}


def rewards_figure(summary: Mapping[str, Any]) -> Figure:
    """Fig. 6: the reward of every rollout in order, coloured by phase, and its fold quality."""
    rollouts = summary.get("rollouts")
    if not rollouts:
        raise InvalidArgumentError("summary: has no rollouts", "summary")
    k = np.arange(1, len(rollouts) + 1)
    rewards = np.array([r["reward"] for r in rollouts])
    quality = np.array([r["fold_quality"] for r in rollouts])
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for phase, colour in _PHASE_COLOURS.items():
        m = np.array([r["phase"] == phase for r in rollouts])
        if m.any():
            ax.bar(k[m], rewards[m], color=colour, label=f"reward ({phase})")
    ax.plot(k, quality, "k.--", label="fold quality (ground truth)")
    if summary.get("converged_at"):
        ax.axvline(summary["converged_at"], color="grey", lw=1, ls=":", label="converged")
    ax.set(xlabel="rollout", ylabel="reward / fold quality", ylim=(0, 1.05), title=f"seed {summary.get('seed')}")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def regressors_figure(scores: Sequence[RegressorScore]) -> Figure:
    """Fig. 5: test error (cm) and training time (ms, log scale) of each regressor, with reduced
    and full observations."""
    if not scores:
        raise InvalidArgumentError("scores: empty", "scores")
    names = list(dict.fromkeys(s.name for s in scores))
    inputs = list(dict.fromkeys(s.inputs for s in scores))
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    width = 0.8 / len(inputs)
    for j, inp in enumerate(inputs):
        sel = {s.name: s for s in scores if s.inputs == inp}
        x = np.arange(len(names)) + j * width
        n_in = next(iter(sel.values())).n_inputs
        axes[0].bar(x, [sel[n].mean_error_cm for n in names], width, label=f"{inp} ({n_in})")
        axes[1].bar(x, [sel[n].train_ms for n in names], width, label=f"{inp} ({n_in})")
    for ax in axes:
        ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names)
        ax.legend(fontsize=7)
    axes[0].set(ylabel="mean error (cm)", title="accuracy")
    axes[1].set(ylabel="training time (ms)", yscale="log", title="training time")
    fig.tight_layout()
    return fig


def components_figure(counts: Mapping[float, Mapping[float, int]]) -> Figure:
    """Fig. 4: principal components for each variance fraction (bars) at each frame rate, from
    :func:`clothfold.tasks.towel.analysis.components_by_rate`."""
    if not counts:
        raise InvalidArgumentError("counts: empty", "counts")
    rates = list(counts)
    fractions = list(next(iter(counts.values())))
    fig, ax = plt.subplots(figsize=(6, 3.4))
    width = 0.8 / len(fractions)
    x = np.arange(len(rates))
    for j, f in enumerate(fractions):
        vals = [counts[r][f] for r in rates]
        bars = ax.bar(x + j * width, vals, width, label=f"{100 * f:.0f} % variance")
        ax.bar_label(bars, fontsize=7)
    ax.set_xticks(x + width * (len(fractions) - 1) / 2, [f"{r:g} Hz" for r in rates])
    top = max(max(c.values()) for c in counts.values())
    ax.set(ylabel="principal components", title="Fig. 4: components of O per frame rate", ylim=(0, 1.3 * top))
    ax.legend(fontsize=7, ncol=len(fractions), loc="upper center")
    fig.tight_layout()
    return fig


def rollout_animation(
    times: ArrayLike,
    positions: ArrayLike,
    grippers: ArrayLike,
    triangles: ArrayLike,
    path: str | Path,
    *,
    table: tuple[float, float, float] = (0.72, 0.35, 1.15),
    fps: int = 12,
    dpi: int = 60,
    title: str = "",
) -> int:
    """Writes a GIF of a rollout: side view (x-z) and top view (x-y) of the towel's mesh and the
    robot's two grippers, every ``frame_rate / fps``-th frame. ``table`` is (top, near x, far x).
    Returns the number of frames written."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    t = np.asarray(times, dtype=np.float64)
    x = np.asarray(positions, dtype=np.float64)
    g = np.asarray(grippers, dtype=np.float64)
    tri = np.asarray(triangles)
    if x.ndim != 3 or x.shape[0] != t.shape[0] or g.shape != (t.shape[0], 2, 3):
        raise InvalidArgumentError(
            f"positions, grippers: expected (T, N, 3) and (T, 2, 3) for T = {t.shape[0]}, got {x.shape}, {g.shape}",
            "positions",
        )
    if fps < 1:
        raise InvalidArgumentError(f"fps: must be >= 1, got {fps}", "fps")
    step = max(1, round((t.shape[0] - 1) / max(t[-1] - t[0], 1e-9) / fps))
    frames = list(range(0, t.shape[0], step))
    if frames[-1] != t.shape[0] - 1:
        frames.append(t.shape[0] - 1)
    top, near, far = table
    fig, (side, plan) = plt.subplots(1, 2, figsize=(8, 3.6))
    lo, hi = np.minimum(x.min(axis=(0, 1)), g.min(axis=(0, 1))), np.maximum(x.max(axis=(0, 1)), g.max(axis=(0, 1)))
    pad = 0.05
    side.set(xlim=(lo[0] - pad, hi[0] + pad), ylim=(min(lo[2], top) - pad, hi[2] + pad), aspect="equal")
    side.set(xlabel="x (m, toward the table)", ylabel="z (m)")
    plan.set(xlim=(lo[0] - pad, hi[0] + pad), ylim=(lo[1] - pad, hi[1] + pad), aspect="equal")
    plan.set(xlabel="x (m)", ylabel="y (m)")
    side.plot([near, far], [top, top], "k-", lw=3)
    plan.axvspan(near, far, color="0.9")
    # The mesh as one line collection per view, its segments replaced frame by frame.
    e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    edges = np.unique(e, axis=0)
    mesh_side = LineCollection(x[0][edges][:, :, [0, 2]], colors="tab:blue", linewidths=0.5)
    mesh_plan = LineCollection(x[0][edges][:, :, [0, 1]], colors="tab:blue", linewidths=0.5)
    side.add_collection(mesh_side)
    plan.add_collection(mesh_plan)
    grip_side = side.plot(g[0, :, 0], g[0, :, 2], "rs", ms=6)[0]
    grip_plan = plan.plot(g[0, :, 0], g[0, :, 1], "rs", ms=6)[0]
    label = fig.suptitle("")
    fig.tight_layout()

    def draw(k: int) -> list[Any]:
        seg = x[k][edges]
        mesh_side.set_segments(seg[:, :, [0, 2]])
        mesh_plan.set_segments(seg[:, :, [0, 1]])
        grip_side.set_data(g[k, :, 0], g[k, :, 2])
        grip_plan.set_data(g[k, :, 0], g[k, :, 1])
        label.set_text(f"{title}  t = {t[k]:.2f} s")
        return [mesh_side, mesh_plan, grip_side, grip_plan, label]

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return len(frames)


_VALUE_COLOURS = {**_PHASE_COLOURS, "replay": "#9467bd"}


def values_figure(summary: Mapping[str, Any]) -> Figure:
    """A figure of a noisy run's ``summary``: every execution's reward in order (dots), and
    under it each action's estimated value R̄ ± 1.96 σ/√n (bars, by phase), θ_top marked, with
    the returned action's noisy re-executions and their fold rate."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.5))
    recs = summary["rollouts"]
    x = np.arange(1, len(recs) + 1)
    top.scatter(x, [r["reward"] for r in recs], c=[_VALUE_COLOURS.get(r["phase"], "k") for r in recs], s=14)
    folded = [k + 1 for k, r in enumerate(recs) if r["fold_quality"] >= 0.9]
    top.scatter(
        folded, [recs[k - 1]["reward"] for k in folded], facecolors="none", edgecolors="k", s=60, label="folded"
    )
    if summary.get("converged_at"):
        top.axvline(summary["converged_at"], color="k", ls="--", lw=0.8, label=f"converged ({summary['converged_at']})")
    top.set_xlabel("robot execution")
    top.set_ylabel("reward")
    top.set_title(f"{summary['method']}, seed {summary['seed']}: every execution ({len(recs)})")
    top.legend(loc="lower right", fontsize=8)
    values = summary["values"]
    i = np.arange(len(values))
    means = np.array([v["mean"] for v in values])
    errs = 1.96 * np.array([v["sem"] for v in values])
    for phase, colour in _VALUE_COLOURS.items():
        sel = [k for k, v in enumerate(values) if v["phase"] == phase]
        if sel:
            bottom.errorbar(i[sel], means[sel], yerr=errs[sel], fmt="o", color=colour, capsize=3, label=phase)
    best = summary["result_entry"]
    if best < len(values):
        bottom.scatter([best], [means[best]], marker="*", s=200, color="gold", edgecolors="k", zorder=5, label="θ_top")
    rate = summary["returned"]["fold_rate"]
    bottom.set_xlabel("action (in the order first executed)")
    bottom.set_ylabel("estimated value R̄ ± 1.96 σ/√n")
    bottom.set_title(
        f"σ = {summary['sigma']:.3f}; returned action: {len(summary['returned']['executions'])} noisy "
        f"re-executions, fold rate {100 * rate:.0f} %"
    )
    bottom.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig
