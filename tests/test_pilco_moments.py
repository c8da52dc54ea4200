"""Moment matching against Monte Carlo sampling; the long-term cost's gradient against finite
differences. Tolerances are a few Monte Carlo standard errors (200 000 samples)."""

from __future__ import annotations

import numpy as np
import pytest
from jax.flatten_util import ravel_pytree

from clothfold.envs import pendulum
from clothfold.learn._jax import jax, jnp
from clothfold.learn.gp import GPHyperparameters, gp_from_hyperparameters
from clothfold.learn.moments import gp_moments, saturating_cost_moments, sin_moments, trig_moments
from clothfold.learn.pilco import Layout, _augment_moments, long_term_cost, propagate
from clothfold.learn.policies import LinearPolicy, RbfPolicy

N_MC = 200_000


def gaussian(rng: np.random.Generator, d: int, scale: float = 0.4) -> tuple[np.ndarray, np.ndarray]:
    a = rng.normal(size=(d, d)) * scale
    return rng.normal(size=d) * 0.5, a @ a.T + 0.05 * np.eye(d)


def mc_check(samples_in: np.ndarray, samples_out: np.ndarray, m: np.ndarray, s: np.ndarray, moments) -> None:
    mean, cov, c = (np.asarray(v) for v in moments)
    n = samples_out.shape[0]
    mc_mean = samples_out.mean(0)
    mc_cov = np.cov(samples_out.T).reshape(cov.shape)
    sd = samples_out.std(0)
    np.testing.assert_array_less(np.abs(mean - mc_mean), 5 * sd / np.sqrt(n) + 1e-12)
    # Var of a sample covariance entry ~ (σ_i² σ_j² + cov_ij²) / n; allow 6 standard errors.
    se_cov = np.sqrt((np.outer(sd**2, sd**2) + mc_cov**2) / n)
    np.testing.assert_array_less(np.abs(cov - mc_cov), 6 * se_cov + 1e-12)
    cross = (samples_in - samples_in.mean(0)).T @ (samples_out - mc_mean) / n
    se_cross = np.sqrt(np.outer(np.diag(s), sd**2) / n)
    np.testing.assert_array_less(np.abs(s @ c - cross), 6 * se_cross + 1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gp_moments_match_monte_carlo(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(30, 3))
    y = np.stack([np.sin(x[:, 0]) + 0.3 * x[:, 1], np.cos(x[:, 2]) * x[:, 0]], 1) + 0.05 * rng.normal(size=(30, 2))
    hyper = GPHyperparameters(np.log([[0.8, 1.2, 2.0], [1.0, 0.7, 0.9]]), np.log([1.1, 0.8]), np.log([0.1, 0.05]))
    model = gp_from_hyperparameters(x, y, hyper)
    m, s = gaussian(rng, 3)
    xs = rng.multivariate_normal(m, s, N_MC)
    mu, var = model.predict(xs)
    f = mu + np.sqrt(var) * rng.standard_normal(mu.shape)
    mc_check(xs, f, m, s, gp_moments(*model.arrays(), jnp.asarray(m), jnp.asarray(s)))
    # Deterministic: the GP mean alone (the RBF policy's case).
    mc_check(xs, mu, m, s, gp_moments(*model.arrays(), jnp.asarray(m), jnp.asarray(s), deterministic=True))
    # Padding the model changes nothing.
    padded = gp_moments(*model.arrays(pad_to=64), jnp.asarray(m), jnp.asarray(s))
    for a, b in zip(padded, gp_moments(*model.arrays(), jnp.asarray(m), jnp.asarray(s)), strict=True):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-10, atol=1e-12)


def test_trig_and_sine_saturation_moments_match_monte_carlo(rng: np.random.Generator) -> None:
    m, s = gaussian(rng, 4, scale=0.6)
    xs = rng.multivariate_normal(m, s, N_MC)
    out = np.stack([f(xs[:, i]) for i in (0, 2) for f in (np.sin, np.cos)], 1)
    mc_check(xs, out, m, s, trig_moments(jnp.asarray(m), jnp.asarray(s), (0, 2)))
    amp = np.array([10.0, 2.5, 1.0, 4.0])
    mc_check(xs, amp * np.sin(xs), m, s, sin_moments(jnp.asarray(m), jnp.asarray(s), jnp.asarray(amp)))


def test_expected_saturating_cost_matches_monte_carlo(rng: np.random.Generator) -> None:
    m, s = gaussian(rng, 3)
    c = rng.normal(size=(2, 3))
    w = c.T @ c / 0.5**2
    t = rng.normal(size=3) * 0.3
    xs = rng.multivariate_normal(m, s, N_MC)
    d = xs - t
    cost = 1 - np.exp(-0.5 * np.einsum("ni,ij,nj->n", d, w, d))
    got = float(saturating_cost_moments(jnp.asarray(m), jnp.asarray(s), jnp.asarray(t), jnp.asarray(w)))
    assert abs(got - cost.mean()) < 5 * cost.std() / np.sqrt(N_MC)
    # A point mass at the target costs nothing.
    zero = saturating_cost_moments(jnp.asarray(t), jnp.zeros((3, 3)), jnp.asarray(t), jnp.asarray(w))
    assert float(zero) == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("policy", [RbfPolicy(n_basis=6), LinearPolicy(initial_std=0.5)])
def test_policy_moments_match_monte_carlo(policy: RbfPolicy | LinearPolicy, rng: np.random.Generator) -> None:
    m, s = gaussian(rng, 3)
    params = policy.init(m, s, 2, rng)
    if isinstance(policy, RbfPolicy):
        params["targets"] = params["targets"] * 10
    xs = rng.multivariate_normal(m, s, N_MC)
    u = np.asarray(policy(params, jnp.asarray(xs)))
    mc_check(xs, u, m, s, policy.moments(params, jnp.asarray(m), jnp.asarray(s)))


def pendulum_model(rng: np.random.Generator, n: int = 25):
    x = np.concatenate([rng.normal(size=(n, 1)), rng.normal(size=(n, 2)) * 0.7, rng.uniform(-2, 2, (n, 1))], 1)
    y = np.stack([0.3 * np.tanh(x[:, 0] + x[:, 3]) - 0.5 * x[:, 1], 0.1 * x[:, 0]], 1)
    hyper = GPHyperparameters(np.log(np.full((2, 4), 1.2)), np.log([0.5, 0.2]), np.log([0.01, 0.01]))
    return gp_from_hyperparameters(x, y, hyper)


@pytest.mark.slow
def test_propagated_state_matches_monte_carlo_of_the_model(rng: np.random.Generator) -> None:
    """One step of the full chain (trig augmentation, policy, saturation, GP) against sampling
    the same chain: states, their sin/cos, the policy, its saturation and GP draws. Each block is
    exact for a Gaussian input, the chain approximates the intermediate distributions by
    Gaussians (PILCO's approximation), so with a narrow input the error must be small."""
    system = pendulum()
    layout = Layout.of(system)
    model = pendulum_model(rng)
    policy = RbfPolicy(n_basis=5)
    m0, s0 = np.array([0.3, 0.4]), np.array([[0.09, 0.02], [0.02, 0.04]]) / 16
    ma, sa = _augment_moments(layout, jnp.asarray(m0), jnp.asarray(s0))
    inp = list(layout.input_dims)
    params = policy.init(np.asarray(ma)[inp], np.asarray(sa)[np.ix_(inp, inp)], 1, rng)
    params["targets"] = params["targets"] * 3
    m1, s1 = propagate(
        policy, params, model.arrays(), layout, jnp.asarray(system.control_limit), jnp.asarray(m0), jnp.asarray(s0)
    )
    xs = rng.multivariate_normal(m0, s0, N_MC)
    z = np.stack([xs[:, 0], np.sin(xs[:, 1]), np.cos(xs[:, 1])], 1)
    u = system.control_limit * np.sin(np.asarray(policy(params, jnp.asarray(z))))
    mu, var = model.predict(np.concatenate([z, u], 1))
    nxt = xs + mu + np.sqrt(var) * rng.standard_normal(mu.shape)
    sd = nxt.std(0)
    np.testing.assert_array_less(np.abs(np.asarray(m1) - nxt.mean(0)), 0.05 * sd + 5 * sd / np.sqrt(N_MC))
    np.testing.assert_allclose(np.asarray(s1), np.cov(nxt.T), rtol=0.05, atol=0.02 * sd.max() ** 2)


def test_long_term_cost_gradient_matches_finite_differences(rng: np.random.Generator) -> None:
    system = pendulum()
    layout = Layout.of(system)
    model = pendulum_model(rng)
    policy = RbfPolicy(n_basis=4)
    ma, sa = _augment_moments(layout, jnp.zeros(2), jnp.asarray(system.initial_cov))
    inp = list(layout.input_dims)
    params = policy.init(np.asarray(ma)[inp], np.asarray(sa)[np.ix_(inp, inp)], 1, rng)
    params["targets"] = params["targets"] * 10
    flat, unravel = ravel_pytree(params)
    c = system.cost_matrix
    args = (
        model.arrays(),
        layout,
        jnp.asarray(system.control_limit),
        jnp.asarray([0.0, np.pi, 0.0, -1.0]),
        jnp.asarray(c.T @ c / system.cost_width**2),
        jnp.zeros(2),
        jnp.asarray(system.initial_cov),
        6,
    )

    def cost(theta):
        return long_term_cost(policy, unravel(theta), *args)[0]

    f = jax.jit(cost)
    grad = np.asarray(jax.jit(jax.grad(cost))(flat))
    h = 1e-6
    fd = np.array([(f(flat.at[i].add(h)) - f(flat.at[i].add(-h))) / (2 * h) for i in range(flat.shape[0])])
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-8)
    assert np.abs(grad).max() > 1e-4
