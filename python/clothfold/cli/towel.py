"""``clothfold demos`` and ``clothfold towel {sweep,sweep-readme,regressors}``, with ``clothfold demo``
and ``clothfold towel {replay,learn,results}`` from :mod:`clothfold.cli.towel_noise`: the towel
momentum fold's commands."""

from __future__ import annotations

import argparse
import sys

from clothfold.cli import towel_noise
from clothfold.cli._args import count, input_path, out_dir, out_file, real
from clothfold.cli.view import add_rerun_argument, record_if_asked

#: The towel learning methods (``clothfold.tasks.towel.learning.METHODS``, named here so that the
#: parser does not import the learning stack).
TOWEL_METHODS = ("full", "power_importance", "rl_random", "explore")

__all__ = ["TOWEL_METHODS", "add_parser"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Adds ``demo``, ``demos`` and ``towel`` to the ``clothfold`` command."""
    from clothfold.sweeps import add_sweep_arguments

    towel_noise.add_demo(sub)
    dm = sub.add_parser("demos", help="synthesise towel-fold demonstrations and capture them to C3D")
    dm.add_argument("--n", type=count(1), default=80, help="successful demonstrations to keep (default 80)")
    dm.add_argument("--seed", type=count(0, 2**32 - 1), default=0)
    dm.add_argument("--out", type=out_dir, required=True, help="directory for the C3D and npz files")
    dm.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    add_rerun_argument(dm)
    dm.set_defaults(func=_demos)
    towel = sub.add_parser("towel", help="the towel momentum fold").add_subparsers(dest="towel", required=True)
    towel_noise.add_parsers(towel)
    sw = towel.add_parser("sweep", help="the full method and the baselines over seeds, in parallel processes")
    sw.add_argument("--seeds", type=count(1), default=20, help="seeds 0 .. N-1 (default 20)")
    add_sweep_arguments(sw, workers=2)  # --workers --ray --ray-address --retries --resume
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


def _demos(args: argparse.Namespace) -> int:
    from clothfold.tasks.towel.dataset import record_demonstrations

    rec = record_demonstrations(args.out, args.n, seed=args.seed, progress=not args.quiet)
    print(
        f"{len(rec.names)} demonstrations ({rec.attempts} motions tried) captured with {rec.ghosts} ghosts and "
        f"{rec.missing_samples} missing samples -> {rec.directory}"
    )
    record_if_asked(args, rec.directory)
    return 0 if len(rec.names) == args.n else 1


def _towel_sweep(args: argparse.Namespace) -> int:
    from clothfold.exceptions import ClothfoldError
    from clothfold.learn import PowerConfig
    from clothfold.sweeps import backend_from_args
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
            args.out,
            args.seeds,
            demos=args.demos,
            config=config,
            progress=tick,
            backend=backend_from_args(args),
            resume=args.resume,
            bar=False if args.quiet else None,
            **kwargs,
        )
    except ClothfoldError as exc:
        print(f"clothfold towel sweep: {exc}", file=sys.stderr)
        return 1
    print(table_markdown(result["table"]), end="")
    print(f"-> {args.out}/sweep.json, {args.out}/sweep.md")
    return 1 if result["failures"] else 0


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
