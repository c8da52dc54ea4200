"""``clothfold pilco {cartpole,pendulum}``: a PILCO run on a benchmark, written to a directory.

``RUN/summary.json`` holds the seed, the episodes to success (``null`` if none), the cost and
predicted cost of every episode, the time of each GP fit and policy optimisation, and ``success``;
it is rewritten after every episode (``complete`` is false until the run ends);
``RUN/cost.png`` plots the cost per episode.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Adds the ``pilco`` subcommand to ``sub``."""
    p = sub.add_parser("pilco", help="learn a benchmark swing-up with PILCO")
    p.add_argument("system", choices=["cartpole", "pendulum"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="run directory")
    p.add_argument("--episodes", type=int, default=15, help="most learnt episodes after the random one")
    p.add_argument("--iterations", type=int, default=150, help="L-BFGS-B iterations per policy optimisation")
    p.add_argument("--basis", type=int, default=10, help="RBF policy basis functions")
    p.add_argument("--horizon", type=float, default=4.0, help="episode length (s)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs the subcommand; returns the exit status."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from clothfold.learn.pilco import PilcoConfig, run_pilco
    from clothfold.learn.systems import cartpole, pendulum

    system = cartpole() if args.system == "cartpole" else pendulum()
    config = PilcoConfig(
        horizon=args.horizon, n_basis=args.basis, max_episodes=args.episodes, policy_iterations=args.iterations
    )
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    episodes: list = []

    def summarise(complete: bool) -> dict:
        first = next((k + 1 for k, e in enumerate(episodes) if e.success), None)
        learnt = [e for e in episodes if not e.random]
        return {
            "system": args.system,
            "seed": args.seed,
            "complete": complete,
            "episodes": first,
            "success": first is not None,
            "interaction_seconds": None if first is None else first * config.horizon,
            "cost": [e.cost for e in episodes],
            "predicted_cost": [None if e.random else e.predicted_cost for e in episodes],
            "episode_success": [e.success for e in episodes],
            "gp_seconds": [e.gp_seconds for e in learnt],
            "optimisation_seconds": [e.optimisation_seconds for e in learnt],
            "wall_seconds": time.perf_counter() - start,
            "config": {
                "horizon": config.horizon,
                "dt": system.dt,
                "n_basis": config.n_basis,
                "policy_iterations": config.policy_iterations,
                "max_episodes": config.max_episodes,
                "control_limit": float(np.asarray(system.control_limit)[0]),
                "cost_width": system.cost_width,
            },
        }

    def on_episode(record: object) -> None:
        # Written after every episode, so a run that is cut short still leaves its record.
        episodes.append(record)
        (out / "summary.json").write_text(json.dumps(summarise(False), indent=2) + "\n")

    result = run_pilco(system, config, seed=args.seed, log=None if args.quiet else print, on_episode=on_episode)
    summary = summarise(True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(range(len(result.costs)), result.costs, "o-", label="observed")
    pred = [np.nan if e.random else e.predicted_cost for e in result.episodes]
    ax.plot(range(len(pred)), pred, "x--", label="predicted")
    ax.set_xlabel("episode (0 = random)")
    ax.set_ylabel(f"cost over {config.horizon:g} s")
    ax.set_title(f"PILCO {args.system}, seed {args.seed}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "cost.png", dpi=120)
    plt.close(fig)
    n = result.episodes_to_success
    print(f"{args.system} seed {args.seed} episodes {n if n is not None else 'none'} success {n is not None}")
    return 0
