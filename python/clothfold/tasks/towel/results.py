"""The towel results page: distributions over seeds of the noisy learning runs, paired tests,
and its figures, written from the runs' ``summary.json`` files (``clothfold towel results``).

Per method: the returned action's fold rate over its noisy re-executions, pooled over seeds with
a 95 % Wilson interval and as the median and quartiles of the per-seed rates; executions (all,
and to convergence by the method's rule: median and quartiles over the seeds that converged);
and, paired over seeds, one-sided Wilcoxon signed-rank tests of the full method's per-seed fold
rate against every other method's.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import wilcoxon

from clothfold.exceptions import InvalidArgumentError
from clothfold.tasks.towel.replay import wilson

__all__ = ["collect_runs", "method_table", "paired_tests", "results_page"]

_LABELS = {
    "full": "full method under noise (value estimates, statistical rule)",
    "paper": "the paper's Algorithm 2, literal (one execution per action)",
    "explore": "exploration alone (value estimates)",
    "replay": "best direct replay (no learning)",
}


def collect_runs(root: str | Path) -> list[dict[str, Any]]:
    """Every ``METHOD/seed_SS/summary.json`` under ``root`` that has a ``returned`` block."""
    runs = []
    for path in sorted(Path(root).glob("*/seed_*/summary.json")):
        s = json.loads(path.read_text())
        if isinstance(s.get("returned"), dict):
            runs.append(s)
    if not runs:
        raise InvalidArgumentError(f"sweep: no finished noisy runs under {root}", "sweep")
    return runs


def _quartiles(values: Sequence[float]) -> dict[str, float | int | None]:
    v = np.asarray([x for x in values if x is not None], dtype=np.float64)
    if v.size == 0:
        return {"n": 0, "median": None, "q1": None, "q3": None}
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"n": int(v.size), "median": float(med), "q1": float(q1), "q3": float(q3)}


def _methods(runs: Sequence[dict[str, Any]]) -> list[str]:
    """The methods of ``runs``: the known ones in the page's order, then any other."""
    seen = list(dict.fromkeys(r["method"] for r in runs))
    return [m for m in _LABELS if m in seen] + [m for m in seen if m not in _LABELS]


def method_table(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per method (see the module's doc)."""
    rows = []
    for method in _methods(runs):
        mine = [r for r in runs if r["method"] == method]
        ex = [e for r in mine for e in r["returned"]["executions"]]
        folds = sum(e["fold_quality"] >= 0.9 for e in ex)
        rows.append(
            {
                "method": method,
                "seeds": len(mine),
                "returned_fold_rate_pooled": folds / len(ex) if ex else None,
                "returned_fold_rate_95ci": wilson(folds, len(ex)),
                "returned_fold_rate_per_seed": _quartiles([r["returned"]["fold_rate"] for r in mine]),
                "returned_reward": _quartiles(
                    [np.mean([e["reward"] for e in r["returned"]["executions"]]) for r in mine]
                ),
                "executions": _quartiles([r["executions"] for r in mine]),
                "converged": sum(r["converged_at"] is not None for r in mine),
                "converged_at": _quartiles([r["converged_at"] for r in mine]),
            }
        )
    return rows


def paired_tests(runs: Sequence[dict[str, Any]], against: str = "full") -> list[dict[str, Any]]:
    """One-sided Wilcoxon signed-rank tests, paired over seeds, that ``against``'s per-seed
    returned fold rate is greater than each other method's."""
    rate = {(r["method"], r["seed"]): r["returned"]["fold_rate"] for r in runs}
    out = []
    for other in _methods(runs):
        if other == against:
            continue
        seeds = sorted(s for (m, s) in rate if m == against and (other, s) in rate)
        d = np.array([rate[(against, s)] - rate[(other, s)] for s in seeds])
        if d.size == 0 or not np.any(d != 0):
            p = None
        else:
            p = float(wilcoxon(d, alternative="greater", zero_method="wilcox").pvalue)
        out.append(
            {"method": other, "seeds": len(seeds), "median_difference": float(np.median(d)) if d.size else None, "p": p}
        )
    return out


def _q(s: dict[str, Any], fmt: str = "{:.0f}", scale: float = 1.0) -> str:
    if not s["n"]:
        return "–"
    return f"{fmt.format(scale * s['median'])} ({fmt.format(scale * s['q1'])}–{fmt.format(scale * s['q3'])})"


def results_page(root: str | Path, page: str | Path, *, command: str) -> str:
    """Writes the markdown results page ``page`` (and ``page``'s ``.png`` figure beside it)
    from the runs under ``root``; returns the page's text. ``command`` is printed on the page as
    the command that made it."""
    runs = collect_runs(root)
    rows = method_table(runs)
    tests = paired_tests(runs) if any(r["method"] == "full" for r in runs) else []
    lines = [
        "# Towel: results under execution noise",
        "",
        f"Generated by `{command}` from {len(runs)} runs under `{root}`; do not edit by hand.",
        "",
        "Fold rate: share of the returned action's noisy re-executions with fold quality ≥ 0.9. "
        "Medians with quartiles over seeds; pooled rates with a 95 % Wilson interval.",
        "",
        "| method | seeds | returned fold rate, pooled (95 % CI) | per seed, median (quartiles) | "
        "returned reward | executions | converged | executions to convergence |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lo, hi = r["returned_fold_rate_95ci"]
        pooled = r["returned_fold_rate_pooled"]
        lines.append(
            f"| {_LABELS.get(r['method'], r['method'])} | {r['seeds']} | "
            f"{'–' if pooled is None else f'{100 * pooled:.0f} %'} ({100 * lo:.0f}–{100 * hi:.0f} %) | "
            f"{_q(r['returned_fold_rate_per_seed'], '{:.0f} %', 100)} | {_q(r['returned_reward'], '{:.3f}')} | "
            f"{_q(r['executions'])} | {r['converged']}/{r['seeds']} | {_q(r['converged_at'])} |"
        )
    if tests:
        lines += ["", "Paired over seeds, one-sided Wilcoxon signed-rank (full > other):", ""]
        lines += ["| against | seeds | median difference | p |", "|---|---|---|---|"]
        for t in tests:
            p = "– (no differences)" if t["p"] is None else f"{t['p']:.3g}"
            md = "–" if t["median_difference"] is None else f"{100 * t['median_difference']:.0f} points"
            lines.append(f"| {_LABELS.get(t['method'], t['method'])} | {t['seeds']} | {md} | {p} |")
    lines += [
        "",
        "The paper converged after 19 rollouts on its robot.",
        "",
        f"![per-seed fold rates]({Path(page).with_suffix('.png').name})",
        "",
    ]
    text = "\n".join(lines)
    out = Path(page)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    _figure(runs, out.with_suffix(".png"))
    (out.with_suffix(".json")).write_text(json.dumps({"table": rows, "tests": tests}, indent=1))
    return text


def _figure(runs: Sequence[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = _methods(runs)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    rates = [[100 * r["returned"]["fold_rate"] for r in runs if r["method"] == m] for m in methods]
    axes[0].boxplot(rates, tick_labels=methods)
    for k, v in enumerate(rates):
        axes[0].scatter(np.full(len(v), k + 1) + np.linspace(-0.1, 0.1, len(v)), v, s=10, color="k", alpha=0.6)
    axes[0].set_ylabel("returned action's fold rate over seeds (%)")
    execs = [[r["executions"] for r in runs if r["method"] == m] for m in methods]
    axes[1].boxplot(execs, tick_labels=methods)
    axes[1].set_ylabel("robot executions per run")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
