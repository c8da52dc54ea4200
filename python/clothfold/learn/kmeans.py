"""The exploration layer: Lloyd's k-means on the demonstrated actions, and the real demonstration
nearest each centroid (a centroid is only an average and may not fold at all)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.cluster import KMeans

from clothfold._checks import MAX_COUNT, integer, matrix, positive
from clothfold.exceptions import DegenerateInputError, InvalidArgumentError, NonFiniteError

__all__ = ["Clustering", "KMeansConfig", "explore"]


@dataclass(frozen=True)
class KMeansConfig:
    """Lloyd's k-means settings. ``n_clusters`` is the paper's M (10)."""

    n_clusters: int = 10
    n_init: int = 10
    max_iter: int = 300
    tol: float = 1e-10


@dataclass(frozen=True)
class Clustering:
    """The outcome of :func:`explore`.

    Attributes:
        centroids: ``(M, D)`` cluster means.
        labels: ``(N,)`` cluster of each action.
        inertia: sum of squared distances to the assigned centroids.
        representatives: ``(M,)`` index, for each cluster, of its member nearest the centroid.
    """

    centroids: NDArray[np.float64]
    labels: NDArray[np.int64]
    inertia: float
    representatives: NDArray[np.int64]


def explore(actions: ArrayLike, config: KMeansConfig = KMeansConfig(), *, rng: np.random.Generator) -> Clustering:
    """Clusters ``actions (N, D)`` with Lloyd's algorithm and picks a real action per cluster.

    Raises :class:`InvalidArgumentError` when there are fewer actions than clusters.
    """
    x = matrix("actions", actions)
    integer("n_clusters", config.n_clusters, minimum=1, maximum=MAX_COUNT)
    integer("n_init", config.n_init, minimum=1, maximum=MAX_COUNT)
    integer("max_iter", config.max_iter, minimum=1, maximum=MAX_COUNT)
    positive("tol", config.tol, allow_zero=True)
    if x.shape[0] < config.n_clusters:
        raise InvalidArgumentError(f"actions: {x.shape[0]} actions cannot make {config.n_clusters} clusters", "actions")
    distinct = len(np.unique(x, axis=0))
    if distinct < config.n_clusters:
        raise DegenerateInputError(
            f"actions: {distinct} distinct actions cannot make {config.n_clusters} clusters", "actions"
        )
    if not np.isfinite(np.square(x).sum()):
        raise NonFiniteError("actions: values too large for squared distances", "actions")
    km = KMeans(
        n_clusters=config.n_clusters,
        algorithm="lloyd",
        n_init=config.n_init,
        max_iter=config.max_iter,
        tol=config.tol,
        random_state=int(rng.integers(2**31 - 1)),
    ).fit(x)
    labels = km.labels_.astype(np.int64)
    centroids = km.cluster_centers_
    reps = np.empty(config.n_clusters, dtype=np.int64)
    for j in range(config.n_clusters):
        members = np.flatnonzero(labels == j)
        d = np.linalg.norm(x[members] - centroids[j], axis=1)
        reps[j] = members[np.argmin(d)]
    return Clustering(centroids=centroids, labels=labels, inertia=float(km.inertia_), representatives=reps)
