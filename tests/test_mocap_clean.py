"""Cleaning against the ground truth of simulated captures, each step, and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.exceptions import InvalidArgumentError, ShapeError
from clothfold.mocap import (
    Recording,
    clean,
    fill_edges,
    fill_pca,
    fill_spline,
    initial_methods,
    towel_edges,
    track_markers,
)
from clothfold.mocap.capture import capture, score
from clothfold.mocap.towel import TowelMotionConfig, towel_motion


@pytest.fixture(scope="module")
def occluded_capture():
    """A towel rolled up to 5 rad/m, filmed by 8 cameras: cloth occlusions, dropouts, ghosts."""
    m = towel_motion(TowelMotionConfig(max_curvature=5.0), seed=3)
    cap = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, seed=13)
    return m, cap


def test_capture_has_the_faults_it_is_meant_to_test(occluded_capture) -> None:
    _, cap = occluded_capture
    assert cap.occluded.sum() > 50 and cap.dropped.sum() > 50 and cap.n_ghosts > 10


def test_ghosts_removed_labels_kept_gaps_rebuilt(occluded_capture) -> None:
    _, cap = occluded_capture
    c = clean(cap.recording)
    s = score(cap, c.source, c.recording.points, c.methods)
    assert s.ghosts_kept == 0 and s.ghosts_removed_fraction == 1.0
    assert s.true_removed == 0
    assert s.label_swaps == 0
    assert s.unfilled == 0
    assert s.fill_errors.size == cap.missing.sum()
    assert np.median(s.fill_errors) <= 3e-3
    assert np.percentile(s.fill_errors, 95) <= 10e-3
    assert c.report.ghosts_removed == cap.n_ghosts
    # Observed samples are the raw points, untouched.
    obs = c.methods == 0
    rows = np.nonzero(obs)
    np.testing.assert_array_equal(c.recording.points[obs], cap.recording.points[rows[0], c.source[obs]])


def test_paper_order_uses_the_edge_reconstruction(occluded_capture) -> None:
    _, cap = occluded_capture
    c = clean(cap.recording, methods=("edge",))
    s = score(cap, c.source, c.recording.points, c.methods)
    assert c.report.samples_by_method["edge"] > 0
    assert c.report.edge_attempts >= c.report.edge_failures
    # The paper's method alone: accurate for most samples, worse in the curled frames.
    assert np.median(s.fill_errors) <= 3e-3


def test_report_lists_gaps_and_serialises(occluded_capture) -> None:
    _, cap = occluded_capture
    c = clean(cap.recording)
    d = json.loads(json.dumps(c.report.to_dict()))
    total = sum(g["length"] for g in d["gaps"])
    assert total == int((c.source < 0).sum())
    assert all(sum(g["filled_by"].values()) == g["length"] for g in d["gaps"])
    assert d["ghosts_removed"] == cap.n_ghosts
    assert d["corners"] == [0, 9, 14, 23]


def test_same_seed_same_capture_and_cleaning() -> None:
    m = towel_motion(TowelMotionConfig(duration=1.0), seed=5)
    a = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, seed=9)
    b = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, seed=9)
    np.testing.assert_array_equal(a.recording.points, b.recording.points)
    ca, cb = clean(a.recording), clean(b.recording)
    np.testing.assert_array_equal(ca.recording.points, cb.recording.points)


def test_steps_one_by_one_match_the_pipeline() -> None:
    m = towel_motion(TowelMotionConfig(duration=1.5), seed=2)
    cap = capture(m.times, m.markers, vertices=m.vertices, triangles=m.triangles, seed=4)
    labelled, _source, ghosts = track_markers(cap.recording)
    assert ghosts.sum() == cap.n_ghosts
    order, corners = towel_edges(labelled.points[0])
    assert corners == [0, 9, 14, 23]
    ring = labelled.points[:, order]
    pts, methods, _n = fill_spline(labelled.times, ring, degree=3, context=4, max_gap=12)
    pts, methods, _ = fill_pca(pts, methods)
    pts, methods, _, _ = fill_edges(pts, methods, corners=corners)
    full = clean(cap.recording)
    np.testing.assert_array_equal(pts, full.recording.points)
    np.testing.assert_array_equal(methods, full.methods)


def _moving_cloud(rng: np.random.Generator, t: int, k: int) -> np.ndarray:
    base = rng.uniform(-0.5, 0.5, (k, 3))
    # Markers at least 5 cm apart so the ε = 1 cm test is unambiguous.
    while k > 1 and np.min(np.linalg.norm(base[:, None] - base[None], axis=2) + np.eye(k)) < 0.05:
        base = rng.uniform(-0.5, 0.5, (k, 3))
    drift = np.cumsum(rng.normal(0, 0.001, (t, 1, 3)), axis=0)
    return base[None] + drift


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 40), st.integers(1, 12), st.integers(0, 2**31), st.floats(0.0, 0.3))
def test_tracking_recovers_labels_of_shuffled_frames(t: int, k: int, seed: int, drop: float) -> None:
    rng = np.random.default_rng(seed)
    truth = _moving_cloud(rng, t, k)
    present = rng.random((t, k)) >= drop
    present[0] = True
    slots = k + 2
    raw = np.full((t, slots, 3), np.nan)
    who = np.full((t, slots), -1)
    for f in range(t):
        ids = np.flatnonzero(present[f])
        pts = truth[f, ids]
        if f > 0:  # one far ghost per frame
            pts = np.vstack([pts, truth[f].mean(0) + [3.0, 0, 0]])
            ids = np.append(ids, -1)
        perm = rng.permutation(len(ids))
        raw[f, : len(ids)] = pts[perm]
        who[f, : len(ids)] = ids[perm]
    _rec, source, ghosts = track_markers(Recording(np.arange(t) / 120, raw), n_markers=k)
    true_of = who[0, source[0]]
    got = np.where(source >= 0, who[np.arange(t)[:, None], np.maximum(source, 0)], -2)
    assert np.all((got == true_of[None]) | (got == -2))
    assert np.array_equal(got >= 0, present[:, true_of])
    assert ghosts[1:].sum() == t - 1


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 12), st.sampled_from([3, 5]))
def test_spline_fill_is_exact_on_polynomials(seed: int, gap: int, degree: int) -> None:
    rng = np.random.default_rng(seed)
    times = np.sort(rng.uniform(0, 1, 40)) + np.arange(40)
    c = rng.normal(size=(degree + 1, 3))
    tt = (times - times.mean()) / times.std()
    pts = np.stack([np.polyval(c[:, i], tt) for i in range(3)], axis=1)[:, None, :]
    holed = pts.copy()
    holed[10 : 10 + gap] = np.nan
    out, methods, n = fill_spline(times, holed, degree=degree, context=6)
    assert n == gap
    np.testing.assert_allclose(out, pts, atol=1e-7 * (1 + np.abs(pts).max()))
    assert np.all(methods[10 : 10 + gap] == 2)


def test_edge_fill_against_a_circle(rng: np.random.Generator) -> None:
    # A flat ring whose long edges bow as arcs of a circle of radius 3 m (sag 3.4 cm): the
    # reconstruction should fall on the arc within a fraction of a millimetre.
    m = towel_motion(TowelMotionConfig(duration=0.05, max_curvature=0.0, wave=0.0))
    ring = m.markers[:1].copy()
    r = 3.0
    for e in (range(0, 10), range(14, 24)):
        idx = np.array(list(e))
        x = ring[0, idx, 0]
        ring[0, idx, 2] += r - np.sqrt(r**2 - x**2)
    holed = ring.copy()
    holed[0, [3, 5]] = np.nan
    out, _methods, failures, attempts = fill_edges(holed)
    assert failures == 0 and attempts == 1
    assert np.max(np.linalg.norm(out[0, [3, 5]] - ring[0, [3, 5]], axis=1)) < 1e-3


def test_pca_fill_needs_complete_frames() -> None:
    pts = np.zeros((30, 3, 3)) + np.arange(30)[:, None, None] * 0.01
    pts[:, 1] += 0.1
    pts[5:25, 0] = np.nan
    out, _, n = fill_pca(pts, min_complete=20)
    assert n == 0 and np.isnan(out[5:25, 0]).all()
    out, _methods, n = fill_pca(pts, min_complete=5)
    assert n == 20
    np.testing.assert_allclose(out[5:25, 0, 0], np.arange(5, 25) * 0.01, atol=1e-9)


def _small_recording(t: int = 10, k: int = 3) -> Recording:
    pts = np.stack([np.column_stack([np.arange(t) * 1e-3, np.full(t, 0.1 * i), np.zeros(t)]) for i in range(k)], 1)
    return Recording(np.arange(t) / 120.0, pts)


def test_bad_input_gives_clear_errors() -> None:
    r = _small_recording()
    with pytest.raises(InvalidArgumentError, match="frame 0") as info:
        p = r.points.copy()
        p[0, 1] = np.nan
        clean(Recording(r.times, p), n_markers=3, layout="free")
    assert info.value.argument == "points"
    with pytest.raises(InvalidArgumentError, match="fewer than n_markers"):
        clean(r, n_markers=4, layout="free")
    with pytest.raises(InvalidArgumentError, match="frame 0 must show all n_markers = 2"):
        clean(r, n_markers=2, layout="free")
    with pytest.raises(InvalidArgumentError) as info:
        clean(Recording([0.0], r.points[:1]), n_markers=3, layout="free")
    assert info.value.argument == "times"
    bad = [("max_jump", 0.0), ("max_jump", -1.0), ("max_gate", 0.0), ("n_markers", 0), ("pca_variance", 1.5)]
    bad += [("pca_min_complete", 1), ("degree", 4), ("min_edge_points", 3)]
    for name, value in bad:
        with pytest.raises(InvalidArgumentError) as info:
            clean(r, layout="free", **{name: value, **({} if name == "n_markers" else {"n_markers": 3})})
        assert info.value.argument == name
    with pytest.raises(InvalidArgumentError, match="towel layout"):
        clean(r, n_markers=3, layout="free", methods=("edge",))
    with pytest.raises(InvalidArgumentError, match="unknown fill method"):
        clean(r, n_markers=3, layout="free", methods=("linear",))
    with pytest.raises(InvalidArgumentError) as info:
        clean(r, n_markers=3, layout="towel")
    assert info.value.argument == "points"
    with pytest.raises(InvalidArgumentError):
        clean(r.points, n_markers=3)  # type: ignore[arg-type]


def test_step_functions_reject_bad_arrays() -> None:
    r = _small_recording()
    nan_marker = r.points.copy()
    nan_marker[:, 2] = np.nan
    with pytest.raises(InvalidArgumentError, match="marker 2 has no finite sample"):
        fill_spline(r.times, nan_marker)
    with pytest.raises(InvalidArgumentError, match="marker 2"):
        fill_pca(nan_marker)
    with pytest.raises(ShapeError) as info:
        fill_spline(r.times, r.points[:, :, :2])
    assert info.value.argument == "points"
    with pytest.raises(ShapeError):
        fill_spline(r.times[:-1], r.points)
    with pytest.raises(InvalidArgumentError) as info:
        fill_spline(r.times[::-1], r.points)
    assert info.value.argument == "times"
    with pytest.raises(InvalidArgumentError) as info:
        fill_spline(np.zeros(10), r.points)
    assert info.value.argument == "times"
    with pytest.raises(InvalidArgumentError) as info:
        fill_spline(r.times, r.points, degree=4)
    assert info.value.argument == "degree"
    with pytest.raises(ShapeError) as info:
        fill_pca(r.points, np.zeros((3, 3), dtype=np.uint8))
    assert info.value.argument == "methods"
    with pytest.raises(InvalidArgumentError) as info:
        fill_edges(np.zeros((2, 28, 3)), corners=(0, 9, 9, 23))
    assert info.value.argument == "corners"
    with pytest.raises(InvalidArgumentError) as info:
        fill_edges(np.zeros((2, 28, 3)), min_edge_points=3)
    assert info.value.argument == "min_edge_points"
    with pytest.raises(InvalidArgumentError):
        towel_edges(np.zeros((5, 3)))
    assert initial_methods(nan_marker)[:, 2].tolist() == [4] * 10


@pytest.mark.parametrize("methods", [None, ("edge", "spline", "pca")])
def test_steps_give_what_clean_gives(occluded_capture, methods) -> None:
    from clothfold.mocap.clean import clean_steps

    _, cap = occluded_capture
    steps = clean_steps(cap.recording, methods=methods)
    names = list(steps)
    assert len(names) == steps.total
    a, b = steps.result(), clean(cap.recording, methods=methods)
    np.testing.assert_array_equal(a.recording.points, b.recording.points)
    np.testing.assert_array_equal(a.methods, b.methods)
    assert a.report.to_dict() == b.report.to_dict()


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 4.0), st.floats(0.0, 0.03))
def test_towel_edges_find_the_ring_of_any_pose(seed: int, curvature: float, wave: float) -> None:
    from scipy.spatial.transform import Rotation

    from clothfold.registration import ring_permutations

    rng = np.random.default_rng(seed)
    m = towel_motion(TowelMotionConfig(duration=1.0, max_curvature=curvature, wave=wave), seed=seed % 1000)
    frame = m.markers[rng.integers(0, m.times.size)]
    frame = frame @ Rotation.random(random_state=seed).as_matrix().T + rng.normal(0, 0.0005, frame.shape)
    shuffle = rng.permutation(28)
    order, corners = towel_edges(frame[shuffle])
    assert corners == [0, 9, 14, 23]
    ring = shuffle[order]
    # The ring found is the true ring up to one of the towel's four symmetries.
    assert any(np.array_equal(ring, p) for p in ring_permutations(28, [0, 9, 14, 23]))
