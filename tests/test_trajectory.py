"""Resampling against scipy and the paper's fixed-length layout."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.trajectory import Dataset, resample, resample_at, to_fixed


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 60), st.integers(1, 5), st.integers(0, 2**31))
def test_matches_scipy_natural_spline_and_numpy_interp(t: int, d: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.001, 0.02, t))
    values = rng.normal(size=(t, d))
    new = np.sort(rng.uniform(times[0], times[-1], 17))
    lin = resample_at(times, values, new, "linear")
    np.testing.assert_allclose(lin, np.stack([np.interp(new, times, values[:, i]) for i in range(d)], 1), atol=1e-12)
    cub = resample_at(times, values, new, "cubic")
    ref = CubicSpline(times, values, bc_type="natural")(new) if t > 2 else lin
    np.testing.assert_allclose(cub, ref, atol=1e-9 * (1 + np.abs(values).max()))


def test_resample_rate_and_marker_shapes() -> None:
    times = np.arange(121) / 120
    pts = np.random.default_rng(0).normal(size=(121, 28, 3))
    nt, out = resample(times, pts, 30.0, "linear")
    assert out.shape == (31, 28, 3)
    np.testing.assert_allclose(nt, np.arange(31) / 30, atol=1e-12)
    np.testing.assert_allclose(out, pts[::4], atol=1e-12)


def test_fixed_layout_is_the_papers() -> None:
    times = 2.0 + np.arange(481) / 120  # a 4 s motion starting at t = 2 s
    pts = np.random.default_rng(1).normal(size=(481, 28, 3))
    o = to_fixed(times, pts)
    assert o.shape == (150, 85) and o.ravel().size == 12750
    np.testing.assert_allclose(o[:, 0], np.linspace(0.0, 4.0, 150))
    np.testing.assert_allclose(o[0, 1:], pts[0].ravel())
    np.testing.assert_allclose(o[-1, 1:], pts[-1].ravel(), atol=1e-12)
    grip = to_fixed(times, pts[:, :2])
    assert grip.ravel().size == 1050


def test_dataset_stacks_and_views() -> None:
    rng = np.random.default_rng(2)
    motions, grips = [], []
    for s in range(4):
        t = np.arange(int(120 * (3.5 + 0.5 * s)) + 1) / 120
        motions.append((t, rng.normal(size=(t.size, 28, 3))))
        grips.append((t, rng.normal(size=(t.size, 2, 3))))
    d = Dataset.from_motions(motions, grips)
    assert d.observations.shape == (4, 12750) and d.actions.shape == (4, 1050)
    assert d.n_markers == 28 and d.n_grippers == 2
    np.testing.assert_allclose(d.durations(), [3.5, 4.0, 4.5, 5.0])
    np.testing.assert_allclose(d.markers(1)[0], motions[1][1][0])
    np.testing.assert_allclose(d.grippers(3)[-1], grips[3][1][-1], atol=1e-12)
    assert np.shares_memory(d.markers(0), d.observations)
    with pytest.raises(InvalidArgumentError):
        d.markers(4)
    with pytest.raises(ShapeError):
        Dataset(np.zeros((2, 100)), np.zeros((2, 1050)))


@pytest.mark.parametrize(
    ("call", "argument", "error"),
    [
        (lambda: resample(np.arange(5.0), np.zeros((5, 2)), 0.0), "rate", InvalidArgumentError),
        (lambda: resample(np.arange(5.0), np.zeros((5, 2)), -30.0), "rate", InvalidArgumentError),
        (lambda: to_fixed([0.0], np.zeros((1, 2))), "times", InvalidArgumentError),
        (lambda: to_fixed([], np.zeros((0, 2))), "times", InvalidArgumentError),
        (lambda: to_fixed([0.0, 1.0, 1.0], np.zeros((3, 2))), "times", InvalidArgumentError),
        (lambda: to_fixed([0.0, 2.0, 1.0], np.zeros((3, 2))), "times", InvalidArgumentError),
        (lambda: to_fixed([0.0, 1.0], np.zeros((3, 2))), "values", ShapeError),
        (lambda: to_fixed([0.0, 1.0], [np.nan, 0.0]), "values", ShapeError),
        (lambda: to_fixed([0.0, 1.0], [[np.nan], [0.0]]), "values", NonFiniteError),
        (lambda: to_fixed([0.0, 1.0], [[0.0], [0.0]], n=1), "n", InvalidArgumentError),
        (lambda: to_fixed([0.0, 1.0], [[0.0], [0.0]], method="spline"), "method", InvalidArgumentError),
        (lambda: resample_at([0.0, 1.0], [[0.0], [0.0]], [1.5]), "new_times", InvalidArgumentError),
    ],
)
def test_bad_input(call, argument, error) -> None:
    with pytest.raises(error) as info:
        call()
    assert info.value.argument == argument
