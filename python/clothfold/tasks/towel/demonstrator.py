"""The synthetic human demonstrator of the momentum fold.

A person holds the two corners of a hanging towel's top edge in front of a table, swings it back,
then up and forward so that its lower half flies out over the table, brakes, and lowers the hands
so that the lower half lands flat on the table ahead of them. Each motion is a smooth path of
both hands through keyframes drawn from :class:`SwingFamily` — duration, back-swing, swing height
and reach, timing, and a slight asymmetry between the hands — free of any robot's limits.
The person (:class:`clothfold.tasks.towel.person.Person`) performs only the motions their body
allows (reach with a forward lean, hand speed): others are drawn again. Every performed motion is
simulated in the person's own scene with the cloth simulator at 120 Hz, the towel's corners in
the person's hands, and only the folds the person saw succeed (fold quality above a threshold)
are kept, as the paper records positive examples only. Each kept demonstration carries the
grips' exact paths (for diagnosis) and the hand markers the capture sees, offset from the grips
and turning with the wrist's roll.

The task frame: x forward (toward the table), y to the left, z up; the table's near edge is at
``x = table_near``. The towel's first grid axis runs along y (its width, between the hands), its
second along z (its hanging height); particle ``i + nx * j``, the top edge is ``j = ny - 1``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import PchipInterpolator

from clothfold.exceptions import InvalidArgumentError
from clothfold.mocap.capture import CaptureConfig
from clothfold.sim import Air, Cloth, Grasp, Scene, SimResult, Table, simulate_many, towel
from clothfold.tasks.towel.metrics import fold_quality
from clothfold.tasks.towel.person import Person, hand_markers, wrist_roll

__all__ = ["TOWEL_CAPTURE", "Demonstration", "Swing", "SwingFamily", "TowelTask", "demonstrate", "simulate_swings"]

#: The capture of the towel's markers: they sit on its rim, so the cameras see them from either
#: side of the cloth (the cloth still occludes them when it lies between marker and camera).
TOWEL_CAPTURE = CaptureConfig(one_sided=False)


@dataclass(frozen=True)
class TowelTask:
    """The scene of the fold: table, towel, where the towel starts, simulation settings.

    Attributes:
        table_top: height of the table top, m.
        table_near: x of the table's near edge, m; the table extends ``table_depth`` beyond it.
        table_depth, table_width: table size, m (centred on y = 0).
        towel_width, towel_height: the towel, m (held by the corners of a ``towel_width`` edge).
        nx, ny: particles along the towel's width and height.
        start_gap: the hanging towel's bottom edge above the table top at the start, m.
        start_setback: the hanging towel's distance in front of the table's near edge, m.
        friction, kinetic_friction: cloth on table.
        frame_rate: output rate, Hz.
        substeps: simulator substeps per frame (``None``: the simulator's default).
        min_quality: fold quality a demonstration needs to be kept.
    """

    table_top: float = 0.72
    table_near: float = 0.35
    table_depth: float = 0.8
    table_width: float = 1.4
    towel_width: float = 0.9
    towel_height: float = 0.5
    nx: int = 19
    ny: int = 11
    start_gap: float = 0.17
    start_setback: float = 0.12
    friction: float = 0.6
    kinetic_friction: float = 0.5
    frame_rate: float = 120.0
    substeps: int | None = None
    min_quality: float = 0.9

    def cloth(self) -> Cloth:
        """The towel at its start: hanging in the y-z plane, with the 28 ring markers."""
        origin = (
            self.table_near - self.start_setback,
            0.0,
            self.table_top + self.start_gap + self.towel_height / 2,
        )
        return towel(self.nx, self.ny, width=self.towel_width, height=self.towel_height, plane="yz", origin=origin)

    @property
    def held(self) -> list[int]:
        """The particles at the two top corners: left hand (+y) first, then right."""
        top = self.nx * (self.ny - 1)
        return [top + self.nx - 1, top]

    def scene(self) -> Scene:
        """Table (with friction), still air, self-collision on."""
        extent = (
            self.table_near,
            self.table_near + self.table_depth,
            -self.table_width / 2,
            self.table_width / 2,
        )
        table = Table(top=self.table_top, friction=self.friction, kinetic_friction=self.kinetic_friction, extent=extent)
        return Scene(table=table, air=Air(), self_collision=True)

    def lower_half(self, cloth: Cloth) -> NDArray[np.bool_]:
        """Particles of the towel's lower half (rest height at or below the middle)."""
        z = cloth.positions[:, 2]
        return z <= 0.5 * (z.min() + z.max()) + 1e-9

    def quality(self, cloth: Cloth, final: NDArray[np.float64]) -> float:
        """Fold quality of a final state: the lower half's area flat on the table."""
        return fold_quality(
            final,
            cloth.triangles,
            self.lower_half(cloth),
            self.table_top + cloth.material.thickness / 2,
            rest=cloth.positions,
        )


@dataclass(frozen=True)
class Swing:
    """One demonstrated motion: keyframes of both hands, relative to where they start.

    Attributes:
        duration: seconds from start to end (the last keyframe).
        key_times: ``(2, K)`` keyframe times of each hand, s (increasing, from 0 to duration).
        key_offsets: ``(2, K, 3)`` hand offsets from the start position at those times, m.
    """

    duration: float
    key_times: NDArray[np.float64] = field(repr=False)
    key_offsets: NDArray[np.float64] = field(repr=False)

    def hands(self, start: NDArray[np.float64], frame_rate: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(times (T,), hands (T, 2, 3))`` sampled at ``frame_rate`` from 0 to the duration:
        shape-preserving cubic interpolation (no overshoot) through the keyframes."""
        t = np.arange(int(np.floor(self.duration * frame_rate + 1e-9)) + 1) / frame_rate
        out = np.empty((t.size, 2, 3))
        for h in range(2):
            kt = self.key_times[h]
            interp = PchipInterpolator(kt, self.key_offsets[h], axis=0)
            out[:, h] = start[h] + interp(np.clip(t, kt[0], kt[-1]))
        return t, out


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


@dataclass(frozen=True)
class SwingFamily:
    """The ranges the demonstrator draws its motions from (uniform in each).

    Attributes:
        duration: total motion time, s (the paper's motions: 3.5-5.5 s).
        lead: still time before the swing, as a fraction of the duration.
        tempo: factor on the swing phases' lengths (slower or quicker swings).
        back: back-swing distance, m; dip: its height change, m.
        reach: forward reach at the top of the swing, m; lift: its height, m.
        brake: further forward travel while braking, m.
        settle: final hand height relative to the start, m (negative: lower).
        lag: right hand's time offset, s; skew: its reach offset, m; tilt: its height offset, m.
    """

    duration: tuple[float, float] = (3.5, 5.5)
    lead: tuple[float, float] = (0.12, 0.25)
    tempo: tuple[float, float] = (0.85, 1.2)
    back: tuple[float, float] = (0.05, 0.2)
    dip: tuple[float, float] = (-0.08, 0.0)
    reach: tuple[float, float] = (0.25, 0.42)
    lift: tuple[float, float] = (0.05, 0.3)
    brake: tuple[float, float] = (0.05, 0.12)
    settle: tuple[float, float] = (-0.47, -0.41)
    lag: tuple[float, float] = (-0.04, 0.04)
    skew: tuple[float, float] = (-0.03, 0.03)
    tilt: tuple[float, float] = (-0.02, 0.02)

    def sample(self, rng: np.random.Generator) -> Swing:
        """One motion of the family."""
        duration = _u(rng, *self.duration)
        tempo = _u(rng, *self.tempo)
        t1 = _u(rng, *self.lead) * duration
        phases = np.array([0.4, 0.45, 0.25, 0.6]) * tempo  # back, forward-up, brake, lay down
        times = np.concatenate([[0.0, t1], t1 + np.cumsum(phases)])
        back, dip = _u(rng, *self.back), _u(rng, *self.dip)
        reach, lift = _u(rng, *self.reach), _u(rng, *self.lift)
        brake, settle = _u(rng, *self.brake), _u(rng, *self.settle)
        lag, skew, tilt = _u(rng, *self.lag), _u(rng, *self.skew), _u(rng, *self.tilt)
        xs = np.array([0.0, 0.0, -back, reach, reach + brake, reach + brake + 0.02])
        zs = np.array([0.0, 0.0, dip, lift, lift - 0.05, settle])
        key_times = np.empty((2, times.size + 1))
        key_offsets = np.zeros((2, times.size + 1, 3))
        for h, (dt, dx, dz) in enumerate(((0.0, 0.0, 0.0), (lag, skew, tilt))):
            kt = times.copy()
            kt[2:] += dt
            key_times[h] = np.append(kt, duration)
            key_offsets[h, :-1, 0] = xs + np.where(np.arange(xs.size) >= 3, dx, 0.0)
            key_offsets[h, :-1, 2] = zs + np.where(np.arange(zs.size) >= 3, dz, 0.0)
            key_offsets[h, -1] = key_offsets[h, -2]
        if np.any(np.diff(key_times, axis=1) <= 0):
            raise InvalidArgumentError("duration: too short for the swing phases of this family", "duration")
        return Swing(duration=duration, key_times=key_times, key_offsets=key_offsets)


@dataclass(frozen=True)
class Demonstration:
    """A simulated demonstration.

    Attributes:
        swing: the motion's keyframes.
        times: ``(T,)`` s, at the task's frame rate.
        hands: ``(T, 2, 3)`` the grips' exact paths (left, right), m: the towel's corners.
        markers: ``(T, 28, 3)`` true marker paths, m.
        positions: ``(T, N, 3)`` all particles (for the capture's occlusions), m.
        quality: fold quality at the end of the swing, in the person's scene.
        hand_markers: ``(T, 2, 3)`` the true positions of the markers on the backs of the hands.
        roll: ``(T, 2)`` the wrists' roll, rad.
    """

    swing: Swing
    times: NDArray[np.float64] = field(repr=False)
    hands: NDArray[np.float64] = field(repr=False)
    markers: NDArray[np.float64] = field(repr=False)
    positions: NDArray[np.float64] = field(repr=False)
    quality: float
    hand_markers: NDArray[np.float64] = field(repr=False)
    roll: NDArray[np.float64] = field(repr=False)


def simulate_swings(task: TowelTask, hands: Sequence[NDArray[np.float64]]) -> list[SimResult]:
    """Simulates the towel held on each of the given hand paths ``(T, 2, 3)``, in parallel."""
    cloth = task.cloth()
    runs = []
    for path in hands:
        duration = (path.shape[0] - 1) / task.frame_rate
        runs.append(
            {
                "cloth": cloth,
                "scene": task.scene(),
                "grasps": [Grasp(particles=task.held, path=path)],
                "duration": duration,
                "frame_rate": task.frame_rate,
                "record": ("markers", "positions"),
                "substeps": task.substeps,
            }
        )
    return simulate_many(runs)


def demonstrate(
    task: TowelTask,
    n: int,
    *,
    rng: np.random.Generator,
    family: SwingFamily | None = None,
    person: Person | None = None,
    batch: int = 8,
    max_attempts: int | None = None,
) -> tuple[list[Demonstration], int]:
    """Draws motions from the family that ``person`` can perform (default :class:`Person`) and
    keeps the first ``n`` whose fold quality in the person's scene reaches ``task.min_quality``.
    Returns the demonstrations and how many motions were performed (at most ``max_attempts``,
    default ``10 n``; fewer than ``n`` come back when it runs out). Motions beyond the person's
    body are drawn again, at most 50 times each, and are not counted as performed."""
    if n < 1:
        raise InvalidArgumentError(f"n: must be >= 1, got {n}", "n")
    family = family or SwingFamily()
    person = person or Person()
    budget = 10 * n if max_attempts is None else max_attempts
    cloth = task.cloth()
    start = cloth.positions[task.held]
    kept: list[Demonstration] = []
    attempts = 0
    while len(kept) < n and attempts < budget:
        drawn = [_performable_swing(family, person, task, start, rng) for _ in range(min(batch, budget - attempts))]
        swings = [d for d in drawn if d is not None]
        attempts += len(drawn)
        paths = [s.hands(start, task.frame_rate) for s in swings]
        results = simulate_swings(task, [p for _, p in paths])
        for swing, (times, hands), result in zip(swings, paths, results, strict=True):
            assert result.positions is not None
            q = task.quality(cloth, result.positions[-1])
            if q >= task.min_quality and len(kept) < n:
                roll = wrist_roll(times, hands, float(rng.uniform(0.25, 1.0)) * person.max_roll)
                marks = hand_markers(person, hands, roll, task.table_near)
                kept.append(Demonstration(swing, times, hands, result.markers, result.positions, q, marks, roll))
    return kept, attempts


def _performable_swing(
    family: SwingFamily, person: Person, task: TowelTask, start: NDArray[np.float64], rng: np.random.Generator
) -> Swing | None:
    """A motion of the family the person's body allows (None after 50 draws beyond it)."""
    for _ in range(50):
        swing = family.sample(rng)
        times, hands = swing.hands(start, task.frame_rate)
        if person.performable(times, hands, task.table_near).ok:
            return swing
    return None
