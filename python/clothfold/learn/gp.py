"""Gaussian-process regression for PILCO's dynamics model.

One independent GP per output dimension, each with a squared-exponential kernel with automatic
relevance determination (one lengthscale per input dimension),

    k(x, x') = σ_f² exp(−½ Σ_d (x_d − x'_d)² / ℓ_d²),

and Gaussian observation noise σ_n². The hyperparameters (log ℓ, log σ_f, log σ_n) maximise the
log marginal likelihood (L-BFGS-B, gradients by JAX), with PILCO's soft curbs that keep the
lengthscales within ``lengthscale_limit`` input standard deviations and the signal-to-noise ratio
σ_f / σ_n below ``snr_limit``, so the noise cannot collapse onto the data.

Past ``max_exact_points`` training points the model switches to the sparse FITC approximation
(Snelson & Ghahramani 2006) on ``n_inducing`` inducing inputs chosen from the data. Either way the
fitted model is summarised by the arrays the moment matching needs: the (inducing) inputs, the
weights ``beta`` and the matrix ``inv_gram`` such that the latent predictive moments are

    mean(x) = k(x, X) beta,    var(x) = σ_f² − k(x, X) inv_gram k(X, x).

For an exact GP ``inv_gram = (K + σ_n² I)⁻¹`` and ``beta = inv_gram y``; for FITC
``inv_gram = K_uu⁻¹ − Q⁻¹`` and ``beta = Q⁻¹ K_uf Λ⁻¹ y`` with ``Q = K_uu + K_uf Λ⁻¹ K_fu``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from clothfold._checks import matrix
from clothfold.exceptions import ClothfoldError, InvalidArgumentError, ShapeError
from clothfold.learn._jax import batch_map, jax, jnp, single_threaded_blas

__all__ = [
    "GPArrays",
    "GPConfig",
    "GPHyperparameters",
    "GPModel",
    "fit_gp",
    "fitc_log_marginal_likelihood",
    "gp_from_hyperparameters",
    "log_marginal_likelihood",
    "padded_size",
    "se_kernel",
]

_JITTER = 1e-8


@dataclass(frozen=True)
class GPConfig:
    """How the dynamics GPs are trained.

    Attributes:
        max_exact_points: above this many training points the sparse FITC model is used.
        n_inducing: inducing inputs of the FITC model (a subset of the training inputs).
        max_iterations: L-BFGS-B iterations of the marginal-likelihood maximisation.
        snr_limit: soft upper limit of σ_f / σ_n.
        lengthscale_limit: soft upper limit of ℓ_d in units of the input's standard deviation.
        curb_power: steepness of the soft limits (PILCO uses 30).
        min_points: fewest training points accepted.
        pad_to: training sets are padded (exactly, by masked rows) to a multiple of this size,
            so that JAX compiles the likelihood once per size bucket rather than per data set.
    """

    max_exact_points: int = 300
    n_inducing: int = 200
    max_iterations: int = 300
    snr_limit: float = 500.0
    lengthscale_limit: float = 100.0
    curb_power: int = 30
    min_points: int = 3
    pad_to: int = 100

    def validate(self) -> None:
        """Raises :class:`InvalidArgumentError` naming the first invalid field."""
        for name in ("max_exact_points", "n_inducing", "max_iterations", "min_points", "curb_power", "pad_to"):
            if int(getattr(self, name)) < 1:
                raise InvalidArgumentError(f"{name}: must be >= 1, got {getattr(self, name)!r}", name)
        if self.n_inducing > self.max_exact_points:
            raise InvalidArgumentError("n_inducing: must not exceed max_exact_points", "n_inducing")
        for name in ("snr_limit", "lengthscale_limit"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v <= 1.0:
                raise InvalidArgumentError(f"{name}: must be a finite number > 1, got {v!r}", name)


@dataclass(frozen=True)
class GPHyperparameters:
    """Hyperparameters of ``E`` GPs on ``D`` inputs, all in log space.

    Attributes:
        log_lengthscales: ``(E, D)``.
        log_signal_std: ``(E,)``, log σ_f.
        log_noise_std: ``(E,)``, log σ_n.
    """

    log_lengthscales: NDArray[np.float64]
    log_signal_std: NDArray[np.float64]
    log_noise_std: NDArray[np.float64]

    def __post_init__(self) -> None:
        ell = np.atleast_2d(np.asarray(self.log_lengthscales, dtype=np.float64))
        sf = np.atleast_1d(np.asarray(self.log_signal_std, dtype=np.float64))
        sn = np.atleast_1d(np.asarray(self.log_noise_std, dtype=np.float64))
        if sf.shape != (ell.shape[0],) or sn.shape != (ell.shape[0],):
            raise ShapeError("log_signal_std: one value per output (row of log_lengthscales)", "log_signal_std")
        for name, v in (("log_lengthscales", ell), ("log_signal_std", sf), ("log_noise_std", sn)):
            if not np.all(np.isfinite(v)):
                raise InvalidArgumentError(f"{name}: non-finite value", name)
        object.__setattr__(self, "log_lengthscales", ell)
        object.__setattr__(self, "log_signal_std", sf)
        object.__setattr__(self, "log_noise_std", sn)


class GPArrays(NamedTuple):
    """What moment matching needs of a fitted GP (a JAX pytree).

    ``inputs (n, D)``, ``beta (n, E)``, ``inv_gram (E, n, n)``, ``log_lengthscales (E, D)``,
    ``log_signal_std (E,)``.
    """

    inputs: Any
    beta: Any
    inv_gram: Any
    log_lengthscales: Any
    log_signal_std: Any


@dataclass(frozen=True)
class GPModel:
    """A fitted GP dynamics model (exact or FITC).

    Attributes:
        hyper: the hyperparameters.
        inputs: training inputs (exact) or inducing inputs (FITC), ``(n, D)``.
        beta: ``(n, E)`` weights of the predictive mean.
        inv_gram: ``(E, n, n)``, see the module docstring.
        sparse: whether the FITC approximation is used.
        n_train: number of training points.
        log_likelihood: the (exact or FITC) log marginal likelihood per output at ``hyper``.
    """

    hyper: GPHyperparameters
    inputs: NDArray[np.float64]
    beta: NDArray[np.float64]
    inv_gram: NDArray[np.float64]
    sparse: bool
    n_train: int
    log_likelihood: NDArray[np.float64]

    @property
    def input_dim(self) -> int:
        """Number of inputs ``D``."""
        return int(self.inputs.shape[1])

    @property
    def output_dim(self) -> int:
        """Number of outputs ``E``."""
        return int(self.beta.shape[1])

    def arrays(self, pad_to: int | None = None) -> GPArrays:
        """The model as JAX arrays for moment matching, optionally padded to a multiple of
        ``pad_to`` points (padding has zero weight and zero ``inv_gram``: it changes nothing but
        lets JAX reuse a compilation across data sets of similar size)."""
        n = self.inputs.shape[0]
        size = n if pad_to is None else padded_size(n, pad_to)
        extra = size - n
        inputs = np.concatenate([self.inputs, np.repeat(self.inputs[:1], extra, axis=0)])
        beta = np.concatenate([self.beta, np.zeros((extra, self.output_dim))])
        inv_gram = np.pad(self.inv_gram, ((0, 0), (0, extra), (0, extra)))
        return GPArrays(
            jnp.asarray(inputs),
            jnp.asarray(beta),
            jnp.asarray(inv_gram),
            jnp.asarray(self.hyper.log_lengthscales),
            jnp.asarray(self.hyper.log_signal_std),
        )

    def predict(self, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Latent predictive mean and variance ``(m, E)`` each at test inputs ``x (m, D)``
        (add ``exp(2 log_noise_std)`` for the variance of a new observation)."""
        xs = matrix("x", x, cols=self.input_dim)
        mean = np.empty((xs.shape[0], self.output_dim))
        var = np.empty_like(mean)
        for e in range(self.output_dim):
            k = se_kernel(xs, self.inputs, self.hyper.log_lengthscales[e], self.hyper.log_signal_std[e])
            mean[:, e] = k @ self.beta[:, e]
            sf2 = np.exp(2.0 * self.hyper.log_signal_std[e])
            var[:, e] = np.maximum(sf2 - np.einsum("ij,jk,ik->i", k, self.inv_gram[e], k), 0.0)
        return mean, var


def se_kernel(a: ArrayLike, b: ArrayLike, log_lengthscales: ArrayLike, log_signal_std: float) -> NDArray[np.float64]:
    """The squared-exponential ARD kernel matrix ``k(a_i, b_j)`` (numpy)."""
    ell = np.exp(np.asarray(log_lengthscales, dtype=np.float64))
    aa = np.asarray(a, dtype=np.float64) / ell
    bb = np.asarray(b, dtype=np.float64) / ell
    sq = (aa**2).sum(1)[:, None] + (bb**2).sum(1)[None, :] - 2.0 * aa @ bb.T
    return np.exp(2.0 * float(log_signal_std) - 0.5 * np.maximum(sq, 0.0))


def _kernel_jax(a: Any, b: Any, log_ell: Any, log_sf: Any) -> Any:
    aa = a / jnp.exp(log_ell)
    bb = b / jnp.exp(log_ell)
    sq = (aa**2).sum(1)[:, None] + (bb**2).sum(1)[None, :] - 2.0 * aa @ bb.T
    return jnp.exp(2.0 * log_sf - 0.5 * jnp.maximum(sq, 0.0))


def _exact_lml(x: Any, y: Any, mask: Any, log_ell: Any, log_sf: Any, log_sn: Any) -> Any:
    # Rows with mask 0 are padding: their kernel rows become identity rows and their targets 0,
    # so they add exactly nothing (padding to fixed sizes lets JAX reuse its compilation).
    k = _kernel_jax(x, x, log_ell, log_sf) * mask[:, None] * mask[None, :]
    k = k + jnp.diag(mask * (jnp.exp(2.0 * log_sn) + _JITTER) + (1.0 - mask))
    chol = jnp.linalg.cholesky(k)
    ym = y * mask
    alpha = jax.scipy.linalg.cho_solve((chol, True), ym)
    return -0.5 * ym @ alpha - jnp.log(jnp.diag(chol)).sum() - 0.5 * mask.sum() * jnp.log(2.0 * jnp.pi)


def _fitc_lml(x: Any, y: Any, mask: Any, xu: Any, log_ell: Any, log_sf: Any, log_sn: Any) -> Any:
    m = xu.shape[0]
    kuu = _kernel_jax(xu, xu, log_ell, log_sf) + _JITTER * jnp.exp(2.0 * log_sf) * jnp.eye(m)
    kuf = _kernel_jax(xu, x, log_ell, log_sf) * mask[None, :]
    luu = jnp.linalg.cholesky(kuu)
    v = jax.scipy.linalg.solve_triangular(luu, kuf, lower=True)
    lam = mask * (jnp.exp(2.0 * log_sf) - (v**2).sum(0) + jnp.exp(2.0 * log_sn) + _JITTER) + (1.0 - mask)
    ym = y * mask
    a = jnp.eye(m) + (v / lam) @ v.T
    la = jnp.linalg.cholesky(a)
    w = jax.scipy.linalg.solve_triangular(la, v @ (ym / lam), lower=True)
    quad = (ym**2 / lam).sum() - (w**2).sum()
    logdet = jnp.log(lam).sum() + 2.0 * jnp.log(jnp.diag(la)).sum()
    return -0.5 * quad - 0.5 * logdet - 0.5 * mask.sum() * jnp.log(2.0 * jnp.pi)


def _curb(log_ell: Any, log_sf: Any, log_sn: Any, log_x_std: Any, log_ls_lim: Any, log_snr_lim: Any, p: int) -> Any:
    return (((log_ell - log_x_std) / log_ls_lim) ** p).sum() + ((log_sf - log_sn) / log_snr_lim) ** p


def _exact_objective(theta: Any, x: Any, y: Any, mask: Any, curb_args: Any, e: int, p: int) -> Any:
    d = x.shape[1]
    t = theta.reshape(e, d + 2)

    def one(yc: Any, le: Any, sf: Any, sn: Any) -> Any:
        return -_exact_lml(x, yc, mask, le, sf, sn) + _curb(le, sf, sn, *curb_args, p)

    return batch_map(one, y.T, t[:, :d], t[:, d], t[:, d + 1]).sum()


def _fitc_objective(theta: Any, x: Any, y: Any, mask: Any, xu: Any, curb_args: Any, e: int, p: int) -> Any:
    d = x.shape[1]
    t = theta.reshape(e, d + 2)

    def one(yc: Any, le: Any, sf: Any, sn: Any) -> Any:
        return -_fitc_lml(x, yc, mask, xu, le, sf, sn) + _curb(le, sf, sn, *curb_args, p)

    return batch_map(one, y.T, t[:, :d], t[:, d], t[:, d + 1]).sum()


_exact_value_and_grad = jax.jit(jax.value_and_grad(_exact_objective), static_argnames=("e", "p"))
_fitc_value_and_grad = jax.jit(jax.value_and_grad(_fitc_objective), static_argnames=("e", "p"))


def padded_size(n: int, bucket: int) -> int:
    """``n`` rounded up to a multiple of ``bucket``."""
    return int(-(-int(n) // int(bucket)) * int(bucket))


def _pad(x: NDArray[np.float64], y: NDArray[np.float64], bucket: int) -> tuple[Any, Any, Any]:
    n = x.shape[0]
    size = padded_size(n, bucket)
    xp = np.concatenate([x, np.repeat(x[:1], size - n, axis=0)])
    yp = np.concatenate([y, np.zeros((size - n, y.shape[1]))])
    mask = np.concatenate([np.ones(n), np.zeros(size - n)])
    return jnp.asarray(xp), jnp.asarray(yp), jnp.asarray(mask)


def log_marginal_likelihood(x: ArrayLike, y: ArrayLike, hyper: GPHyperparameters) -> NDArray[np.float64]:
    """Exact log marginal likelihood ``log p(y_e | X)`` of each output ``e`` at ``hyper``."""
    xs, ys = _data(x, y, 1)
    ones = jnp.ones(xs.shape[0])

    def one(yc: Any, le: Any, sf: Any, sn: Any) -> Any:
        return _exact_lml(xs, yc, ones, le, sf, sn)

    return np.asarray(batch_map(one, ys.T, hyper.log_lengthscales, hyper.log_signal_std, hyper.log_noise_std))


def fitc_log_marginal_likelihood(
    x: ArrayLike, y: ArrayLike, inducing: ArrayLike, hyper: GPHyperparameters
) -> NDArray[np.float64]:
    """FITC log marginal likelihood of each output at ``hyper`` with inducing inputs ``inducing``."""
    xs, ys = _data(x, y, 1)
    xu = matrix("inducing", inducing, cols=xs.shape[1])
    ones = jnp.ones(xs.shape[0])

    def one(yc: Any, le: Any, sf: Any, sn: Any) -> Any:
        return _fitc_lml(xs, yc, ones, xu, le, sf, sn)

    return np.asarray(batch_map(one, ys.T, hyper.log_lengthscales, hyper.log_signal_std, hyper.log_noise_std))


def _data(x: ArrayLike, y: ArrayLike, min_points: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    xs = matrix("x", x)
    ys = np.asarray(y, dtype=np.float64)
    if ys.ndim == 1:
        ys = ys[:, None]
    ys = matrix("y", ys)
    if ys.shape[0] != xs.shape[0]:
        raise ShapeError(f"y: {ys.shape[0]} rows for {xs.shape[0]} inputs", "y")
    if xs.shape[0] < min_points:
        raise InvalidArgumentError(f"x: a GP needs at least {min_points} training points, got {xs.shape[0]}", "x")
    return xs, ys


def _farthest_points(x: NDArray[np.float64], m: int, rng: np.random.Generator) -> NDArray[np.intp]:
    """Indices of ``m`` inputs spread over the data (greedy farthest-point order, random start)."""
    scale = x.std(0)
    z = x / np.where(scale > 0, scale, 1.0)
    chosen = [int(rng.integers(x.shape[0]))]
    d = ((z - z[chosen[0]]) ** 2).sum(1)
    for _ in range(m - 1):
        i = int(np.argmax(d))
        chosen.append(i)
        d = np.minimum(d, ((z - z[i]) ** 2).sum(1))
    return np.asarray(chosen, dtype=np.intp)


@single_threaded_blas
def fit_gp(
    x: ArrayLike,
    y: ArrayLike,
    config: GPConfig | None = None,
    rng: np.random.Generator | None = None,
    init: GPHyperparameters | None = None,
) -> GPModel:
    """Fits one GP per column of ``y (N, E)`` on inputs ``x (N, D)``.

    Hyperparameters start at ``init`` (or from the data's spread) and maximise the marginal
    likelihood (exact, or FITC past ``config.max_exact_points`` points) minus the soft curbs.
    ``rng`` picks the first inducing input of the FITC model.
    """
    cfg = config or GPConfig()
    cfg.validate()
    xs, ys = _data(x, y, int(cfg.min_points))
    n, d = xs.shape
    e = ys.shape[1]
    x_std = np.maximum(xs.std(0), 1e-6)
    y_std = np.maximum(ys.std(0), 1e-6)
    if init is None:
        init = GPHyperparameters(np.tile(np.log(x_std), (e, 1)), np.log(y_std), np.log(y_std / 10.0))
    elif init.log_lengthscales.shape != (e, d):
        raise ShapeError(f"init: log_lengthscales must have shape {(e, d)}", "init")
    sparse = n > cfg.max_exact_points
    xu = None
    if sparse:
        generator = rng if rng is not None else np.random.default_rng(0)
        xu = xs[_farthest_points(xs, int(cfg.n_inducing), generator)]

    curb_args = (
        jnp.asarray(np.log(x_std)),
        float(np.log(cfg.lengthscale_limit)),
        float(np.log(cfg.snr_limit)),
    )
    xj, yj, mask = _pad(xs, ys, int(cfg.pad_to))
    if sparse:
        xuj = jnp.asarray(xu)

        def value_and_grad(theta: Any) -> Any:
            return _fitc_value_and_grad(theta, xj, yj, mask, xuj, curb_args, e=e, p=int(cfg.curb_power))
    else:

        def value_and_grad(theta: Any) -> Any:
            return _exact_value_and_grad(theta, xj, yj, mask, curb_args, e=e, p=int(cfg.curb_power))

    def fun(theta: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        v, g = value_and_grad(jnp.asarray(theta))
        v = float(v)
        if not np.isfinite(v):
            return 1e300, np.zeros_like(theta)
        return v, np.asarray(g, dtype=np.float64)

    theta0 = np.concatenate(
        [init.log_lengthscales, init.log_signal_std[:, None], init.log_noise_std[:, None]], axis=1
    ).ravel()
    lo = np.concatenate([np.log(x_std) - 7.0, np.log(y_std) - 7.0, np.log(y_std) - 12.0])
    hi = np.concatenate([np.log(x_std) + 7.0, np.log(y_std) + 5.0, np.log(y_std) + 3.0])
    bounds = []
    for col in range(e):
        bounds += list(zip(lo[:d], hi[:d], strict=True))
        bounds.append((lo[d + col], hi[d + col]))
        bounds.append((lo[d + e + col], hi[d + e + col]))
    theta0 = np.clip(theta0, [b[0] for b in bounds], [b[1] for b in bounds])
    res = scipy.optimize.minimize(
        fun, theta0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": int(cfg.max_iterations)}
    )
    t = np.asarray(res.x).reshape(e, d + 2)
    hyper = GPHyperparameters(t[:, :d].copy(), t[:, d].copy(), t[:, d + 1].copy())
    return gp_from_hyperparameters(xs, ys, hyper, inducing=xu)


@single_threaded_blas
def gp_from_hyperparameters(
    x: ArrayLike, y: ArrayLike, hyper: GPHyperparameters, inducing: ArrayLike | None = None
) -> GPModel:
    """The exact GP (or, with ``inducing``, the FITC GP) at fixed hyperparameters."""
    xs, ys = _data(x, y, 1)
    n, d = xs.shape
    e = ys.shape[1]
    if hyper.log_lengthscales.shape != (e, d):
        raise ShapeError(f"hyper: log_lengthscales must have shape {(e, d)}", "hyper")
    xu = None if inducing is None else matrix("inducing", inducing, cols=d)
    m = n if xu is None else xu.shape[0]
    beta = np.empty((m, e))
    inv_gram = np.empty((e, m, m))
    try:
        for c in range(e):
            le, lsf, lsn = hyper.log_lengthscales[c], hyper.log_signal_std[c], hyper.log_noise_std[c]
            sf2, sn2 = np.exp(2.0 * lsf), np.exp(2.0 * lsn)
            if xu is None:
                k = se_kernel(xs, xs, le, lsf) + (sn2 + _JITTER) * np.eye(n)
                cf = scipy.linalg.cho_factor(k, lower=True)
                inv_gram[c] = scipy.linalg.cho_solve(cf, np.eye(n))
                beta[:, c] = scipy.linalg.cho_solve(cf, ys[:, c])
            else:
                kuu = se_kernel(xu, xu, le, lsf) + _JITTER * sf2 * np.eye(m)
                kuf = se_kernel(xu, xs, le, lsf)
                cu = scipy.linalg.cho_factor(kuu, lower=True)
                qff_diag = np.einsum("ij,ij->j", kuf, scipy.linalg.cho_solve(cu, kuf))
                lam = sf2 - qff_diag + sn2 + _JITTER
                q = kuu + (kuf / lam) @ kuf.T
                cq = scipy.linalg.cho_factor(q, lower=True)
                inv_gram[c] = scipy.linalg.cho_solve(cu, np.eye(m)) - scipy.linalg.cho_solve(cq, np.eye(m))
                beta[:, c] = scipy.linalg.cho_solve(cq, kuf @ (ys[:, c] / lam))
    except np.linalg.LinAlgError as exc:
        raise ClothfoldError(f"GP covariance is not positive definite ({exc})") from exc
    inv_gram = 0.5 * (inv_gram + inv_gram.transpose(0, 2, 1))
    lml = log_marginal_likelihood(xs, ys, hyper) if xu is None else fitc_log_marginal_likelihood(xs, ys, xu, hyper)
    return GPModel(
        hyper=hyper,
        inputs=xs.copy() if xu is None else xu.copy(),
        beta=beta,
        inv_gram=inv_gram,
        sparse=xu is not None,
        n_train=n,
        log_likelihood=lml,
    )
