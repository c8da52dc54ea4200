"""An action's value estimated from its executions under the execution noise.

Every executed action keeps all its executions' rewards. The noise's standard deviation σ is
pooled over the actions executed more than once (the within-action spread, weighted by its
degrees of freedom; ``prior_sigma`` until two executions of one action exist), so an action
executed once still has an uncertainty, σ/√1. The value of action i is its mean reward R̄ᵢ with
standard error σ/√nᵢ.

- θ_top is the action with the highest lower bound R̄ᵢ − σ/√nᵢ: a value seen once must be
  confirmed before it beats a value seen often.
- Contenders (:meth:`ValueBook.contenders`) are the actions whose upper bound
  R̄ᵢ + z σ/√nᵢ reaches θ_top's lower bound R̄_top − z σ/√n_top: only they can still be the best,
  so only they earn more executions (racing, as in best-arm identification).
- :func:`stalled` is the convergence rule: the paper's "last three rewards within 0.001" asked
  of estimates, with the tolerance the noise allows. The range of three means of one action,
  each over k executions, exceeds 3.31 σ/√k only 5 % of the time (the 95 % point of the range of
  three standard normals), so three estimates within that range are what a search that has
  stopped moving the value gives; the tolerance is never below the paper's 0.001.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["RANGE3_95", "ActionValue", "ValueBook", "stalled"]

#: 95 % point of the range of three independent standard normal draws.
RANGE3_95 = 3.314


@dataclass
class ActionValue:
    """One executed action and its executions."""

    action: NDArray[np.float64] = field(repr=False)
    phase: str
    rewards: list[float] = field(default_factory=list)
    qualities: list[float] = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.rewards)

    @property
    def mean(self) -> float:
        return float(np.mean(self.rewards))


@dataclass
class ValueBook:
    """Every executed action's value estimate (see the module's doc)."""

    prior_sigma: float = 0.05
    z: float = 1.96
    entries: list[ActionValue] = field(default_factory=list)

    def add(self, action: NDArray[np.float64], phase: str) -> int:
        """Registers an action (no execution yet); returns its index."""
        self.entries.append(ActionValue(np.asarray(action, dtype=np.float64).ravel(), phase))
        return len(self.entries) - 1

    def record(self, i: int, reward: float, quality: float) -> None:
        self.entries[i].rewards.append(float(reward))
        self.entries[i].qualities.append(float(quality))

    @property
    def sigma(self) -> float:
        """The pooled within-action standard deviation of the reward."""
        ss, dof = 0.0, 0
        for e in self.entries:
            if e.n >= 2:
                r = np.asarray(e.rewards)
                ss += float(((r - r.mean()) ** 2).sum())
                dof += e.n - 1
        return float(np.sqrt(ss / dof)) if dof >= 2 else self.prior_sigma

    def sem(self, i: int) -> float:
        return self.sigma / np.sqrt(self.entries[i].n)

    def lower(self, i: int, z: float = 1.0) -> float:
        return self.entries[i].mean - z * self.sem(i)

    def upper(self, i: int, z: float = 1.0) -> float:
        return self.entries[i].mean + z * self.sem(i)

    def executed(self) -> list[int]:
        return [i for i, e in enumerate(self.entries) if e.n > 0]

    @property
    def top(self) -> int:
        """θ_top: the highest lower bound R̄ − σ/√n (earliest on ties)."""
        done = self.executed()
        return max(done, key=lambda i: (self.lower(i), -i))

    def contenders(self, max_n: int) -> list[int]:
        """Actions (θ_top included) that may still be the best and have fewer than ``max_n``
        executions, the largest upper bound first."""
        top = self.top
        bar = self.lower(top, self.z)
        out = [i for i in self.executed() if self.upper(i, self.z) >= bar and self.entries[i].n < max_n]
        return sorted(out, key=lambda i: -self.upper(i, self.z))


def stalled(means: list[float], n: int, sigma: float, window: int = 3, floor: float = 1e-3) -> bool:
    """The convergence rule (module doc): the last ``window`` estimates, each of ``n``
    executions, lie within ``max(floor, 3.31 σ / √n)`` of each other."""
    if len(means) < window or n < 1:
        return False
    last = np.asarray(means[-window:])
    return bool(np.ptp(last) <= max(floor, RANGE3_95 * sigma / np.sqrt(n)))
