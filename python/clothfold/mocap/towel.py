"""An analytic towel motion for tests and examples: a smoothly moving, bending sheet.

Until the cloth simulator's motions are in, this stands in for ground-truth marker paths: a
``0.9 x 0.5`` m sheet as a grid mesh, rolled about its long axis with a curvature that varies in
time (an isometric bend, so edge lengths are kept), gently waved along the long axis, and moved
rigidly along a smooth path. The 28 edge markers sit on grid vertices in ring order
(``docs/conventions.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError

__all__ = ["TowelMotion", "TowelMotionConfig", "towel_motion"]


@dataclass(frozen=True)
class TowelMotionConfig:
    """Shape and motion of the analytic towel."""

    width: float = 0.9
    height: float = 0.5
    spacing: tuple[int, int] = (9, 5)  #: marker spacings along the two sides
    subdivisions: int = 2  #: grid cells per marker spacing
    duration: float = 5.0
    rate: float = 120.0
    max_curvature: float = 5.0  #: rad/m of the roll about the long axis
    wave: float = 0.03  #: amplitude (m) of the wave along the long axis
    speed: float = 0.6  #: rough peak speed (m/s) of the rigid motion


@dataclass(frozen=True, eq=False)
class TowelMotion:
    """Ground truth: ``times (T,)``, mesh ``vertices (T, N, 3)``, ``triangles (F, 3)``, the
    markers' vertex indices ``(K,)`` in ring order and their paths ``markers (T, K, 3)``."""

    times: NDArray[np.float64]
    vertices: NDArray[np.float64]
    triangles: NDArray[np.int64]
    marker_vertices: NDArray[np.int64]
    markers: NDArray[np.float64]
    corners: tuple[int, int, int, int]


def _ring_vertices(nx: int, ny: int, sub: int, spacing: tuple[int, int]) -> NDArray[np.int64]:
    nw, nh = spacing
    idx = lambda i, j: j * nx + i  # noqa: E731
    ring = [idx(sub * a, 0) for a in range(nw)]
    ring += [idx(nx - 1, sub * b) for b in range(nh)]
    ring += [idx(nx - 1 - sub * a, ny - 1) for a in range(nw)]
    ring += [idx(0, ny - 1 - sub * b) for b in range(nh)]
    return np.array(ring, dtype=np.int64)


def towel_motion(config: TowelMotionConfig | None = None, *, seed: int = 0) -> TowelMotion:
    """The analytic towel motion; ``seed`` varies its phases and path (same seed, same motion)."""
    c = config or TowelMotionConfig()
    if c.duration <= 0 or c.rate <= 0:
        raise InvalidArgumentError("config: duration and rate must be > 0", "config")
    rng = np.random.default_rng(seed)
    nw, nh = c.spacing
    sub = c.subdivisions
    nx, ny = nw * sub + 1, nh * sub + 1
    u, v = np.meshgrid(np.linspace(0, c.width, nx), np.linspace(0, c.height, ny))
    u, v = u.ravel(), v.ravel()
    cells = [
        (j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i)
        for j in range(ny - 1)
        for i in range(nx - 1)
    ]
    tri = np.array([t for a, b, cc, d in cells for t in ((a, b, cc), (a, cc, d))], dtype=np.int64)
    times = np.arange(round(c.duration * c.rate) + 1) / c.rate
    ph = rng.uniform(0, 2 * np.pi, 6)
    tau = times / c.duration
    # Curvature of the roll about the long axis: rises and falls twice over the motion.
    kappa = c.max_curvature * np.sin(np.pi * tau) ** 2 * (0.6 + 0.4 * np.sin(2 * np.pi * tau + ph[0]))
    verts = np.empty((times.size, u.size, 3))
    for f, t in enumerate(times):
        k = kappa[f]
        vc = v - c.height / 2
        if abs(k) < 1e-9:
            y, z = vc, np.zeros_like(vc)
        else:
            y, z = np.sin(k * vc) / k, (1 - np.cos(k * vc)) / k
        z = z + c.wave * np.sin(np.pi * u / c.width) * np.sin(3 * t + ph[1]) * np.sin(np.pi * tau[f])
        local = np.column_stack([u - c.width / 2, y, z])
        a = 0.5 * np.sin(0.9 * t + ph[2])
        b = 0.35 * np.sin(0.7 * t + ph[3])
        g = 0.3 * np.sin(0.5 * t + ph[4])
        rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
        ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
        rz = np.array([[np.cos(g), -np.sin(g), 0], [np.sin(g), np.cos(g), 0], [0, 0, 1]])
        shift = np.array(
            [c.speed * 0.5 * np.sin(1.1 * t + ph[5]), c.speed * 0.3 * np.sin(0.8 * t), 1.2 + 0.15 * np.sin(1.3 * t)]
        )
        verts[f] = local @ (rz @ ry @ rx).T + shift
    ring = _ring_vertices(nx, ny, sub, c.spacing)
    corners = (0, nw, nw + nh, 2 * nw + nh)
    return TowelMotion(times, verts, tri, ring, np.ascontiguousarray(verts[:, ring]), corners)
