"""JAX in double precision for the PILCO modules (moment matching needs float64).

Importing this module switches JAX to 64-bit floats for the whole process, as every PILCO
computation (GP training, moment matching, policy gradients) needs it; nothing else in clothfold
imports JAX.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import wraps
from typing import Any, TypeVar

import jax
import jax.numpy as jnp
from threadpoolctl import threadpool_limits

jax.config.update("jax_enable_x64", True)

__all__ = ["jax", "jnp", "single_threaded_blas"]

F = TypeVar("F", bound=Callable[..., Any])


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
