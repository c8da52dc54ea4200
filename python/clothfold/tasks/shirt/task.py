"""The sleeve fold as a learning task: state, control, marker distance, E_m, the teacher.

An episode is ``n_moves`` moves of the right hand, each of ``step_seconds``: the control
``u = [ẋ_r, ẏ_r, ż_r, θ]`` sets the hand's velocity for the move (each component within
``±max_speed``) and the yaw signal (``θ < 0`` turns the hand to -π/2 about its approach axis,
``θ >= 0`` back to 0; the turn happens during the move). So an episode holds ``n_moves`` moves
and ``n_moves`` yaw decisions, as the paper's. The hand stays in a workspace box around its start
and at least ``pad_clearance`` in front of the chest pad (the robot does not push through
itself); the state's velocity is the hand's actual one.

The state after each move is the paper's Eq. (2),
``x = [x_r, y_r, z_r, w·d_m, ẋ_r, ẏ_r, ż_r, θ]`` (``θ`` the hand's yaw, 0 or -π/2), where
``d_m`` is the distance of the tracked marker — the front waist hem marker on the folded side
(the paper's yellow one) — from its goal position, the teacher's. When that marker cannot be
seen from in front of the robot (its face turned away, or cloth in front of it), ``d_m`` is
measured on the back waist hem marker at the same point (the green one) and
``hidden_offset`` (-0.1) is added, as in the paper. Without the marker term the state is the
same less ``w·d_m`` (7 dimensions).

``E_m`` of an episode is the distance (m) of the tracked marker from its goal at the end of the
episode (the paper's "distance from the marker to the goal position"), measured on the true
marker position. Learning succeeds when ``E_m < success_threshold`` in ``success_run``
consecutive episodes.

The teacher (:func:`teacher_controls`) is a scripted fold, simulated once: its final marker
positions are the goals and its final hand state the hand part of ``x_target``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold._checks import as_float_array
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.sim import SimState, simulate
from clothfold.tasks.shirt.garment import MARKER_NAMES
from clothfold.tasks.shirt.scene import ChestConfig, ChestScene, chest_scene

__all__ = [
    "TRACKED_BACK",
    "TRACKED_FRONT",
    "Demonstration",
    "Episode",
    "MoveRecord",
    "ShirtTask",
    "TaskConfig",
    "consecutive_success",
    "default_task",
    "marker_visibility",
    "teacher_controls",
]

#: The tracked marker (the folded side's front waist hem, the paper's yellow) and its back-side
#: twin (green), as indices into :data:`clothfold.tasks.shirt.garment.MARKER_NAMES`.
TRACKED_FRONT = MARKER_NAMES.index("front_waist_left")
TRACKED_BACK = MARKER_NAMES.index("back_waist_left")

#: The camera looks at the robot from in front: it sees faces whose normal has a +x component.
VIEW = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class TaskConfig:
    """The task.

    Attributes:
        chest: the scene.
        n_moves: moves (and yaw decisions) per episode.
        step_seconds: duration of one move (s).
        max_speed: largest hand speed per axis (m/s).
        marker_weight: ``w`` of the state's ``w·d_m``.
        hidden_offset: added to ``d_m`` when it is measured on the back-side marker.
        success_threshold: ``E_m`` below this counts as a good fold (m).
        success_run: consecutive good folds that end learning.
        workspace: ``(x_lo, x_hi, y_lo, y_hi, z_lo, z_hi)`` of the hand around its start (m).
        pad_clearance: the hand keeps this far in front of the pad's face (m).
        grid_step: the length of the teacher's moves and of the discrete task's unit moves (m).
        max_spread: the right hand keeps within this many body widths of the left hand's
            shoulder point (the hands cannot pull the shirt much longer than it is between
            them: beyond that the cloth would tear, and the simulator's constraints fight).
    """

    chest: ChestConfig = field(default_factory=ChestConfig)
    n_moves: int = 10
    step_seconds: float = 0.4
    max_speed: float = 0.15
    marker_weight: float = 1.0
    hidden_offset: float = -0.1
    success_threshold: float = 0.15
    success_run: int = 5
    workspace: tuple[float, float, float, float, float, float] = (-0.05, 0.30, -0.10, 0.45, -0.45, 0.03)
    pad_clearance: float = 0.01
    grid_step: float = 0.06
    max_spread: float = 1.1

    def validate(self) -> None:
        """Raises :class:`InvalidArgumentError` naming the first invalid field."""
        self.chest.validate()
        for name in ("n_moves", "success_run"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InvalidArgumentError(f"{name}: must be an int >= 1, got {v!r}", name)
        for name in ("step_seconds", "max_speed", "success_threshold"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise InvalidArgumentError(f"{name}: must be > 0, got {v!r}", name)
        if not (math.isfinite(self.marker_weight) and 0.0 <= self.marker_weight <= 1.0):
            raise InvalidArgumentError(f"marker_weight: must be in [0, 1], got {self.marker_weight!r}", "marker_weight")
        if not math.isfinite(self.hidden_offset):
            raise InvalidArgumentError("hidden_offset: must be finite", "hidden_offset")
        w = self.workspace
        if (
            len(w) != 6
            or not all(math.isfinite(v) for v in w)
            or not (w[0] < 0 < w[1] and w[2] < 0 < w[3] and w[4] < 0 < w[5])
        ):
            raise InvalidArgumentError("workspace: must be (lo, hi) x 3 around the start, lo < 0 < hi", "workspace")
        if not (math.isfinite(self.max_spread) and self.max_spread > 0):
            raise InvalidArgumentError(f"max_spread: must be > 0, got {self.max_spread!r}", "max_spread")
        if not (math.isfinite(self.pad_clearance) and self.pad_clearance >= 0):
            raise InvalidArgumentError("pad_clearance: must be >= 0", "pad_clearance")
        frames = self.step_seconds * self.chest.frame_rate
        if abs(frames - round(frames)) > 1e-9 or round(frames) < 1:
            raise InvalidArgumentError(
                "step_seconds: must be a whole number (>= 1) of frames at chest.frame_rate", "step_seconds"
            )


def teacher_controls(config: TaskConfig | None = None) -> NDArray[np.float64]:
    """The scripted demonstration, ``(n_moves, 4)`` controls: the hand lifts the shoulder off
    the chest, carries it 0.36 m across the back panel, turning its yaw to -π/2 on the way, brings
    it down and lays it on the chest. Every move is one axis at ``grid_step`` per move, so the fold
    lies on the discrete task's grid (:mod:`clothfold.tasks.shirt.qlearning`) and within the
    speed limit."""
    cfg = TaskConfig() if config is None else config
    d = cfg.grid_step / cfg.step_seconds
    # (axis, sign, yaw signal) per move: +x off the chest, +y across, -z down, -x back onto it.
    script = [
        (0, 1, 1.0),
        (1, 1, 1.0),
        (1, 1, 1.0),
        (1, 1, -1.0),
        (1, 1, -1.0),
        (1, 1, -1.0),
        (1, 1, -1.0),
        (2, -1, -1.0),
        (2, -1, -1.0),
        (0, -1, -1.0),
    ]
    if cfg.n_moves != len(script):
        raise InvalidArgumentError(f"n_moves: the teacher's fold has {len(script)} moves, got {cfg.n_moves}", "n_moves")
    if d > cfg.max_speed + 1e-12:
        raise InvalidArgumentError("max_speed: too low for the teacher's moves of grid_step per step", "max_speed")
    u = np.zeros((len(script), 4))
    for k, (axis, sign, yaw) in enumerate(script):
        u[k, axis] = sign * d
        u[k, 3] = yaw
    return u


def _triangle_normals(positions: NDArray[np.float64], triangles: NDArray[np.int64]) -> NDArray[np.float64]:
    a, b, c = positions[triangles[:, 0]], positions[triangles[:, 1]], positions[triangles[:, 2]]
    n = np.cross(b - a, c - a)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-18)


def marker_visibility(
    positions: NDArray[np.float64],
    triangles: NDArray[np.int64],
    marker_triangles: NDArray[np.int64],
    markers: NDArray[np.float64],
    lift: float = 0.004,
) -> NDArray[np.bool_]:
    """Whether each marker can be seen from in front (+x, orthographic): its triangle's outward
    normal faces the camera and no triangle is crossed by the ray from ``lift`` in front of it
    towards +x (triangles sharing a vertex with the marker's own are ignored)."""
    normals = _triangle_normals(positions, triangles)
    a, b, c = positions[triangles[:, 0]], positions[triangles[:, 1]], positions[triangles[:, 2]]
    e1, e2 = b - a, c - a
    pvec = np.cross(VIEW, e2)
    det = (e1 * pvec).sum(1)
    ok = np.abs(det) > 1e-14
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    out = np.empty(len(markers), dtype=bool)
    for k, (f, p) in enumerate(zip(marker_triangles, markers, strict=True)):
        if normals[f] @ VIEW <= 0.0:
            out[k] = False
            continue
        origin = p + lift * VIEW
        tvec = origin - a
        u = (tvec * pvec).sum(1) * inv
        qvec = np.cross(tvec, e1)
        v = (qvec @ VIEW) * inv
        t = (qvec * e2).sum(1) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        own = np.isin(triangles, triangles[f]).any(axis=1)
        out[k] = not np.any(hit & ~own)
    return out


def consecutive_success(e_m: ArrayLike, threshold: float, run: int) -> int | None:
    """The 1-based episode at which ``E_m < threshold`` has held for ``run`` consecutive
    episodes for the first time, or ``None``."""
    streak = 0
    for k, e in enumerate(np.asarray(e_m, dtype=np.float64).reshape(-1)):
        streak = streak + 1 if e < threshold else 0
        if streak >= run:
            return k + 1
    return None


@dataclass(frozen=True, eq=False)
class MoveRecord:
    """What one move did: the hand at its end, the yaw, the markers and their visibility."""

    hand: NDArray[np.float64]
    velocity: NDArray[np.float64]
    yaw: float
    markers: NDArray[np.float64]
    visible: NDArray[np.bool_]
    d_m: float
    positions: NDArray[np.float64] = field(repr=False)


class Episode:
    """One episode in progress: the cloth's state (hidden from the learner), the hand and yaw.

    Use :meth:`ShirtTask.reset` to start one and :meth:`move` to apply a control.
    """

    def __init__(self, task: ShirtTask, record_frames: bool = False) -> None:
        self.task = task
        sc = task.scene
        self.state: SimState = sc.start
        self.hand = sc.hand_start.copy()
        self.velocity = np.zeros(3)
        self.yaw = 0.0
        self.moves: list[MoveRecord] = []
        self.record_frames = record_frames
        self.frames: list[NDArray[np.float64]] = []
        first = task._observe(self.state.positions)
        self.initial = MoveRecord(self.hand.copy(), self.velocity.copy(), 0.0, *first, self.state.positions)

    @property
    def done(self) -> bool:
        """Whether all moves have been made."""
        return len(self.moves) >= self.task.config.n_moves

    def state_vector(self, marker_term: bool = True) -> NDArray[np.float64]:
        """The current state ``x`` (8 values, or 7 without the marker term)."""
        rec = self.moves[-1] if self.moves else self.initial
        return self.task.state_of(rec, marker_term)

    def move(self, control: ArrayLike) -> MoveRecord:
        """Applies ``control = [ẋ, ẏ, ż, θ]`` for one move and simulates the cloth."""
        if self.done:
            raise InvalidArgumentError("control: the episode is over (all moves made)", "control")
        u = as_float_array("control", control).reshape(-1)
        if u.shape != (4,):
            raise ShapeError(
                f"control: expected 4 values [vx, vy, vz, theta], got shape {np.shape(control)}", "control"
            )
        if not np.all(np.isfinite(u)):
            raise NonFiniteError("control: non-finite value", "control")
        cfg = self.task.config
        sc = self.task.scene
        dt = cfg.step_seconds
        v = np.clip(u[:3], -cfg.max_speed, cfg.max_speed)
        target = self.task.clamp_hand(self.hand + v * dt)
        yaw = -0.5 * math.pi if u[3] < 0 else 0.0
        n = round(dt * cfg.chest.frame_rate)
        s = np.linspace(0.0, 1.0, n + 1)
        path = self.hand + s[:, None] * (target - self.hand)
        yaws = self.yaw + s * (yaw - self.yaw)
        result = simulate(
            sc.cloth,
            sc.scene,
            sc.grasps(path, yaws),
            duration=dt,
            frame_rate=cfg.chest.frame_rate,
            record=("positions",) if self.record_frames else (),
            substeps=cfg.chest.substeps,
            state=self.state,
        )
        if self.record_frames and result.positions is not None:
            self.frames.extend(result.positions[1:] if self.frames else result.positions)
        self.state = result.final
        self.velocity = (target - self.hand) / dt
        self.hand = target
        self.yaw = yaw
        rec = MoveRecord(
            self.hand.copy(), self.velocity.copy(), yaw, *self.task._observe(self.state.positions), self.state.positions
        )
        self.moves.append(rec)
        return rec

    def e_m(self) -> float:
        """The distance of the tracked marker from its goal now (m)."""
        rec = self.moves[-1] if self.moves else self.initial
        return float(np.linalg.norm(rec.markers[TRACKED_FRONT] - self.task.goal_markers[TRACKED_FRONT]))


class ShirtTask:
    """The sleeve-fold task: the scene, the teacher's goal, and episodes.

    ``ShirtTask(config)`` builds the scene (cached), simulates the teacher's demonstration
    (:attr:`demonstration`) and keeps its final markers as the goals (:attr:`goal_markers`) and
    its final hand state as the hand part of the target (:attr:`target`).
    """

    def __init__(self, config: TaskConfig | None = None) -> None:
        cfg = TaskConfig() if config is None else config
        if not isinstance(cfg, TaskConfig):
            raise InvalidArgumentError("config: must be a TaskConfig", "config")
        cfg.validate()
        self.config = cfg
        self.scene: ChestScene = chest_scene(cfg.chest)
        self.demonstration = _demonstration(self)
        self.goal_markers = self.demonstration.markers.copy()
        self.goal_markers.setflags(write=False)

    # --- geometry --------------------------------------------------------------------------

    def clamp_hand(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """``p`` kept in the workspace box, within ``max_spread`` of the left hand and in front
        of the pad."""
        cfg = self.config
        w = cfg.workspace
        sc = self.scene
        h0 = sc.hand_start
        q = np.clip(p, h0 + np.array(w[0::2]), h0 + np.array(w[1::2]))
        anchor = sc.left_anchor
        reach = cfg.max_spread * sc.config.pattern.body_width
        d = np.linalg.norm(q - anchor)
        if d > reach:
            q = anchor + (q - anchor) * (reach / d)
        q[0] = max(q[0], float(sc.face_x(q[2], q[1])) + cfg.pad_clearance)
        return q

    # --- observation -----------------------------------------------------------------------

    def _observe(self, positions: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_], float]:
        g = self.scene.garment
        tri = g.triangles[g.markers.triangles]
        markers = np.einsum("kj,kjd->kd", g.markers.weights, positions[tri])
        visible = marker_visibility(positions, g.triangles, g.markers.triangles, markers)
        return markers, visible, self.marker_distance(markers, visible)

    def marker_distance(self, markers: NDArray[np.float64], visible: NDArray[np.bool_]) -> float:
        """``d_m``: the tracked marker's distance from its goal, or the back-side marker's plus
        ``hidden_offset`` when the tracked one is hidden."""
        goal = self.goal_markers[TRACKED_FRONT]
        if visible[TRACKED_FRONT]:
            return float(np.linalg.norm(markers[TRACKED_FRONT] - goal))
        return float(np.linalg.norm(markers[TRACKED_BACK] - goal)) + self.config.hidden_offset

    def state_of(self, rec: MoveRecord, marker_term: bool = True) -> NDArray[np.float64]:
        """The state vector of a move's outcome."""
        head = [*rec.hand, self.config.marker_weight * rec.d_m] if marker_term else list(rec.hand)
        return np.array([*head, *rec.velocity, rec.yaw])

    @property
    def target(self) -> NDArray[np.float64]:
        """``x_target`` (8,): the teacher's final hand position, ``w·d_m = 0``, zero velocity,
        the teacher's final yaw."""
        demo = self.demonstration
        return np.array([*demo.hand[-1], 0.0, 0.0, 0.0, 0.0, demo.yaw[-1]])

    def reset(self, record_frames: bool = False) -> Episode:
        """A new episode from the settled start."""
        return Episode(self, record_frames)


@dataclass(frozen=True, eq=False)
class Demonstration:
    """The teacher's fold, simulated: a smooth hand path through the scripted moves' waypoints
    (Catmull-Rom, at the frame rate) with the yaw turned smoothly during its switching move.

    Attributes:
        times: ``(T,)`` frame times (s).
        hand: ``(T, 3)`` the right hand's path.
        yaw: ``(T,)`` its yaw (rad).
        markers: ``(7, 3)`` the markers at the end: the goals.
        visible: ``(7,)`` their visibility at the end.
        positions: ``(N, 3)`` the cloth at the end.
    """

    times: NDArray[np.float64]
    hand: NDArray[np.float64]
    yaw: NDArray[np.float64]
    markers: NDArray[np.float64]
    visible: NDArray[np.bool_]
    positions: NDArray[np.float64] = field(repr=False)


def _demonstration(task: ShirtTask) -> Demonstration:
    cfg = task.config
    u = teacher_controls(cfg)
    dt = cfg.step_seconds
    knots = [task.scene.hand_start.copy()]
    for v in u[:, :3]:
        knots.append(task.clamp_hand(knots[-1] + v * dt))
    pts = np.array(knots)
    ext = np.concatenate([pts[:1], pts, pts[-1:]])
    per = round(dt * cfg.chest.frame_rate)
    s = np.arange(per) / per
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    path = []
    yaw = []
    yaws = np.concatenate([[0.0], np.where(u[:, 3] < 0, -0.5 * math.pi, 0.0)])
    for k in range(len(u)):
        p0, p1 = ext[k + 1], ext[k + 2]
        m0, m1 = 0.5 * (ext[k + 2] - ext[k]), 0.5 * (ext[k + 3] - ext[k + 1])
        path.append(h00[:, None] * p0 + h10[:, None] * m0 + h01[:, None] * p1 + h11[:, None] * m1)
        yaw.append(yaws[k] + (yaws[k + 1] - yaws[k]) * 0.5 * (1 - np.cos(math.pi * s)))
    hand = np.concatenate([*path, pts[-1:]])
    yaw_arr = np.concatenate([*yaw, yaws[-1:]])
    sc = task.scene
    result = simulate(
        sc.cloth,
        sc.scene,
        sc.grasps(hand, yaw_arr),
        duration=len(u) * dt,
        frame_rate=cfg.chest.frame_rate,
        record=(),
        substeps=cfg.chest.substeps,
        state=sc.start,
    )
    g = sc.garment
    markers = np.einsum("kj,kjd->kd", g.markers.weights, result.final.positions[g.triangles[g.markers.triangles]])
    visible = marker_visibility(result.final.positions, g.triangles, g.markers.triangles, markers)
    times = np.arange(len(hand)) / cfg.chest.frame_rate
    return Demonstration(times, hand, yaw_arr, markers, visible, result.final.positions)


@lru_cache(maxsize=2)
def default_task() -> ShirtTask:
    """The default task (built once per process)."""
    return ShirtTask()
