"""The demonstrating person: an adult body apart from the robot, the hands' markers and the wrist.

The body's proportions are the segment lengths as fractions of stature H tabled by Winter
(*Biomechanics and Motor Control of Human Movement*, 4th ed., Wiley 2009, Fig. 4.1, after
Drillis & Contini 1966): shoulder height 0.818 H, hip (greater trochanter) height 0.530 H,
shoulder width 0.259 H, upper arm 0.186 H, forearm 0.146 H, hand 0.108 H. With the default
stature of 1.75 m (an adult man) the shoulders are 0.45 m apart at 1.43 m, and the pinch
between thumb and index finger (half a hand beyond the wrist) is 0.68 m from the shoulder.

The person stands facing the table, as in the paper's Fig. 1, hips ``stand_back`` behind its
near edge, and may bend forward at the hips (``lean``) to reach over it. A motion is performable
when at every frame each hand's grip lies within arm's reach of its shoulder for some lean in
that range, and the hands never move faster than ``max_hand_speed``.

The capture sees one marker on each hand, not the grip: on the thumbnail, as reach-to-grasp
studies place them, ``marker_offset`` from the pinch (1.8 cm: 1 cm back along the thumb, 1.5 cm
out through the nail) in the hand's frame. A marker on the back of the hand (over the third
metacarpal, about 4.6 cm from the pinch) is the other usual place; ``docs/towel.md`` gives the
replay measured with each. The hand's long axis points along the arm
(shoulder to grip) and the wrist rolls about it (pronation and supination) as the swing
flicks forward, by up to ``max_roll``; so the marker-to-grip vector turns during the motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError

__all__ = ["Performability", "Person", "hand_frames", "hand_markers", "wrist_roll"]


@dataclass(frozen=True)
class Person:
    """An adult demonstrator (lengths from stature, Winter 2009 Fig. 4.1).

    Attributes:
        stature: standing height H, m.
        stand_back: the hips' distance behind the table's near edge, m.
        lean: range of forward bending at the hips, rad (0 upright).
        max_hand_speed: fastest hand speed the person moves at, m/s (no published bound for a
            towel swing was found; 4 m/s is a generous one for an unhurried two-handed swing).
        marker_offset: the hand marker's position relative to the grip in the hand frame
            ``(along the hand towards the wrist, across the palm, out of the back of the hand)``,
            m (default: on the thumbnail).
        max_roll: largest wrist roll during a swing, rad (forearm pronation/supination ranges
            ±80° at rest; a swing uses a part of it).
    """

    stature: float = 1.75
    stand_back: float = 0.4
    lean: tuple[float, float] = (-0.15, 0.9)
    max_hand_speed: float = 4.0
    marker_offset: tuple[float, float, float] = (0.01, 0.0, 0.015)
    max_roll: float = np.radians(40.0)

    def __post_init__(self) -> None:
        for name in ("stature", "stand_back", "max_hand_speed", "max_roll"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InvalidArgumentError(f"{name}: must be a finite number > 0, got {v!r}", name)
        lo, hi = self.lean
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise InvalidArgumentError(f"lean: expected (low, high) with low <= high, got {self.lean!r}", "lean")

    @property
    def shoulder_height(self) -> float:
        return 0.818 * self.stature

    @property
    def hip_height(self) -> float:
        return 0.530 * self.stature

    @property
    def shoulder_width(self) -> float:
        return 0.259 * self.stature

    @property
    def arm_reach(self) -> float:
        """Shoulder to the pinch grip with the arm straight: upper arm, forearm, half a hand."""
        return (0.186 + 0.146 + 0.054) * self.stature

    def shoulders(self, table_near: float, lean: float) -> NDArray[np.float64]:
        """``(2, 3)`` the shoulder joints (left +y, right) when bent forward by ``lean``."""
        torso = self.shoulder_height - self.hip_height
        hip_x = table_near - self.stand_back
        x = hip_x + torso * np.sin(lean)
        z = self.hip_height + torso * np.cos(lean)
        half = self.shoulder_width / 2
        return np.array([[x, half, z], [x, -half, z]])

    def performable(self, times: NDArray[np.float64], grips: NDArray[np.float64], table_near: float) -> Performability:
        """Whether the person can move the grips ``(T, 2, 3)`` at ``times (T,)``: each frame
        within reach for some lean (searched on a 1° grid), and the hands' speed."""
        leans = np.arange(self.lean[0], self.lean[1] + 1e-9, np.radians(1.0))
        sh = np.stack([self.shoulders(table_near, a) for a in leans])  # (A, 2, 3)
        dist = np.linalg.norm(grips[:, None, :, :] - sh[None], axis=3).max(axis=2)  # (T, A)
        best = dist.min(axis=1)
        speed = np.linalg.norm(np.diff(grips, axis=0), axis=2) / np.diff(times)[:, None]
        peak = float(speed.max()) if speed.size else 0.0
        worst = float(best.max() - self.arm_reach)
        return Performability(
            ok=bool(worst <= 0.0 and peak <= self.max_hand_speed), overreach=max(worst, 0.0), peak_speed=peak
        )


@dataclass(frozen=True)
class Performability:
    """Whether a motion fits the person's body: ``overreach`` (m beyond arm's reach at the
    worst frame, 0 when within) and ``peak_speed`` (m/s)."""

    ok: bool
    overreach: float
    peak_speed: float


def wrist_roll(times: NDArray[np.float64], grips: NDArray[np.float64], amplitude: float) -> NDArray[np.float64]:
    """``(T, 2)`` roll angle of each wrist, rad: it follows the hand's forward velocity
    (the flick turns the palm), ``amplitude`` at the fastest forward speed of the motion."""
    if times.size < 2:
        return np.zeros((times.size, 2))
    vx = np.gradient(grips[:, :, 0], times, axis=0)
    peak = np.abs(vx).max()
    return amplitude * vx / peak if peak > 0 else np.zeros_like(vx)


def hand_frames(grips: NDArray[np.float64], shoulders: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(T, 2, 3, 3)`` hand frames without roll: columns ``(along the hand towards the wrist,
    across the palm, out of the back of the hand)``; the first points from grip to shoulder."""
    back = shoulders[None] - grips
    u = back / np.linalg.norm(back, axis=2, keepdims=True)
    lateral = np.array([0.0, 1.0, 0.0])
    w = np.cross(u, lateral)
    w /= np.maximum(np.linalg.norm(w, axis=2, keepdims=True), 1e-12)
    w = np.where(w[..., 2:3] < 0, -w, w)  # the back of the hand faces up at rest
    v = np.cross(w, u)
    return np.stack([u, v, w], axis=3)


def hand_markers(
    person: Person, grips: NDArray[np.float64], roll: NDArray[np.float64], table_near: float
) -> NDArray[np.float64]:
    """``(T, 2, 3)`` where the capture's hand markers are: the grip plus the marker offset in the
    rolled hand frame (the arm pointing from the upright shoulders)."""
    frames = hand_frames(grips, person.shoulders(table_near, 0.0))
    off = np.asarray(person.marker_offset, dtype=np.float64)
    c, s = np.cos(roll), np.sin(roll)
    # Roll about the hand's long axis: the across-palm and back-of-hand axes turn.
    local = np.stack([np.full_like(c, off[0]), c * off[1] - s * off[2], s * off[1] + c * off[2]], axis=-1)
    return grips + np.einsum("thij,thj->thi", frames, local)
