"""Fold metrics and the regressor comparison, on sheets with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.tasks.towel import (
    compare_regressors,
    fold_error,
    fold_quality,
    grid_mirror_pairs,
    gripper_point_error,
)


def grid(nx: int, ny: int, w: float = 0.5, h: float = 0.9) -> tuple[np.ndarray, np.ndarray]:
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    idx = (i + nx * j).T.ravel()
    xy = np.zeros((nx * ny, 3))
    xy[idx, 0] = (i.T.ravel() / (nx - 1)) * w
    xy[idx, 1] = (j.T.ravel() / (ny - 1)) * h
    tris = []
    for jj in range(ny - 1):
        for ii in range(nx - 1):
            a = ii + nx * jj
            tris += [[a, a + 1, a + nx + 1], [a, a + nx + 1, a + nx]]
    return xy, np.array(tris)


def test_fold_quality_counts_the_flat_part() -> None:
    rest, tris = grid(11, 21)
    lower = rest[:, 1] <= 0.45 + 1e-9
    flat = rest.copy()
    assert fold_quality(flat, tris, lower, 0.0) == pytest.approx(1.0)
    # Lift the far quarter of the lower half off the table: about half of its area stays flat.
    lifted = flat.copy()
    lifted[rest[:, 1] < 0.2, 2] = 0.05
    q = fold_quality(lifted, tris, lower, 0.0, rest=rest)
    assert 0.4 < q < 0.65
    # Tilted 30 degrees about the x axis, within 1 cm only near the hinge: near zero.
    tilted = rest.copy()
    tilted[:, 2] = np.tan(np.radians(30)) * rest[:, 1]
    assert fold_quality(tilted, tris, lower, 0.0, rest=rest) < 0.05
    # A narrow strip tilted 20 degrees stays within the height tolerance: the normal test rejects it.
    small = rest.copy()
    small[:, 1] *= 0.02
    small[:, 2] = np.tan(np.radians(20)) * small[:, 1]
    assert fold_quality(small, tris, lower, 0.0, rest=rest) == 0.0


def test_fold_error_of_a_perfect_and_an_open_fold() -> None:
    rest, _ = grid(5, 8)
    pairs = grid_mirror_pairs(5, 8)
    assert pairs.shape == (20, 2)
    folded = rest.copy()
    top = rest[:, 1] > 0.45
    folded[top, 1] = 0.9 - rest[top, 1]
    folded[top, 2] = 0.004
    assert fold_error(folded, pairs) == pytest.approx(0.004)
    assert fold_error(rest, pairs) > 0.2
    odd = grid_mirror_pairs(3, 5)
    assert len(odd) == 6 and not np.isin(np.arange(6, 9), odd).any()
    assert grid_mirror_pairs(4, 3, axis=0).shape == (6, 2)


def test_metrics_reject_bad_input() -> None:
    rest, tris = grid(4, 4)
    with pytest.raises(ShapeError):
        fold_quality(rest[:, :2], tris, np.ones(16, bool), 0.0)
    with pytest.raises(InvalidArgumentError):
        fold_quality(rest, tris + 100, np.ones(16, bool), 0.0)
    with pytest.raises(InvalidArgumentError):
        fold_quality(rest, tris, np.zeros(16, bool), 0.0)
    with pytest.raises(NonFiniteError):
        fold_error(np.full((16, 3), np.nan), grid_mirror_pairs(4, 4))
    with pytest.raises(ShapeError):
        fold_error(rest, np.zeros((0, 2), int))


def test_regressor_comparison_ranks_on_a_smooth_map(rng: np.random.Generator) -> None:
    n, frames = 40, 10
    latent = rng.normal(size=(n, 3))
    obs = np.tanh(latent @ rng.normal(size=(3, 60))) + 0.001 * rng.normal(size=(n, 60))
    actions = np.zeros((n, frames, 7))
    actions[:, :, 0] = np.linspace(0, 4, frames)
    actions[:, :, 1:] = np.sin(latent @ rng.normal(size=(3, 6 * frames))).reshape(n, frames, 6) * 0.3
    actions = actions.reshape(n, -1)
    scores = compare_regressors(obs, actions, rng=rng, test_fraction=0.2)
    assert {(s.name, s.inputs) for s in scores} == {
        (m, i) for m in ("NN", "RBF", "nu-SVR", "eps-SVR") for i in ("reduced", "full")
    }
    mean_predictor = gripper_point_error(np.repeat(actions.mean(0, keepdims=True), n, 0), actions) * 100
    rbf = next(s for s in scores if s.name == "RBF" and s.inputs == "reduced")
    assert rbf.mean_error_cm < mean_predictor
    assert all(s.train_ms > 0 for s in scores)
    with pytest.raises(InvalidArgumentError):
        compare_regressors(obs, actions, rng=rng, models=["GP"])
