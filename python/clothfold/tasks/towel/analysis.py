"""Learning analyses of the towel paper: the principal components kept at each frame rate (its
Fig. 4) and the regressor comparison of its Fig. 5 (NN, RBF, ν-SVR and ε-SVR for O → θ, with
reduced and full inputs, on a 90/10 split)."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.multioutput import MultiOutputRegressor
from sklearn.neural_network import MLPRegressor
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVR, NuSVR

from clothfold._checks import matrix
from clothfold.exceptions import InvalidArgumentError
from clothfold.learn import RBFRegressor, fit_pca
from clothfold.learn.power import ACTION_CHANNELS

__all__ = ["MODELS", "RegressorScore", "compare_regressors", "components_by_rate", "gripper_point_error"]


def components_by_rate(
    recordings: Sequence[tuple[ArrayLike, ArrayLike]],
    rates: Sequence[float] = (120.0, 60.0, 30.0, 15.0),
    fractions: Sequence[float] = (0.90, 0.95, 0.99),
    seconds: float = 5.0,
) -> dict[float, dict[float, int]]:
    """Fig. 4: principal components of the observations needed for each variance fraction when
    the captures ``(times (T,), points (T, K, 3))`` are down-sampled to each rate. As in the
    paper, a rate ``f`` gives fixed-length observations of ``f × seconds`` frames (the paper's
    30 Hz × 5 s = 150), each ``[t, markers]``, resampled evenly over each motion."""
    from clothfold.learn.pca import components_for
    from clothfold.trajectory import to_fixed

    if len(recordings) < 2:
        raise InvalidArgumentError(f"recordings: need at least 2, got {len(recordings)}", "recordings")
    out: dict[float, dict[float, int]] = {}
    for rate in rates:
        if not (np.isfinite(rate) and rate > 0):
            raise InvalidArgumentError(f"rates: must be > 0, got {rate}", "rates")
        n = max(2, round(float(rate) * seconds))
        x = np.stack([to_fixed(t, p, n=n).ravel() for t, p in recordings])
        out[float(rate)] = components_for(x, fractions)
    return out


def gripper_point_error(predicted: ArrayLike, actual: ArrayLike) -> float:
    """Mean Euclidean distance (metres) between predicted and actual gripper positions of actions
    in the paper's layout (frames of ``[t, xl, yl, zl, xr, yr, zr]``), over frames and grippers."""
    p = matrix("predicted", predicted)
    a = matrix("actual", actual, cols=p.shape[1])
    if p.shape != a.shape or p.shape[1] % ACTION_CHANNELS:
        raise InvalidArgumentError(f"actual: shapes {p.shape} and {a.shape} are not matching actions", "actual")
    frames = p.shape[1] // ACTION_CHANNELS
    d = (p - a).reshape(p.shape[0], frames, ACTION_CHANNELS)[:, :, 1:].reshape(p.shape[0], frames, 2, 3)
    return float(np.linalg.norm(d, axis=3).mean())


@dataclass(frozen=True)
class RegressorScore:
    """One bar of Fig. 5: a model, its inputs, its test error and its training time."""

    name: str
    inputs: str
    n_inputs: int
    mean_error_cm: float
    train_ms: float


class _Scaled:
    """A regressor fitted to standardised targets (SVR and MLP need comparable output scales),
    and optionally standardised inputs (the MLP)."""

    def __init__(self, model: object, scale_inputs: bool = False) -> None:
        self.model = model
        self.scaler = StandardScaler()
        self.inputs = StandardScaler() if scale_inputs else None

    def _x(self, x: NDArray[np.float64], fit: bool) -> NDArray[np.float64]:
        if self.inputs is None:
            return x
        return self.inputs.fit_transform(x) if fit else self.inputs.transform(x)

    def fit(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> _Scaled:
        self.model.fit(self._x(x, True), self.scaler.fit_transform(y))  # type: ignore[attr-defined]
        return self

    def predict(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.scaler.inverse_transform(self.model.predict(self._x(x, False)))  # type: ignore[attr-defined]


class _PrecomputedRBF:
    """An SVR per output on one shared RBF Gram matrix (``gamma = 1 / (D var(x))``, scikit-learn's
    "scale"): the kernel of the inputs is computed once rather than once per output."""

    def __init__(self, make: Callable[[], object]) -> None:
        self.model = MultiOutputRegressor(make())  # type: ignore[arg-type]

    def _gram(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        d2 = np.sum(x**2, 1)[:, None] + np.sum(self.x**2, 1)[None, :] - 2 * x @ self.x.T
        return np.exp(-self.gamma * np.maximum(d2, 0.0))

    def fit(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> _PrecomputedRBF:
        self.x = x
        self.gamma = 1.0 / (x.shape[1] * max(float(x.var()), 1e-300))
        self.model.fit(self._gram(x), y)
        return self

    def predict(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.model.predict(self._gram(x))


def _nn(seed: int) -> _Scaled:
    mlp = MLPRegressor(hidden_layer_sizes=(64,), max_iter=1000, alpha=1e-3, tol=1e-5, random_state=seed)
    return _Scaled(mlp, scale_inputs=True)


def _nu_svr(seed: int) -> _Scaled:
    return _Scaled(_PrecomputedRBF(lambda: NuSVR(C=10.0, nu=0.5, kernel="precomputed")))


def _eps_svr(seed: int) -> _Scaled:
    return _Scaled(_PrecomputedRBF(lambda: SVR(C=10.0, epsilon=0.01, kernel="precomputed")))


def _rbf(seed: int) -> RBFRegressor:
    return RBFRegressor(kernel="gaussian", smoothing=1e-6)


#: The models of Fig. 5, by name: factories taking a seed.
MODELS: dict[str, Callable[[int], object]] = {"NN": _nn, "RBF": _rbf, "nu-SVR": _nu_svr, "eps-SVR": _eps_svr}


def compare_regressors(
    observations: ArrayLike,
    actions: ArrayLike,
    *,
    rng: np.random.Generator,
    variance: float = 0.99,
    test_fraction: float = 0.1,
    models: Sequence[str] = tuple(MODELS),
) -> list[RegressorScore]:
    """Trains each model on a random ``1 - test_fraction`` of the pairs, with PCA-reduced and
    with full observations, and scores the held-out pairs by :func:`gripper_point_error`.

    The PCA is fitted on the training split only.
    """
    o = matrix("observations", observations, min_rows=4)
    a = matrix("actions", actions, min_rows=4)
    if a.shape[0] != o.shape[0]:
        raise InvalidArgumentError(f"actions: {a.shape[0]} rows for {o.shape[0]} observations", "actions")
    if not 0.0 < test_fraction < 1.0:
        raise InvalidArgumentError(f"test_fraction: must be in (0, 1), got {test_fraction}", "test_fraction")
    unknown = [m for m in models if m not in MODELS]
    if unknown:
        raise InvalidArgumentError(f"models: unknown {unknown}; known {list(MODELS)}", "models")
    order = rng.permutation(o.shape[0])
    n_test = max(1, round(test_fraction * o.shape[0]))
    test, train = order[:n_test], order[n_test:]
    pca = fit_pca(o[train], variance)
    inputs = {
        "reduced": (pca.transform(o[train]), pca.transform(o[test])),
        "full": (o[train], o[test]),
    }
    seed = int(rng.integers(2**31 - 1))
    scores = []
    for name in models:
        for label, (x_train, x_test) in inputs.items():
            model = MODELS[name](seed)
            t0 = time.perf_counter()
            model.fit(x_train, a[train])  # type: ignore[attr-defined]
            train_ms = 1000.0 * (time.perf_counter() - t0)
            err = gripper_point_error(model.predict(x_test), a[test])  # type: ignore[attr-defined]
            scores.append(RegressorScore(name, label, x_train.shape[1], 100.0 * err, train_ms))
    return scores
