"""Shared fixtures and strategies for the test suite."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation


def towel_ring(
    width: float = 0.9, height: float = 0.5, per_side: tuple[int, int] = (9, 5), bend: float = 0.06
) -> np.ndarray:
    """Edge markers of a towel (ring order from corner 0, corners included), gently draped."""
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
) -> np.ndarray:
    """Edge markers of a towel whose part beyond ``fold * height`` is lifted by ``angle`` about the
    fold line, as at the end of a momentum fold: a shape with no rigid symmetry of its own."""
    ring = towel_ring(width, height, bend=0.0)
    y0 = fold * height
    lifted = ring[:, 1] > y0
    dy = ring[lifted, 1] - y0
    ring[lifted, 1] = y0 + dy * np.cos(angle)
    ring[lifted, 2] = dy * np.sin(angle)
    return ring


def random_rigid(rng: np.random.Generator, max_angle: float = np.pi, max_shift: float = 1.0) -> np.ndarray:
    """A random proper rigid transform as a 4 x 4 matrix."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(0.0, max_angle)
    m = np.eye(4)
    m[:3, :3] = Rotation.from_rotvec(angle * axis).as_matrix()
    m[:3, 3] = rng.uniform(-max_shift, max_shift, 3)
    return m


def apply(m: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Applies a 4 x 4 rigid transform to (..., 3) points."""
    return points @ m[:3, :3].T + m[:3, 3]


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
