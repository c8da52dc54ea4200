"""The ``clothfold`` command line.

``clothfold demo`` runs the project's main job on its embedded defaults (``make demo``);
``clothfold pilco {cartpole,pendulum}`` learns a benchmark swing-up with PILCO;
``clothfold shirt {learn,sweep}`` learns the sleeve fold on Baxter's chest.
Each capability adds its own subcommands from its module of this package; building the parser
imports none of the package's numeric stack (each command imports what it runs).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from clothfold.cli import mocap, pilco, shirt, towel

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = argparse.ArgumentParser(prog="clothfold", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    towel.add_parser(sub)
    mocap.add_parser(sub)
    pilco.add_parser(sub)
    shirt.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``clothfold`` script."""
    args = build_parser().parse_args(argv)
    return int(args.func(args))
