"""The synthetic demonstrator: smooth, seeded motions from the family, successful folds only."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap import read_c3d
from clothfold.tasks.towel.demonstrator import SwingFamily, TowelTask, demonstrate
from clothfold.tasks.towel.record import record_demonstrations

SMALL = TowelTask(nx=10, ny=6)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_swings_are_smooth_start_at_rest_and_stay_in_the_family(seed: int) -> None:
    family = SwingFamily()
    swing = family.sample(np.random.default_rng(seed))
    assert family.duration[0] <= swing.duration <= family.duration[1]
    start = np.array([[0.2, 0.45, 1.4], [0.2, -0.45, 1.4]])
    t, hands = swing.hands(start, 120.0)
    assert hands.shape == (t.size, 2, 3)
    assert t[-1] == pytest.approx(swing.duration, abs=1 / 120)
    np.testing.assert_allclose(hands[0], start)
    # Still during the lead-in, and no jumps: a human hand moves < 5 m/s.
    lead = t < swing.key_times[0, 1]
    np.testing.assert_allclose(hands[lead], np.broadcast_to(start, hands[lead].shape))
    assert np.abs(np.diff(hands, axis=0)).max() * 120 < 5.0
    # The lateral coordinate never changes; the right hand differs only slightly.
    np.testing.assert_allclose(hands[:, :, 1], np.broadcast_to(start[:, 1], hands[:, :, 1].shape))
    assert np.abs((hands[:, 0] - start[0]) - (hands[:, 1] - start[1]))[:, [0, 2]].max() < 0.25


def test_demonstrations_fold_and_repeat_with_the_seed() -> None:
    a, tried = demonstrate(SMALL, 2, rng=np.random.default_rng(3), batch=4)
    b, _ = demonstrate(SMALL, 2, rng=np.random.default_rng(3), batch=4)
    assert len(a) == 2 and tried >= 2
    for d, e in zip(a, b, strict=True):
        assert d.quality >= SMALL.min_quality
        np.testing.assert_array_equal(d.markers, e.markers)
        assert d.markers.shape == (d.times.size, 28, 3)
        # The lower half ends flat on the table, beyond its near edge.
        low = d.positions[-1][SMALL.lower_half(SMALL.cloth())]
        assert np.all(low[:, 0] > SMALL.table_near)


def test_hopeless_family_reports_instead_of_looping() -> None:
    still = SwingFamily(reach=(0.0, 0.0), lift=(0.0, 0.0), back=(0.0, 0.0), brake=(0.0, 0.0), settle=(0.0, 0.0))
    kept, tried = demonstrate(SMALL, 2, rng=np.random.default_rng(0), family=still, max_attempts=3)
    assert kept == [] and tried == 3
    with pytest.raises(InvalidArgumentError):
        demonstrate(SMALL, 0, rng=np.random.default_rng(0))


def test_recorded_set_is_readable_c3d(tmp_path) -> None:
    rec = record_demonstrations(tmp_path, 2, seed=5, task=SMALL, progress=False)
    assert rec.names == ["demo_000", "demo_001"]
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["n"] == 2
    raw = read_c3d(tmp_path / "demo_000.c3d")
    data = np.load(tmp_path / "demo_000.npz")
    assert raw.n_frames == data["times"].size
    assert data["hands"].shape == (data["times"].size, 2, 3)
    assert raw.rate == pytest.approx(120.0)
