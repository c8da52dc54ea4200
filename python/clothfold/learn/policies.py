"""PILCO's policies: an RBF network (the mean of a deterministic GP) and a linear map, both
followed by a sine saturation ``u = u_max · sin(ũ)`` so that ``|u| <= u_max``.

A policy is a small frozen object; its parameters are a pytree of JAX arrays (a ``dict``) so the
long-term cost can be differentiated with respect to them. Each policy gives the exact moments of
its (unsaturated) output at a Gaussian input (:meth:`moments`) and its value at states
(:meth:`__call__`); :func:`clothfold.learn.moments.sin_moments` applies the saturation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from clothfold.exceptions import InvalidArgumentError
from clothfold.learn._jax import batch_map, jax, jnp
from clothfold.learn.moments import gp_moments

__all__ = ["LinearPolicy", "RbfPolicy", "saturate"]


def saturate(u: Any, limit: Any) -> Any:
    """The sine saturation ``limit · sin(u)``."""
    return limit * jnp.sin(u)


@dataclass(frozen=True)
class RbfPolicy:
    """``ũ_f(x) = Σ_i β_fi exp(−½ |(x − c_i) / ℓ_f|²)`` with ``β_f = (K_f + σ² I)⁻¹ y_f``:
    the posterior mean of a GP with unit signal variance and noise ``noise_std`` whose training
    inputs (the centres ``c_i``), targets ``y_i`` and log lengthscales are the parameters.

    Attributes:
        n_basis: number of basis functions (centres).
        noise_std: the fixed regularising noise σ.
        initial_lengthscale: starting value of every lengthscale.
        initial_target_std: spread of the random initial targets.
    """

    n_basis: int = 10
    noise_std: float = 0.01
    initial_lengthscale: float = 1.0
    initial_target_std: float = 0.1

    def init(self, mean: ArrayLike, cov: ArrayLike, control_dim: int, rng: np.random.Generator) -> dict[str, Any]:
        """Random parameters: centres drawn from ``N(mean, cov)`` (the initial policy-input
        distribution), targets from ``N(0, initial_target_std²)``."""
        if int(self.n_basis) < 1:
            raise InvalidArgumentError(f"n_basis: must be >= 1, got {self.n_basis!r}", "n_basis")
        mu = np.asarray(mean, dtype=np.float64)
        c = np.asarray(cov, dtype=np.float64)
        centres = rng.multivariate_normal(mu, 0.5 * (c + c.T), size=int(self.n_basis), method="eigh")
        targets = self.initial_target_std * rng.standard_normal((int(self.n_basis), control_dim))
        log_ell = np.full((control_dim, mu.shape[0]), np.log(self.initial_lengthscale))
        return {
            "centres": jnp.asarray(centres),
            "targets": jnp.asarray(targets),
            "log_lengthscales": jnp.asarray(log_ell),
        }

    def _beta(self, params: dict[str, Any]) -> Any:
        if "beta" in params:
            return params["beta"]
        c = params["centres"]
        n = c.shape[0]
        z = c[None] / jnp.exp(params["log_lengthscales"])[:, None, :]
        sq = ((z[:, :, None, :] - z[:, None, :, :]) ** 2).sum(-1)
        k = jnp.exp(-0.5 * sq) + self.noise_std**2 * jnp.eye(n)
        cols = batch_map(
            lambda kk, y: jax.scipy.linalg.cho_solve((jnp.linalg.cholesky(kk), True), y), k, params["targets"].T
        )
        return cols.T

    def prepare(self, params: dict[str, Any]) -> dict[str, Any]:
        """``params`` with the basis weights ``beta (n_basis, F)`` added, so that evaluating the
        policy many times (every step of a horizon) solves for them once; a function of the
        parameters like any other, so gradients pass through it."""
        return {**params, "beta": self._beta(params)}

    def moments(self, params: dict[str, Any], m: Any, s: Any) -> tuple[Any, Any, Any]:
        """Exact moments ``(M, V, C)`` of the unsaturated output at ``x ~ N(m, s)``."""
        f = params["targets"].shape[1]
        return gp_moments(
            params["centres"],
            self._beta(params),
            jnp.zeros((f, 1, 1)),
            params["log_lengthscales"],
            jnp.zeros(f),
            m,
            s,
            deterministic=True,
        )

    def __call__(self, params: dict[str, Any], x: Any) -> Any:
        """Unsaturated outputs ``(N, F)`` at inputs ``x (N, D)``."""
        beta = self._beta(params)
        outs = []
        for f in range(beta.shape[1]):
            z = (x[:, None, :] - params["centres"][None, :, :]) / jnp.exp(params["log_lengthscales"][f])
            outs.append(jnp.exp(-0.5 * (z**2).sum(-1)) @ beta[:, f])
        return jnp.stack(outs, axis=1)


@dataclass(frozen=True)
class LinearPolicy:
    """``ũ(x) = A x + b``.

    Attributes:
        initial_std: spread of the random initial weights.
    """

    initial_std: float = 0.1

    def init(self, mean: ArrayLike, cov: ArrayLike, control_dim: int, rng: np.random.Generator) -> dict[str, Any]:
        """Random small weights and a zero offset."""
        d = np.asarray(mean).shape[0]
        return {
            "weights": jnp.asarray(self.initial_std * rng.standard_normal((control_dim, d))),
            "offset": jnp.zeros(control_dim),
        }

    def prepare(self, params: dict[str, Any]) -> dict[str, Any]:
        """``params`` unchanged (nothing to precompute)."""
        return params

    def moments(self, params: dict[str, Any], m: Any, s: Any) -> tuple[Any, Any, Any]:
        """Exact moments ``(M, V, C)`` of ``A x + b`` at ``x ~ N(m, s)``."""
        a = params["weights"]
        v = a @ s @ a.T
        return a @ m + params["offset"], 0.5 * (v + v.T), a.T

    def __call__(self, params: dict[str, Any], x: Any) -> Any:
        """Outputs ``(N, F)`` at inputs ``x (N, D)``."""
        return x @ params["weights"].T + params["offset"]
