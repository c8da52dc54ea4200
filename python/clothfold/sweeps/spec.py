"""One run of a sweep: what to call, with what, where, on how many cores; and how a worker runs it.

A :class:`RunSpec` is picklable (a function named ``"package.module:name"`` or a module-level
callable, JSON-able keyword arguments, a run directory, the cores the run uses), so the same spec
runs in a local process or on a Ray worker of another machine. The function is called as
``function(out=run_dir, **kwargs)`` and returns its summary (a dict); :func:`execute` then writes
``run_dir/summary.json`` atomically with ``"complete": true`` and the spec's identity, which a
resumed sweep compares before it skips the run.

Threads: a run declares ``cores``, and every thread pool in the worker is capped to it before the
study imports anything heavy: rayon (``RAYON_NUM_THREADS``, read when the Rust core first builds
its pool), OpenMP, OpenBLAS, MKL and Accelerate (their ``*_NUM_THREADS``, read when the library
loads), and XLA's CPU client (``XLA_FLAGS``: ``--xla_cpu_multi_thread_eigen=false
intra_op_parallelism_threads=N``, read at JAX's first computation). The backends put these
variables into the worker's environment before it starts (:func:`thread_env`), and
:func:`execute` also applies ``threadpoolctl`` limits for a BLAS already loaded.
"""

from __future__ import annotations

import importlib
import json
import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from clothfold.exceptions import ClothfoldError, InvalidArgumentError
from clothfold.sweeps.summary import SUMMARY, jsonable, write_json

__all__ = ["THREAD_VARIABLES", "RunSpec", "SweepRunError", "execute", "resolve", "thread_env"]

#: The environment variables that size a worker's native thread pools.
THREAD_VARIABLES = (
    "RAYON_NUM_THREADS",
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)

_XLA_THREAD_FLAGS = re.compile(r"\s*(--)?(xla_cpu_multi_thread_eigen|intra_op_parallelism_threads)=\S*")


class SweepRunError(ClothfoldError):
    """A run function broke the run contract (for example returned no dict)."""


def thread_env(cores: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment variables that cap a run's thread pools at ``cores`` threads; ``base``
    (default ``os.environ``) supplies the ``XLA_FLAGS`` that are kept."""
    if not isinstance(cores, int) or isinstance(cores, bool) or cores < 1:
        raise InvalidArgumentError(f"cores: must be an integer >= 1, got {cores!r}", "cores")
    env = {name: str(cores) for name in THREAD_VARIABLES}
    kept = _XLA_THREAD_FLAGS.sub("", (os.environ if base is None else base).get("XLA_FLAGS", "")).strip()
    xla = f"--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads={cores}"
    env["XLA_FLAGS"] = f"{kept} {xla}".strip()
    return env


def resolve(function: str | Callable[..., Any]) -> Callable[..., Any]:
    """The callable ``function`` names (``"package.module:name"``), or ``function`` itself."""
    if callable(function):
        return function
    module, sep, name = str(function).partition(":")
    if not sep or not module or not name:
        raise InvalidArgumentError(f"function: expected 'package.module:name', got {function!r}", "function")
    try:
        target: Any = importlib.import_module(module)
        for part in name.split("."):
            target = getattr(target, part)
    except (ImportError, AttributeError) as exc:
        raise InvalidArgumentError(f"function: cannot import {function!r}: {exc}", "function") from exc
    if not callable(target):
        raise InvalidArgumentError(f"function: {function!r} is not callable", "function")
    return target


def _target(function: str | Callable[..., Any]) -> str:
    if isinstance(function, str):
        return function
    module, name = getattr(function, "__module__", None), getattr(function, "__qualname__", None)
    if not module or not name or "<" in name:
        raise InvalidArgumentError(
            f"function: {function!r} is not a module-level function (a worker could not import it)", "function"
        )
    return f"{module}:{name}"


@dataclass(frozen=True)
class RunSpec:
    """One run: ``function(out=run_dir, **kwargs)`` on ``cores`` cores; ``label`` names it in the
    progress and the failure list (default: the run directory)."""

    function: str | Callable[..., Any]
    kwargs: Mapping[str, Any]
    run_dir: Path
    cores: int = 1
    label: str = field(default="")

    def __post_init__(self) -> None:
        object.__setattr__(self, "run_dir", Path(self.run_dir))
        object.__setattr__(self, "kwargs", dict(self.kwargs))
        if "out" in self.kwargs:
            raise InvalidArgumentError("kwargs: 'out' is the run directory, given as run_dir", "kwargs")
        thread_env(self.cores, {})  # validates cores
        _target(self.function)
        if not self.label:
            object.__setattr__(self, "label", str(self.run_dir))

    @property
    def target(self) -> str:
        """The function as ``"package.module:name"``."""
        return _target(self.function)

    def identity(self) -> dict[str, Any]:
        """What makes two runs the same run: the function and its arguments, as JSON reads them
        back (a summary records it; a resumed sweep compares it)."""
        return json.loads(json.dumps({"function": self.target, "kwargs": jsonable(self.kwargs)}))


def execute(spec: RunSpec) -> dict[str, Any]:
    """Runs ``spec`` in this process and writes its complete summary atomically; returns it."""
    from threadpoolctl import threadpool_limits

    for name, value in thread_env(spec.cores).items():
        os.environ[name] = value
    function = resolve(spec.function)
    spec.run_dir.mkdir(parents=True, exist_ok=True)
    with threadpool_limits(limits=spec.cores):
        result = function(out=spec.run_dir, **spec.kwargs)
    if not isinstance(result, dict):
        raise SweepRunError(f"{spec.target} returned {type(result).__name__}, not its summary (a dict)")
    summary = {**result, "complete": True, "run_spec": spec.identity()}
    write_json(spec.run_dir / SUMMARY, summary)
    return summary
