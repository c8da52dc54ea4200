"""Radial-basis-function regression from (reduced) observations to actions: the paper's f: O -> θ."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import RBFInterpolator
from scipy.spatial.distance import pdist

from clothfold._checks import matrix, positive
from clothfold.exceptions import ClothfoldError, InvalidArgumentError

__all__ = ["RBFRegressor"]

_KERNELS = ("gaussian", "multiquadric", "inverse_multiquadric", "thin_plate_spline", "cubic", "linear")


@dataclass
class RBFRegressor:
    """RBF network regression (scipy's ``RBFInterpolator``) with a data-driven shape parameter.

    Attributes:
        kernel: one of scipy's kernels; ``"gaussian"`` by default.
        epsilon: shape parameter; ``None`` sets it to 1 / (median pairwise input distance).
        smoothing: ridge term; 0 interpolates the training pairs exactly.
    """

    kernel: str = "gaussian"
    epsilon: float | None = None
    smoothing: float = 1e-6
    _model: RBFInterpolator | None = field(default=None, init=False, repr=False)
    _dims: tuple[int, int] = field(default=(0, 0), init=False, repr=False)

    def fit(self, x: ArrayLike, y: ArrayLike) -> RBFRegressor:
        """Fits ``y (N, Dy)`` as a function of ``x (N, Dx)``; returns ``self``."""
        if self.kernel not in _KERNELS:
            raise InvalidArgumentError(f"kernel: must be one of {_KERNELS}, got {self.kernel!r}", "kernel")
        xs = matrix("x", x, min_rows=2)
        ys = matrix("y", y, min_rows=2)
        if ys.shape[0] != xs.shape[0]:
            raise InvalidArgumentError(f"y: {ys.shape[0]} rows for {xs.shape[0]} inputs", "y")
        positive("smoothing", self.smoothing, allow_zero=True)
        eps = self.epsilon
        if eps is None:
            scale = float(np.median(pdist(xs)))
            if scale <= 0:
                raise InvalidArgumentError("x: all inputs coincide", "x")
            eps = 1.0 / scale
        positive("epsilon", eps)
        self._model = RBFInterpolator(xs, ys, kernel=self.kernel, epsilon=eps, smoothing=self.smoothing)
        self._dims = (xs.shape[1], ys.shape[1])
        return self

    def predict(self, x: ArrayLike) -> NDArray[np.float64]:
        """Predictions ``(M, Dy)`` at ``x (M, Dx)``."""
        if self._model is None:
            raise ClothfoldError("RBFRegressor.predict called before fit")
        return np.asarray(self._model(matrix("x", x, cols=self._dims[0])), dtype=np.float64)
