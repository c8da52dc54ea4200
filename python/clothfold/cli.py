"""The ``clothfold`` command line.

``clothfold demo`` runs the project's main job on its embedded defaults (``make demo``);
``clothfold pilco {cartpole,pendulum}`` learns a benchmark swing-up with PILCO.
Each capability adds its own subcommand here.
"""

from __future__ import annotations

import argparse
import runpy
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = ["build_parser", "main"]

_EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _demo(_: argparse.Namespace) -> int:
    script = _EXAMPLES / "registration" / "align_towel.py"
    if not script.exists():
        print(f"clothfold demo: {script} not found (run it from a source checkout)", file=sys.stderr)
        return 2
    runpy.run_path(str(script), run_name="__main__")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = argparse.ArgumentParser(prog="clothfold", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run the main job on its embedded defaults")
    demo.set_defaults(func=_demo)
    from clothfold.learn import pilco_cli

    pilco_cli.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``clothfold`` script."""
    args = build_parser().parse_args(argv)
    return int(args.func(args))
