"""JAX in double precision for the PILCO modules (moment matching needs float64).

Importing this module switches JAX to 64-bit floats for the whole process, as every PILCO
computation (GP training, moment matching, policy gradients) needs it; nothing else in clothfold
imports JAX. It also turns off XLA's multi-threaded Eigen pool on the CPU (``XLA_FLAGS``), unless
the user has set that flag, and JAX's asynchronous dispatch on the CPU, since runs were seen to
deadlock here with either on.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from functools import wraps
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

jax.config.update("jax_enable_x64", True)
# With the Eigen flag set, a cart-pole run still hung once for good: the main thread waiting in
# BlockUntilReady for a result while every XLA worker thread sat idle in the pools' WaitForWork
# (a lost hand-off between the caller and the CPU client's threads; native stacks taken with
# gdb). Without asynchronous dispatch a CPU computation runs on the calling thread. Every PILCO
# call turns its result into a NumPy value at once, so nothing overlaps that is lost.
jax.config.update("jax_cpu_enable_async_dispatch", False)

__all__ = ["batch_map", "jax", "jnp", "single_threaded_blas"]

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
