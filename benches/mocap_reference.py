"""A straightforward numpy/scipy version of the cleaning method, the peer of the Rust core in
``make bench`` and an independent check of it in the tests.

Same method, written the obvious way: per frame, gated distances with ``scipy.spatial.distance
.cdist`` and the assignment by ``scipy.optimize.linear_sum_assignment``; per frame and edge, the
plane by ``numpy.linalg.svd``, coordinates by ``numpy.linalg.qr``, the cubic by ``numpy.linalg.
lstsq`` on ``numpy.vander``, arc-length placement by Gauss-Legendre quadrature and Newton steps.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

__all__ = ["clean_reference", "fill_edges_reference", "track_reference"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(5)


def _kabsch(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ca, cb = a.mean(0), b.mean(0)
    u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return r, cb - r @ ca


def _assign(pred: np.ndarray, gate: np.ndarray, pts: np.ndarray, active: np.ndarray) -> dict[int, int]:
    ok = np.flatnonzero(active)
    if ok.size == 0 or pts.shape[0] == 0:
        return {}
    d = cdist(pred[ok], pts)
    inside = d <= gate[ok, None]
    # Unmatched marker costs its gate: a pair inside the gate always beats leaving both alone.
    big = 1e6 * max(1.0, float(gate.max()))
    cost = np.where(inside, d, big)
    dummy = np.full((ok.size, ok.size), big)
    np.fill_diagonal(dummy, gate[ok])
    rows, cols = linear_sum_assignment(np.hstack([cost, dummy]))
    return {int(ok[r]): int(c) for r, c in zip(rows, cols, strict=True) if c < pts.shape[0] and inside[r, c]}


def track_reference(raw: np.ndarray, k: int, max_jump=0.01, gate_growth=0.5, max_gate=0.05):
    """Labels raw ``(T, P, 3)`` points: ``(points (T, K, 3), source (T, K))``."""
    t_n, _, _ = raw.shape
    present0 = np.flatnonzero(~np.isnan(raw[0, :, 0]))
    assert present0.size == k
    out = np.full((t_n, k, 3), np.nan)
    source = np.full((t_n, k), -1)
    out[0] = raw[0, present0]
    source[0] = present0
    last, last_frame, vel = out[0].copy(), np.zeros(k, dtype=int), np.zeros((k, 3))
    for t in range(1, t_n):
        slots = np.flatnonzero(~np.isnan(raw[t, :, 0]))
        pts = raw[t, slots]
        recent = last_frame == t - 1
        found = _assign(last + vel, np.full(k, max_jump), pts, recent)
        back = ~recent
        if back.any():
            free = np.setdiff1d(np.arange(slots.size), list(found.values()))
            age = t - last_frame
            gate = np.minimum(max_jump * (1 + gate_growth * (age - 1)), max(max_gate, max_jump))
            pred = last.copy()
            for m in np.flatnonzero(back):
                then = out[last_frame[m]]
                cand = [j for j in found if j != m and not np.isnan(then[j, 0])]
                if not cand:
                    continue
                dist = np.linalg.norm(then[cand] - last[m], axis=1)
                near = [cand[i] for i in np.argsort(dist, kind="stable")[:6]]
                old, new = then[near], pts[[found[j] for j in near]]
                if len(near) >= 3:
                    r, s = _kabsch(old, new)
                    pred[m] = r @ last[m] + s
                else:
                    pred[m] = last[m] + (new - old).mean(0)
            more = _assign(pred, gate, pts[free], back)
            found.update({m: int(free[i]) for m, i in more.items()})
        for m, i in found.items():
            p = pts[i]
            vel[m] = p - last[m] if last_frame[m] == t - 1 else 0.0
            last[m], last_frame[m] = p, t
            out[t, m], source[t, m] = p, slots[i]
    return out, source


def _rebuild(present: list[tuple[int, np.ndarray]], missing: list[int]) -> list[np.ndarray] | None:
    pos = np.array([j for j, _ in present], dtype=float)
    p = np.array([q for _, q in present])
    if len(p) < 4:
        return None
    c = p.mean(0)
    u, _s, _ = np.linalg.svd((p - c).T)
    along, across = u[:, 0], u[:, 1]
    if along @ (p[-1] - p[0]) < 0:
        along = -along
    normal = np.cross(along, across)
    q, r = np.linalg.qr(np.column_stack([along, across]))
    xy = np.linalg.solve(r, q.T @ (p - c).T).T
    w = (p - c) @ normal
    if np.any(np.diff(xy[:, 0]) <= 0):
        return None
    x0, h = (xy[0, 0] + xy[-1, 0]) / 2, (xy[-1, 0] - xy[0, 0]) / 2
    xi = (xy[:, 0] - x0) / h
    v = np.vander(xi, 4, increasing=True)
    cy = np.linalg.lstsq(v, xy[:, 1] / h, rcond=None)[0]
    cw = np.linalg.lstsq(v, w / h, rcond=None)[0]
    dy, dw = np.polynomial.polynomial.polyder(cy), np.polynomial.polynomial.polyder(cw)

    def speed(x):
        return np.sqrt(1 + np.polynomial.polynomial.polyval(x, dy) ** 2 + np.polynomial.polynomial.polyval(x, dw) ** 2)

    def arc(a, b):
        m, half = (a + b) / 2, (b - a) / 2
        return half * np.sum(_GL_W * speed(m + half * _GL_X))

    s_at = np.array([arc(xi[0], x) for x in xi])
    spacing = s_at[-1] / (pos[-1] - pos[0])
    x_spacing = (xi[-1] - xi[0]) / (pos[-1] - pos[0])
    out = []
    for j in missing:
        b = np.searchsorted(pos, j, side="right")
        if 0 < b < len(pos):
            f = (j - pos[b - 1]) / (pos[b] - pos[b - 1])
            target, x = s_at[b - 1] + f * (s_at[b] - s_at[b - 1]), xi[b - 1] + f * (xi[b] - xi[b - 1])
        elif b == 0:
            target, x = (j - pos[0]) * spacing, xi[0] + (j - pos[0]) * x_spacing
        else:
            target, x = s_at[-1] + (j - pos[-1]) * spacing, xi[-1] + (j - pos[-1]) * x_spacing
        for _ in range(8):
            step = (arc(xi[0], x) - target) / speed(x)
            x = float(np.clip(x - step, -4, 4))
            if abs(step) < 1e-12:
                break
        y, ww = np.polynomial.polynomial.polyval(x, cy), np.polynomial.polynomial.polyval(x, cw)
        out.append(c + along * (x * h + x0) + across * (y * h) + normal * (ww * h))
    return out


def fill_edges_reference(
    points: np.ndarray, corners=(0, 9, 14, 23), max_extrapolation: int = 1
) -> tuple[np.ndarray, int]:
    """The paper's per-edge reconstruction of ring-ordered ``(T, K, 3)``: (points, failures).
    Markers more than ``max_extrapolation`` positions beyond the edge's present ones are skipped."""
    t_n, k, _ = points.shape
    out = points.copy()
    ends = [*corners[1:], k]
    edges = [[r % k for r in range(a, b + 1)] for a, b in zip(corners, ends, strict=True)]
    failures = 0
    for t in range(t_n):
        ok = ~np.isnan(points[t, :, 0])
        if ok.all():
            continue
        acc, cnt = np.zeros((k, 3)), np.zeros(k)
        for e in edges:
            miss = [j for j, r in enumerate(e) if not ok[r]]
            if not miss:
                continue
            present = [j for j, r in enumerate(e) if ok[r]]
            if present:
                lo, hi = present[0] - max_extrapolation, present[-1] + max_extrapolation
                miss = [j for j in miss if lo <= j <= hi]
            got = _rebuild([(j, points[t, e[j]]) for j in present], miss)
            if got is None:
                failures += 1
                continue
            for j, p in zip(miss, got, strict=True):
                acc[e[j]] += p
                cnt[e[j]] += 1
        out[t, cnt > 0] = acc[cnt > 0] / cnt[cnt > 0, None]
    return out, failures


def clean_reference(raw: np.ndarray, k: int = 28) -> tuple[np.ndarray, np.ndarray, int]:
    """Tracking, ring order from the given corners (the capture's ring) and the edge fill."""
    from clothfold.mocap import towel_edges

    pts, source = track_reference(raw, k)
    order, corners = towel_edges(pts[0])
    filled, failures = fill_edges_reference(pts[:, order], tuple(corners))
    return filled, source[:, order], failures
