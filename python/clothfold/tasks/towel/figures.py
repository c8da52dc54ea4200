"""Fig. 6 under noise: every executed action's estimated value with its uncertainty."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["values_figure"]

_COLOURS = {"explore": "tab:blue", "expand": "tab:orange", "rl": "tab:green", "replay": "tab:purple"}


def values_figure(summary: dict[str, Any]) -> Any:
    """A figure of a noisy run's ``summary``: every execution's reward in order (dots), and
    under it each action's estimated value R̄ ± 1.96 σ/√n (bars, by phase), θ_top marked, with
    the returned action's noisy re-executions and their fold rate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.5))
    recs = summary["rollouts"]
    x = np.arange(1, len(recs) + 1)
    top.scatter(x, [r["reward"] for r in recs], c=[_COLOURS.get(r["phase"], "k") for r in recs], s=14)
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
    for phase, colour in _COLOURS.items():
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
