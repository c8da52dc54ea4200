"""Type stubs of the native module ``clothfold._core`` (hand-written; checked by stubtest)."""

from typing import Any, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "AirSpec",
    "ClothSpec",
    "GraspSpec",
    "IcpResult",
    "ObstacleSpec",
    "SceneSpec",
    "SimOptions",
    "SimOutput",
    "TableSpec",
    "__version__",
    "_panic_probe",
    "clean",
    "cloth_grid",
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

# --- cloth simulator (clothfold.sim builds these frozen descriptions) -----------------------

@final
class ClothSpec:
    """A triangulated sheet with its material; building it builds (and checks) its springs."""

    def __new__(
        cls,
        vertices: NDArray[np.float64],
        triangles: NDArray[np.int64],
        areal_density: float,
        stretch: float,
        shear: float,
        bending: float,
        damping_time: float,
        thickness: float,
        grid: tuple[int, int] | None = None,
    ) -> ClothSpec: ...
    def springs(self) -> dict[str, NDArray[Any]]: ...

@final
class TableSpec:
    """A table top: height, friction coefficients and an optional extent."""

    def __new__(
        cls,
        top: float,
        friction: float,
        kinetic_friction: float,
        extent: tuple[float, float, float, float] | None = None,
    ) -> TableSpec: ...

@final
class AirSpec:
    """Air: density, drag and lift coefficients, wind velocity ``(T, 3)``."""

    def __new__(cls, density: float, drag: float, lift: float, velocity: NDArray[np.float64]) -> AirSpec: ...

@final
class ObstacleSpec:
    """A rigid obstacle: its kind and parameters, ``(T, 7)`` poses and friction."""

    def __new__(
        cls,
        kind: str,
        poses: NDArray[np.float64],
        friction: float,
        size: list[float],
        points: NDArray[np.float64] | None = None,
        triangles: NDArray[np.int64] | None = None,
    ) -> ObstacleSpec: ...

@final
class SceneSpec:
    """Everything the cloth meets: gravity, an optional table and air, obstacles, self-collision."""

    def __new__(
        cls,
        gravity: tuple[float, float, float],
        self_collision: bool,
        obstacles: list[ObstacleSpec],
        table: TableSpec | None = None,
        air: AirSpec | None = None,
    ) -> SceneSpec: ...

@final
class GraspSpec:
    """Particles held on a ``(T, P, 3)`` path from ``start`` until ``release``."""

    def __new__(
        cls, particles: NDArray[np.int64], path: NDArray[np.float64], start: float, release: float | None = None
    ) -> GraspSpec: ...

@final
class SimOptions:
    """How to run: duration, frame rate, substeps, the integrator and its settings, markers, records."""

    def __new__(
        cls,
        duration: float,
        frame_rate: float,
        substeps: int,
        integrator: str,
        velocity_damping: float,
        max_speed: float,
        marker_triangles: NDArray[np.int64],
        marker_weights: NDArray[np.float64],
        record_positions: bool,
        record_velocities: bool,
        long_range_attachments: bool = True,
        iterations: int | None = None,
        cg_tolerance: float | None = None,
        cg_max_iterations: int | None = None,
        initial_positions: NDArray[np.float64] | None = None,
        initial_velocities: NDArray[np.float64] | None = None,
    ) -> SimOptions: ...

@final
class SimOutput:
    """What one simulation produces: frames, markers, optional trajectories, final state, figures."""

    @property
    def times(self) -> NDArray[np.float64]: ...
    @property
    def markers(self) -> NDArray[np.float64]: ...
    @property
    def positions(self) -> NDArray[np.float64] | None: ...
    @property
    def velocities(self) -> NDArray[np.float64] | None: ...
    @property
    def final_positions(self) -> NDArray[np.float64]: ...
    @property
    def final_velocities(self) -> NDArray[np.float64]: ...
    @property
    def substeps(self) -> int: ...
    @property
    def max_strain(self) -> float: ...
    @property
    def contacts(self) -> int: ...
    @property
    def self_contacts(self) -> int: ...
    @property
    def cg_iterations(self) -> int: ...
    @property
    def wall_time(self) -> float: ...

def simulate(cloth: ClothSpec, scene: SceneSpec, grasps: list[GraspSpec], options: SimOptions) -> SimOutput: ...
def simulate_many(
    runs: list[tuple[ClothSpec, SceneSpec, list[GraspSpec], SimOptions]],
) -> list[SimOutput]: ...
def cloth_grid(
    width: float, height: float, nx: int, ny: int, origin: list[float], plane: str
) -> tuple[NDArray[np.float64], NDArray[np.int64]]: ...
