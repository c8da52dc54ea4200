"""Tabular Q-learning (Watkins 1989; Sutton & Barto 1998, section 6.5) with ε-greedy exploration.

The environment is anything with ``reset() -> state`` and ``step(action) -> (state, reward,
done)`` over hashable states and ``n_actions`` integer actions. The table starts at
``initial_value`` (0 with non-positive rewards is optimistic, which drives exploration) and
each step applies ``Q(s, a) += α (r + γ max_a' Q(s', a') − Q(s, a))`` (no bootstrap past the
end). Ties in the greedy choice go to the lowest action index, so one seed gives one run.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError

__all__ = ["QConfig", "QEnvironment", "QTable", "epsilon_at"]


class QEnvironment(Protocol):
    """An episodic environment with discrete states and actions."""

    n_actions: int

    def reset(self) -> Hashable: ...

    def step(self, action: int) -> tuple[Hashable, float, bool]: ...


@dataclass(frozen=True)
class QConfig:
    """Q-learning settings.

    Attributes:
        learning_rate: α.
        discount: γ.
        epsilon_start: exploration rate of the first episode.
        epsilon_decay: factor per episode.
        epsilon_min: floor of the exploration rate.
        initial_value: the table's initial entries.
    """

    learning_rate: float = 0.5
    discount: float = 1.0
    epsilon_start: float = 0.3
    epsilon_decay: float = 0.97
    epsilon_min: float = 0.02
    initial_value: float = 0.0

    def validate(self) -> None:
        """Raises :class:`InvalidArgumentError` naming the first invalid field."""
        checks = {
            "learning_rate": 0 < self.learning_rate <= 1,
            "discount": 0 <= self.discount <= 1,
            "epsilon_start": 0 <= self.epsilon_start <= 1,
            "epsilon_decay": 0 < self.epsilon_decay <= 1,
            "epsilon_min": 0 <= self.epsilon_min <= 1,
            "initial_value": math.isfinite(self.initial_value),
        }
        for name, ok in checks.items():
            if not ok:
                raise InvalidArgumentError(f"{name}: out of range, got {getattr(self, name)!r}", name)


def epsilon_at(config: QConfig, episode: int) -> float:
    """The exploration rate of 0-based ``episode``."""
    return max(config.epsilon_min, config.epsilon_start * config.epsilon_decay**episode)


class QTable:
    """The action values of the states met so far."""

    def __init__(self, n_actions: int, config: QConfig | None = None) -> None:
        if isinstance(n_actions, bool) or not isinstance(n_actions, int) or n_actions < 1:
            raise InvalidArgumentError(f"n_actions: must be an int >= 1, got {n_actions!r}", "n_actions")
        self.config = QConfig() if config is None else config
        self.config.validate()
        self.n_actions = n_actions
        self.values: dict[Hashable, NDArray[np.float64]] = {}

    def row(self, state: Hashable) -> NDArray[np.float64]:
        """``Q(state, ·)`` (created at the initial value when first met)."""
        r = self.values.get(state)
        if r is None:
            r = np.full(self.n_actions, self.config.initial_value)
            self.values[state] = r
        return r

    def greedy(self, state: Hashable) -> int:
        """The best action (lowest index among ties)."""
        return int(np.argmax(self.row(state)))

    def choose(self, state: Hashable, epsilon: float, rng: np.random.Generator) -> int:
        """ε-greedy: a uniformly random action with probability ``epsilon``, else greedy."""
        if rng.random() < epsilon:
            return int(rng.integers(self.n_actions))
        return self.greedy(state)

    def update(self, state: Hashable, action: int, reward: float, next_state: Hashable, done: bool) -> float:
        """One Q-learning backup; returns the temporal-difference error."""
        if not math.isfinite(reward):
            raise InvalidArgumentError(f"reward: must be finite, got {reward!r}", "reward")
        row = self.row(state)
        target = reward if done else reward + self.config.discount * float(np.max(self.row(next_state)))
        delta = target - row[action]
        row[action] += self.config.learning_rate * delta
        return float(delta)

    def episode(self, env: QEnvironment, epsilon: float, rng: np.random.Generator) -> tuple[list[int], float]:
        """Runs and learns from one episode; returns its actions and total reward."""
        s = env.reset()
        actions, total, done = [], 0.0, False
        while not done:
            a = self.choose(s, epsilon, rng)
            s2, r, done = env.step(a)
            self.update(s, a, r, s2, done)
            actions.append(a)
            total += r
            s = s2
        return actions, total
