"""A robot rollout of the towel fold, end to end, on a coarse towel."""

from __future__ import annotations

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError
from clothfold.robot import Robot, wam_torso
from clothfold.tasks.towel.demonstrator import TowelTask, demonstrate
from clothfold.tasks.towel.rollout import RolloutConfig, action_hands, execute
from clothfold.trajectory import to_fixed

TASK = TowelTask(nx=10, ny=6)


@pytest.fixture(scope="module")
def demo_and_finals():
    demos, _ = demonstrate(TASK, 2, rng=np.random.default_rng(2), batch=4)
    finals = np.stack([to_fixed(d.times, d.markers)[-1, 1:].reshape(28, 3) for d in demos])
    return demos[0], finals


def test_action_hands_round_trip(demo_and_finals) -> None:
    demo, _ = demo_and_finals
    action = to_fixed(demo.times, demo.hands)
    assert action.shape == (150, 7)
    times, hands = action_hands(action, 120.0)
    assert times[-1] == pytest.approx(demo.times[-1], abs=1 / 120)
    n = min(len(times), len(demo.times))
    assert np.abs(hands[:n] - demo.hands[:n]).max() < 0.01
    with pytest.raises(InvalidArgumentError):
        action_hands(np.zeros((150, 7)), 120.0)


def test_rollout_of_a_demonstration(demo_and_finals) -> None:
    demo, finals = demo_and_finals
    action = to_fixed(demo.times, demo.hands)
    with Robot(wam_torso()) as robot:
        runs = [
            execute(TASK, robot, action, finals, rng=np.random.default_rng(7), config=RolloutConfig(observe=obs))
            for obs in ("exact", "capture", "exact")
        ]
    exact, captured, again = runs
    assert 0.0 < exact.reward <= 1.0
    assert exact.observation.shape == (150, 85)
    assert exact.achieved.shape == exact.targets.shape
    assert 0.0 <= exact.fold_quality <= 1.0
    # The capture and cleaning observe the same towel to within a few millimetres.
    assert abs(captured.reward - exact.reward) < 0.05
    assert again.reward == exact.reward
