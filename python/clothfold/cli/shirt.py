"""``clothfold shirt learn`` and ``clothfold shirt sweep``: the sleeve fold learnt by PILCO (with
and without the marker term) and by Q-learning.

``learn`` writes ``RUN/summary.json`` (rewritten after every episode; ``complete`` is false
until the run ends): ``method``, ``seed``, ``episodes`` (the 1-based episode at which ``E_m <
0.15`` had held for five consecutive episodes, or null), ``success``, ``E_m`` and ``cost`` per
episode, ``final_E_m``, ``seconds`` per episode, the settings; both write it with
:func:`clothfold.sweeps.studies.shirt_run`. ``sweep`` runs several methods and seeds on the sweep
runner (a local process pool, or Ray: ``--workers --ray --ray-address --retries --resume``, see
``docs/sweeps.md``) into ``OUT/<method>-<seed>/`` and writes ``OUT/table.json``, ``OUT/table.md``
(Table II beside the paper's) and the Fig. 4-style plot ``OUT/e_m.png`` from the complete
summaries on disk; its exit status is 1 when a run failed. ``table`` rebuilds the table and the
figure from the summaries of a (possibly unfinished) sweep.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from clothfold.cli._args import count, input_path, out_dir, out_file
from clothfold.cli.view import add_rerun_argument, record_if_asked

__all__ = ["METHODS", "PAPER_TABLE_II", "add_parser", "table_ii", "table_markdown"]

METHODS = ("pilco", "pilco-no-marker", "qlearning")

#: The paper's Table II: E_m and episodes N per method.
PAPER_TABLE_II: dict[str, tuple[float, int]] = {
    "pilco": (0.0358, 11),
    "pilco-no-marker": (0.2058, 7),
    "qlearning": (0.1328, 200),
}


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Adds the ``shirt`` subcommands to ``sub``."""
    from clothfold.sweeps import add_sweep_arguments

    shirt = sub.add_parser("shirt", help="the sleeve fold on Baxter's chest").add_subparsers(
        dest="shirt", required=True
    )
    lp = shirt.add_parser("learn", help="learn the sleeve fold with one method and seed")
    lp.add_argument("--method", choices=METHODS, required=True)
    lp.add_argument("--seed", type=count(0, 2**32 - 1), default=0)
    lp.add_argument("--out", type=out_dir, required=True, help="run directory")
    _common(lp)
    add_rerun_argument(lp)
    lp.set_defaults(func=_learn)
    sp = shirt.add_parser("sweep", help="Table II: every method over several seeds")
    sp.add_argument("--methods", default=",".join(METHODS), help="comma-separated, default all three")
    sp.add_argument("--seeds", type=count(1), default=10, help="seeds 0 .. N-1 (default 10)")
    sp.add_argument("--first-seed", type=count(0, 2**32 - 1), default=0)
    sp.add_argument("--out", type=out_dir, required=True)
    _common(sp)
    add_sweep_arguments(sp, workers=2)  # --workers --ray --ray-address --retries --resume
    sp.set_defaults(func=_sweep)
    tp = shirt.add_parser("table", help="Table II and the E_m figure from the summaries under a directory")
    tp.add_argument("runs", type=input_path, help="directory holding <method>-<seed>/summary.json")
    tp.add_argument("--figure", type=out_file, help="write the E_m-per-episode figure here (PNG)")
    tp.add_argument("--complete-only", action="store_true", help="leave out runs still in progress")
    tp.set_defaults(func=_table)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--pilco-episodes", type=count(1), default=15, help="PILCO: most episodes, the random one included")
    p.add_argument("--iterations", type=count(1), default=30, help="PILCO: L-BFGS-B iterations per policy optimisation")
    p.add_argument("--basis", type=count(1), default=10, help="PILCO: RBF policy basis functions")
    p.add_argument("--q-episodes", type=count(1), default=300, help="Q-learning: most episodes")
    p.add_argument("--quiet", action="store_true")


def _settings(args: argparse.Namespace) -> dict[str, Any]:
    """The run settings of ``shirt_run`` the options give."""
    return {
        "pilco_episodes": int(args.pilco_episodes),
        "iterations": int(args.iterations),
        "basis": int(args.basis),
        "q_episodes": int(args.q_episodes),
    }


def _learn(args: argparse.Namespace) -> int:
    from clothfold.sweeps import SUMMARY, write_json
    from clothfold.sweeps.studies import shirt_run

    s = shirt_run(args.out, args.method, int(args.seed), **_settings(args), log=not args.quiet)
    write_json(args.out / SUMMARY, s)
    n = s["episodes"]
    print(
        f"{s['method']} seed {s['seed']} episodes {n if n is not None else 'none'} success {s['success']} "
        f"final_E_m {s['final_E_m']:.4f}"
    )
    record_if_asked(args, args.out)
    return 0


def table_ii(summaries: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per method: seeds run, successes, E_m of the final episode (mean, median, std) and episodes
    to success N (mean and median over the successful seeds)."""
    import numpy as np

    out: dict[str, dict[str, Any]] = {}
    for method in METHODS:
        runs = [s for s in summaries if s["method"] == method]
        if not runs:
            continue
        final = np.array([s["final_E_m"] for s in runs], dtype=float)
        n = [s["episodes"] for s in runs if s["episodes"] is not None]
        out[method] = {
            "seeds": len(runs),
            "successes": len(n),
            "E_m_mean": float(final.mean()),
            "E_m_median": float(np.median(final)),
            "E_m_std": float(final.std()),
            "N_mean": float(np.mean(n)) if n else None,
            "N_median": float(np.median(n)) if n else None,
            "episodes_run": [len(s["E_m"]) for s in runs],
            "paper_E_m": PAPER_TABLE_II[method][0],
            "paper_N": PAPER_TABLE_II[method][1],
        }
    return out


def table_markdown(table: dict[str, dict[str, Any]]) -> str:
    """Table II as Markdown, ours beside the paper's."""
    lines = [
        "| method | seeds | succeeded | E_m final, mean ± std (median) | N to success, mean (median) "
        "| paper E_m | paper N |",
        "|---|---|---|---|---|---|---|",
    ]
    for method, r in table.items():
        nm = "—" if r["N_mean"] is None else f"{r['N_mean']:.1f} ({r['N_median']:.1f})"
        lines.append(
            f"| {method} | {r['seeds']} | {r['successes']} | {r['E_m_mean']:.4f} ± {r['E_m_std']:.4f} "
            f"({r['E_m_median']:.4f}) | {nm} | {r['paper_E_m']} | {r['paper_N']} |"
        )
    return "\n".join(lines) + "\n"


def _table(args: argparse.Namespace) -> int:
    from clothfold.viz.shirt import e_m_figure

    summaries = [json.loads(p.read_text()) for p in sorted(Path(args.runs).glob("*/summary.json"))]
    if args.complete_only:
        summaries = [s for s in summaries if s.get("complete")]
    if not summaries:
        print(f"clothfold shirt table: no summary.json under {args.runs}", file=sys.stderr)
        return 1
    if args.figure:
        e_m_figure(summaries, args.figure)
    print(table_markdown(table_ii(summaries)), end="")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    import sys

    from tqdm import tqdm

    from clothfold.exceptions import ClothfoldError
    from clothfold.sweeps import backend_from_args, complete_summaries, run_sweep, write_json
    from clothfold.sweeps.studies import shirt_specs
    from clothfold.viz.shirt import e_m_figure

    out: Path = args.out
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    first = int(args.first_seed)

    def tables(figure: bool) -> dict[str, dict[str, Any]]:
        # from every complete summary on disk: the runs done now and those a resume kept
        summaries = complete_summaries(specs)
        table = table_ii(summaries)
        write_json(out / "table.json", table)
        (out / "table.md").write_text(table_markdown(table))
        if figure and summaries:
            e_m_figure(summaries, out / "e_m.png")
        return table

    def finished(_spec: Any, s: dict[str, Any]) -> None:
        if not args.quiet:
            tqdm.write(
                f"sweep {s['method']} seed {s['seed']} episodes {s['episodes']} final_E_m {s['final_E_m']:.4f} "
                f"{s['wall_seconds']:.0f}s"
            )
        tables(figure=False)

    try:
        specs = shirt_specs(out, methods, range(first, first + int(args.seeds)), **_settings(args))
        result = run_sweep(
            specs,
            backend=backend_from_args(args),
            resume=args.resume,
            desc="shirt sweep",
            progress=False if args.quiet else None,
            on_result=finished,
        )
    except ClothfoldError as exc:
        print(f"clothfold shirt sweep: {exc}", file=sys.stderr)
        return 2
    print(table_markdown(tables(figure=True)), end="")
    print(f"-> {out}/table.json, {out}/table.md, {out}/e_m.png")
    return result.exit_status
