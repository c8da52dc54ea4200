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

from clothfold.learn._jax import jax, jnp

__all__ = ["extend_joint", "gp_moments", "saturating_cost_moments", "sin_moments", "trig_moments"]


def _spd_solve(a: Any, b: Any) -> Any:
    return jax.scipy.linalg.cho_solve((jnp.linalg.cholesky(a), True), b)


def _logdet_pd(a: Any) -> Any:
    return 2.0 * jnp.log(jnp.diagonal(jnp.linalg.cholesky(a), axis1=-2, axis2=-1)).sum(-1)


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
    """
    d = inputs.shape[1]
    e = beta.shape[1]
    eye = jnp.eye(d)
    nu = inputs - m
    ell = jnp.exp(log_lengthscales)
    ell2 = ell**2
    sf2 = jnp.exp(2.0 * log_signal_std)
    means, cs = [], []
    for a in range(e):
        t = _spd_solve(s + jnp.diag(ell2[a]), nu.T).T
        b = (s / ell[a][:, None]) / ell[a][None, :] + eye
        c = sf2[a] * jnp.exp(-0.5 * _logdet_pd(b))
        lb = jnp.exp(-0.5 * (nu * t).sum(1)) * beta[:, a] * c
        means.append(lb.sum())
        cs.append(t.T @ lb)
    mean = jnp.stack(means)
    cmat = jnp.stack(cs, axis=1)
    zeta = [nu / ell2[a] for a in range(e)]
    logk = [jnp.log(sf2[a]) - 0.5 * (nu * zeta[a]).sum(1) for a in range(e)]
    second = [[None] * e for _ in range(e)]
    for a in range(e):
        for bb in range(a, e):
            # R = S P + I with P = Λ_a⁻¹ + Λ_b⁻¹; through B = P^½ S P^½ + I (symmetric):
            # |R| = |B| and R⁻¹ S = P^-½ (I − B⁻¹) P^-½.
            ph = jnp.sqrt(1.0 / ell2[a] + 1.0 / ell2[bb])
            chol = jnp.linalg.cholesky((s * ph[:, None]) * ph[None, :] + eye)
            logdet_r = 2.0 * jnp.log(jnp.diag(chol)).sum()
            binv = jax.scipy.linalg.cho_solve((chol, True), eye)
            tmat = (eye - binv) / ph[:, None] / ph[None, :]
            tmat = 0.5 * (tmat + tmat.T)
            za, zb = zeta[a], zeta[bb]
            aa = ((za @ tmat) * za).sum(1)
            bq = ((zb @ tmat) * zb).sum(1)
            ab = za @ tmat @ zb.T
            q = jnp.exp(logk[a][:, None] + logk[bb][None, :] + 0.5 * (aa[:, None] + bq[None, :]) + ab - 0.5 * logdet_r)
            val = beta[:, a] @ q @ beta[:, bb]
            if a == bb and not deterministic:
                val = val + sf2[a] - (inv_gram[a] * q).sum()
            second[a][bb] = val
            second[bb][a] = val
    ey2 = jnp.stack([jnp.stack(row) for row in second])
    cov = ey2 - jnp.outer(mean, mean)
    cov = 0.5 * (cov + cov.T)
    return mean, cov, cmat


def trig_moments(m: Any, s: Any, idx: tuple[int, ...], amplitude: Any = None) -> tuple[Any, Any, Any]:
    """Moments of ``[a_i sin x_i, a_i cos x_i]`` for the dimensions ``idx`` of ``x ~ N(m, s)``,
    interleaved ``(sin, cos)`` per index. Returns ``M (2k,)``, ``V (2k, 2k)``, ``C (D, 2k)``."""
    k = len(idx)
    ii = jnp.asarray(idx)
    a = jnp.ones(k) if amplitude is None else jnp.asarray(amplitude) * jnp.ones(k)
    mi = m[ii]
    sii = s[ii][:, ii]
    dg = jnp.diag(sii)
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
    c = jnp.zeros((d, 2 * k))
    c = c.at[ii, 2 * jnp.arange(k)].set(a * mcos)
    c = c.at[ii, 2 * jnp.arange(k) + 1].set(-a * msin)
    return mean, v, c


def sin_moments(m: Any, s: Any, amplitude: Any) -> tuple[Any, Any, Any]:
    """Moments of ``amplitude · sin(x)`` (elementwise) for ``x ~ N(m, s)``: the sine saturation
    of controls to ``|u| <= amplitude``. Returns ``M (F,)``, ``V (F, F)``, ``C (F, F)``."""
    f = m.shape[0]
    mean, v, c = trig_moments(m, s, tuple(range(f)), amplitude)
    sin_cols = 2 * jnp.arange(f)
    return mean[sin_cols], v[sin_cols][:, sin_cols], c[:, sin_cols]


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
    cross = s[:, idx] @ c
    top = jnp.concatenate([s, cross], axis=1)
    bottom = jnp.concatenate([cross.T, cov], axis=1)
    return jnp.concatenate([m, mean]), jnp.concatenate([top, bottom], axis=0)
