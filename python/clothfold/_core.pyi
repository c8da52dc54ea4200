"""Type stubs of the native module ``clothfold._core`` (hand-written; checked by stubtest)."""

from typing import Any, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "IcpResult",
    "__version__",
    "_panic_probe",
    "clean",
    "cloth_grid",
    "cloth_springs",
    "fill_edges",
    "fill_pca",
    "fill_spline",
    "fit_edge",
    "icp",
    "kabsch",
    "min_errors",
    "min_icp_error",
    "resample",
    "resample_at",
    "ring_permutations",
    "simulate",
    "simulate_many",
    "to_fixed",
    "towel_edges",
    "track_markers",
    "visible_cameras",
]

__version__: str

def _panic_probe(message: str) -> None:
    """Panics inside the binding guard: raises ``InternalError`` (for the tests)."""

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

# --- motion capture (clothfold.mocap) ---

def track_markers(
    points: NDArray[np.float64],
    n_markers: int,
    max_jump: float,
    gate_growth: float,
    max_gate: float,
    predict_velocity: bool,
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]: ...
def towel_edges(frame: NDArray[np.float64]) -> tuple[list[int], list[int]]: ...
def fill_edges(
    points: NDArray[np.float64],
    methods: NDArray[np.uint8],
    corners: list[int],
    min_points: int,
    max_extrapolation: int,
) -> tuple[NDArray[np.float64], NDArray[np.uint8], int, int]: ...
def fill_spline(
    times: NDArray[np.float64],
    points: NDArray[np.float64],
    methods: NDArray[np.uint8],
    degree: int,
    context: int,
    max_gap: int,
) -> tuple[NDArray[np.float64], NDArray[np.uint8], int]: ...
def fill_pca(
    points: NDArray[np.float64],
    methods: NDArray[np.uint8],
    variance: float,
    max_gap: int,
    window: int,
    min_complete: int,
) -> tuple[NDArray[np.float64], NDArray[np.uint8], int]: ...
def clean(
    times: NDArray[np.float64],
    points: NDArray[np.float64],
    n_markers: int,
    max_jump: float,
    gate_growth: float,
    max_gate: float,
    predict_velocity: bool,
    layout: str,
    corners: list[int] | None,
    methods: list[str],
    min_edge_points: int,
    max_extrapolation: int,
    degree: int,
    context: int,
    spline_max_gap: int,
    max_gap: int,
    pca_variance: float,
    pca_window: int,
    pca_min_complete: int,
) -> tuple[
    NDArray[np.float64],
    NDArray[np.uint8],
    NDArray[np.int64],
    NDArray[np.int64],
    list[int],
    list[int],
    int,
    int,
]: ...
def visible_cameras(
    markers: NDArray[np.float64],
    cameras: NDArray[np.float64],
    vertices: NDArray[np.float64],
    triangles: NDArray[np.int64],
    clearance: float,
) -> NDArray[np.bool_]: ...
def fit_edge(
    points: NDArray[np.float64], positions: list[int], min_points: int
) -> tuple[list[float], list[list[float]], list[list[float]], tuple[float, float], list[float], list[float]] | None: ...

# --- trajectories (clothfold.trajectory) ---

def resample_at(
    times: NDArray[np.float64], values: NDArray[np.float64], new_times: NDArray[np.float64], method: str
) -> NDArray[np.float64]: ...
def resample(
    times: NDArray[np.float64], values: NDArray[np.float64], rate: float, method: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
def to_fixed(times: NDArray[np.float64], values: NDArray[np.float64], n: int, method: str) -> NDArray[np.float64]: ...

# --- cloth simulator (clothfold.sim builds the description dicts) ---------------------------

def simulate(spec: dict[str, Any]) -> dict[str, Any]: ...
def simulate_many(specs: list[dict[str, Any]]) -> list[dict[str, Any]]: ...
def cloth_grid(
    width: float, height: float, nx: int, ny: int, origin: list[float], plane: str
) -> tuple[NDArray[np.float64], NDArray[np.int64]]: ...
def cloth_springs(cloth_spec: dict[str, Any]) -> dict[str, Any]: ...
