"""Principal component analysis of the observations (the paper keeps 99 % of the variance)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.decomposition import PCA

from clothfold._checks import matrix
from clothfold.exceptions import DegenerateInputError, InvalidArgumentError, NonFiniteError

__all__ = ["PCAModel", "components_for", "fit_pca"]


@dataclass(frozen=True)
class PCAModel:
    """A fitted linear subspace: ``z = (x - mean) @ components.T``.

    Attributes:
        mean: ``(D,)``.
        components: ``(k, D)`` orthonormal rows, by decreasing variance.
        explained_variance: ``(k,)`` variance along each component.
        explained_ratio: ``(k,)`` fraction of the total variance along each component.
    """

    mean: NDArray[np.float64]
    components: NDArray[np.float64]
    explained_variance: NDArray[np.float64]
    explained_ratio: NDArray[np.float64]

    @property
    def n_components(self) -> int:
        return int(self.components.shape[0])

    def transform(self, x: ArrayLike) -> NDArray[np.float64]:
        """Coordinates ``(N, k)`` of ``x (N, D)`` in the subspace."""
        return (matrix("x", x, cols=self.mean.shape[0]) - self.mean) @ self.components.T

    def inverse(self, z: ArrayLike) -> NDArray[np.float64]:
        """Points ``(N, D)`` of the subspace with coordinates ``z (N, k)``."""
        return matrix("z", z, cols=self.n_components) @ self.components + self.mean


def _variance_fraction(variance: float) -> float:
    if not 0.0 < variance <= 1.0:
        raise InvalidArgumentError(f"variance: must be in (0, 1], got {variance}", "variance")
    return variance


def fit_pca(x: ArrayLike, variance: float = 0.99) -> PCAModel:
    """The fewest principal components of ``x (N, D)`` keeping ``variance`` of its variance."""
    data = matrix("x", x, min_rows=2)
    frac = _variance_fraction(variance)
    if np.all(data == data[0]):
        raise DegenerateInputError("x: every row is the same, so there is no variance to keep", "x")
    if not np.isfinite(np.square(data - data.mean(axis=0)).sum()):
        raise NonFiniteError("x: values too large for a finite variance", "x")
    full = PCA(svd_solver="full").fit(data)
    ratio = full.explained_variance_ratio_
    k = int(min(np.searchsorted(np.cumsum(ratio), frac - 1e-12) + 1, len(ratio)))
    return PCAModel(
        mean=full.mean_,
        components=full.components_[:k],
        explained_variance=full.explained_variance_[:k],
        explained_ratio=ratio[:k],
    )


def components_for(x: ArrayLike, fractions: Sequence[float] = (0.90, 0.95, 0.99)) -> dict[float, int]:
    """How many principal components of ``x`` keep each fraction of its variance (Fig. 4)."""
    data = matrix("x", x, min_rows=2)
    ratio = PCA(svd_solver="full").fit(data).explained_variance_ratio_
    cum = np.cumsum(ratio)
    return {f: int(min(np.searchsorted(cum, _variance_fraction(f) - 1e-12) + 1, len(ratio))) for f in fractions}
