"""``clothfold pilco {cartpole,pendulum}``: PILCO runs on a benchmark, written to a directory.

With ``--seed S``, ``RUN/summary.json`` holds the seed, the episodes to success (``null`` if
none), the cost and predicted cost of every episode, the time of each GP fit and policy
optimisation, and ``success``; it is rewritten after every episode (``complete`` is false until the
run ends); ``RUN/cost.png`` plots the cost per episode.

With ``--seeds 0-9`` (or ``0,3,5``) the seeds run one after the other in this process (so JAX's
compilations are shared between them), each into ``RUN/seed-S/``, and ``RUN/table.md`` and
``RUN/sweep.json`` gather one row per seed, rewritten after every seed.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from clothfold.cli._args import count, out_dir, real
from clothfold.exceptions import InvalidArgumentError

__all__ = ["add_parser", "parse_seeds", "run", "sweep_table"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Adds the ``pilco`` subcommand to ``sub``."""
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


def _one(args: argparse.Namespace, seed: int, out: Path) -> dict[str, Any]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from clothfold.envs import cartpole, pendulum
    from clothfold.learn.pilco import PilcoConfig, run_pilco

    system = cartpole() if args.system == "cartpole" else pendulum()
    config = PilcoConfig(
        horizon=args.horizon,
        n_basis=args.basis,
        max_episodes=args.episodes,
        policy_iterations=args.iterations,
        policy_restarts=args.restarts,
    )
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    episodes: list = []

    def summarise(complete: bool) -> dict[str, Any]:
        first = next((k + 1 for k, e in enumerate(episodes) if e.success), None)
        learnt = [e for e in episodes if not e.random]
        return {
            "system": args.system,
            "seed": seed,
            "complete": complete,
            "episodes": first,
            "success": first is not None,
            "interaction_seconds": None if first is None else first * config.horizon,
            "cost": [e.cost for e in episodes],
            "predicted_cost": [None if e.random else e.predicted_cost for e in episodes],
            "episode_success": [e.success for e in episodes],
            "gp_seconds": [e.gp_seconds for e in learnt],
            "optimisation_seconds": [e.optimisation_seconds for e in learnt],
            "optimisation_cpu_seconds": [e.optimisation_cpu_seconds for e in learnt],
            "restarts": [e.restarts for e in learnt],
            "evaluations": [e.evaluations for e in learnt],
            "wall_seconds": time.perf_counter() - start,
            "config": {
                "horizon": config.horizon,
                "dt": system.dt,
                "n_basis": config.n_basis,
                "policy_iterations": config.policy_iterations,
                "policy_restarts": config.policy_restarts,
                "max_episodes": config.max_episodes,
                "control_limit": float(np.asarray(system.control_limit)[0]),
                "cost_width": system.cost_width,
                "success": f"tip within {system.cost_width} m of upright for the last {config.success_window} s",
            },
        }

    def on_episode(record: object) -> None:
        # Written after every episode, so a run that is cut short still leaves its record.
        episodes.append(record)
        (out / "summary.json").write_text(json.dumps(summarise(False), indent=2) + "\n")

    log = None if args.quiet else print
    result = run_pilco(system, config, seed=seed, log=log, on_episode=on_episode)
    summary = summarise(True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(range(len(result.costs)), result.costs, "o-", label="observed")
    pred = [np.nan if e.random else e.predicted_cost for e in result.episodes]
    ax.plot(range(len(pred)), pred, "x--", label="predicted")
    ax.set_xlabel("episode (0 = random)")
    ax.set_ylabel(f"cost over {config.horizon:g} s")
    ax.set_title(f"PILCO {args.system}, seed {seed}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "cost.png", dpi=120)
    plt.close(fig)
    return summary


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
    from clothfold.learn._jax import enable_compilation_cache

    enable_compilation_cache()
    out: Path = args.out
    if args.seeds is None:
        summary = _one(args, args.seed, out)
        n = summary["episodes"]
        print(f"{args.system} seed {args.seed} episodes {n if n is not None else 'none'} success {n is not None}")
        return 0
    seeds = parse_seeds(args.seeds)
    summaries = []
    for seed in seeds:
        summaries.append(_one(args, seed, out / f"seed-{seed}"))
        (out / "sweep.json").write_text(json.dumps(summaries, indent=2) + "\n")
        (out / "table.md").write_text(sweep_table(summaries))
        n = summaries[-1]["episodes"]
        print(f"{args.system} seed {seed} episodes {n if n is not None else 'none'} success {n is not None}")
    ok = sum(s["success"] for s in summaries)
    print(f"{args.system} seeds {len(seeds)} succeeded {ok}")
    return 0
