"""Towel-fold figures: the paper's Fig. 5 (regressors for O → θ) and Fig. 6 (reward per rollout
through exploration, expansion and reinforcement), with fold quality beside the reward."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from clothfold.exceptions import InvalidArgumentError
from clothfold.tasks.towel.analysis import RegressorScore

__all__ = ["regressors_figure", "rewards_figure"]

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
