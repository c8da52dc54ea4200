"""``clothfold pilco {cartpole,pendulum}``: PILCO runs on a benchmark, written to a directory.

With ``--seed S``, ``RUN/summary.json`` holds the seed, the episodes to success (``null`` if
none), the cost and predicted cost of every episode, the time of each GP fit and policy
optimisation, and ``success``; it is rewritten after every episode (``complete`` is false until the
run ends); ``RUN/cost.png`` plots the cost per episode.

With ``--seeds 0-9`` (or ``0,3,5``) the seeds run on the sweep runner (a local process pool, or
Ray: ``--workers --ray --ray-address --retries --resume``, see ``docs/sweeps.md``), each into
``RUN/seed-S/``; ``RUN/table.md`` and ``RUN/sweep.json`` gather one row per complete seed on
disk, rebuilt after every seed and at the end (after a resume too); the exit status is 1 when a
seed's run failed. Both write the summary with :func:`clothfold.sweeps.studies.pilco_run`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from clothfold.cli._args import count, out_dir, real
from clothfold.exceptions import InvalidArgumentError

__all__ = ["add_parser", "parse_seeds", "run", "sweep_table"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Adds the ``pilco`` subcommand to ``sub``."""
    from clothfold.sweeps import add_sweep_arguments

    p = sub.add_parser("pilco", help="learn a benchmark swing-up with PILCO")
    p.add_argument("system", choices=["cartpole", "pendulum"])
    p.add_argument("--seed", type=count(0, 2**32 - 1), default=0)
    p.add_argument("--seeds", type=str, default=None, help="a sweep: '0-9' or '0,3,5' (overrides --seed)")
    p.add_argument("--out", type=out_dir, required=True, help="run directory")
    p.add_argument("--episodes", type=count(0), default=15, help="most learnt episodes after the random one")
    p.add_argument("--iterations", type=count(1), default=150, help="L-BFGS-B iterations per policy optimisation")
    p.add_argument("--restarts", type=count(0), default=2, help="extra random policy initialisations (see PilcoConfig)")
    p.add_argument("--basis", type=count(1), default=10, help="RBF policy basis functions")
    p.add_argument("--horizon", type=real(0.0, 3600.0, strict=True), default=4.0, help="episode length (s)")
    p.add_argument("--quiet", action="store_true")
    add_sweep_arguments(p, workers=2)  # --workers --ray --ray-address --retries --resume: with --seeds
    p.set_defaults(func=run)


def parse_seeds(text: str) -> list[int]:
    """``'0-9'`` → ``[0, …, 9]``; ``'0,3,5'`` → ``[0, 3, 5]``; ranges and lists combine."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            lo, sep, hi = part.strip().partition("-")
            seeds += list(range(int(lo), int(hi) + 1)) if sep else [int(lo)]
    except ValueError as exc:
        raise InvalidArgumentError(f"seeds: expected e.g. '0-9' or '0,3,5', got {text!r}", "seeds") from exc
    if not seeds:
        raise InvalidArgumentError(f"seeds: no seed in {text!r}", "seeds")
    return seeds


def _settings(args: argparse.Namespace) -> dict[str, Any]:
    """The run settings of ``pilco_run`` the options give."""
    return {
        "episodes": args.episodes,
        "iterations": args.iterations,
        "restarts": args.restarts,
        "basis": args.basis,
        "horizon": args.horizon,
    }


def _mean_max(values: list[float]) -> str:
    return f"{np.mean(values):.1f} / {np.max(values):.1f}" if values else "-"


def sweep_table(summaries: list[dict[str, Any]]) -> str:
    """A markdown table of a sweep: one row per seed, then the medians over the seeds."""
    lines = [
        "| seed | trials to success (incl. the random one) | interaction (s) | final cost | "
        "policy optimisation, wall (s): mean / max | policy optimisation, CPU (s): mean / max | wall (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in summaries:
        opt = s["optimisation_seconds"]
        cpu = s["optimisation_cpu_seconds"]
        n = s["episodes"]
        lines.append(
            f"| {s['seed']} | {n if n is not None else 'none in ' + str(len(s['cost']))} | "
            f"{s['interaction_seconds'] if n is not None else '-'} | {s['cost'][-1]:.1f} | "
            f"{_mean_max(opt)} | {_mean_max(cpu)} | {s['wall_seconds']:.0f} |"
        )
    ok = [s["episodes"] for s in summaries if s["episodes"] is not None]
    opts = [t for s in summaries for t in s["optimisation_seconds"]]
    cpus = [t for s in summaries for t in s["optimisation_cpu_seconds"]]
    lines.append("")
    trials = f"median {np.median(ok):g}, mean {np.mean(ok):.1f}, range {min(ok)}-{max(ok)}" if ok else "none succeeded"
    optimisations = (
        f"median {np.median(opts):.1f} s wall, {np.median(cpus):.1f} s CPU over {len(opts)} optimisations"
        if opts
        else "none run"
    )
    lines.append(
        f"{len(ok)} of {len(summaries)} seeds succeeded; trials to success: {trials}; policy optimisation: "
        f"{optimisations}."
    )
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    """Runs the subcommand; returns the exit status."""
    import sys

    from clothfold.sweeps import SUMMARY, write_json
    from clothfold.sweeps.studies import pilco_run

    if args.seeds is not None:
        return _sweep(args)
    if args.workers is not None or args.ray or args.ray_address or args.retries or args.resume:
        print("clothfold pilco: --workers, --ray, --ray-address, --retries and --resume need --seeds", file=sys.stderr)
        return 2
    out: Path = args.out
    summary = pilco_run(out, args.system, args.seed, **_settings(args), log=not args.quiet)
    write_json(out / SUMMARY, summary, indent=2)
    n = summary["episodes"]
    print(f"{args.system} seed {args.seed} episodes {n if n is not None else 'none'} success {n is not None}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    import sys

    from tqdm import tqdm

    from clothfold.exceptions import ClothfoldError
    from clothfold.sweeps import backend_from_args, complete_summaries, run_sweep, write_json
    from clothfold.sweeps.studies import pilco_specs

    out: Path = args.out

    def tables() -> list[dict[str, Any]]:
        # from every complete summary on disk: the seeds done now and those a resume kept
        summaries = complete_summaries(specs)
        write_json(out / "sweep.json", summaries, indent=2)
        (out / "table.md").write_text(sweep_table(summaries))
        return summaries

    def finished(_spec: Any, s: dict[str, Any]) -> None:
        if not args.quiet:
            n = s["episodes"]
            tqdm.write(
                f"{s['system']} seed {s['seed']} episodes {n if n is not None else 'none'} success {s['success']}"
            )
        tables()

    try:
        specs = pilco_specs(out, args.system, parse_seeds(args.seeds), **_settings(args))
        result = run_sweep(
            specs,
            backend=backend_from_args(args),
            resume=args.resume,
            desc=f"pilco {args.system}",
            progress=False if args.quiet else None,
            on_result=finished,
        )
    except ClothfoldError as exc:
        print(f"clothfold pilco: {exc}", file=sys.stderr)
        return 2
    summaries = tables()
    failed = f", {len(result.failures)} failed" if result.failures else ""
    print(f"{args.system} seeds {len(specs)} succeeded {sum(s['success'] for s in summaries)}{failed}")
    return result.exit_status
