"""``clothfold demo`` and ``clothfold towel {replay,learn,results}``: the towel fold under
execution noise. :func:`add_demo` adds the main job, :func:`add_parsers` the ``towel`` group's
commands.

Bad input (a missing or corrupt demonstration directory, a negative spread, zero executions)
ends with a message naming the argument and exit status 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

__all__ = ["METHODS", "add_demo", "add_parsers"]

#: Methods of ``learn``: those of clothfold.tasks.towel.robust.NOISY_METHODS, then the noiseless
#: baselines of clothfold.tasks.towel.learning (named here so that the parser does not import the
#: learning stack).
METHODS = ("full", "paper", "explore", "replay", "power_importance", "rl_random")
NOISY = METHODS[:4]


def _noise_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--repeatability", type=float, default=0.001, help="smooth jitter of the grippers, m (0.001)")
    p.add_argument("--grasp-along", type=float, default=0.01, help="towel's place in the pinches along it, m (0.01)")
    p.add_argument("--grasp-across", type=float, default=0.003, help="its place across and up, m (0.003)")
    p.add_argument("--hang-tilt", type=float, default=2.0, help="hanging towel's tilt, degrees (2)")
    p.add_argument("--ik", choices=("numerical", "analytic"), default="numerical", help="IK method")
    p.add_argument("--orientation", choices=("none", "down"), default="none", help="grip orientation asked of the IK")
    p.add_argument("--no-acceleration-limits", action="store_true", help="joint speed limits only")


def _setup(args: argparse.Namespace):
    from clothfold.robot.acceleration import WAM_ACCELERATION
    from clothfold.tasks.towel.noise import ExecutionNoise
    from clothfold.tasks.towel.rollout import RolloutConfig

    noise = ExecutionNoise(
        repeatability=args.repeatability,
        grasp_along=args.grasp_along,
        grasp_across=args.grasp_across,
        hang_tilt=math.radians(args.hang_tilt),
    )
    rollout = RolloutConfig(ik_method=args.ik, orientation=None if args.orientation == "none" else args.orientation)
    return noise, rollout, None if args.no_acceleration_limits else WAM_ACCELERATION


def _fail(name: str, exc: Exception) -> int:
    print(f"clothfold towel {name}: {exc}", file=sys.stderr)
    return 2


def _replay(args: argparse.Namespace) -> int:
    from clothfold.exceptions import ClothfoldError
    from clothfold.tasks.towel.replay import replay_demonstrations

    try:
        noise, rollout, acc = _setup(args)
        replay_demonstrations(
            args.demos,
            args.out,
            executions=args.executions,
            noise=noise,
            source=args.source,
            seed=args.seed,
            rollout=rollout,
            acceleration=acc,
        )
    except ClothfoldError as exc:
        return _fail("replay", exc)
    print((Path(args.out) / "replay.md").read_text().splitlines()[0] + f" -> {args.out}/replay.json")
    return 0


def _learn(args: argparse.Namespace) -> int:
    from clothfold.exceptions import ClothfoldError
    from clothfold.learn import PowerConfig
    from clothfold.tasks.towel.dataset import load_training_set
    from clothfold.tasks.towel.figures import values_figure
    from clothfold.tasks.towel.robust import NoisyLearnConfig, learn_noisy

    try:
        noise, rollout, acc = _setup(args)
        config = NoisyLearnConfig(
            method=args.method if args.method in NOISY else "full",
            noise=noise,
            budget=args.budget,
            returned_executions=args.returned_executions,
            power=PowerConfig(max_rollouts=args.max_rollouts),
            rollout=rollout,
            acceleration=acc,
        )
        training = load_training_set(args.demos)
        if args.method in NOISY:
            s = learn_noisy(training, seed=args.seed, out=args.out, config=config)
        else:
            s = _baseline(args, training, noise, rollout)
    except ClothfoldError as exc:
        return _fail("learn", exc)
    if s["values"]:
        values_figure(s).savefig(Path(args.out) / "fig6_values.png", dpi=110)
    print(
        f"{args.method}: {s['executions']} executions ({s['learning_executions']} learning), converged at "
        f"{s['converged_at']}, returned action's value {s['result_reward']:.3f} ± {s['result_reward_sem']:.3f} "
        f"(σ {s['sigma']:.3f}), its {len(s['returned']['executions'])} noisy re-executions fold in "
        f"{100 * s['returned']['fold_rate']:.0f} % -> {args.out}"
    )
    return 0


def _baseline(args: argparse.Namespace, training, noise, rollout):
    """A noiseless baseline of clothfold.tasks.towel.learning, its result re-executed under noise."""
    from clothfold.learn import PowerConfig
    from clothfold.tasks.towel.learning import LearnConfig, learn
    from clothfold.tasks.towel.robust import add_returned

    config = LearnConfig(method=args.method, power=PowerConfig(max_rollouts=args.max_rollouts), rollout=rollout)
    s = learn(training, seed=args.seed, out=args.out, config=config)
    s = add_returned(s, training, args.out, noise=noise, executions=args.returned_executions, rollout=rollout)
    s.setdefault("values", [])
    return {**s, "result_reward_sem": float("nan"), "sigma": float("nan")}


def _results(args: argparse.Namespace) -> int:
    from clothfold.exceptions import ClothfoldError
    from clothfold.tasks.towel.results import results_page

    try:
        text = results_page(
            args.sweep, args.page, command=f"clothfold towel results --sweep {args.sweep} --page {args.page}"
        )
    except ClothfoldError as exc:
        return _fail("results", exc)
    print(text)
    return 0


def _demo(args: argparse.Namespace) -> int:
    from clothfold.exceptions import ClothfoldError
    from clothfold.tasks.towel.noisy_job import run_noisy_job

    try:
        r = run_noisy_job(
            args.out,
            n_demos=args.n,
            seed=args.seed,
            budget=args.budget,
            returned_executions=args.returned_executions,
            progress=not args.quiet,
        )
    except ClothfoldError as exc:
        return _fail("demo", exc)
    lo, hi = r["replay_fold_rate_95ci"]
    print(
        f"main job: {r['demonstrations']} demonstrations ({r['motions_performed']} performed), direct replay folds "
        f"{100 * r['replay_fold_rate']:.0f} % (95 % CI {100 * lo:.0f}-{100 * hi:.0f} %); full method: "
        f"{r['executions']} executions, converged at {r['converged_at']}, returned action's value "
        f"{r['returned_value']:.3f} ± {r['returned_value_sem']:.3f}; its {r['returned_reexecutions']} noisy "
        f"re-executions fold in {100 * r['returned_fold_rate']:.0f} %, {r['seconds']['total']:.0f} s -> {args.out}"
    )
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Adds ``replay``, ``learn`` and ``results`` to the ``towel`` group ``sub``."""
    rp = sub.add_parser("replay", help="every demonstration executed directly on the robot, no learning")
    rp.add_argument("--demos", type=Path, required=True, help="directory of recorded demonstrations")
    rp.add_argument("--out", type=Path, required=True, help="directory for replay.json, replay.md, replay.png")
    rp.add_argument("--executions", type=int, default=1, help="executions of each demonstration (1)")
    rp.add_argument("--source", choices=("capture", "exact"), default="capture", help="θ from the capture or exact")
    rp.add_argument("--seed", type=int, default=0)
    _noise_args(rp)
    rp.set_defaults(func=_replay)
    ln = sub.add_parser("learn", help="learn under execution noise (every execution counted)")
    ln.add_argument("--demos", type=Path, required=True)
    ln.add_argument("--out", type=Path, required=True, help="run directory (summary.json, executions)")
    ln.add_argument("--method", choices=METHODS, default="full")
    ln.add_argument("--seed", type=int, default=0)
    ln.add_argument("--budget", type=int, default=60, help="learning executions at most (60)")
    ln.add_argument("--returned-executions", type=int, default=10, help="noisy re-executions of the result (10)")
    ln.add_argument("--max-rollouts", type=int, default=20, help="reinforcement rollouts at most, --method paper")
    _noise_args(ln)
    ln.set_defaults(func=_learn)
    rs = sub.add_parser("results", help="the results page from a sweep's runs")
    rs.add_argument("--sweep", type=Path, required=True, help="directory with METHOD/seed_SS/summary.json")
    rs.add_argument("--page", type=Path, default=Path("docs/towel_results.md"))
    rs.set_defaults(func=_results)


def add_demo(sub: argparse._SubParsersAction) -> None:
    """Adds ``demo`` (``make demo``) to the ``clothfold`` command."""
    dm = sub.add_parser("demo", help="the main job under noise: demonstrations, replay, learning, Fig. 6")
    dm.add_argument("--out", type=Path, default=Path("runs/demo"))
    dm.add_argument("--n", type=int, default=24, help="demonstrations (24)")
    dm.add_argument("--seed", type=int, default=0)
    dm.add_argument("--budget", type=int, default=40, help="learning executions at most (40)")
    dm.add_argument("--returned-executions", type=int, default=10, help="noisy re-executions of the result (10)")
    dm.add_argument("-q", "--quiet", action="store_true")
    dm.set_defaults(func=_demo)
