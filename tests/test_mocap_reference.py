"""The Rust cleaning against an independent numpy/scipy implementation of the same method."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))

from mocap_reference import clean_reference

from clothfold.mocap import clean
from clothfold.mocap.capture import capture
from clothfold.mocap.towel import TowelMotionConfig, towel_motion


def test_core_agrees_with_the_numpy_version() -> None:
    m = towel_motion(TowelMotionConfig(duration=2.5, max_curvature=5.0), seed=3)
    cap = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, seed=13)
    ref, source, failures = clean_reference(cap.recording.points)
    got = clean(cap.recording, methods=("edge",))
    np.testing.assert_array_equal(source, got.source)
    assert failures == got.report.edge_failures
    assert np.array_equal(np.isnan(ref), np.isnan(got.recording.points))
    np.testing.assert_allclose(got.recording.points, ref, atol=1e-10, equal_nan=True)
