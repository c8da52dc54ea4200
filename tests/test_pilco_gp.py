"""The PILCO dynamics GP against scikit-learn, and FITC against the exact GP and its dense form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.learn._jax import use_double_precision
from clothfold.learn.gp import (
    GPConfig,
    GPHyperparameters,
    fit_gp,
    fitc_log_marginal_likelihood,
    gp_from_hyperparameters,
    log_marginal_likelihood,
    se_kernel,
)

use_double_precision()


def data(rng: np.random.Generator, n: int = 40, d: int = 3) -> tuple[np.ndarray, np.ndarray]:
    x = rng.normal(size=(n, d))
    y = np.stack([np.sin(x[:, 0]) + 0.5 * x[:, 1] ** 2, np.cos(x[:, -1]) * x[:, 0]], axis=1)
    return x, y + 0.05 * rng.normal(size=y.shape)


def sklearn_gp(x: np.ndarray, y: np.ndarray, ell: np.ndarray, sf: float, sn: float) -> GaussianProcessRegressor:
    kernel = ConstantKernel(sf**2, "fixed") * RBF(ell, "fixed") + WhiteKernel(sn**2, "fixed")
    return GaussianProcessRegressor(kernel, alpha=1e-8, optimizer=None).fit(x, y)


@settings(max_examples=8, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    ell=st.lists(st.floats(0.3, 3.0), min_size=3, max_size=3),
    sf=st.floats(0.3, 3.0),
    sn=st.floats(0.01, 0.5),
)
def test_exact_gp_matches_sklearn(seed: int, ell: list[float], sf: float, sn: float) -> None:
    rng = np.random.default_rng(seed)
    x, y = data(rng)
    hyper = GPHyperparameters(np.log([ell, ell]), np.log([sf, sf]), np.log([sn, sn]))
    ours = gp_from_hyperparameters(x, y, hyper)
    xt = rng.normal(size=(7, 3))
    mean, var = ours.predict(xt)
    for e in range(2):
        ref = sklearn_gp(x, y[:, e], np.asarray(ell), sf, sn)
        mu, sd = ref.predict(xt, return_std=True)
        np.testing.assert_allclose(mean[:, e], mu, atol=1e-7 * max(1.0, np.abs(mu).max()))
        # sklearn's WhiteKernel adds the noise to the predictive variance; ours is latent.
        np.testing.assert_allclose(var[:, e] + sn**2, sd**2, rtol=1e-6, atol=1e-9)
        lml = ref.log_marginal_likelihood(ref.kernel_.theta)
        assert ours.log_likelihood[e] == pytest.approx(lml, rel=1e-8, abs=1e-6)


def test_fitted_hyperparameters_beat_the_start_and_keep_the_noise(rng: np.random.Generator) -> None:
    x, y = data(rng, n=60)
    model = fit_gp(x, y)
    start = GPHyperparameters(np.tile(np.log(x.std(0)), (2, 1)), np.log(y.std(0)), np.log(y.std(0) / 10))
    assert np.all(model.log_likelihood > log_marginal_likelihood(x, y, start))
    # The data carry noise of std 0.05: the fit finds it within a factor of two, far from collapse.
    noise = np.exp(model.hyper.log_noise_std)
    assert np.all((noise > 0.025) & (noise < 0.1))
    ratio = np.exp(model.hyper.log_signal_std - model.hyper.log_noise_std)
    assert np.all(ratio < 600)


def test_noise_free_data_stay_within_the_signal_to_noise_curb(rng: np.random.Generator) -> None:
    x = rng.normal(size=(40, 2))
    y = np.sin(x[:, :1]) * 3.0
    model = fit_gp(x, y, GPConfig(snr_limit=100.0))
    ratio = float(np.exp(model.hyper.log_signal_std - model.hyper.log_noise_std)[0])
    assert 10 < ratio < 150


def test_fitc_on_all_points_is_the_exact_gp(rng: np.random.Generator) -> None:
    x, y = data(rng, n=30)
    hyper = GPHyperparameters(np.log([[0.8, 1.2, 2.0], [1.0, 0.7, 0.9]]), np.log([1.1, 0.8]), np.log([0.1, 0.05]))
    exact = gp_from_hyperparameters(x, y, hyper)
    sparse = gp_from_hyperparameters(x, y, hyper, inducing=x)
    xt = rng.normal(size=(6, 3))
    np.testing.assert_allclose(sparse.predict(xt)[0], exact.predict(xt)[0], atol=1e-5)
    np.testing.assert_allclose(sparse.predict(xt)[1], exact.predict(xt)[1], atol=1e-5)
    np.testing.assert_allclose(sparse.log_likelihood, exact.log_likelihood, rtol=1e-6)


def test_fitc_matches_its_dense_covariance(rng: np.random.Generator) -> None:
    x, y = data(rng, n=50)
    xu = x[::5]
    hyper = GPHyperparameters(np.log([[0.9, 1.1, 1.5], [1.2, 0.8, 1.0]]), np.log([1.0, 0.7]), np.log([0.1, 0.2]))
    model = gp_from_hyperparameters(x, y, hyper, inducing=xu)
    xt = rng.normal(size=(5, 3))
    for e in range(2):
        le, lsf, lsn = hyper.log_lengthscales[e], hyper.log_signal_std[e], hyper.log_noise_std[e]
        kuu_inv = np.linalg.inv(se_kernel(xu, xu, le, lsf))

        def q(a, b, le=le, lsf=lsf, kuu_inv=kuu_inv):
            return se_kernel(a, xu, le, lsf) @ kuu_inv @ se_kernel(xu, b, le, lsf)

        kff = se_kernel(x, x, le, lsf)
        cov = q(x, x) + np.diag(np.diag(kff - q(x, x)) + np.exp(2 * lsn))
        _, logdet = np.linalg.slogdet(cov)
        lml = -0.5 * y[:, e] @ np.linalg.solve(cov, y[:, e]) - 0.5 * logdet - 25 * np.log(2 * np.pi)
        assert model.log_likelihood[e] == pytest.approx(lml, rel=1e-6)
        # Predictive moments of the FITC prior: test covariance Q_** + diag(K_** - Q_**).
        kts = q(xt, x)
        mean = kts @ np.linalg.solve(cov, y[:, e])
        var = np.exp(2 * lsf) - np.einsum("ij,ji->i", kts, np.linalg.solve(cov, kts.T))
        np.testing.assert_allclose(model.predict(xt)[0][:, e], mean, atol=1e-6)
        np.testing.assert_allclose(model.predict(xt)[1][:, e], var, atol=1e-6)


def test_sparse_model_is_used_past_the_threshold(rng: np.random.Generator) -> None:
    x, y = data(rng, n=120)
    model = fit_gp(x, y, GPConfig(max_exact_points=100, n_inducing=40, max_iterations=50), rng)
    assert model.sparse and model.inputs.shape == (40, 3) and model.n_train == 120
    mean, _ = model.predict(x[:20])
    assert np.sqrt(np.mean((mean - y[:20]) ** 2)) < 0.3
    small = fit_gp(x[:50], y[:50], GPConfig(max_exact_points=100, n_inducing=40, max_iterations=50), rng)
    assert not small.sparse


def test_fit_is_deterministic(rng: np.random.Generator) -> None:
    x, y = data(rng, n=30)
    a, b = fit_gp(x, y), fit_gp(x, y)
    np.testing.assert_array_equal(a.hyper.log_lengthscales, b.hyper.log_lengthscales)
    np.testing.assert_array_equal(a.beta, b.beta)


def test_bad_input_names_the_argument(rng: np.random.Generator) -> None:
    x, y = data(rng, n=10)
    with pytest.raises(InvalidArgumentError) as err:
        fit_gp(x[:2], y[:2])
    assert err.value.argument == "x"
    bad = y.copy()
    bad[3, 0] = np.nan
    with pytest.raises(NonFiniteError) as err:
        fit_gp(x, bad)
    assert err.value.argument == "y"
    with pytest.raises(ShapeError) as err:
        fit_gp(x, y[:5])
    assert err.value.argument == "y"
    with pytest.raises(InvalidArgumentError) as err:
        fit_gp(x, y, GPConfig(n_inducing=0))
    assert err.value.argument == "n_inducing"
    model = fit_gp(x, y, GPConfig(max_iterations=5))
    with pytest.raises(ShapeError) as err:
        model.predict(np.zeros((2, 4)))
    assert err.value.argument == "x"
    with pytest.raises(InvalidArgumentError):
        fitc_log_marginal_likelihood(x, y, np.zeros((3, 2)), model.hyper)
