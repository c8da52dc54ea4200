"""The Ray backend: each run a Ray task, on a local Ray started on the spot or on a cluster.

A task asks for ``num_cpus = spec.cores``, so Ray places no more runs on a node than it has CPUs,
and runs in a worker whose environment carries the run's thread caps (``runtime_env`` env_vars:
Ray starts such workers with the variables set, before anything is imported). The driver keeps
only as many tasks in flight as the cluster has CPUs for, counted again on every completion, so
"running" on the progress bar means running and nodes that join are used. A worker or node that
dies fails its task (``retries`` times it is resubmitted first, by Ray); a task that raises is
not retried. Ray is an optional extra: ``pip install 'clothfold[cluster]'``.
"""

from __future__ import annotations

import os
import sys
import traceback
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

from clothfold.exceptions import ClothfoldError, InvalidArgumentError
from clothfold.sweeps.pool import Outcome
from clothfold.sweeps.spec import RunSpec, execute, thread_env

__all__ = ["RayBackend", "RayUnavailableError", "import_ray"]

INSTALL_HINT = "Ray is not installed: pip install 'clothfold[cluster]' (or pip install 'ray[default]')"


class RayUnavailableError(ClothfoldError):
    """``--ray`` or ``--ray-address`` was asked for and Ray cannot be imported."""


def import_ray(*, loopback: bool = False) -> Any:
    """The ``ray`` module, or :class:`RayUnavailableError` saying how to install it. With
    ``loopback``, a Ray not yet imported is set to start its local instance on 127.0.0.1 alone
    (Ray otherwise binds a local instance to the machine's network address; the switch is read
    when Ray is imported, and is the one Ray uses on machines without cluster support)."""
    if loopback and "ray" not in sys.modules:
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    try:
        import ray
    except ImportError as exc:
        raise RayUnavailableError(INSTALL_HINT) from exc
    return ray


def _run_task(spec: RunSpec) -> dict[str, Any]:
    return execute(spec)


class RayBackend:
    """Runs specs as Ray tasks. ``address`` None starts a local Ray with ``num_cpus`` CPUs (all
    of this machine's when None) and shuts it down afterwards; otherwise it connects to the
    cluster at ``address`` ("auto" for the one this machine belongs to) and leaves it running.
    A Ray already initialised in this process is used as it is."""

    name = "ray"

    def __init__(self, address: str | None = None, *, num_cpus: int | None = None, retries: int = 0) -> None:
        if num_cpus is not None and (not isinstance(num_cpus, int) or num_cpus < 1):
            raise InvalidArgumentError(f"num_cpus: must be an integer >= 1, got {num_cpus!r}", "num_cpus")
        if address is not None and num_cpus is not None:
            raise InvalidArgumentError(
                "num_cpus: a cluster at an address has its own CPUs; give one or the other", "num_cpus"
            )
        if not isinstance(retries, int) or retries < 0:
            raise InvalidArgumentError(f"retries: must be an integer >= 0, got {retries!r}", "retries")
        self.address = address
        self.num_cpus = num_cpus
        self.retries = retries
        self.ray = import_ray(loopback=address is None)

    def describe(self) -> str:
        """A short description for the progress bar."""
        if self.address is not None:
            return f"Ray at {self.address}"
        return "local Ray" + ("" if self.num_cpus is None else f", {self.num_cpus} CPUs")

    def _connect(self) -> bool:
        """Initialises Ray unless it already is; returns whether this backend started it."""
        ray = self.ray
        if ray.is_initialized():
            return False
        if self.address is None:
            ray.init(num_cpus=self.num_cpus, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=self.address, log_to_driver=False)
        return True

    def _capacity(self) -> float:
        """The cluster's CPUs now (nodes may have joined or left)."""
        return float(self.ray.cluster_resources().get("CPU", 0.0))

    def run(
        self, specs: Sequence[RunSpec], started: Callable[[RunSpec], None], finished: Callable[[Outcome], None]
    ) -> None:
        """Runs every spec; calls ``started`` as a task is submitted and ``finished`` with each
        outcome as it arrives."""
        ray = self.ray
        own = self._connect()
        remote = ray.remote(_run_task)
        pending = deque(specs)
        flight: dict[Any, RunSpec] = {}
        try:
            total = self._capacity()
            if specs and max(s.cores for s in specs) > total:
                raise InvalidArgumentError(
                    f"cores: a run declares {max(s.cores for s in specs)} cores, the Ray cluster has {total:g} CPUs",
                    "cores",
                )
            while pending or flight:
                free = self._capacity() - sum(s.cores for s in flight.values())
                while pending and (not flight or pending[0].cores <= free):
                    spec = pending.popleft()
                    ref = remote.options(
                        num_cpus=spec.cores,
                        max_retries=self.retries,
                        retry_exceptions=False,
                        runtime_env={"env_vars": thread_env(spec.cores)},
                        name=spec.label,
                    ).remote(spec)
                    flight[ref] = spec
                    free -= spec.cores
                    started(spec)
                done, _ = ray.wait(list(flight), num_returns=1)
                for ref in done:
                    spec = flight.pop(ref)
                    try:
                        finished(Outcome(spec, ray.get(ref), None))
                    except ray.exceptions.RayTaskError as exc:
                        cause = exc.cause if isinstance(exc.cause, BaseException) else exc
                        finished(Outcome(spec, None, "".join(traceback.format_exception(cause)).rstrip()))
                    except ray.exceptions.RayError as exc:
                        finished(Outcome(spec, None, f"{type(exc).__name__}: {exc}"))
        finally:
            for ref in flight:
                ray.cancel(ref, force=True)
            if own:
                ray.shutdown()
