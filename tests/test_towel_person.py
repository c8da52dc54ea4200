"""The person apart from the robot: body, hand markers, calibration, and the noise of execution."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap.capture import Calibration
from clothfold.sim import towel
from clothfold.tasks.towel.dataset import load_training_set
from clothfold.tasks.towel.noise import ExecutionDraw, ExecutionNoise, start_cloth
from clothfold.tasks.towel.person import Person, hand_frames, hand_markers, wrist_roll
from clothfold.tasks.towel.values import RANGE3_95, ValueBook, stalled


def test_body_proportions_follow_stature() -> None:
    p = Person(stature=1.75)
    assert p.shoulder_height == pytest.approx(0.818 * 1.75)
    assert p.shoulder_width == pytest.approx(0.259 * 1.75)
    assert p.arm_reach == pytest.approx(0.386 * 1.75)
    # Leaning forward moves the shoulders forward and down on a circle about the hips.
    up, bent = p.shoulders(0.35, 0.0), p.shoulders(0.35, 0.5)
    torso = p.shoulder_height - p.hip_height
    assert bent[0, 0] - up[0, 0] == pytest.approx(torso * np.sin(0.5))
    assert up[0, 2] - bent[0, 2] == pytest.approx(torso * (1 - np.cos(0.5)))


def test_performable_rejects_reach_and_speed() -> None:
    p = Person()
    t = np.arange(11) / 120.0
    near = np.broadcast_to(np.array([[0.2, 0.45, 1.4], [0.2, -0.45, 1.4]]), (11, 2, 3)).copy()
    assert p.performable(t, near, 0.35).ok
    far = near.copy()
    far[:, :, 0] += 2.0
    res = p.performable(t, far, 0.35)
    assert not res.ok and res.overreach > 1.0
    fast = near.copy()
    fast[:, :, 2] += np.linspace(0.0, 0.1, 11)[:, None]  # 0.1 m in 1/12 s: 1.2 m/s
    assert p.performable(t, fast, 0.35).peak_speed == pytest.approx(1.2)
    assert not Person(max_hand_speed=1.0).performable(t, fast, 0.35).ok
    with pytest.raises(InvalidArgumentError, match="stature"):
        Person(stature=-1.0)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_hand_markers_keep_their_distance_from_the_grip(seed: int) -> None:
    rng = np.random.default_rng(seed)
    p = Person()
    grips = np.array([0.2, 0.45, 1.4]) * [1, 1, 1] + rng.uniform(-0.3, 0.3, (20, 2, 3))
    grips[:, 1, 1] -= 0.9
    roll = rng.uniform(-1, 1, (20, 2))
    frames = hand_frames(grips, p.shoulders(0.35, 0.0))
    np.testing.assert_allclose(
        np.einsum("thji,thjk->thik", frames, frames), np.broadcast_to(np.eye(3), (20, 2, 3, 3)), atol=1e-12
    )
    m = hand_markers(p, grips, roll, 0.35)
    np.testing.assert_allclose(np.linalg.norm(m - grips, axis=2), np.linalg.norm(p.marker_offset), rtol=1e-12)


def test_wrist_roll_follows_the_forward_speed() -> None:
    t = np.linspace(0, 1, 121)
    grips = np.zeros((121, 2, 3))
    grips[:, :, 0] = np.sin(np.pi * t)[:, None]
    roll = wrist_roll(t, grips, 0.5)
    assert np.abs(roll).max() == pytest.approx(0.5)
    assert roll[0, 0] > 0 and roll[-1, 0] < 0  # forward at the start, back at the end


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_calibration_is_a_rigid_map(seed: int) -> None:
    rng = np.random.default_rng(seed)
    cal = Calibration.with_error(rng, 0.002, np.radians(0.2))
    r = cal.matrix
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    pts = rng.normal(size=(5, 3))
    out = cal.apply(pts)
    np.testing.assert_allclose(np.linalg.norm(out[0] - out[1]), np.linalg.norm(pts[0] - pts[1]))
    # A small rotation vector turns a point by its angle: |Δ| ≈ |ω × p|.
    small = Calibration((1e-4, 0.0, 0.0), (0.0, 0.0, 0.0))
    np.testing.assert_allclose(small.apply([0.0, 1.0, 0.0]), [0.0, np.cos(1e-4), np.sin(1e-4)], atol=1e-15)
    with pytest.raises(InvalidArgumentError, match="rotation_sigma"):
        Calibration.with_error(rng, 0.002, -1.0)


def test_noise_validates_and_draws_the_spreads() -> None:
    with pytest.raises(InvalidArgumentError, match="repeatability"):
        ExecutionNoise(repeatability=-0.001)
    with pytest.raises(InvalidArgumentError, match="hang_tilt"):
        ExecutionNoise(hang_tilt=float("nan"))
    noise = ExecutionNoise()
    draws = [noise.draw(np.random.default_rng(s)) for s in range(400)]
    grasp = np.array([d.grasp for d in draws])
    # Sample standard deviations within 4 standard errors (σ / √(2n)) of the configured spreads.
    for axis, sigma in enumerate((noise.grasp_along, noise.grasp_across, noise.grasp_across)):
        assert abs(grasp[:, axis].std() - sigma) < 4 * sigma / np.sqrt(800)
    tilt = np.array([d.tilt for d in draws])
    assert abs(tilt.std() - noise.hang_tilt) < 4 * noise.hang_tilt / np.sqrt(800)
    assert np.all(draws[0].jitter.reshape(150, 7)[:, 0] == 0)
    off = ExecutionNoise.off().draw(np.random.default_rng(0))
    assert not off.jitter.any() and not off.grasp.any() and off.tilt == 0


def test_start_cloth_is_rigid_and_hangs_from_the_grips() -> None:
    cloth = towel(7, 5, width=0.9, height=0.5, plane="yz", origin=(0.2, 0.0, 1.15))
    held = [7 * 4 + 6, 7 * 4]
    grips = np.array([[0.3, 0.5, 1.3], [0.32, -0.4, 1.31]])
    moved, corners = start_cloth(cloth, held, grips, ExecutionDraw(np.zeros(1050), np.zeros(3), 0.0))
    p0, p1 = cloth.positions, moved.positions
    d0 = np.linalg.norm(p0[:, None] - p0[None], axis=2)
    np.testing.assert_allclose(np.linalg.norm(p1[:, None] - p1[None], axis=2), d0, atol=1e-12)
    np.testing.assert_allclose(corners.mean(axis=0), grips.mean(axis=0), atol=1e-12)
    # The top edge lies along the grips' line in the horizontal.
    e = corners[0] - corners[1]
    g = grips[0] - grips[1]
    assert abs(e[0] * g[1] - e[1] * g[0]) < 1e-12 and abs(e[2]) < 1e-12
    tilted, _ = start_cloth(cloth, held, grips, ExecutionDraw(np.zeros(1050), np.zeros(3), 0.1))
    bottom = tilted.positions[:7].mean(axis=0) - corners.mean(axis=0)
    assert np.degrees(np.arctan2(np.hypot(bottom[0], bottom[1]), -bottom[2])) == pytest.approx(np.degrees(0.1), abs=0.1)


def test_values_pool_sigma_rank_by_lower_bound_and_race() -> None:
    book = ValueBook(prior_sigma=0.1)
    a, b = book.add(np.zeros(3), "x"), book.add(np.ones(3), "x")
    book.record(a, 0.80, 1.0)
    book.record(b, 0.805, 1.0)
    assert book.sigma == 0.1  # not yet pooled
    for r in (0.78, 0.82, 0.80):
        book.record(a, r, 1.0)
    assert book.sigma == pytest.approx(np.std([0.80, 0.78, 0.82, 0.80], ddof=1))
    # b's single 0.805 does not beat a's four executions around 0.80.
    assert book.top == a
    assert b in book.contenders(max_n=4)


def test_stalled_tolerance_is_the_noise_range() -> None:
    assert not stalled([0.5, 0.6], 2, 0.01)
    sigma, n = 0.02, 2
    tol = RANGE3_95 * sigma / np.sqrt(n)
    assert stalled([0.5, 0.5 + 0.99 * tol, 0.5], n, sigma)
    assert not stalled([0.5, 0.5 + 1.01 * tol, 0.5], n, sigma)
    assert stalled([0.5, 0.5009, 0.5], n, 0.0)  # never tighter than the paper's 0.001
    # The 95 % point: three standard normal draws exceed that range about 5 % of the time.
    z = np.random.default_rng(0).standard_normal((200_000, 3))
    assert np.mean(np.ptp(z, axis=1) > RANGE3_95) == pytest.approx(0.05, abs=0.003)


def test_loading_bad_demonstrations_names_the_argument(tmp_path) -> None:
    with pytest.raises(InvalidArgumentError, match="demos"):
        load_training_set(tmp_path / "nowhere")
    with pytest.raises(InvalidArgumentError, match="manifest"):
        load_training_set(tmp_path)
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(InvalidArgumentError, match="demos"):
        load_training_set(tmp_path)
    (tmp_path / "manifest.json").write_text(
        json.dumps({"calibration": {"rotation": [0, 0, 0], "translation": [0, 0, 0]}})
    )
    with pytest.raises(InvalidArgumentError, match="no demo"):
        load_training_set(tmp_path)
    (tmp_path / "demo_000.c3d").write_bytes(b"garbage")
    with pytest.raises(InvalidArgumentError, match="corrupt"):
        load_training_set(tmp_path)


@pytest.mark.slow
def test_recorded_session_gives_theta_from_the_hand_capture(tmp_path) -> None:
    from clothfold.tasks.towel.dataset import record_demonstrations
    from clothfold.tasks.towel.demonstrator import TowelTask

    small = TowelTask(nx=10, ny=6)
    rec = record_demonstrations(tmp_path, 2, seed=5, task=small, progress=False)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["n"] == 2 and 0 < manifest["person_success_rate"] <= 1
    assert (tmp_path / "hands_000.c3d").is_file()
    data = np.load(tmp_path / "demo_000.npz")
    # The hand markers sit the marker offset away from the grips, which hold the corners.
    off = np.linalg.norm(data["hand_markers"] - data["grips"], axis=2)
    np.testing.assert_allclose(off, np.linalg.norm(manifest["person"]["marker_offset"]), rtol=1e-9)
    cap = load_training_set(tmp_path)
    exact = load_training_set(tmp_path, source="exact")
    assert cap.names == exact.names == rec.names
    a = cap.actions.reshape(2, 150, 7)
    b = exact.actions.reshape(2, 150, 7)
    np.testing.assert_allclose(a[..., 0], b[..., 0], atol=1 / 120)
    err = np.linalg.norm(a[..., 1:4] - b[..., 1:4], axis=2)
    # At the still first frame only the calibration's error remains (a few mm); later the wrist's
    # turn of the marker offset adds at most the offset's length twice, plus the capture noise.
    assert err[:, 0].max() < 0.01
    assert 0 < err.max() < 2 * np.linalg.norm(manifest["person"]["marker_offset"]) + 0.01
    np.testing.assert_array_equal(cap.observations, exact.observations)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_joint_tracker_respects_its_limits_and_follows_slow_paths(seed: int) -> None:
    from clothfold.robot.acceleration import track

    rng = np.random.default_rng(seed)
    times = np.arange(241) / 120.0
    vmax, amax = np.array([2.0, 3.0]), np.array([10.0, 20.0])
    # A reference that jumps: the tracker lags within its limits.
    ref = np.cumsum(rng.normal(0, 0.05, (241, 2)), axis=0)
    q, held = track(ref, times, vmax, amax)
    v = np.diff(q, axis=0) * 120.0
    assert np.all(np.abs(v) <= vmax * (1 + 1e-9))
    assert held.any()
    assert np.all(np.abs(np.diff(np.vstack([np.zeros(2), v]), axis=0)) * 120.0 <= amax * (1 + 1e-9))
    # A slow, smooth reference starting at rest is followed exactly.
    slow = 0.2 * (1 - np.cos(np.pi * times / 2))[:, None] * np.array([1.0, -1.0])
    q2, held2 = track(slow, times, vmax, amax)
    np.testing.assert_allclose(q2, slow, atol=1e-3)
    assert not held2.any()
    # A step of d: reached without overshoot, in about the time-optimal time (accelerate, coast
    # at the speed limit when d > vmax² / a, brake).
    d = 0.5
    step = np.full((241, 2), d)
    step[0] = 0.0
    q3, _ = track(step, times, vmax, amax)
    assert np.all(q3 <= d + 1e-9)
    optimal = np.where(d > vmax**2 / amax, d / vmax + vmax / amax, 2 * np.sqrt(d / amax))
    reached = np.argmax(np.abs(q3 - d) < 1e-3, axis=0) / 120.0
    assert np.all(np.abs(reached - optimal) < 0.05)
