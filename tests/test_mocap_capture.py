"""The simulated optical capture: line of sight against an independent ray cast, faults, seeds."""

from __future__ import annotations

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError, ShapeError
from clothfold.mocap.capture import CaptureConfig, camera_ring, capture, visible_cameras
from clothfold.mocap.towel import TowelMotionConfig, towel_motion


def _seen_reference(origin, cams, verts, tris, clearance):
    """Line of sight by plain geometry: intersect each segment with each triangle's plane and
    test the hit point with barycentric coordinates (not Möller–Trumbore)."""
    out = np.ones((origin.shape[0], cams.shape[0]), dtype=bool)
    for i, o in enumerate(origin):
        for j, c in enumerate(cams):
            d = c - o
            length = np.linalg.norm(d)
            d = d / length
            for a, b, cc in verts[tris]:
                n = np.cross(b - a, cc - a)
                den = n @ d
                if abs(den) < 1e-14:
                    continue
                t = n @ (a - o) / den
                if not (clearance < t < length):
                    continue
                p = o + t * d
                v0, v1, v2 = b - a, cc - a, p - a
                d00, d01, d11, d20, d21 = v0 @ v0, v0 @ v1, v1 @ v1, v2 @ v0, v2 @ v1
                den2 = d00 * d11 - d01 * d01
                v = (d11 * d20 - d01 * d21) / den2
                w = (d00 * d21 - d01 * d20) / den2
                if v >= 0 and w >= 0 and v + w <= 1:
                    out[i, j] = False
                    break
    return out


def test_line_of_sight_matches_a_reference(rng: np.random.Generator) -> None:
    m = towel_motion(TowelMotionConfig(duration=0.1, max_curvature=8.0), seed=1)
    cams = camera_ring(CaptureConfig())
    f = 6
    origin = m.markers[f] + rng.normal(0, 0.01, m.markers[f].shape)
    got = visible_cameras(origin[None], cams, m.vertices[f : f + 1], m.triangles, 0.0)[0]
    ref = _seen_reference(origin, cams, m.vertices[f], m.triangles, 0.0)
    assert (got != ref).sum() <= 1  # a ray grazing a triangle edge may go either way
    assert (~ref).sum() > 0


def test_faults_follow_the_config() -> None:
    m = towel_motion(TowelMotionConfig(duration=2.0, max_curvature=5.0), seed=3)
    quiet = CaptureConfig(noise=0.0, ghost_rate=0.0, dropout_rate=0.0, one_sided=False)
    cap = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, config=quiet, seed=0)
    assert cap.n_ghosts == 0 and not cap.dropped.any()
    rec = cap.recording
    present = ~np.isnan(rec.points[..., 0])
    assert np.array_equal(present.sum(1), (~cap.missing).sum(1))
    rows, slots = np.nonzero(cap.slot_marker >= 0)
    np.testing.assert_array_equal(rec.points[rows, slots], m.markers[rows, cap.slot_marker[rows, slots]])
    noisy = capture(m.times, m.markers, config=CaptureConfig(ghost_rate=0.0, dropout_rate=0.0), seed=0)
    err = noisy.recording.points[:, :28] - m.markers[np.arange(m.times.size)[:, None], noisy.slot_marker[:, :28]]
    assert err.std() == pytest.approx(0.0005, rel=0.05)
    ghosty = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, seed=1)
    g = ghosty.slot_marker == -1
    assert g.sum() == ghosty.n_ghosts > 0 and not g[0].any()
    rows, slots = np.nonzero(g)
    d = np.linalg.norm(ghosty.recording.points[rows, slots][:, None] - m.markers[rows], axis=2).min(1)
    assert d.min() >= CaptureConfig().ghost_clearance


def test_capture_bad_input() -> None:
    with pytest.raises(ShapeError):
        capture(np.arange(3.0), np.zeros((3, 2)))
    with pytest.raises(InvalidArgumentError):
        capture(np.arange(3.0), np.full((3, 2, 3), np.nan))
    with pytest.raises(InvalidArgumentError):
        capture(np.arange(3.0), np.zeros((3, 2, 3)), vertices=np.zeros((3, 4, 3)))
    with pytest.raises(ShapeError):
        capture(np.arange(3.0), np.zeros((3, 2, 3)), vertices=np.zeros((3, 4, 3)), triangles=[[0, 1, 9]])
