"""The sweep options every study's command shares: ``--workers --ray --ray-address --retries
--resume``, and the backend they choose.

A command adds them with :func:`add_sweep_arguments` and hands ``args`` to :func:`backend_from_args`;
``args.resume`` goes to the sweep. Without ``--ray`` or ``--ray-address`` runs go to a local
process pool of ``--workers`` processes; ``--ray`` starts a local Ray of ``--workers`` CPUs (all
of them when not given); ``--ray-address`` joins an existing cluster.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from clothfold.exceptions import InvalidArgumentError
from clothfold.sweeps.pool import PoolBackend
from clothfold.sweeps.runner import Backend

__all__ = ["add_sweep_arguments", "backend_from_args"]


def _at_least(minimum: int) -> Callable[[str], int]:
    """An integer option of at least ``minimum``, refused by the parser (exit 2) otherwise."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value

    parse.__name__ = "integer"
    return parse


def add_sweep_arguments(parser: argparse.ArgumentParser, *, workers: int | None = 2) -> None:
    """Adds the sweep options to ``parser``; ``workers`` is ``--workers``'s default."""
    g = parser.add_argument_group("sweep execution")
    g.add_argument(
        "--workers",
        type=_at_least(1),
        default=None,
        help=f"runs at a time: local processes, or the CPUs of a local Ray (default {workers} processes; "
        "with --ray, every CPU)",
    )
    g.add_argument(
        "--ray",
        action="store_true",
        help="run on a local Ray started for this sweep (pip install 'clothfold[cluster]')",
    )
    g.add_argument(
        "--ray-address", metavar="ADDRESS", help="run on the Ray cluster at ADDRESS (e.g. auto, or HOST:6379)"
    )
    g.add_argument(
        "--retries", type=_at_least(0), default=0, help="restarts of a run whose worker or node died (default 0)"
    )
    g.add_argument(
        "--resume", action="store_true", help="continue the sweep in --out: keep its complete runs, redo the rest"
    )
    parser.set_defaults(_sweep_default_workers=workers)


def backend_from_args(args: argparse.Namespace) -> Backend:
    """The backend the parsed options ask for (a :class:`RayUnavailableError` naming the install
    when Ray is asked for and missing)."""
    workers = args.workers
    if args.ray and args.ray_address:
        raise InvalidArgumentError("ray_address: give --ray (a local Ray) or --ray-address, not both", "ray_address")
    if args.ray_address:
        if workers is not None:
            raise InvalidArgumentError(
                "workers: a Ray cluster runs as many runs as it has CPUs; drop --workers", "workers"
            )
        from clothfold.sweeps.ray_backend import RayBackend

        return RayBackend(args.ray_address, retries=args.retries)
    if args.ray:
        from clothfold.sweeps.ray_backend import RayBackend

        return RayBackend(num_cpus=workers, retries=args.retries)
    default = getattr(args, "_sweep_default_workers", 2)
    return PoolBackend(default if workers is None else workers, retries=args.retries)
