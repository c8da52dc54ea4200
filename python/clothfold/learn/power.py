"""Reinforcement: the towel paper's modified PoWER, the original PoWER update for comparison,
and the exploration noise both need.

The modified update (the paper's section V-C) moves the current action toward the best action
seen so far, by a step that shrinks as the current reward nears the best:

    θ_{n+1} = θ_n + (θ_top − θ_n) (R_top − R_n)

Taken alone it cannot move once θ_n is the best, so every proposal adds exploration noise that
is smooth in time: by default in the principal subspace of the demonstrated gripper paths (so a
perturbation looks like the difference between two human swings), optionally as Gaussian bumps in
time. Its scale decays geometrically with the rollout count. The time channel is never perturbed.
Search stops when the last three rewards lie within 0.001 of each other, or at a rollout cap.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold._checks import matrix, positive
from clothfold.exceptions import InvalidArgumentError

__all__ = ["ActionNoise", "PowerConfig", "PowerSearch", "converged", "importance_update", "modified_update"]

#: Channels of one action frame: t, then left xyz, then right xyz.
ACTION_CHANNELS = 7


def modified_update(theta_n: ArrayLike, theta_top: ArrayLike, r_top: float, r_n: float) -> NDArray[np.float64]:
    """The paper's update ``θ_n + (θ_top − θ_n)(R_top − R_n)``."""
    a = np.asarray(theta_n, dtype=np.float64)
    b = np.asarray(theta_top, dtype=np.float64)
    if a.shape != b.shape:
        raise InvalidArgumentError(f"theta_top: shape {b.shape} differs from theta_n's {a.shape}", "theta_top")
    return a + (b - a) * (float(r_top) - float(r_n))


def importance_update(
    theta_n: ArrayLike, thetas: ArrayLike, rewards: ArrayLike, n_best: int = 5
) -> NDArray[np.float64]:
    """PoWER's original update with importance sampling over the ``n_best`` best rollouts:
    ``θ_n + Σ_k (θ_k − θ_n) R_k / Σ_k R_k`` (Kober & Peters)."""
    a = np.asarray(theta_n, dtype=np.float64).ravel()
    t = matrix("thetas", thetas, cols=a.shape[0])
    r = np.asarray(rewards, dtype=np.float64).ravel()
    if r.shape[0] != t.shape[0]:
        raise InvalidArgumentError(f"rewards: {r.shape[0]} rewards for {t.shape[0]} rollouts", "rewards")
    if np.any(r < 0) or not np.all(np.isfinite(r)):
        raise InvalidArgumentError("rewards: must be finite and >= 0", "rewards")
    best = np.argsort(-r, kind="stable")[: max(1, n_best)]
    w = r[best]
    if w.sum() <= 0:
        return a.copy()
    return a + ((t[best] - a) * w[:, None]).sum(axis=0) / w.sum()


def converged(rewards: Sequence[float], window: int = 3, tolerance: float = 1e-3) -> bool:
    """True when the last ``window`` rewards lie within ``tolerance`` of each other."""
    if len(rewards) < window:
        return False
    last = np.asarray(rewards[-window:], dtype=np.float64)
    return bool(last.max() - last.min() <= tolerance)


@dataclass(frozen=True)
class ActionNoise:
    """Smooth exploration noise for fixed-length actions ``(n_frames × 7)``, flattened.

    ``basis (B, n_frames × 6)`` spans perturbations of the gripper positions; ``scales (B,)`` are
    their standard deviations at unit noise scale. Build one with :meth:`from_actions` or
    :meth:`time_basis`.
    """

    basis: NDArray[np.float64]
    scales: NDArray[np.float64]
    n_frames: int

    @classmethod
    def from_actions(cls, actions: ArrayLike, n_components: int = 10, n_frames: int = 150) -> ActionNoise:
        """Principal directions of the demonstrated gripper paths ``(N, n_frames × 7)``."""
        a = matrix("actions", actions, min_rows=2, cols=n_frames * ACTION_CHANNELS)
        pos = a.reshape(-1, n_frames, ACTION_CHANNELS)[:, :, 1:].reshape(a.shape[0], -1)
        centred = pos - pos.mean(axis=0)
        _, s, vt = np.linalg.svd(centred, full_matrices=False)
        k = max(1, min(n_components, int(np.sum(s > 1e-12 * max(s[0], 1e-300)))))
        return cls(basis=vt[:k], scales=s[:k] / np.sqrt(a.shape[0] - 1), n_frames=n_frames)

    @classmethod
    def time_basis(cls, n_frames: int = 150, n_basis: int = 8, amplitude: float = 0.02) -> ActionNoise:
        """Gaussian bumps in normalised time, one set per position channel, each of standard
        deviation ``amplitude`` metres at its peak."""
        positive("amplitude", amplitude)
        if n_basis < 1:
            raise InvalidArgumentError(f"n_basis: must be >= 1, got {n_basis}", "n_basis")
        s = np.linspace(0.0, 1.0, n_frames)
        centres = np.linspace(0.0, 1.0, n_basis)
        width = 1.0 / max(n_basis - 1, 1)
        bumps = np.exp(-0.5 * ((s[:, None] - centres[None, :]) / width) ** 2)  # (n_frames, B)
        basis = np.zeros((6 * n_basis, n_frames * 6))
        for c in range(6):
            for b in range(n_basis):
                row = np.zeros((n_frames, 6))
                row[:, c] = bumps[:, b]
                basis[c * n_basis + b] = row.ravel()
        return cls(basis=basis, scales=np.full(6 * n_basis, amplitude), n_frames=n_frames)

    def sample(self, rng: np.random.Generator, scale: float = 1.0) -> NDArray[np.float64]:
        """One perturbation ``(n_frames × 7,)``: zero on the time channel."""
        xi = rng.standard_normal(self.scales.shape[0]) * self.scales * scale
        pos = (xi @ self.basis).reshape(self.n_frames, 6)
        out = np.zeros((self.n_frames, ACTION_CHANNELS))
        out[:, 1:] = pos
        return out.ravel()


@dataclass(frozen=True)
class PowerConfig:
    """Policy-search settings.

    Attributes:
        update: ``"modified"`` (the paper's) or ``"importance"`` (original PoWER).
        noise_scale: exploration noise at the first reinforcement rollout, in units of the
            noise basis' scales.
        noise_decay: factor applied to the noise scale after each rollout.
        n_best: rollouts weighted by the importance-sampling update.
        window, tolerance: convergence, the last ``window`` rewards within ``tolerance``.
        max_rollouts: reinforcement rollouts at most.
    """

    update: Literal["modified", "importance"] = "modified"
    noise_scale: float = 0.1
    noise_decay: float = 0.5
    n_best: int = 5
    window: int = 3
    tolerance: float = 1e-3
    max_rollouts: int = 20


@dataclass
class PowerSearch:
    """Policy search over actions, seeded by the imitation layers' rollouts.

    ``seeds`` are ``(action, reward)`` pairs already executed (the best explored action and the
    expanded ones); they compete for ``θ_top`` but do not count toward convergence. Call
    :meth:`propose` for the next action, execute it, and :meth:`tell` its reward.
    """

    config: PowerConfig
    noise: ActionNoise
    seeds: list[tuple[NDArray[np.float64], float]]
    actions: list[NDArray[np.float64]] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.seeds:
            raise InvalidArgumentError("seeds: at least one executed (action, reward) pair is needed", "seeds")
        if self.config.update not in ("modified", "importance"):
            raise InvalidArgumentError(f"update: unknown {self.config.update!r}", "update")
        self.seeds = [(np.asarray(a, dtype=np.float64).ravel(), float(r)) for a, r in self.seeds]

    def _pool(self) -> tuple[list[NDArray[np.float64]], list[float]]:
        return [a for a, _ in self.seeds] + self.actions, [r for _, r in self.seeds] + self.rewards

    @property
    def top(self) -> tuple[NDArray[np.float64], float]:
        """The best action so far and its reward (earliest on ties)."""
        actions, rewards = self._pool()
        i = int(np.argmax(rewards))
        return actions[i], rewards[i]

    @property
    def done(self) -> bool:
        """Converged, or out of rollouts."""
        return (
            converged(self.rewards, self.config.window, self.config.tolerance)
            or len(self.rewards) >= self.config.max_rollouts
        )

    @property
    def converged(self) -> bool:
        return converged(self.rewards, self.config.window, self.config.tolerance)

    def propose(self, rng: np.random.Generator) -> NDArray[np.float64]:
        """The next action: the update from the last rollout plus decaying smooth noise."""
        theta_top, r_top = self.top
        if self.actions:
            theta_n, r_n = self.actions[-1], self.rewards[-1]
        else:
            theta_n, r_n = theta_top, r_top
        if self.config.update == "modified":
            mean = modified_update(theta_n, theta_top, r_top, r_n)
        else:
            actions, rewards = self._pool()
            mean = importance_update(theta_n, np.stack(actions), rewards, self.config.n_best)
        scale = self.config.noise_scale * self.config.noise_decay ** len(self.rewards)
        return mean + self.noise.sample(rng, scale)

    def tell(self, action: ArrayLike, reward: float) -> None:
        """Records an executed action and its reward."""
        r = float(reward)
        if not np.isfinite(r):
            raise InvalidArgumentError(f"reward: must be finite, got {reward!r}", "reward")
        self.actions.append(np.asarray(action, dtype=np.float64).ravel())
        self.rewards.append(r)
