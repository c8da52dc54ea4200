"""Property-based bad input over the numeric API (hypothesis): arrays of any shape, dtype and
magnitude (empty, NaN, infinities, huge and tiny values, degenerate geometry), counts of any
size. Every call either returns finite numbers or raises a ``clothfold.exceptions`` error; no
other exception, no crash, no silent NaN. ``HARDENING_EXAMPLES`` sets the examples per
property (the table in docs/hardening.md comes from a run with more)."""

from __future__ import annotations

import dataclasses
import json
import os
from collections import Counter, defaultdict
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from clothfold.exceptions import ClothfoldError
from clothfold.learn.kmeans import KMeansConfig, explore
from clothfold.learn.pca import fit_pca
from clothfold.registration import icp, kabsch, min_icp_error, ring_permutations
from clothfold.trajectory import resample, resample_at, to_fixed

EXAMPLES = int(os.environ.get("HARDENING_EXAMPLES", "25"))
PROFILE = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])

FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1e-300, -1e-300, 1e300, -1e300, 1e154, 5e-324]),
    st.floats(min_value=-10, max_value=10),
)


def arrays(max_dims: int = 3) -> st.SearchStrategy[Any]:
    """Float arrays of hostile shapes and values, sometimes of another dtype."""
    shapes = hnp.array_shapes(min_dims=0, max_dims=max_dims, min_side=0, max_side=9)
    floats = hnp.arrays(np.float64, shapes, elements=FLOATS)
    others = hnp.arrays(
        st.sampled_from([np.int64, np.float32, np.complex128, np.bool_, np.uint8]), shapes, elements=None
    )
    return st.one_of(floats, floats, others)


def clouds() -> st.SearchStrategy[Any]:
    """(N, 3) clouds mostly of the right shape, with hostile values and scales."""
    good = hnp.arrays(np.float64, st.tuples(st.integers(0, 12), st.just(3)), elements=FLOATS)
    scaled = st.tuples(st.integers(3, 12), st.sampled_from([1e-150, 1e-9, 1.0, 1e9, 1e77, 1e150])).map(
        lambda a: np.random.default_rng(a[0]).normal(size=(a[0], 3)) * a[1]
    )
    flat = st.integers(3, 12).map(lambda n: np.c_[np.random.default_rng(n).normal(size=(n, 2)), np.zeros(n)])
    same = st.integers(3, 8).map(lambda n: np.ones((n, 3)))
    return st.one_of(good, scaled, flat, same, arrays())


COUNTS = st.one_of(
    st.integers(-5, 20), st.sampled_from([2**31, 2**62, 2**63 - 1, 2**64]), st.floats(-3, 30), st.just(True)
)


def _finite(value: Any) -> bool:
    if isinstance(value, tuple):
        return all(_finite(v) for v in value)
    if hasattr(value, "transform") and hasattr(value, "mean_error"):
        return _finite((value.transform, value.mean_error, value.rmse))
    if dataclasses.is_dataclass(value):
        return all(_finite(getattr(value, f.name)) for f in dataclasses.fields(value))
    a = np.asarray(value)
    return a.dtype.kind not in "fc" or bool(np.all(np.isfinite(a)))


#: Outcomes per module, written to ``$HARDENING_REPORT`` (JSON) after the module's tests.
OUTCOMES: dict[str, Counter[str]] = defaultdict(Counter)


@pytest.fixture(scope="module", autouse=True)
def _report() -> Iterator[None]:
    yield
    path = os.environ.get("HARDENING_REPORT")
    if path:
        Path(path).write_text(json.dumps({k: dict(v) for k, v in sorted(OUTCOMES.items())}, indent=1))


def check(call: Callable[[], Any], module: str) -> None:
    """Either a finite result or a ClothfoldError; anything else fails the property."""
    try:
        out = call()
    except ClothfoldError:
        OUTCOMES[module]["clear error"] += 1
        return
    except Exception:
        OUTCOMES[module]["other exception"] += 1
        raise
    if not _finite(out):
        OUTCOMES[module]["silent non-finite"] += 1
    assert _finite(out), f"non-finite result {out!r}"
    OUTCOMES[module]["finite result"] += 1


@PROFILE
@given(a=clouds(), b=clouds(), w=st.one_of(st.none(), arrays(1)))
def test_kabsch(a: Any, b: Any, w: Any) -> None:
    check(lambda: kabsch(a, b, w), "registration")


@PROFILE
@given(a=clouds(), b=clouds(), restarts=st.one_of(st.just("auto"), COUNTS), iters=COUNTS, trim=FLOATS)
def test_icp(a: Any, b: Any, restarts: Any, iters: Any, trim: float) -> None:
    check(lambda: icp(a, b, restarts=restarts, max_iterations=iters, trim=trim), "registration")


@PROFILE
@given(s=arrays(), f=clouds())
def test_min_icp_error(s: Any, f: Any) -> None:
    check(lambda: min_icp_error(s, f, method="labelled"), "registration")


@PROFILE
@given(n=COUNTS, corners=st.lists(st.integers(-3, 30), max_size=6))
def test_ring_permutations(n: Any, corners: list[int]) -> None:
    check(lambda: ring_permutations(n, corners), "registration")


@PROFILE
@given(
    t=st.one_of(arrays(1), st.integers(2, 9).map(lambda n: np.linspace(0, 1, n))),
    v=arrays(),
    rate=st.one_of(FLOATS, st.sampled_from([1e18, 1e300, -1.0, 0.0])),
    n=COUNTS,
)
def test_trajectory(t: Any, v: Any, rate: float, n: Any) -> None:
    check(lambda: resample(t, v, rate), "trajectory")
    check(lambda: to_fixed(t, v, n), "trajectory")
    check(lambda: resample_at(t, v, t), "trajectory")


@PROFILE
@given(x=arrays(2), k=COUNTS)
def test_learning(x: Any, k: Any) -> None:
    check(lambda: fit_pca(x), "learn.pca")
    check(lambda: explore(x, KMeansConfig(n_clusters=k, n_init=1), rng=np.random.default_rng(0)), "learn.kmeans")


@pytest.mark.slow
@settings(max_examples=500, deadline=None)
@given(a=clouds(), b=clouds(), w=st.one_of(st.none(), arrays(1)))
def test_kabsch_many(a: Any, b: Any, w: Any) -> None:
    check(lambda: kabsch(a, b, w), "registration")
