"""The PILCO modules' JAX set-up: double precision, the single-threaded Eigen pool, synchronous dispatch."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

PROBE = (
    "import os, clothfold.learn.gp, jax, jax.numpy as jnp;print(os.environ.get('XLA_FLAGS'));print(jnp.ones(2).dtype)"
)


@pytest.mark.parametrize(
    ("given", "expected"),
    [
        (None, "--xla_cpu_multi_thread_eigen=false"),
        ("--xla_dump_to=/tmp/x", "--xla_dump_to=/tmp/x --xla_cpu_multi_thread_eigen=false"),
        ("--xla_cpu_multi_thread_eigen=true", "--xla_cpu_multi_thread_eigen=true"),  # the user's choice is kept
    ],
)
def test_importing_pilco_sets_the_eigen_flag_once(given: str | None, expected: str) -> None:
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    if given is not None:
        env["XLA_FLAGS"] = given
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True)
    lines = out.stdout.strip().splitlines()
    assert lines[-2] == expected
    assert lines[-1] == "float64"


def test_importing_pilco_runs_cpu_computations_synchronously() -> None:
    probe = (
        "import clothfold.learn.gp, jax, jax.numpy as jnp;"
        "print(jax.config.read('jax_cpu_enable_async_dispatch'));"
        "print(float(jnp.linalg.cholesky(jnp.eye(3) * 4.0)[0, 0]))"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-2:] == ["False", "2.0"]
