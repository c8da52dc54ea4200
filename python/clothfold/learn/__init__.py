"""Learning algorithms of the towel momentum fold: k-means exploration, PCA, RBF regression,
Gaussian expansion (the paper's Algorithm 2) and the modified PoWER policy search.

Each algorithm is a function or a small class taking a frozen config; randomness comes in as a
``numpy.random.Generator``.
"""

from clothfold.learn.expand import ExpandResult, expand
from clothfold.learn.kmeans import Clustering, KMeansConfig, explore
from clothfold.learn.pca import PCAModel, components_for, fit_pca
from clothfold.learn.power import (
    ActionNoise,
    PowerConfig,
    PowerSearch,
    converged,
    importance_update,
    modified_update,
)
from clothfold.learn.rbf import RBFRegressor

__all__ = [
    "ActionNoise",
    "Clustering",
    "ExpandResult",
    "KMeansConfig",
    "PCAModel",
    "PowerConfig",
    "PowerSearch",
    "RBFRegressor",
    "components_for",
    "converged",
    "expand",
    "explore",
    "fit_pca",
    "importance_update",
    "modified_update",
]
