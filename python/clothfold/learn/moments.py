"""Moment matching of Gaussian distributions through PILCO's building blocks (JAX).

Every operator takes an input distribution N(m, S) and returns the exact mean ``M`` and
covariance ``V`` of its output, and ``C = S⁻¹ cov[x, y]``, the input-output covariance
premultiplied by the inverse input covariance (PILCO's convention: it is computed without
inverting ``S``, and ``cov[z, y] = cov[z, x] C`` for any ``z`` jointly Gaussian with ``x``).

- :func:`gp_moments`: the output of a GP (Deisenroth & Rasmussen 2011, eqs. 14-23;
  Deisenroth's thesis section 2.3), or of a deterministic GP / RBF network.
- :func:`trig_moments`: ``sin`` and ``cos`` of chosen dimensions (angle augmentation).
- :func:`sin_moments`: ``a · sin(x)``, the sine saturation of controls.
- :func:`saturating_cost_moments`: the expected saturating cost 1 − exp(−½ (x−t)ᵀW(x−t)).
- :func:`extend_joint`: appends an operator's output to a joint Gaussian.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from clothfold.learn._jax import batch_map, jax, jnp

__all__ = [
    "extend_joint",
    "gp_moments",
    "gp_moments_with_weights",
    "gp_pair_weights",
    "saturating_cost_moments",
    "sin_moments",
    "trig_moments",
]


def _static_index(idx: Any) -> NDArray[np.intp] | None:
    """``idx`` as a numpy index array if it is known at trace time (a tuple, list, numpy array
    or concrete JAX array), else ``None``."""
    if isinstance(idx, jax.core.Tracer):
        return None
    return np.asarray(idx, dtype=np.intp).reshape(-1)


def select(x: Any, idx: Any, axis: int = 0) -> Any:
    """``x`` restricted to the indices ``idx`` along ``axis``.

    With indices known at trace time this is a slice (contiguous indices) or a product with a
    constant 0/1 matrix, never a gather: gathers and their transposes (scatters) make XLA's CPU
    compilation of the differentiated horizon several times slower. The product is exact.
    """
    ii = _static_index(idx)
    if ii is None:
        return jnp.take(x, jnp.asarray(idx), axis=axis)
    if ii.size and np.all(np.diff(ii) == 1):
        return jax.lax.slice_in_dim(x, int(ii[0]), int(ii[-1]) + 1, axis=axis)
    onehot = np.zeros((ii.size, x.shape[axis]))
    onehot[np.arange(ii.size), ii] = 1.0
    moved = jnp.moveaxis(x, axis, 0)
    return jnp.moveaxis(jnp.tensordot(jnp.asarray(onehot, dtype=x.dtype), moved, axes=1), 0, axis)


def gp_moments(
    inputs: Any,
    beta: Any,
    inv_gram: Any,
    log_lengthscales: Any,
    log_signal_std: Any,
    m: Any,
    s: Any,
    deterministic: bool = False,
) -> tuple[Any, Any, Any]:
    """Exact moments of the GP prediction at a Gaussian input ``N(m, s)``.

    ``inputs (n, D)``, ``beta (n, E)``, ``inv_gram (E, n, n)`` (unused if ``deterministic``),
    ``log_lengthscales (E, D)``, ``log_signal_std (E,)``. With ``deterministic`` the GP is
    treated as a deterministic function (its posterior mean: PILCO's RBF policy), so the
    predictive variance term is dropped. Returns ``M (E,)``, ``V (E, E)``, ``C (D, E)``.

    All outputs, and all pairs of outputs of the second moments, are computed as batches (one
    batched factorisation, one ``(pairs, n, n)`` exponential), which keeps the compiled program
    small and its evaluation free of per-output overhead.
    """
    return gp_moments_with_weights(
        inputs,
        beta,
        gp_pair_weights(beta, inv_gram, deterministic),
        log_lengthscales,
        log_signal_std,
        m,
        s,
        deterministic,
    )


def gp_pair_weights(beta: Any, inv_gram: Any, deterministic: bool = False) -> Any:
    """The weights ``W_ab = β_a β_bᵀ − [a = b] K_a⁻¹`` of the second moments, one ``(n, n)``
    matrix per pair of outputs ``a <= b`` (``np.triu_indices(E)`` order), so that
    ``E[f_a f_b] = Σ_ij W_ab,ij Q_ab,ij`` (plus ``σ_f²`` for ``a = b``). They depend on the model
    only: computed once, they serve every step of a horizon (:func:`gp_moments_with_weights`)."""
    ia, ib = np.triu_indices(beta.shape[1])
    bt = beta.T
    weights = select(bt, ia)[:, :, None] * select(bt, ib)[:, None, :]
    if deterministic:
        return weights
    diag = jnp.asarray(ia == ib, dtype=weights.dtype)
    return weights - diag[:, None, None] * select(inv_gram, ia)


def gp_moments_with_weights(
    inputs: Any,
    beta: Any,
    pair_weights: Any,
    log_lengthscales: Any,
    log_signal_std: Any,
    m: Any,
    s: Any,
    deterministic: bool = False,
) -> tuple[Any, Any, Any]:
    """:func:`gp_moments` with the pair weights from :func:`gp_pair_weights` given."""
    d = inputs.shape[1]
    e = beta.shape[1]
    eye = jnp.eye(d)
    nu = inputs - m
    ell2 = jnp.exp(2.0 * log_lengthscales)
    log_sf2 = 2.0 * log_signal_std

    # First moments: t_a = (S + Λ_a)⁻¹ ν and |S Λ_a⁻¹ + I| = |S + Λ_a| / |Λ_a|.
    def first(l2: Any) -> tuple[Any, Any]:
        c = jnp.linalg.cholesky(s + l2[:, None] * eye)
        return c, jax.scipy.linalg.cho_solve((c, True), nu.T).T

    chol_a, t = batch_map(first, ell2)
    logdet_b = 2.0 * jnp.log(jnp.diagonal(chol_a, axis1=1, axis2=2)).sum(1) - jnp.log(ell2).sum(1)
    lb = jnp.exp(log_sf2[:, None] - 0.5 * logdet_b[:, None] - 0.5 * (nu[None] * t).sum(2)) * beta.T
    mean = lb.sum(1)
    cmat = jnp.einsum("end,en->de", t, lb)
    # Second moments of each pair (a, b), a <= b: R = S P + I with P = Λ_a⁻¹ + Λ_b⁻¹, through
    # B = P^½ S P^½ + I (symmetric): |R| = |B| and R⁻¹ S = P^-½ (I − B⁻¹) P^-½.
    ia, ib = np.triu_indices(e)
    zeta = nu[None] / ell2[:, None, :]
    logk = log_sf2[:, None] - 0.5 * (nu[None] * zeta).sum(2)
    ph = jnp.sqrt(1.0 / select(ell2, ia) + 1.0 / select(ell2, ib))

    def second(p: Any) -> tuple[Any, Any]:
        c = jnp.linalg.cholesky(s * p[:, None] * p[None, :] + eye)
        return c, jax.scipy.linalg.cho_solve((c, True), eye)

    chol, binv = batch_map(second, ph)
    logdet_r = 2.0 * jnp.log(jnp.diagonal(chol, axis1=1, axis2=2)).sum(1)
    tmat = (eye - binv) / ph[:, :, None] / ph[:, None, :]
    tmat = 0.5 * (tmat + jnp.swapaxes(tmat, 1, 2))
    za, zb = select(zeta, ia), select(zeta, ib)
    lka, lkb = select(logk, ia), select(logk, ib)
    zat = jnp.einsum("pnd,pde->pne", za, tmat)
    aa = (zat * za).sum(2)
    bq = (jnp.einsum("pnd,pde->pne", zb, tmat) * zb).sum(2)
    lq_a = lka + 0.5 * aa - 0.25 * logdet_r[:, None]
    lq_b = lkb + 0.5 * bq - 0.25 * logdet_r[:, None]
    lq = lq_a[:, :, None] + lq_b[:, None, :]
    q = jnp.exp(lq + jnp.einsum("pne,pme->pnm", zat, zb))
    # E[f_a f_b] = β_aᵀ Q β_b, plus for a = b the expected variance σ_f² − tr(K⁻¹ Q).
    vals = (q * pair_weights).sum((1, 2))
    diag = ia == ib
    if not deterministic:
        vals = vals + jnp.asarray(diag, dtype=vals.dtype) * jnp.exp(select(log_sf2, ia))
    # Scatter the pairs into the symmetric (E, E) matrix by constant 0/1 products (no scatter op).
    oa, ob = np.eye(e)[ia], np.eye(e)[ib]
    upper = jnp.einsum("pa,p,pb->ab", oa, jnp.where(diag, 0.5, 1.0) * vals, ob)
    ey2 = upper + upper.T
    cov = ey2 - jnp.outer(mean, mean)
    cov = 0.5 * (cov + cov.T)
    return mean, cov, cmat


def trig_moments(m: Any, s: Any, idx: tuple[int, ...], amplitude: Any = None) -> tuple[Any, Any, Any]:
    """Moments of ``[a_i sin x_i, a_i cos x_i]`` for the dimensions ``idx`` of ``x ~ N(m, s)``,
    interleaved ``(sin, cos)`` per index. Returns ``M (2k,)``, ``V (2k, 2k)``, ``C (D, 2k)``."""
    k = len(idx)
    ii = np.asarray(idx, dtype=np.intp)
    a = jnp.ones(k) if amplitude is None else jnp.asarray(amplitude) * jnp.ones(k)
    mi = select(m, ii)
    sii = select(select(s, ii, 0), ii, 1)
    dg = jnp.diagonal(sii)
    ex = jnp.exp(-0.5 * dg)
    msin, mcos = ex * jnp.sin(mi), ex * jnp.cos(mi)
    vsum = dg[:, None] + dg[None, :]
    em = jnp.exp(-0.5 * (vsum - 2.0 * sii))
    ep = jnp.exp(-0.5 * (vsum + 2.0 * sii))
    dm = mi[:, None] - mi[None, :]
    sm = mi[:, None] + mi[None, :]
    ss = 0.5 * (em * jnp.cos(dm) - ep * jnp.cos(sm)) - jnp.outer(msin, msin)
    cc = 0.5 * (em * jnp.cos(dm) + ep * jnp.cos(sm)) - jnp.outer(mcos, mcos)
    sc = 0.5 * (ep * jnp.sin(sm) + em * jnp.sin(dm)) - jnp.outer(msin, mcos)
    aa = jnp.outer(a, a)
    mean = jnp.stack([a * msin, a * mcos], axis=1).ravel()
    v = jnp.stack([jnp.stack([ss, sc], axis=2), jnp.stack([sc.T, cc], axis=2)], axis=1)
    v = v.reshape(2 * k, 2 * k) * jnp.repeat(jnp.repeat(aa, 2, 0), 2, 1)
    v = 0.5 * (v + v.T)
    d = m.shape[0]
    # C[i_j, 2j] = a_j E[cos], C[i_j, 2j + 1] = −a_j E[sin]: rows placed by a constant product.
    block = jnp.stack([jnp.diag(a * mcos), jnp.diag(-a * msin)], axis=2).reshape(k, 2 * k)
    place = np.zeros((d, k))
    place[ii, np.arange(k)] = 1.0
    c = jnp.asarray(place, dtype=block.dtype) @ block
    return mean, v, c


def sin_moments(m: Any, s: Any, amplitude: Any) -> tuple[Any, Any, Any]:
    """Moments of ``amplitude · sin(x)`` (elementwise) for ``x ~ N(m, s)``: the sine saturation
    of controls to ``|u| <= amplitude``. Returns ``M (F,)``, ``V (F, F)``, ``C (F, F)``."""
    f = m.shape[0]
    mean, v, c = trig_moments(m, s, tuple(range(f)), amplitude)
    return mean[0::2], v[0::2, 0::2], c[:, 0::2]


def saturating_cost_moments(m: Any, s: Any, target: Any, weight: Any) -> Any:
    """Expected saturating cost ``E[1 − exp(−½ (x − t)ᵀ W (x − t))]`` for ``x ~ N(m, s)``."""
    d = m.shape[0]
    a = jnp.eye(d) + s @ weight
    sw = jnp.linalg.solve(a.T, weight).T
    diff = m - target
    _, logdet = jnp.linalg.slogdet(a)
    return 1.0 - jnp.exp(-0.5 * logdet - 0.5 * diff @ sw @ diff)


def extend_joint(m: Any, s: Any, idx: Any, mean: Any, cov: Any, c: Any) -> tuple[Any, Any]:
    """The joint Gaussian of ``[x, y]`` where ``y`` came out of an operator applied to ``x[idx]``
    with moments ``(mean, cov, c)``."""
    cross = select(s, idx, 1) @ c
    top = jnp.concatenate([s, cross], axis=1)
    bottom = jnp.concatenate([cross.T, cov], axis=1)
    return jnp.concatenate([m, mean]), jnp.concatenate([top, bottom], axis=0)
