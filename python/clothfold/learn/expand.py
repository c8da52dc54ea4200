"""The expansion layer (the paper's Algorithm 2): a multivariate Gaussian fitted to the reduced
training observations is sampled until a sample's duration is within ε of the best explored
action's, and the RBF maps each accepted sample to a new action."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold._checks import matrix, positive
from clothfold.exceptions import InvalidArgumentError

__all__ = ["ExpandResult", "expand"]


@dataclass(frozen=True)
class ExpandResult:
    """The outcome of :func:`expand`.

    Attributes:
        actions: ``(m, Dθ)`` new actions (``m = l`` unless the draw budget ran out).
        samples: ``(m, k)`` the accepted samples in the reduced observation space.
        draws: how many samples were drawn in all.
    """

    actions: NDArray[np.float64]
    samples: NDArray[np.float64]
    draws: int

    @property
    def complete(self) -> bool:
        return self.actions.shape[0] > 0


def expand(
    reduced: ArrayLike,
    predict: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    duration_of: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    best_duration: float,
    *,
    n: int = 5,
    epsilon: float = 0.2,
    rng: np.random.Generator,
    max_draws: int = 100_000,
    batch: int = 256,
) -> ExpandResult:
    """Algorithm 2, run ``n`` times (the paper's l = 5).

    Args:
        reduced: ``(N, k)`` training observations in PCA space.
        predict: maps reduced observations ``(m, k)`` to actions ``(m, Dθ)`` (the trained RBF).
        duration_of: the duration in seconds of reduced observations ``(m, k)`` (e.g. the last
            frame's time channel after the inverse PCA).
        best_duration: duration of the best explored action, seconds.
        n: how many actions to generate.
        epsilon: acceptance window on the duration, seconds.
        rng: the random generator.
        max_draws: the draw budget; fewer than ``n`` actions come back when it runs out.
        batch: samples drawn per round.
    """
    z = matrix("reduced", reduced, min_rows=2)
    if n < 1:
        raise InvalidArgumentError(f"n: must be >= 1, got {n}", "n")
    positive("epsilon", epsilon)
    if not np.isfinite(best_duration):
        raise InvalidArgumentError("best_duration: must be finite", "best_duration")
    mu = z.mean(axis=0)
    sigma = np.cov(z, rowvar=False).reshape(z.shape[1], z.shape[1])
    accepted: list[NDArray[np.float64]] = []
    draws = 0
    while len(accepted) < n and draws < max_draws:
        m = min(batch, max_draws - draws)
        s = rng.multivariate_normal(mu, sigma, size=m, method="eigh")
        draws += m
        ok = np.abs(np.asarray(duration_of(s)) - best_duration) <= epsilon
        accepted.extend(s[ok][: n - len(accepted)])
    samples = np.array(accepted, dtype=np.float64).reshape(len(accepted), z.shape[1])
    actions = predict(samples) if len(accepted) else np.empty((0, 0))
    return ExpandResult(actions=np.asarray(actions, dtype=np.float64), samples=samples, draws=draws)
