"""Registration: Kabsch, ICP and the towel reward, against independent implementations."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from clothfold.exceptions import DegenerateInputError, InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.registration import (
    icp,
    kabsch,
    min_icp_error,
    min_icp_errors,
    reward,
    rewards,
    ring_permutations,
)
from clothfold.testing import apply_transform as apply
from clothfold.testing import folded_towel, random_final, random_rigid, towel_ring

CORNERS = [0, 9, 14, 23]


def numpy_icp(source: np.ndarray, target: np.ndarray, iterations: int = 50) -> float:
    """A plain scipy/numpy point-to-point ICP, the independent reference: final mean error."""
    tree = cKDTree(target)
    moved = source - source.mean(0) + target.mean(0)
    for _ in range(iterations):
        _, j = tree.query(moved)
        r, _ = Rotation.align_vectors(target[j] - target[j].mean(0), moved - moved.mean(0))
        moved = r.apply(moved - moved.mean(0)) + target[j].mean(0)
    d, _ = tree.query(moved)
    return float(d.mean())


def test_kabsch_recovers_random_rigid_transforms(rng: np.random.Generator) -> None:
    for _ in range(200):
        src = rng.normal(size=(rng.integers(3, 40), 3))
        truth = random_rigid(rng, max_shift=5.0)
        fit = kabsch(src, apply(truth, src))
        np.testing.assert_allclose(fit, truth, atol=1e-9)


def test_kabsch_matches_scipy_align_vectors(rng: np.random.Generator) -> None:
    for _ in range(50):
        src = rng.normal(size=(20, 3))
        dst = src @ rng.normal(size=(3, 3)) + rng.normal(size=3)  # not rigid: a least-squares fit
        w = rng.uniform(0.1, 2.0, 20)
        fit = kabsch(src, dst, w)
        cs, ct = np.average(src, 0, w), np.average(dst, 0, w)
        ref, _ = Rotation.align_vectors(dst - ct, src - cs, weights=w)
        np.testing.assert_allclose(fit[:3, :3], ref.as_matrix(), atol=1e-9)
        np.testing.assert_allclose(fit[:3, 3], ct - ref.apply(cs), atol=1e-9)


def test_kabsch_handles_reflection(rng: np.random.Generator) -> None:
    src = rng.normal(size=(30, 3))
    mirrored = src * [-1.0, 1.0, 1.0]
    fit = kabsch(src, mirrored)
    assert np.linalg.det(fit[:3, :3]) == pytest.approx(1.0)
    ref, _ = Rotation.align_vectors(mirrored - mirrored.mean(0), src - src.mean(0))
    np.testing.assert_allclose(fit[:3, :3], ref.as_matrix(), atol=1e-9)


def test_icp_recovers_small_perturbations(rng: np.random.Generator) -> None:
    towel = towel_ring()
    for _ in range(50):
        truth = random_rigid(rng, max_angle=np.radians(3), max_shift=0.01)
        result = icp(towel, apply(truth, towel), restarts=1, tolerance=0.0, max_iterations=200)
        assert result.mean_error < 1e-8
        np.testing.assert_allclose(result.transform, truth, atol=1e-7)


def _restart_trial(rng: np.random.Generator, towel: np.ndarray, restarts: int | str) -> tuple[bool, bool]:
    """One noisy ICP from a rotation of up to 30 degrees: (true pose reached, global optimum reached).

    The global optimum counts as reached when the final error is no worse than the error at the
    true pose (plus 0.1 mm): on a nearly symmetric towel a symmetric pose fits equally well.
    """
    truth = random_rigid(rng, max_angle=np.radians(30), max_shift=0.2)
    src = towel + rng.normal(0, 0.001, towel.shape)
    dst = apply(truth, towel) + rng.normal(0, 0.001, towel.shape)
    at_truth = np.linalg.norm(apply(truth, src) - dst, axis=1).mean()
    r = icp(src, dst, restarts=restarts)
    angle = (Rotation.from_matrix(r.transform[:3, :3]) * Rotation.from_matrix(truth[:3, :3]).inv()).magnitude()
    return bool(angle < np.radians(2)), bool(r.mean_error <= at_truth + 1e-4)


def test_restarts_reach_the_true_pose_where_plain_icp_fails() -> None:
    n = 400
    for restarts, floor in ((1, None), ("auto", 0.99)):
        rng = np.random.default_rng(3)
        hits = [
            _restart_trial(
                rng,
                folded_towel(
                    rng.uniform(0.6, 1.0), rng.uniform(0.3, 0.55), rng.uniform(0.25, 0.4), rng.uniform(0.5, 2.1)
                ),
                restarts,
            )[0]
            for _ in range(n)
        ]
        rate = np.mean(hits)
        if floor is None:
            plain = rate
        else:
            assert rate >= floor
            assert rate > plain


def test_restarts_reach_the_global_optimum_on_nearly_symmetric_towels() -> None:
    n = 400
    for restarts in (1, "auto"):
        rng = np.random.default_rng(4)
        hits = [
            _restart_trial(
                rng, towel_ring(rng.uniform(0.6, 1.0), rng.uniform(0.3, 0.55), bend=rng.uniform(0, 0.1)), restarts
            )[1]
            for _ in range(n)
        ]
        if restarts == 1:
            plain = np.mean(hits)
        else:
            assert np.mean(hits) >= 0.99
            assert np.mean(hits) > plain


def test_icp_agrees_with_an_independent_numpy_icp(rng: np.random.Generator) -> None:
    towel = towel_ring()
    for _ in range(20):
        truth = random_rigid(rng, max_angle=np.radians(5), max_shift=0.02)
        dst = apply(truth, towel) + rng.normal(0, 0.001, towel.shape)
        ours = icp(towel, dst, restarts=1).mean_error
        assert ours == pytest.approx(numpy_icp(towel, dst), abs=2e-5)


def test_large_clouds_use_the_tree_and_agree(rng: np.random.Generator) -> None:
    cloud = rng.uniform(-1, 1, size=(5000, 3)) * [1.0, 0.5, 0.1]
    truth = random_rigid(rng, max_angle=np.radians(4), max_shift=0.02)
    result = icp(cloud, apply(truth, cloud), restarts=1, tolerance=0.0, max_iterations=100)
    assert result.mean_error < 1e-6


def test_trim_ignores_outliers(rng: np.random.Generator) -> None:
    towel = towel_ring()
    dst = towel.copy()
    dst[[3, 17]] += [0.0, 0.0, 0.4]
    assert icp(towel, dst, trim=0.1).mean_error < 1e-9
    assert icp(towel, dst).mean_error > 1e-3


def test_reward_picks_the_nearest_training_frame(rng: np.random.Generator) -> None:
    frames = np.stack([towel_ring(bend=b) for b in (0.0, 0.05, 0.1, 0.15)])
    current = apply(random_rigid(rng, max_angle=np.radians(20)), towel_ring(bend=0.1))
    error, index = min_icp_error(frames, current)
    assert index == 2
    assert error < 1e-9
    assert reward(frames, current) == pytest.approx(1.0)


def test_batch_matches_single(rng: np.random.Generator) -> None:
    frames = np.stack([towel_ring(bend=b) for b in np.linspace(0, 0.2, 8)])
    finals = np.stack(
        [apply(random_rigid(rng), towel_ring(bend=b)) + rng.normal(0, 1e-3, (28, 3)) for b in rng.uniform(0, 0.2, 6)]
    )
    errors, indices = min_icp_errors(frames, finals)
    for f, e, i in zip(finals, errors, indices, strict=True):
        assert (e, i) == min_icp_error(frames, f)
    np.testing.assert_allclose(rewards(frames, finals), np.exp(-errors * 10))


def test_labelled_reward_needs_the_ring_symmetries(rng: np.random.Generator) -> None:
    towel = towel_ring(bend=0.1)
    perms = ring_permutations(28, CORNERS)
    assert perms.shape == (4, 28)
    assert ring_permutations(28, [0, 7, 14, 21]).shape == (8, 28)
    flipped = apply(random_rigid(rng), towel[perms[2]])
    plain, _ = min_icp_error(towel[None], flipped, method="labelled")
    sym, _ = min_icp_error(towel[None], flipped, method="labelled", permutations=perms)
    by_icp, _ = min_icp_error(towel[None], flipped)
    assert sym < 1e-9
    assert by_icp < 1e-9
    assert plain > 1e-3


finite = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    bend=st.floats(0.0, 0.2),
    angle=st.floats(0.0, np.pi),
)
def test_reward_properties(seed: int, bend: float, angle: float) -> None:
    rng = np.random.default_rng(seed)
    towel = towel_ring(bend=bend) + rng.normal(0, 0.002, (28, 3))
    other = folded_towel(fold=0.3, angle=0.5 + 5 * bend)
    frames = np.stack([towel, other])
    assert reward(frames, towel) == pytest.approx(1.0)
    # A current frame close to, but not in, the training set: the reward is below 1 and the
    # same whichever rigid motion moves either side.
    current = other + rng.normal(0, 0.002, (28, 3))
    motion = random_rigid(rng, max_angle=angle)
    r0 = reward(frames, current)
    moved_current = reward(frames, apply(motion, current))
    moved_training = reward(apply(motion, frames.reshape(-1, 3)).reshape(frames.shape), current)
    assert 0.0 < r0 < 1.0
    assert moved_current == pytest.approx(r0, abs=1e-6)
    assert moved_training == pytest.approx(r0, abs=1e-6)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), shrink=st.sampled_from([1.0, 0.7, 0.5]), trim=st.sampled_from([0.0, 0.1]))
def test_reward_equals_the_best_of_every_frames_own_icp(seed: int, shrink: float, trim: float) -> None:
    # The reward skips training frames by a lower bound; the minimum over every frame's own ICP
    # (nothing skipped) must come out the same, bit for bit, on towels from 1:1 to 2:1 and with
    # smaller current towels, where the bound skips most frames.
    rng = np.random.default_rng(seed)
    training = np.stack([random_final(rng) for _ in range(20)])
    final = random_final(rng) * shrink
    errors = [icp(frame, final, trim=trim).mean_error for frame in training]
    error, index = min_icp_error(training, final, trim=trim)
    assert error == min(errors)
    assert index == int(np.argmin(errors))
    every, _ = min_icp_error(training, final, trim=trim, restarts="all")
    assert every <= error


def test_deterministic(rng: np.random.Generator) -> None:
    frames = np.stack([towel_ring(bend=b) for b in np.linspace(0, 0.2, 5)])
    finals = rng.normal(size=(4, 28, 3))
    a = min_icp_errors(frames, finals)
    b = min_icp_errors(frames, finals)
    np.testing.assert_array_equal(a[0], b[0])


def test_inputs_are_converted_not_rejected() -> None:
    towel = towel_ring()
    f32 = towel.astype(np.float32)
    strided = np.asfortranarray(towel)
    assert icp(f32, towel).mean_error < 1e-6
    assert icp(strided, towel.tolist()).mean_error < 1e-12


@pytest.mark.parametrize(
    ("call", "error", "argument"),
    [
        (lambda t: icp(t[:2], t), InvalidArgumentError, "source"),
        (lambda t: icp(t, t[:, :2]), ShapeError, "target"),
        (lambda t: icp(np.where(t > 0.5, np.inf, t), t), NonFiniteError, "source"),
        (lambda t: icp(np.zeros((5, 3)), t), DegenerateInputError, "source"),
        (lambda t: icp(t, t, trim=1.0), InvalidArgumentError, "trim"),
        (lambda t: icp(t, t, restarts=0), InvalidArgumentError, "restarts"),
        (lambda t: icp(t, t, restarts="many"), InvalidArgumentError, "restarts"),
        (lambda t: icp(t, t, max_iterations=-3), InvalidArgumentError, "max_iterations"),
        (lambda t: icp(t, t, tolerance=float("nan")), InvalidArgumentError, "tolerance"),
        (lambda t: icp("abc", t), InvalidArgumentError, "source"),
        (lambda t: kabsch(t, t[:10]), ShapeError, "target"),
        (lambda t: kabsch(t, t, weights=np.zeros(28)), InvalidArgumentError, "weights"),
        (lambda t: kabsch(t, t, weights=np.ones((28, 1))), ShapeError, "weights"),
        (lambda t: reward(np.zeros((0, 28, 3)), t), InvalidArgumentError, "training_finals"),
        (lambda t: reward(t, t), ShapeError, "training_finals"),
        (lambda t: reward(t[None], t[:20]), ShapeError, "final"),
        (lambda t: reward(t[None], np.ones((28, 3))), DegenerateInputError, "final"),
        (lambda t: reward(t[None], t, method="closest"), InvalidArgumentError, "method"),
        (
            lambda t: reward(t[None], t, method="labelled", permutations=[[0] * 28]),
            InvalidArgumentError,
            "permutations",
        ),
        (lambda t: rewards(t[None], t[:20][None]), ShapeError, "finals"),
        (lambda t: ring_permutations(28, [0, 40]), InvalidArgumentError, "corners"),
    ],
)
def test_bad_input_names_the_argument(call, error, argument) -> None:
    with pytest.raises(error) as info:
        call(towel_ring())
    assert info.value.argument == argument
