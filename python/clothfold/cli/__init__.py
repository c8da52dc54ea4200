"""The ``clothfold`` command line.

``clothfold demo`` runs the project's main job on its embedded defaults (``make demo``);
``clothfold pilco {cartpole,pendulum}`` learns a benchmark swing-up with PILCO;
``clothfold shirt {learn,sweep}`` learns the sleeve fold on Baxter's chest;
``clothfold view`` records a run, demonstrations or a C3D file for the rerun viewer.
Each capability adds its own subcommands from its module of this package; building the parser
imports none of the package's numeric stack (each command imports what it runs).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from clothfold.cli import mocap, pilco, shirt, towel, view
from clothfold.cli._args import OneLineParser

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = OneLineParser(prog="clothfold", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    towel.add_parser(sub)
    mocap.add_parser(sub)
    pilco.add_parser(sub)
    shirt.add_parser(sub)
    view.add_view_command(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``clothfold`` script.

    Usage errors exit with code 2 and one line on stderr (from the parser, before any work);
    run-time failures (a :class:`~clothfold.exceptions.ClothfoldError`, an unreadable or
    unwritable file, malformed JSON) exit with code 1 and one line on stderr, no traceback.
    """
    from clothfold.exceptions import ClothfoldError

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ClothfoldError, OSError, json.JSONDecodeError, UnicodeDecodeError, KeyError) as exc:
        name = type(exc).__name__
        print(f"clothfold {args.command}: {name}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"clothfold {args.command}: interrupted", file=sys.stderr)
        return 130
