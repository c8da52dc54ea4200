"""The PILCO modules' JAX set-up: double precision on request only, the persistent compilation
cache, the single-threaded Eigen pool, synchronous dispatch."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest

from clothfold.learn._jax import (
    CACHE_ENV,
    add_cache_arguments,
    clear_compilation_cache,
    compilation_cache_dir,
    enable_compilation_cache_from_arguments,
)

PROBE = (
    "import os, clothfold.learn.gp, jax, jax.numpy as jnp;"
    "clothfold.learn.gp.use_double_precision();"
    "print(os.environ.get('XLA_FLAGS'));print(jnp.ones(2).dtype)"
)

JAX_MODULES = (
    "clothfold",
    "clothfold.learn",
    "clothfold.learn.gp",
    "clothfold.learn.moments",
    "clothfold.learn.policies",
    "clothfold.learn.pilco",
    "clothfold.tasks.shirt.pilco",
)


def _run(code: str, env: dict[str, str] | None = None) -> list[str]:
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return out.stdout.strip().splitlines()


def _clean_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("JAX_ENABLE_X64", CACHE_ENV)}
    env.update(extra)
    return env


def test_importing_leaves_jax_in_single_precision() -> None:
    code = ";".join(
        ["import jax, jax.numpy as jnp"]
        + [f"import {m};print({m!r}, jax.config.jax_enable_x64, jnp.ones(2).dtype)" for m in JAX_MODULES]
    )
    lines = [line for line in _run(code, _clean_env()) if line.split(" ")[0] in JAX_MODULES]
    assert lines == [f"{m} False float32" for m in JAX_MODULES]


def test_the_pilco_entry_points_ask_for_double_precision() -> None:
    code = (
        "import numpy as np, jax, jax.numpy as jnp;from clothfold.learn.gp import GPConfig, fit_gp;"
        "print(jax.config.jax_enable_x64);"
        "x = np.linspace(0, 1, 12)[:, None];"
        "fit_gp(x, np.sin(3 * x), GPConfig(max_iterations=3), rng=np.random.default_rng(0));"
        "print(jax.config.jax_enable_x64);print(jnp.ones(2).dtype)"
    )
    assert _run(code, _clean_env())[-3:] == ["False", "True", "float64"]


CACHE_PROBE = (
    "import sys, jax;from clothfold.learn._jax import enable_compilation_cache, jnp;"
    "events = [];jax.monitoring.register_event_listener(lambda name, **kw: events.append(name));"
    "print(enable_compilation_cache());"
    "print(float(jax.jit(lambda x: jnp.sin(x) * 2.0 + x)(jnp.ones(3))[0]));"
    "print(sum(e.endswith('/cache_hits') for e in events), sum(e.endswith('/cache_misses') for e in events))"
)


def test_a_second_process_compiles_nothing(tmp_path: Path) -> None:
    folder = tmp_path / "jax-cache"
    env = _clean_env(**{CACHE_ENV: str(folder)})
    first = _run(CACHE_PROBE, env)
    second = _run(CACHE_PROBE, env)
    assert first[-3] == second[-3] == str(folder)
    assert first[-2] == second[-2]
    hits, misses = (int(v) for v in first[-1].split())
    assert hits == 0 and misses >= 1
    hits, misses = (int(v) for v in second[-1].split())
    assert hits >= 1 and misses == 0
    assert any(folder.iterdir())


def test_the_cache_can_be_turned_off(monkeypatch: pytest.MonkeyPatch) -> None:
    out = _run(CACHE_PROBE, _clean_env(**{CACHE_ENV: "off"}))
    assert out[-3] == "None"
    assert out[-1].split()[0] == "0"
    for value in ("0", "OFF", " no "):
        monkeypatch.setenv(CACHE_ENV, value)
        assert compilation_cache_dir() is None


def test_cache_folder_defaults_and_clearing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(CACHE_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert compilation_cache_dir() == tmp_path / "xdg" / "clothfold" / "jax"
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "env"))
    assert compilation_cache_dir() == tmp_path / "env"
    assert compilation_cache_dir(tmp_path / "given") == tmp_path / "given"
    folder = tmp_path / "env"
    (folder / "sub").mkdir(parents=True)
    (folder / "sub" / "entry").write_text("x")
    assert clear_compilation_cache() == folder
    assert not folder.exists()
    assert clear_compilation_cache() == folder  # clearing an absent cache is fine
    monkeypatch.setenv(CACHE_ENV, "off")
    assert clear_compilation_cache() is None


def test_cache_arguments(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "env"))
    parser = argparse.ArgumentParser()
    add_cache_arguments(parser)
    assert enable_compilation_cache_from_arguments(parser.parse_args(["--no-jax-cache"])) is None
    args = parser.parse_args(["--jax-cache", str(tmp_path / "given")])
    assert args.jax_cache == tmp_path / "given"
    assert not args.no_jax_cache
    with pytest.raises(SystemExit):
        parser.parse_args(["--jax-cache", "x", "--no-jax-cache"])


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
