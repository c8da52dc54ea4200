"""Running simulations: :func:`simulate`, :func:`simulate_many` and their :class:`SimResult`."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from clothfold import _core
from clothfold._checks import as_float_array
from clothfold.exceptions import InvalidArgumentError
from clothfold.sim.cloth import Cloth
from clothfold.sim.integrators import (
    ImplicitEuler,
    IntegratorSettings,
    ProjectiveDynamics,
    SymplecticEuler,
    Xpbd,
    settings_for,
)
from clothfold.sim.scene import Grasp, Scene

__all__ = ["DEFAULT_SUBSTEPS", "SimResult", "SimState", "SimStats", "simulate", "simulate_many"]

Integrator = Literal["xpbd", "symplectic_euler", "pd", "implicit"]
Record = Literal["markers", "positions", "velocities"]
_Run = tuple[_core.ClothSpec, _core.SceneSpec, list[_core.GraspSpec], _core.SimOptions]

#: Substeps per output frame when none are given: XPBD at 120 Hz needs few (chosen by the
#: benchmark's strain criterion, see the README, cloth simulator section); the explicit reference needs many;
#: projective dynamics (implicit) is stable at one, but needs a few for the strain criterion;
#: so does implicit Euler with conjugate gradients.
DEFAULT_SUBSTEPS: dict[str, int] = {"xpbd": 8, "symplectic_euler": 200, "pd": 2, "implicit": 2}

#: Local-global iterations per substep of projective dynamics when none are given.
DEFAULT_ITERATIONS = 10

#: Implicit Euler's conjugate gradients stop once the preconditioned residual has fallen to this
#: fraction of its start value ...
DEFAULT_CG_TOLERANCE = 1e-3
#: ... or after this many iterations, whichever comes first.
DEFAULT_CG_MAX_ITERATIONS = 200


@dataclass(frozen=True, eq=False)
class SimState:
    """Particle positions and velocities, ``(N, 3)`` each."""

    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]


@dataclass(frozen=True)
class SimStats:
    """Figures about a run.

    Attributes:
        substeps: substeps taken in all.
        max_strain: largest structural-spring strain ``|d| / L - 1`` at any output frame.
        contacts: particles touching the table or an obstacle at the last frame.
        self_contacts: particle-triangle self-contacts at the last frame.
        wall_time: wall-clock seconds (the only output that varies between identical runs).
        cg_iterations: conjugate-gradient iterations in all (``integrator="implicit"``; else 0).
    """

    substeps: int
    max_strain: float
    contacts: int
    self_contacts: int
    wall_time: float
    cg_iterations: int = 0


@dataclass(frozen=True, eq=False)
class SimResult:
    """The outcome of :func:`simulate`.

    Attributes:
        times: ``(T,)`` frame times from 0 (s).
        markers: ``(T, K, 3)`` marker positions.
        positions: ``(T, N, 3)`` particle positions if ``"positions"`` was recorded, else None.
        velocities: ``(T, N, 3)`` particle velocities if recorded, else None.
        final: the state after the last frame (to continue from with ``state=``).
        stats: substeps, strain, contacts, wall time.
    """

    times: NDArray[np.float64]
    markers: NDArray[np.float64] = field(repr=False)
    positions: NDArray[np.float64] | None = field(repr=False)
    velocities: NDArray[np.float64] | None = field(repr=False)
    final: SimState = field(repr=False)
    stats: SimStats


def _spec(
    cloth: Cloth,
    scene: Scene,
    grasps: Iterable[Grasp],
    duration: float,
    frame_rate: float,
    record: Sequence[Record] | str,
    substeps: int | None,
    integrator: Integrator | IntegratorSettings,
    velocity_damping: float,
    long_range_attachments: bool,
    max_speed: float,
    state: SimState | None,
    iterations: int = DEFAULT_ITERATIONS,
    cg_tolerance: float = DEFAULT_CG_TOLERANCE,
    cg_max_iterations: int = DEFAULT_CG_MAX_ITERATIONS,
) -> _Run:
    if not isinstance(cloth, Cloth):
        raise InvalidArgumentError("cloth: must be a clothfold.sim.Cloth", "cloth")
    if not isinstance(scene, Scene):
        raise InvalidArgumentError("scene: must be a clothfold.sim.Scene", "scene")
    grasps = list(grasps)
    if not all(isinstance(g, Grasp) for g in grasps):
        raise InvalidArgumentError("grasps: must be clothfold.sim.Grasp instances", "grasps")
    channels: tuple[str, ...] = (record,) if isinstance(record, str) else tuple(record)
    unknown = set(channels) - {"markers", "positions", "velocities"}
    if unknown:
        raise InvalidArgumentError(f"record: unknown channels {sorted(unknown)}", "record")
    method = settings_for(integrator)
    steps = DEFAULT_SUBSTEPS[method.name] if substeps is None else substeps
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise InvalidArgumentError(f"substeps: must be an int >= 1, got {substeps!r}", "substeps")
    if isinstance(iterations, bool) or not isinstance(iterations, int | np.integer) or iterations < 1:
        raise InvalidArgumentError(f"iterations: must be an int >= 1, got {iterations!r}", "iterations")
    # Types here; the ranges are checked once, by the core (cg::Settings::validate).
    if isinstance(cg_max_iterations, bool) or not isinstance(cg_max_iterations, int | np.integer):
        raise InvalidArgumentError(f"cg_max_iterations: must be an int, got {cg_max_iterations!r}", "cg_max_iterations")
    if isinstance(cg_tolerance, bool) or not isinstance(cg_tolerance, int | float | np.floating):
        raise InvalidArgumentError(f"cg_tolerance: must be a number, got {cg_tolerance!r}", "cg_tolerance")
    if isinstance(integrator, str):  # the name with the keyword arguments' settings
        from_keywords: dict[str, IntegratorSettings] = {
            "xpbd": Xpbd(bool(long_range_attachments)),
            "symplectic_euler": SymplecticEuler(),
            "pd": ProjectiveDynamics(int(iterations)),
            "implicit": ImplicitEuler(float(cg_tolerance), int(cg_max_iterations)),
        }
        method = from_keywords[method.name]
    numbers: dict[str, float] = {}
    given = (("duration", duration), ("frame_rate", frame_rate), ("velocity_damping", velocity_damping))
    for name, value in (*given, ("max_speed", max_speed)):
        try:
            numbers[name] = float(value)
        except (TypeError, ValueError) as exc:
            raise InvalidArgumentError(f"{name}: must be a number, got {value!r}", name) from exc
    options = _core.SimOptions(
        numbers["duration"],
        numbers["frame_rate"],
        int(steps),
        method.name,
        numbers["velocity_damping"],
        numbers["max_speed"],
        cloth.markers.triangles,
        cloth.markers.weights,
        "positions" in channels,
        "velocities" in channels,
        long_range_attachments=method.long_range_attachments if isinstance(method, Xpbd) else False,
        iterations=method.iterations if isinstance(method, ProjectiveDynamics) else None,
        cg_tolerance=method.cg_tolerance if isinstance(method, ImplicitEuler) else None,
        cg_max_iterations=method.cg_max_iterations if isinstance(method, ImplicitEuler) else None,
        initial_positions=None if state is None else as_float_array("positions", state.positions),
        initial_velocities=None if state is None else as_float_array("velocities", state.velocities),
    )
    return cloth.spec(), scene.spec(), [g.spec() for g in grasps], options


def _result(raw: _core.SimOutput) -> SimResult:
    stats = SimStats(
        substeps=raw.substeps,
        max_strain=raw.max_strain,
        contacts=raw.contacts,
        self_contacts=raw.self_contacts,
        wall_time=raw.wall_time,
        cg_iterations=raw.cg_iterations,
    )
    return SimResult(
        times=raw.times,
        markers=raw.markers,
        positions=raw.positions,
        velocities=raw.velocities,
        final=SimState(raw.final_positions, raw.final_velocities),
        stats=stats,
    )


def simulate(
    cloth: Cloth,
    scene: Scene | None = None,
    grasps: Iterable[Grasp] = (),
    duration: float = 5.0,
    frame_rate: float = 120.0,
    record: Sequence[Record] | str = ("markers",),
    *,
    substeps: int | None = None,
    integrator: Integrator | IntegratorSettings = "xpbd",
    velocity_damping: float = 0.0,
    long_range_attachments: bool = True,
    max_speed: float = 100.0,
    state: SimState | None = None,
    iterations: int = DEFAULT_ITERATIONS,
    cg_tolerance: float = DEFAULT_CG_TOLERANCE,
    cg_max_iterations: int = DEFAULT_CG_MAX_ITERATIONS,
) -> SimResult:
    """Simulates ``cloth`` in ``scene`` for ``duration`` seconds, output at ``frame_rate``.

    Frames are at ``k / frame_rate`` for ``k = 0 .. floor(duration * frame_rate)`` (so ``times``
    starts at 0), each split into ``substeps`` steps of the chosen integrator: ``"xpbd"`` (the
    production method: XPBD with one sweep per substep and long-range attachments to the held
    particles), ``"symplectic_euler"`` (the explicit reference, for validation; needs many
    substeps) or ``"pd"`` (projective dynamics, Liu et al. 2013: implicit Euler by ``iterations``
    local-global iterations per substep with a prefactored sparse Cholesky; it ignores the
    springs' damping coefficients, its implicit step dissipates more) or ``"implicit"`` (implicit
    Euler with conjugate gradients, Baraff & Witkin 1998: one linearised backward-Euler step per
    substep with the springs' stretch and damping Jacobians, solved by block-Jacobi preconditioned
    CG with the held particles as filtered constraints; CG stops when its preconditioned residual
    has fallen to ``cg_tolerance`` times its start value, or after ``cg_max_iterations``
    iterations). ``integrator`` may also be one of the frozen settings objects of
    :mod:`clothfold.sim.integrators` (``Xpbd``, ``SymplecticEuler``, ``ProjectiveDynamics``,
    ``ImplicitEuler``), whose fields then replace the matching keyword arguments (``iterations``,
    ``cg_tolerance``, ``cg_max_iterations``, ``long_range_attachments``). ``velocity_damping`` is a
    global rate (1/s), 0 by default. ``state`` starts from a previous run's ``final`` instead of
    the rest shape at rest.

    The native core runs with the GIL released. A state that turns non-finite, or a particle
    faster than ``max_speed`` (m/s), raises :class:`clothfold.exceptions.SimulationError` with
    the frame; bad arguments raise the matching ``clothfold.exceptions`` error naming them.

    Example:
        >>> import numpy as np
        >>> from clothfold.sim import Cloth, Scene, Table, Grasp, simulate
        >>> cloth = Cloth.grid(0.5, 0.5, 8, 8, mass=0.05, origin=(0, 0, 0.3))
        >>> hold = Grasp(particles=[0, 7], path=np.repeat(cloth.positions[[0, 7]][None], 2, axis=0))
        >>> result = simulate(cloth, Scene(table=Table(top=0.0)), [hold], duration=0.5)
        >>> result.markers.shape
        (61, 28, 3)
    """
    spec = _spec(
        cloth,
        Scene() if scene is None else scene,
        grasps,
        duration,
        frame_rate,
        record,
        substeps,
        integrator,
        velocity_damping,
        long_range_attachments,
        max_speed,
        state,
        iterations,
        cg_tolerance,
        cg_max_iterations,
    )
    return _result(_core.simulate(*spec))


def simulate_many(runs: Iterable[Mapping[str, Any]]) -> list[SimResult]:
    """Runs independent simulations in parallel (rayon, GIL released).

    Each run is a mapping of :func:`simulate`'s arguments (``cloth``, ``scene``, ``grasps``,
    ``duration``, …). Every result is bit-identical to running it alone; the first failure is
    raised.
    """
    specs = []
    for k, run in enumerate(runs):
        if not isinstance(run, Mapping):
            raise InvalidArgumentError(f"runs[{k}]: must be a mapping of simulate() arguments", "runs")
        args = dict(run)
        try:
            cloth = args.pop("cloth")
        except KeyError:
            raise InvalidArgumentError(f"runs[{k}]: needs a 'cloth'", "runs") from None
        specs.append(_spec_from_kwargs(cloth, args, k))
    return [_result(r) for r in _core.simulate_many(specs)]


def _spec_from_kwargs(cloth: Cloth, args: dict[str, Any], k: int) -> _Run:
    defaults: dict[str, Any] = {
        "scene": None,
        "grasps": (),
        "duration": 5.0,
        "frame_rate": 120.0,
        "record": ("markers",),
        "substeps": None,
        "integrator": "xpbd",
        "velocity_damping": 0.0,
        "long_range_attachments": True,
        "max_speed": 100.0,
        "state": None,
        "iterations": DEFAULT_ITERATIONS,
        "cg_tolerance": DEFAULT_CG_TOLERANCE,
        "cg_max_iterations": DEFAULT_CG_MAX_ITERATIONS,
    }
    unknown = set(args) - set(defaults)
    if unknown:
        raise InvalidArgumentError(f"runs[{k}]: unknown arguments {sorted(unknown)}", "runs")
    a = {**defaults, **args}
    scene = Scene() if a["scene"] is None else a["scene"]
    return _spec(
        cloth,
        scene,
        a["grasps"],
        a["duration"],
        a["frame_rate"],
        a["record"],
        a["substeps"],
        a["integrator"],
        a["velocity_damping"],
        a["long_range_attachments"],
        a["max_speed"],
        a["state"],
        a["iterations"],
        a["cg_tolerance"],
        a["cg_max_iterations"],
    )
