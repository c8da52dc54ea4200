"""The imitation and reinforcement layers, checked against their defining properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.exceptions import ClothfoldError, InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.learn import (
    ActionNoise,
    KMeansConfig,
    PowerConfig,
    PowerSearch,
    RBFRegressor,
    components_for,
    converged,
    expand,
    explore,
    fit_pca,
    importance_update,
    modified_update,
)


def blobs(rng: np.random.Generator, k: int = 4, per: int = 20, d: int = 6) -> tuple[np.ndarray, np.ndarray]:
    centres = rng.normal(0, 10, (k, d))
    x = np.concatenate([c + rng.normal(0, 0.1, (per, d)) for c in centres])
    return x, np.repeat(np.arange(k), per)


def test_kmeans_is_a_lloyd_fixed_point_and_recovers_blobs(rng: np.random.Generator) -> None:
    x, truth = blobs(rng)
    c = explore(x, KMeansConfig(n_clusters=4), rng=rng)
    # Every point is assigned to its nearest centroid, every centroid is its members' mean.
    d = np.linalg.norm(x[:, None] - c.centroids[None], axis=2)
    np.testing.assert_array_equal(c.labels, d.argmin(axis=1))
    for j in range(4):
        np.testing.assert_allclose(c.centroids[j], x[c.labels == j].mean(axis=0), atol=1e-9)
    # The blobs are recovered up to relabelling.
    for j in range(4):
        assert len(set(truth[c.labels == j])) == 1
    # Representatives are real members, the nearest to their centroid.
    for j, r in enumerate(c.representatives):
        members = np.flatnonzero(c.labels == j)
        assert r in members
        assert np.linalg.norm(x[r] - c.centroids[j]) == pytest.approx(d[members, j].min())


def test_kmeans_is_deterministic_and_checks_input(rng: np.random.Generator) -> None:
    x, _ = blobs(rng, k=10, per=8)
    a = explore(x, rng=np.random.default_rng(3))
    b = explore(x, rng=np.random.default_rng(3))
    np.testing.assert_array_equal(a.representatives, b.representatives)
    with pytest.raises(InvalidArgumentError) as info:
        explore(x[:5], rng=rng)
    assert info.value.argument == "actions"
    with pytest.raises(NonFiniteError):
        explore(np.full((20, 3), np.nan), KMeansConfig(n_clusters=2), rng=rng)


def test_pca_matches_the_svd_spectrum(rng: np.random.Generator) -> None:
    sd = np.array([5.0, 3.0, 1.0, 0.5, 0.1, 0.01])
    x = rng.normal(size=(400, 6)) * sd @ np.linalg.qr(rng.normal(size=(6, 6)))[0]
    s = np.linalg.svd(x - x.mean(0), compute_uv=False)
    ratio = s**2 / np.sum(s**2)
    model = fit_pca(x, 0.99)
    k = int(np.searchsorted(np.cumsum(ratio), 0.99) + 1)
    assert model.n_components == k
    np.testing.assert_allclose(model.explained_ratio, ratio[:k], rtol=1e-9)
    z = model.transform(x)
    np.testing.assert_allclose(model.transform(model.inverse(z)), z, atol=1e-9)
    counts = components_for(x, (0.5, 0.9, 1.0))
    assert counts[0.5] == int(np.searchsorted(np.cumsum(ratio), 0.5) + 1)
    assert counts[1.0] == 6
    with pytest.raises(InvalidArgumentError):
        fit_pca(x, 1.5)
    with pytest.raises(ShapeError):
        model.transform(x[:, :3])


def test_rbf_interpolates_and_generalises(rng: np.random.Generator) -> None:
    x = rng.uniform(-1, 1, (80, 3))

    def f(p: np.ndarray) -> np.ndarray:
        return np.column_stack([np.sin(2 * p[:, 0]) + p[:, 1] ** 2, p[:, 2] * p[:, 0]])

    exact = RBFRegressor(smoothing=0.0).fit(x, f(x))
    np.testing.assert_allclose(exact.predict(x), f(x), atol=1e-6)
    test = rng.uniform(-0.8, 0.8, (200, 3))
    err = np.abs(RBFRegressor().fit(x, f(x)).predict(test) - f(test)).mean()
    baseline = np.abs(f(x).mean(0) - f(test)).mean()
    assert err < 0.2 * baseline
    with pytest.raises(ClothfoldError):
        RBFRegressor().predict(x)
    with pytest.raises(InvalidArgumentError):
        RBFRegressor(kernel="nope").fit(x, f(x))
    with pytest.raises(InvalidArgumentError):
        RBFRegressor().fit(x, f(x)[:10])


def test_expand_accepts_only_durations_within_epsilon(rng: np.random.Generator) -> None:
    z = rng.normal(size=(80, 5))
    z[:, 0] = 4.5 + 0.5 * z[:, 0]  # the first coordinate plays the duration

    result = expand(z, lambda s: s * 2.0, lambda s: s[:, 0], 4.2, n=5, epsilon=0.2, rng=rng)
    assert result.actions.shape == (5, 5)
    assert np.all(np.abs(result.samples[:, 0] - 4.2) <= 0.2)
    np.testing.assert_allclose(result.actions, 2.0 * result.samples)
    again = expand(z, lambda s: s * 2.0, lambda s: s[:, 0], 4.2, n=5, rng=np.random.default_rng(1))
    same = expand(z, lambda s: s * 2.0, lambda s: s[:, 0], 4.2, n=5, rng=np.random.default_rng(1))
    np.testing.assert_array_equal(again.actions, same.actions)
    # An unreachable duration exhausts the budget and is reported, not raised.
    none = expand(z, lambda s: s, lambda s: s[:, 0], 40.0, n=5, rng=rng, max_draws=1000)
    assert not none.complete
    assert none.draws == 1000


def test_modified_update_is_the_papers_formula() -> None:
    a, b = np.zeros(4), np.ones(4) * 2
    np.testing.assert_allclose(modified_update(a, b, 0.9, 0.6), 0.6 * np.ones(4))
    np.testing.assert_allclose(modified_update(b, b, 0.9, 0.9), b)
    with pytest.raises(InvalidArgumentError):
        modified_update(a, np.ones(3), 0.9, 0.5)


@settings(max_examples=50, deadline=None)
@given(r_top=st.floats(0.0, 1.0), frac=st.floats(0.0, 1.0), seed=st.integers(0, 2**32 - 1))
def test_modified_update_stays_between_current_and_top(r_top: float, frac: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=8), rng.normal(size=8)
    new = modified_update(a, b, r_top, frac * r_top)
    t = np.dot(new - a, b - a) / max(np.dot(b - a, b - a), 1e-300)
    assert -1e-9 <= t <= 1.0 + 1e-9
    np.testing.assert_allclose(new, a + t * (b - a), atol=1e-9)


def test_importance_update_weights_the_best_rollouts() -> None:
    theta = np.zeros(2)
    rollouts = np.array([[1.0, 0.0], [0.0, 1.0], [5.0, 5.0]])
    np.testing.assert_allclose(importance_update(theta, rollouts, [0.5, 0.5, 0.0], n_best=2), [0.5, 0.5])
    np.testing.assert_allclose(importance_update(theta, rollouts, [0.1, 0.9, 0.2], n_best=1), [0.0, 1.0])


def test_convergence_window() -> None:
    assert not converged([0.9, 0.9])
    assert converged([0.1, 0.9, 0.9005, 0.9009])
    assert not converged([0.9, 0.9, 0.902])


def demo_actions(rng: np.random.Generator, n: int = 30) -> np.ndarray:
    t = np.linspace(0, 4.0, 150)
    out = np.zeros((n, 150, 7))
    for i in range(n):
        amp, phase = rng.uniform(0.2, 0.4), rng.uniform(-0.3, 0.3)
        out[i, :, 0] = t
        for c in range(1, 7):
            out[i, :, c] = amp * np.sin(np.pi * t / 4.0 + phase + c)
    return out.reshape(n, -1)


def test_noise_is_smooth_and_leaves_time_alone(rng: np.random.Generator) -> None:
    actions = demo_actions(rng)
    for noise in (ActionNoise.from_actions(actions, 5), ActionNoise.time_basis(amplitude=0.01)):
        e = noise.sample(rng).reshape(150, 7)
        assert np.all(e[:, 0] == 0.0)
        rough = np.abs(np.diff(e[:, 1:], 2, axis=0)).max()
        assert rough < 0.05 * max(np.abs(e[:, 1:]).max(), 1e-12)
    pca = ActionNoise.from_actions(actions, 5)
    pos = actions.reshape(30, 150, 7)[:, :, 1:].reshape(30, -1)
    centred = pos - pos.mean(0)
    e = pca.sample(rng).reshape(150, 7)[:, 1:].ravel()
    coef, *_ = np.linalg.lstsq(centred.T, e, rcond=None)
    np.testing.assert_allclose(centred.T @ coef, e, atol=1e-9)


def test_power_search_climbs_a_smooth_reward(rng: np.random.Generator) -> None:
    actions = demo_actions(rng)
    target = actions[0] + ActionNoise.from_actions(actions, 5).sample(np.random.default_rng(9), 1.0)

    def reward(a: np.ndarray) -> float:
        return float(np.exp(-np.sum((a - target) ** 2) / 50.0))

    for update in ("modified", "importance"):
        search = PowerSearch(
            PowerConfig(update=update, noise_scale=0.5, noise_decay=0.8, max_rollouts=40),
            ActionNoise.from_actions(actions, 5),
            seeds=[(actions[1], reward(actions[1]))],
        )
        local = np.random.default_rng(4)
        while not search.done:
            a = search.propose(local)
            search.tell(a, reward(a))
        assert search.top[1] >= reward(actions[1])
        assert len(search.rewards) <= 40


def test_power_search_is_deterministic_and_checks_input(rng: np.random.Generator) -> None:
    actions = demo_actions(rng)
    noise = ActionNoise.from_actions(actions, 5)

    def run(seed: int) -> list[float]:
        s = PowerSearch(PowerConfig(max_rollouts=6), noise, seeds=[(actions[0], 0.5)])
        g = np.random.default_rng(seed)
        while not s.done:
            a = s.propose(g)
            s.tell(a, float(np.exp(-np.abs(a).mean())))
        return s.rewards

    assert run(2) == run(2)
    with pytest.raises(InvalidArgumentError):
        PowerSearch(PowerConfig(), noise, seeds=[])
    s = PowerSearch(PowerConfig(), noise, seeds=[(actions[0], 0.5)])
    with pytest.raises(InvalidArgumentError):
        s.tell(actions[0], float("nan"))
    with pytest.raises(ShapeError):
        ActionNoise.from_actions(actions[:, :100])
