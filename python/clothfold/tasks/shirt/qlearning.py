"""Tabular Q-learning on a discretised sleeve fold.

The discretisation (the same cloth, scene, moves and yaw switch as the continuous task):

- **state**: ``(i, j, k, yaw)`` — the hand's cell on a grid of spacing ``grid_step`` (0.06 m)
  around its start (``i, j, k`` = round of the offset / ``grid_step`` per axis, within the
  workspace box: 7 × 10 × 10 cells) and the yaw (0 or −π/2): 1400 states, the move index is not
  part of it (discount ``γ = 0.9`` stands in for the horizon);
- **actions**: 14 = 7 unit moves (stay, ±x, ±y, ±z, each ``grid_step`` in one move of
  ``step_seconds``) × the yaw signal (0 or −π/2);
- **reward**: minus the same saturating cost PILCO minimises, on the full continuous state after
  the move (hand, ``w·d_m``, velocity, yaw).

The teacher's moves lie on this grid, so the demonstrated fold is one of the policies.

Episodes are deterministic functions of their action sequences, and each move continues the
simulation from the previous move's final state; so the cloth state after every prefix of
actions is kept (up to ``cache_size`` of them) and a later episode that starts with the same
moves continues from there: the result is exactly that of simulating it afresh.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field

import numpy as np

from clothfold.exceptions import InvalidArgumentError
from clothfold.learn.pilco import immediate_cost
from clothfold.learn.qlearning import QConfig, QTable, epsilon_at
from clothfold.tasks.shirt.pilco import ShirtPilcoConfig, ShirtRun, ShirtSystem
from clothfold.tasks.shirt.task import Episode, ShirtTask, consecutive_success

__all__ = ["MOVES", "DiscreteShirt", "ShirtQConfig", "run_shirt_qlearning"]

#: The unit moves: stay, +x, -x, +y, -y, +z, -z.
MOVES = np.array([[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)


@dataclass(frozen=True)
class ShirtQConfig:
    """Q-learning on the shirt.

    Attributes:
        q: the learning rule and exploration.
        max_episodes: most episodes.
        cache_size: cloth states of action prefixes kept.
        cost: the cost whose negative is the reward (its ``cost_width`` and ``yaw_weight``).
    """

    q: QConfig = field(default_factory=lambda: QConfig(discount=0.9, epsilon_start=0.1))
    max_episodes: int = 300
    cache_size: int = 4000
    cost: ShirtPilcoConfig = field(default_factory=ShirtPilcoConfig)

    def validate(self) -> None:
        """Raises :class:`InvalidArgumentError` naming the first invalid field."""
        self.q.validate()
        for name in ("max_episodes", "cache_size"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InvalidArgumentError(f"{name}: must be an int >= 1, got {v!r}", name)


class DiscreteShirt:
    """The discretised task as a :class:`clothfold.learn.qlearning.QEnvironment`."""

    n_actions = 2 * len(MOVES)

    def __init__(self, task: ShirtTask, config: ShirtQConfig) -> None:
        self.task = task
        self.config = config
        self.system = ShirtSystem(task, config.cost)  # the marker-term state and its cost
        self._cache: OrderedDict[tuple[int, ...], Episode] = OrderedDict()
        self.episode: Episode | None = None
        self._prefix: tuple[int, ...] = ()
        self.simulated_moves = 0

    def control(self, action: int) -> np.ndarray:
        """The continuous control of a discrete action."""
        if not 0 <= int(action) < self.n_actions:
            raise InvalidArgumentError(f"action: must be in 0..{self.n_actions - 1}, got {action!r}", "action")
        move, yaw = divmod(int(action), 2)
        v = MOVES[move] * self.task.config.grid_step / self.task.config.step_seconds
        return np.array([*v, -1.0 if yaw else 1.0])

    def key(self, episode: Episode) -> Hashable:
        """The discrete state of an episode."""
        offset = episode.hand - self.task.scene.hand_start
        cell = tuple(int(c) for c in np.round(offset / self.task.config.grid_step))
        return (*cell, int(episode.yaw != 0.0))

    def reset(self) -> Hashable:
        """Back to the start."""
        self.episode = self.task.reset()
        self._prefix = ()
        return self.key(self.episode)

    def step(self, action: int) -> tuple[Hashable, float, bool]:
        """One move (from the prefix cache when this action sequence has been simulated)."""
        if self.episode is None:
            raise InvalidArgumentError("action: reset() first", "action")
        prefix = (*self._prefix, int(action))
        cached = self._cache.get(prefix)
        if cached is not None:
            self._cache.move_to_end(prefix)
            self.episode = _copy_episode(cached)
        else:
            self.episode.move(self.control(action))
            self.simulated_moves += 1
            self._cache[prefix] = _copy_episode(self.episode)
            if len(self._cache) > self.config.cache_size:
                self._cache.popitem(last=False)
        self._prefix = prefix
        x = self.task.state_of(self.episode.moves[-1], True)
        reward = -float(immediate_cost(self.system, x[None])[0])
        return self.key(self.episode), reward, self.episode.done


def _copy_episode(ep: Episode) -> Episode:
    out = Episode.__new__(Episode)
    out.__dict__.update(ep.__dict__)
    out.moves = list(ep.moves)
    out.hand = ep.hand.copy()
    out.velocity = ep.velocity.copy()
    out.frames = []
    return out


def run_shirt_qlearning(
    task: ShirtTask,
    config: ShirtQConfig | None = None,
    seed: int = 0,
    log: Callable[[str], None] | None = None,
    on_episode: Callable[[ShirtRun], None] | None = None,
) -> ShirtRun:
    """Q-learning until ``E_m < success_threshold`` in ``success_run`` consecutive episodes or
    ``max_episodes``."""
    cfg = ShirtQConfig() if config is None else config
    if not isinstance(cfg, ShirtQConfig):
        raise InvalidArgumentError("config: must be a ShirtQConfig", "config")
    cfg.validate()
    tc = task.config
    env = DiscreteShirt(task, cfg)
    table = QTable(env.n_actions, cfg.q)
    rng = np.random.default_rng(seed)
    e_m: list[float] = []
    cost: list[float] = []
    seconds: list[float] = []
    first = None
    final_hand: list[list[float]] = []
    final_controls: list[list[float]] = []

    def snapshot() -> ShirtRun:
        return ShirtRun(
            "qlearning",
            int(seed),
            list(e_m),
            list(cost),
            first,
            list(seconds),
            final_hand,
            final_controls,
            {"states_visited": len(table.values), "simulated_moves": env.simulated_moves},
        )

    for k in range(int(cfg.max_episodes)):
        t0 = time.perf_counter()
        actions, total = table.episode(env, epsilon_at(cfg.q, k), rng)
        ep = env.episode
        assert ep is not None
        e_m.append(ep.e_m())
        cost.append(-total)
        seconds.append(time.perf_counter() - t0)
        final_hand = [m.hand.tolist() for m in ep.moves]
        final_controls = [env.control(a).tolist() for a in actions]
        first = consecutive_success(e_m, tc.success_threshold, tc.success_run)
        if log is not None and (k % 10 == 0 or first is not None):
            log(f"qlearning seed {seed} episode {k + 1} E_m {e_m[-1]:.4f} cost {cost[-1]:.3f} {seconds[-1]:.2f}s")
        if on_episode is not None:
            on_episode(snapshot())
        if first is not None:
            break
    return snapshot()
