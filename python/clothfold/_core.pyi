"""Type stubs of the native module ``clothfold._core`` (hand-written; checked by stubtest)."""

from typing import Any, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "IcpResult",
    "__version__",
    "cloth_grid",
    "cloth_springs",
    "icp",
    "kabsch",
    "min_errors",
    "min_icp_error",
    "ring_permutations",
    "simulate",
    "simulate_many",
]

__version__: str

@final
class IcpResult:
    """The outcome of one ICP registration."""

    @property
    def transform(self) -> NDArray[np.float64]: ...
    @property
    def mean_error(self) -> float: ...
    @property
    def rmse(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def converged(self) -> bool: ...
    @property
    def start(self) -> int: ...

def kabsch(
    source: NDArray[np.float64],
    target: NDArray[np.float64],
    weights: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]: ...
def icp(
    source: NDArray[np.float64],
    target: NDArray[np.float64],
    max_iterations: int,
    tolerance: float,
    trim: float,
    restarts: int,
) -> IcpResult: ...
def min_icp_error(
    training_finals: NDArray[np.float64],
    final_frame: NDArray[np.float64],
    method_name: str,
    max_iterations: int,
    tolerance: float,
    trim: float,
    restarts: int,
    permutations: NDArray[np.int64] | None = None,
) -> tuple[float, int]: ...
def min_errors(
    training_finals: NDArray[np.float64],
    finals: NDArray[np.float64],
    method_name: str,
    max_iterations: int,
    tolerance: float,
    trim: float,
    restarts: int,
    permutations: NDArray[np.int64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]: ...
def ring_permutations(n: int, corners: list[int]) -> NDArray[np.int64]: ...

# --- cloth simulator (clothfold.sim builds the description dicts) ---------------------------

def simulate(spec: dict[str, Any]) -> dict[str, Any]: ...
def simulate_many(specs: list[dict[str, Any]]) -> list[dict[str, Any]]: ...
def cloth_grid(
    width: float, height: float, nx: int, ny: int, origin: list[float], plane: str
) -> tuple[NDArray[np.float64], NDArray[np.int64]]: ...
def cloth_springs(cloth_spec: dict[str, Any]) -> dict[str, Any]: ...
