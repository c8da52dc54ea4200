"""JAX set-up for the PILCO modules: double precision, the persistent compilation cache, and two
workarounds for XLA CPU deadlocks.

Every PILCO computation (GP training, moment matching, policy gradients) needs 64-bit floats.
Importing a clothfold module leaves JAX's precision alone: :func:`use_double_precision` switches
it on, and the PILCO entry points (:func:`clothfold.learn.pilco.run_pilco`,
:func:`clothfold.learn.gp.fit_gp`, :func:`clothfold.tasks.shirt.pilco.run_shirt_pilco`) call it;
call it yourself before using the lower-level functions (moments, propagation, policies) directly.

JAX compiles PILCO's long-term cost and the GP fits anew in every process (over a minute of a
shirt run). :func:`enable_compilation_cache` keeps the compiled programs in a folder, so a second
run of the same configuration compiles nothing; the ``clothfold`` command turns it on, in
``$CLOTHFOLD_JAX_CACHE`` or by default ``~/.cache/clothfold/jax`` (``$XDG_CACHE_HOME`` honoured),
and off when that variable is ``off``. :func:`clear_compilation_cache` empties the folder.

Importing this module also turns off XLA's multi-threaded Eigen pool on the CPU (``XLA_FLAGS``),
unless the user has set that flag, and JAX's asynchronous dispatch on the CPU, since runs were
seen to deadlock here with either on; neither changes a number.
"""

from __future__ import annotations

import argparse
import os
import shutil
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Any, TypeVar

# XLA's multi-threaded Eigen pool on the CPU can wedge: a cart-pole run here hung for good inside
# one GP evaluation, every thread parked on a futex (a known XLA CPU fault; the documented
# workaround is this flag). PILCO's matrices are small, so one thread loses little. The flag is
# read when JAX creates its CPU client, i.e. at the first computation; a user's own setting of
# it is kept.
_EIGEN_FLAG = "--xla_cpu_multi_thread_eigen=false"
if "xla_cpu_multi_thread_eigen" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} {_EIGEN_FLAG}".strip()

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

# With the Eigen flag set, a cart-pole run still hung once for good: the main thread waiting in
# BlockUntilReady for a result while every XLA worker thread sat idle in the pools' WaitForWork
# (a lost hand-off between the caller and the CPU client's threads; native stacks taken with
# gdb). Without asynchronous dispatch a CPU computation runs on the calling thread. Every PILCO
# call turns its result into a NumPy value at once, so nothing overlaps that is lost.
jax.config.update("jax_cpu_enable_async_dispatch", False)

__all__ = [
    "CACHE_ENV",
    "add_cache_arguments",
    "batch_map",
    "clear_compilation_cache",
    "compilation_cache_dir",
    "enable_compilation_cache",
    "enable_compilation_cache_from_arguments",
    "jax",
    "jnp",
    "single_threaded_blas",
    "use_double_precision",
]

#: The environment variable naming the compilation cache folder (``off`` turns the cache off).
CACHE_ENV = "CLOTHFOLD_JAX_CACHE"
_OFF = ("off", "0", "false", "no", "none")


def use_double_precision() -> None:
    """Switches JAX to 64-bit floats for the process (``jax_enable_x64``), as PILCO needs.

    Called by the PILCO entry points; importing clothfold never does it. Idempotent.
    """
    if not jax.config.jax_enable_x64:
        jax.config.update("jax_enable_x64", True)


def _default_cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "clothfold" / "jax"


def compilation_cache_dir(path: str | os.PathLike[str] | None = None) -> Path | None:
    """The cache folder :func:`enable_compilation_cache` would use for ``path``: ``path`` itself,
    else ``$CLOTHFOLD_JAX_CACHE``, else ``~/.cache/clothfold/jax``; ``None`` when the variable
    says ``off``."""
    if path is not None:
        return Path(path).expanduser()
    env = os.environ.get(CACHE_ENV)
    if env is not None and env.strip().lower() in _OFF:
        return None
    if env:
        return Path(env).expanduser()
    return _default_cache_dir()


def enable_compilation_cache(path: str | os.PathLike[str] | None = None) -> Path | None:
    """Turns on JAX's persistent compilation cache in ``path`` (see :func:`compilation_cache_dir`
    for the default and for ``off``), caching every compiled program however quick its
    compilation. Returns the folder, or ``None`` when the cache stays off.

    The cache key covers the program, its shapes and dtypes, the JAX and XLA versions and the
    flags, so a stale entry is never used; clearing the folder only frees disk space.
    """
    folder = compilation_cache_dir(path)
    if folder is None:
        return None
    folder.mkdir(parents=True, exist_ok=True)
    from jax.experimental.compilation_cache import compilation_cache

    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    # The cache is set up at the first compilation; start it afresh so a new folder is used.
    compilation_cache.reset_cache()
    return folder


def clear_compilation_cache(path: str | os.PathLike[str] | None = None) -> Path | None:
    """Deletes the cache folder that :func:`enable_compilation_cache` would use for ``path``
    (nothing when the cache is ``off``); returns it."""
    folder = compilation_cache_dir(path)
    if folder is not None and folder.exists():
        shutil.rmtree(folder)
    return folder


def add_cache_arguments(parser: argparse.ArgumentParser) -> None:
    """Adds ``--jax-cache DIR`` and ``--no-jax-cache`` to a command's parser; read them back
    with :func:`enable_compilation_cache_from_arguments`."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--jax-cache",
        type=Path,
        default=None,
        metavar="DIR",
        help=f"JAX compilation cache folder (default: ${CACHE_ENV} or ~/.cache/clothfold/jax)",
    )
    group.add_argument("--no-jax-cache", action="store_true", help="compile afresh, cache nothing")


def enable_compilation_cache_from_arguments(args: argparse.Namespace) -> Path | None:
    """:func:`enable_compilation_cache` as the options of :func:`add_cache_arguments` ask
    (absent options: the default)."""
    if getattr(args, "no_jax_cache", False):
        return None
    return enable_compilation_cache(getattr(args, "jax_cache", None))


F = TypeVar("F", bound=Callable[..., Any])


def batch_map(func: Callable[..., Any], *xs: Any) -> Any:
    """``func`` applied to the leading-axis slices of ``xs``, one slice after another
    (``jax.lax.map``), where ``jax.vmap`` would batch it.

    For functions that factorise or solve (Cholesky, triangular solves): a batched LAPACK call on
    the CPU splits its batch over XLA's intra-op thread pool and waits for the pieces on a pool
    thread; two such calls running at once on a two-thread pool then wait for each other for
    good (seen here: a GP fit hung with both pool threads blocked in ``lapack_dtrsm_ffi``'s
    ``ParallelBatchMap``; a script with three independent batched triangular solves hung within
    100 calls every time, the same with ``lax.map`` ran 1500 calls). One matrix at a time never
    waits on the pool.
    """
    return jax.lax.map(lambda args: func(*args), xs)


def single_threaded_blas(func: F) -> F:
    """Runs ``func`` with BLAS/LAPACK limited to one thread.

    PILCO's matrices are small (a few hundred rows): OpenBLAS's threads only add
    synchronisation, and on a loaded machine a multi-threaded 160 x 160 Cholesky factorisation
    was measured 30-1000 times slower than a single-threaded one (JAX's CPU linear algebra
    calls the same OpenBLAS).
    """

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with threadpool_limits(limits=1, user_api="blas"):
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
