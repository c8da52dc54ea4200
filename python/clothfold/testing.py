"""Synthetic towel shapes and rigid motions for tests, benchmarks and examples.

The shapes follow the marker conventions of ``docs/conventions.md``: 28 markers in ring order
from corner 0, corners at ring indices 0, 9, 14, 23 for the default 9 and 5 spacings a side.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["TOWEL_CORNERS", "apply_transform", "folded_towel", "random_final", "random_rigid", "towel_ring"]

#: Ring indices of the corners of the default 28-marker towel.
TOWEL_CORNERS = (0, 9, 14, 23)


def towel_ring(
    width: float = 0.9, height: float = 0.5, per_side: tuple[int, int] = (9, 5), bend: float = 0.06
) -> NDArray[np.float64]:
    """Edge markers of a towel (ring order from corner 0, corners included), gently draped:
    ``z = bend sin(pi x / width) + 0.3 bend y``."""
    corners = np.array([[0, 0], [width, 0], [width, height], [0, height], [0, 0]], dtype=float)
    counts = [per_side[0], per_side[1], per_side[0], per_side[1]]
    xy = np.concatenate(
        [
            corners[e] + np.linspace(0, 1, counts[e], endpoint=False)[:, None] * (corners[e + 1] - corners[e])
            for e in range(4)
        ]
    )
    z = bend * np.sin(np.pi * xy[:, 0] / width) + 0.3 * bend * xy[:, 1]
    return np.column_stack([xy, z])


def folded_towel(
    width: float = 0.9, height: float = 0.5, fold: float = 0.5, angle: float = np.radians(80)
) -> NDArray[np.float64]:
    """Edge markers of a towel whose part beyond ``fold * height`` is lifted by ``angle`` about the
    fold line, as at the end of a momentum fold: a shape with no rigid symmetry unless
    ``fold = 0.5``."""
    ring = towel_ring(width, height, bend=0.0)
    y0 = fold * height
    lifted = ring[:, 1] > y0
    dy = ring[lifted, 1] - y0
    ring[lifted, 1] = y0 + dy * np.cos(angle)
    ring[lifted, 2] = dy * np.sin(angle)
    return ring


def random_final(rng: np.random.Generator, aspects: tuple[float, float] = (1.0, 2.0)) -> NDArray[np.float64]:
    """A towel's final frame as the reward sees one: a rectangle 0.35-0.5 m high and ``aspect``
    times as wide (uniform in ``aspects``), its 28 markers spread over the sides in proportion to
    their lengths, flat, sagging, partly folded or with wavy edges (one of the four at random),
    turned by a random yaw, shifted up to 0.2 m on the table, with 1 mm capture noise."""
    height = rng.uniform(0.35, 0.5)
    width = height * rng.uniform(*aspects)
    along = int(np.clip(round(14 * width / (width + height)), 2, 12))
    ring = towel_ring(width, height, per_side=(along, 14 - along), bend=0.0)
    x, y = ring[:, 0], ring[:, 1]
    kind = rng.integers(4)
    if kind == 1:
        across = np.maximum(np.sin(np.pi * y / height), 0.3)
        ring[:, 2] = -rng.uniform(0.02, 0.1) * np.sin(np.pi * x / width) * across
    elif kind == 2:
        y0, angle = rng.uniform(0.2, 0.5) * height, rng.uniform(0.3, 2.8)
        up = y > y0
        ring[up, 1] = y0 + (y[up] - y0) * np.cos(angle)
        ring[up, 2] = (y[up] - y0) * np.sin(angle)
    elif kind == 3:
        s = np.arange(28) / 28
        ring[:, 2] = rng.uniform(0.005, 0.02) * np.sin(2 * np.pi * rng.uniform(2, 6) * s + rng.uniform(0, 2 * np.pi))
    m = np.eye(4)
    m[:3, :3] = Rotation.from_euler("z", rng.uniform(0, 2 * np.pi)).as_matrix()
    m[:3, 3] = [*rng.uniform(-0.2, 0.2, 2), 0.0]
    return apply_transform(m, ring) + rng.normal(0, 1e-3, ring.shape)


def random_rigid(rng: np.random.Generator, max_angle: float = np.pi, max_shift: float = 1.0) -> NDArray[np.float64]:
    """A random proper rigid transform (4 x 4): uniform axis, angle uniform in [0, max_angle],
    translation uniform in [-max_shift, max_shift]^3."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    m = np.eye(4)
    m[:3, :3] = Rotation.from_rotvec(rng.uniform(0.0, max_angle) * axis).as_matrix()
    m[:3, 3] = rng.uniform(-max_shift, max_shift, 3)
    return m


def apply_transform(m: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Applies a 4 x 4 rigid transform to ``(..., 3)`` points."""
    return points @ m[:3, :3].T + m[:3, 3]
