"""``clothfold demo``, ``clothfold demos`` and ``clothfold towel {learn,sweep,sweep-readme,regressors}``:
the towel momentum fold's commands."""

from __future__ import annotations

import argparse
import sys

from clothfold.cli._args import count, input_path, out_dir, out_file, real

#: The towel learning methods (``clothfold.tasks.towel.learning.METHODS``, named here so that the
#: parser does not import the learning stack).
TOWEL_METHODS = ("full", "power_importance", "rl_random", "explore")

__all__ = ["TOWEL_METHODS", "add_parser"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Adds ``demo``, ``demos`` and ``towel`` to the ``clothfold`` command."""
    demo = sub.add_parser("demo", help="run the main job on its embedded defaults")
    demo.add_argument("--out", type=out_dir, default="runs/demo")
    demo.add_argument("--n", type=count(1), default=80, help="demonstrations (default 80)")
    demo.add_argument("--seed", type=count(0, 2**32 - 1), default=0)
    demo.add_argument("--max-rollouts", type=count(1), default=20, help="reinforcement rollouts at most (default 20)")
    demo.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    demo.set_defaults(func=_demo)
    dm = sub.add_parser("demos", help="synthesise towel-fold demonstrations and capture them to C3D")
    dm.add_argument("--n", type=count(1), default=80, help="successful demonstrations to keep (default 80)")
    dm.add_argument("--seed", type=count(0, 2**32 - 1), default=0)
    dm.add_argument("--out", type=out_dir, required=True, help="directory for the C3D and npz files")
    dm.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    dm.set_defaults(func=_demos)
    towel = sub.add_parser("towel", help="the towel momentum fold").add_subparsers(dest="towel", required=True)
    tl = towel.add_parser("learn", help="explore, expand and reinforce from recorded demonstrations")
    tl.add_argument("--demos", type=input_path, required=True, help="directory written by 'clothfold demos'")
    tl.add_argument("--seed", type=count(0, 2**32 - 1), default=0)
    tl.add_argument("--out", type=out_dir, required=True, help="run directory (summary.json, rollouts)")
    tl.add_argument("--max-rollouts", type=count(1), default=20, help="reinforcement rollouts at most (default 20)")
    tl.add_argument("--method", choices=TOWEL_METHODS, default="full", help="the paper's method or a baseline")
    tl.add_argument("--observe", choices=("capture", "exact"), default="capture", help="how rollouts are observed")
    tl.add_argument(
        "--evaluations", type=count(0), default=0, help="re-executions of the returned action with jitter (default 0)"
    )
    tl.add_argument("--jitter", type=real(0.0), default=0.001, help="their execution jitter, m (default 0.001)")
    tl.set_defaults(func=_towel_learn)
    sw = towel.add_parser("sweep", help="the full method and the baselines over seeds, in parallel processes")
    sw.add_argument("--seeds", type=count(1), default=20, help="seeds 0 .. N-1 (default 20)")
    sw.add_argument("--workers", type=count(1, 256), default=2, help="runs at a time (default 2)")
    sw.add_argument("--out", type=out_dir, required=True, help="sweep directory (sweep.json, sweep.md, runs)")
    sw.add_argument(
        "--demos", type=input_path, help="recorded demonstrations (default: 80 recorded with seed 0 in OUT/demos)"
    )
    sw.add_argument("--methods", help=f"comma-separated subset of {','.join(TOWEL_METHODS)} (default all)")
    sw.add_argument("--max-rollouts", type=count(1), default=20, help="reinforcement rollouts at most (default 20)")
    sw.add_argument("--observe", choices=("capture", "exact"), default="capture", help="how rollouts are observed")
    sw.add_argument(
        "--evaluations", type=count(0), default=3, help="re-executions of the returned action with jitter (default 3)"
    )
    sw.add_argument("--jitter", type=real(0.0), default=0.001, help="their execution jitter, m (default 0.001)")
    sw.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    sw.set_defaults(func=_towel_sweep)
    sr = towel.add_parser("sweep-readme", help="put a sweep's table into the README between its markers")
    sr.add_argument("--sweep", type=input_path, required=True, help="sweep.json written by 'clothfold towel sweep'")
    sr.add_argument("--readme", type=out_file, default="README.md")
    sr.set_defaults(func=_towel_sweep_readme)
    tr = towel.add_parser("regressors", help="Fig. 5: NN, RBF, nu-SVR, eps-SVR for O -> theta")
    tr.add_argument("--demos", type=input_path, required=True)
    tr.add_argument("--out", type=out_file, required=True, help="PNG (a .json beside it)")
    tr.add_argument("--seed", type=count(0, 2**32 - 1), default=0)
    tr.set_defaults(func=_towel_regressors)


def _demo(args: argparse.Namespace) -> int:
    from clothfold.tasks.towel.pipeline import run_main_job

    r = run_main_job(args.out, n_demos=args.n, seed=args.seed, progress=not args.quiet, max_rollouts=args.max_rollouts)
    print(
        f"main job: {r['demonstrations']} demonstrations ({r['usable_after_cleaning']} usable after cleaning), "
        f"{r['capture']['rollouts']} rollouts, best reward {r['capture']['best_reward']:.4f}, converged at "
        f"{r['capture']['converged_at']}, final fold quality {r['capture']['final_fold_quality']:.3f} "
        f"(exact markers: converged at {r['exact']['converged_at']}, final fold quality "
        f"{r['exact']['final_fold_quality']:.3f}), fold error after finishing "
        f"{100 * r['fold_error_after_finishing_m']:.1f} cm, {r['seconds']['total']:.0f} s -> {args.out}"
    )
    return 0


def _demos(args: argparse.Namespace) -> int:
    from clothfold.tasks.towel.record import record_demonstrations

    rec = record_demonstrations(args.out, args.n, seed=args.seed, progress=not args.quiet)
    print(
        f"{len(rec.names)} demonstrations ({rec.attempts} motions tried) captured with {rec.ghosts} ghosts and "
        f"{rec.missing_samples} missing samples -> {rec.directory}"
    )
    return 0 if len(rec.names) == args.n else 1


def _towel_learn(args: argparse.Namespace) -> int:
    from clothfold.exceptions import ClothfoldError
    from clothfold.learn import PowerConfig
    from clothfold.tasks.towel.learning import LearnConfig, learn, load_training_set
    from clothfold.tasks.towel.rollout import RolloutConfig

    try:
        training = load_training_set(args.demos)
        config = LearnConfig(
            method=args.method,
            power=PowerConfig(max_rollouts=args.max_rollouts),
            rollout=RolloutConfig(observe=args.observe),
            evaluations=args.evaluations,
            evaluation_jitter=args.jitter,
        )
        summary = learn(training, seed=args.seed, out=args.out, config=config)
    except ClothfoldError as exc:
        print(f"clothfold towel learn: {exc}", file=sys.stderr)
        return 1
    evaluated = summary["evaluation"]
    print(
        f"{len(summary['rollouts'])} rollouts, best reward {summary['best_reward']:.4f}, "
        f"converged at {summary['converged_at']}, final fold quality {summary['final_fold_quality']:.3f}, "
        f"returned action's {summary['result_fold_quality']:.3f}"
        + ("" if evaluated is None else f" ({100 * evaluated['success_rate']:.0f} % of jittered re-executions fold)")
        + f" -> {args.out}"
    )
    return 0


def _towel_sweep(args: argparse.Namespace) -> int:
    from clothfold.exceptions import ClothfoldError
    from clothfold.learn import PowerConfig
    from clothfold.tasks.towel.learning import LearnConfig
    from clothfold.tasks.towel.rollout import RolloutConfig
    from clothfold.tasks.towel.sweep import run_sweep, table_markdown

    methods = args.methods.split(",") if args.methods else None
    done = [0]

    def tick(r: dict) -> None:
        done[0] += 1
        if not args.quiet:
            print(
                f"[{done[0]}] {r['method']} seed {r['seed']}: {r['rollouts']} rollouts, converged at "
                f"{r['converged_at']}, final fold quality {r['final_fold_quality']:.3f}",
                flush=True,
            )

    try:
        config = LearnConfig(
            power=PowerConfig(max_rollouts=args.max_rollouts),
            rollout=RolloutConfig(observe=args.observe),
            evaluations=args.evaluations,
            evaluation_jitter=args.jitter,
        )
        kwargs = {} if methods is None else {"methods": methods}
        result = run_sweep(
            args.out, args.seeds, workers=args.workers, demos=args.demos, config=config, progress=tick, **kwargs
        )
    except ClothfoldError as exc:
        print(f"clothfold towel sweep: {exc}", file=sys.stderr)
        return 1
    print(table_markdown(result["table"]), end="")
    print(f"-> {args.out}/sweep.json, {args.out}/sweep.md")
    return 0


def _towel_sweep_readme(args: argparse.Namespace) -> int:
    from clothfold.exceptions import ClothfoldError
    from clothfold.tasks.towel.sweep import readme_table

    try:
        print(readme_table(args.sweep, args.readme), end="")
    except ClothfoldError as exc:
        print(f"clothfold towel sweep-readme: {exc}", file=sys.stderr)
        return 1
    return 0


def _towel_regressors(args: argparse.Namespace) -> int:
    from clothfold.tasks.towel.pipeline import regressor_figure_job

    for row in regressor_figure_job(args.demos, args.out, seed=args.seed):
        print(f"{row['name']:8} {row['inputs']:8} {row['mean_error_cm']:8.3f} cm {row['train_ms']:10.1f} ms")
    return 0
