"""Hostile input to the native bindings and the numeric API: every size checked before
allocation, no Rust panic across the boundary, complex input refused, finite results or a
clear ``clothfold.exceptions`` error naming the argument."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from clothfold import _core
from clothfold.exceptions import ClothfoldError, InternalError, InvalidArgumentError, SimulationError
from clothfold.learn.pilco import PilcoConfig
from clothfold.registration import icp, kabsch, ring_permutations
from clothfold.trajectory import resample, to_fixed

BINDINGS = Path(__file__).resolve().parents[1] / "rust" / "clothfold-py" / "src"
GUARDED = ["registration.rs", "mocap.rs", "trajectory.rs", "sim.rs"]


def test_a_core_panic_arrives_as_internal_error() -> None:
    with pytest.raises(InternalError, match="boom"):
        _core._panic_probe("boom")
    assert issubclass(InternalError, ClothfoldError)


@pytest.mark.parametrize("name", GUARDED)
def test_every_binding_calls_the_core_through_the_panic_guard(name: str) -> None:
    """Each binding's core call goes through ``errors::run`` (catch_unwind + GIL release): no
    bare ``detach`` is left, and every function with a core call has a ``run(``."""
    text = (BINDINGS / name).read_text()
    assert ".detach(" not in text
    for body in re.split(r"#\[pyfunction\]", text)[1:]:
        body = body.split("\n}\n", 1)[0]
        if re.search(r"\bcore_\w+\(|\bmin_error\(", body):
            assert "run(" in body, body.splitlines()[1]


SIZE_CASES = """
import numpy as np
from clothfold.exceptions import InvalidArgumentError
from clothfold.registration import icp, ring_permutations
from clothfold.trajectory import resample, to_fixed
from clothfold.sim import Cloth
pts = np.random.default_rng(0).normal(size=(10, 3))
t = np.linspace(0, 1, 5)
cases = [
    ("restarts", lambda: icp(pts, pts, restarts=2**62)),
    ("max_iterations", lambda: icp(pts, pts, max_iterations=2**62)),
    ("n", lambda: ring_permutations(2**62, [0, 1, 2, 3])),
    ("n", lambda: ring_permutations(200_000, [0, 1, 2, 3])),
    ("n", lambda: to_fixed(t, np.zeros((5, 2)), n=2**62)),
    ("rate", lambda: resample(t, np.zeros((5, 2)), rate=1e18)),
    ("nx", lambda: Cloth.grid(0.2, 0.2, 2**63 - 1, 2)),
    ("nx", lambda: Cloth.grid(0.2, 0.2, 100000, 100000)),
]
for want, call in cases:
    try:
        call()
    except InvalidArgumentError as e:
        assert e.argument == want, (want, e.argument, str(e))
        print("ok", want)
    else:
        raise AssertionError(want)
"""


def test_huge_sizes_are_refused_before_allocation() -> None:
    """In a subprocess: without the checks these abort the interpreter on allocation."""
    out = subprocess.run([sys.executable, "-c", SIZE_CASES], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("ok") == 8


@pytest.mark.parametrize(
    "call",
    [
        lambda z: kabsch(z, z),
        lambda z: icp(z, z),
        lambda z: resample(np.linspace(0, 1, 6), z, rate=10.0),
        lambda z: to_fixed(np.linspace(0, 1, 6), z),
    ],
)
def test_complex_input_is_refused(call) -> None:
    z = np.random.default_rng(1).normal(size=(6, 3)) + 1j
    with pytest.raises(InvalidArgumentError, match="complex"):
        call(z)


def test_kabsch_of_huge_identical_clouds_is_the_identity() -> None:
    pts = np.random.default_rng(2).normal(size=(8, 3)) * 1e77
    fit = kabsch(pts, pts)
    assert np.all(np.isfinite(fit))
    np.testing.assert_allclose(fit[:3, :3], np.eye(3), atol=1e-9)
    np.testing.assert_allclose(fit[:3, 3], 0.0, atol=1e77 * 1e-9)


def test_kabsch_keeps_ordinary_results_bit_for_bit() -> None:
    """The scaled path is a fallback only: ordinary input goes straight to the core."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(12, 3))
    b = a @ np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]]).T + 0.5
    assert np.array_equal(kabsch(a, b), _core.kabsch(a, b, None))


def test_ring_permutations_still_lists_a_rectangle() -> None:
    assert ring_permutations(28, [0, 9, 14, 23]).shape == (4, 28)


@pytest.mark.parametrize(
    ("field", "value"), [("horizon", 1e300), ("n_basis", 2.5), ("max_episodes", -1), ("policy_iterations", True)]
)
def test_pilco_config_refuses_huge_horizons_and_non_integer_counts(field: str, value: object) -> None:
    from clothfold.envs.pendulum import pendulum
    from clothfold.learn.pilco import run_pilco

    with pytest.raises(InvalidArgumentError) as err:
        run_pilco(pendulum(), PilcoConfig(**{field: value}))  # type: ignore[arg-type]
    assert err.value.argument == field


@pytest.mark.parametrize("gravity", [(0.0, 0.0, -1e200), (0.0, 0.0, -1e308)])
def test_implicit_integrator_raises_on_overflow_like_the_others(gravity) -> None:
    from clothfold.sim import Cloth, Scene, simulate

    cloth = Cloth.grid(0.2, 0.2, 3, 3, mass=0.05, markers=None)
    for integrator in ("implicit", "xpbd"):
        with pytest.raises(SimulationError):
            simulate(cloth, Scene(gravity=gravity), duration=0.05, integrator=integrator)  # type: ignore[arg-type]
