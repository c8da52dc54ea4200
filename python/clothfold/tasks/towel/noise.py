"""The noise of a robot execution: what changes from one execution of the same action to the next.

- **Repeatability**: the arms do not retrace a path exactly. Smooth jitter on every gripper
  coordinate: Gaussian bumps in normalised time (8 per coordinate), each of standard deviation
  ``repeatability`` at its peak (1 mm by default, about the WAM's published repeatability; see
  ``docs/towel.md``).
- **Start state**: the towel as the pick-up step hands it over. Where the towel's edge sits in
  the two pinches (``grasp_along`` along the edge: the pinches take it a little way in from one
  corner and out from the other; ``grasp_across`` across the cloth and vertically), and the
  hanging towel's tilt about its top edge (``hang_tilt``: it is never quite still when the swing
  begins). The towel stays rigid in its rest shape: its particles are 5 cm apart, so a pinch that
  takes the edge a centimetre in from the corner is modelled as the corner held a centimetre from
  the pinch point (a flap narrower than the mesh is not resolved).
- **Capture**: the rollout's observation goes through the simulated capture and the cleaning,
  with their own randomness (on when the rollout observes through the capture).

:meth:`ExecutionNoise.draw` draws one execution's perturbations; the same generator state gives
the same draw, so candidates executed with the same stream share their noise (common random
numbers).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.learn.power import ActionNoise
from clothfold.sim import Cloth
from clothfold.trajectory import FIXED_FRAMES

__all__ = ["ExecutionDraw", "ExecutionNoise", "start_cloth"]


@dataclass(frozen=True)
class ExecutionDraw:
    """One execution's perturbations.

    Attributes:
        jitter: ``(150 × 7,)`` added to the action (zero on the time channel), m.
        grasp: ``(3,)`` the towel's offset from the pinch points in its frame ``(along the
            edge, across the cloth, up)``, m.
        tilt: the hanging towel's tilt about its top edge, rad.
    """

    jitter: NDArray[np.float64] = field(repr=False)
    grasp: NDArray[np.float64] = field(repr=False)
    tilt: float

    @classmethod
    def none(cls) -> ExecutionDraw:
        """No perturbation at all."""
        return cls(np.zeros(FIXED_FRAMES * 7), np.zeros(3), 0.0)


@dataclass(frozen=True)
class ExecutionNoise:
    """Spreads of an execution's noise (standard deviations; 0 turns a term off).

    Attributes:
        repeatability: smooth jitter of the gripper paths, m.
        grasp_along: the towel's offset from the pinches along its edge, m.
        grasp_across: its offset across the cloth and vertically, m.
        hang_tilt: the hanging towel's tilt about its top edge, rad.
    """

    repeatability: float = 0.001
    grasp_along: float = 0.01
    grasp_across: float = 0.003
    hang_tilt: float = float(np.radians(2.0))

    def __post_init__(self) -> None:
        for name in ("repeatability", "grasp_along", "grasp_across", "hang_tilt"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or not np.isfinite(v) or v < 0:
                raise InvalidArgumentError(f"noise.{name}: must be a finite spread >= 0, got {v!r}", name)

    @classmethod
    def off(cls) -> ExecutionNoise:
        """Every term zero: the paper's noiseless model."""
        return cls(0.0, 0.0, 0.0, 0.0)

    def scaled(self, factor: float) -> ExecutionNoise:
        """Every spread times ``factor``."""
        return replace(
            self,
            repeatability=self.repeatability * factor,
            grasp_along=self.grasp_along * factor,
            grasp_across=self.grasp_across * factor,
            hang_tilt=self.hang_tilt * factor,
        )

    def draw(self, rng: np.random.Generator) -> ExecutionDraw:
        """One execution's perturbations (always the same number of draws from ``rng``)."""
        basis = ActionNoise.time_basis(FIXED_FRAMES, amplitude=max(self.repeatability, 1e-300))
        jitter = basis.sample(rng) * (1.0 if self.repeatability > 0 else 0.0)
        z = rng.standard_normal(3)
        grasp = z * np.array([self.grasp_along, self.grasp_across, self.grasp_across])
        tilt = float(rng.standard_normal() * self.hang_tilt)
        return ExecutionDraw(jitter, grasp, tilt)


def start_cloth(
    cloth: Cloth, held: list[int], grips: NDArray[np.float64], draw: ExecutionDraw
) -> tuple[Cloth, NDArray[np.float64]]:
    """The towel as it hangs from the grippers at the start: ``cloth`` (built hanging in its
    rest pose, corners ``held``, left first) moved rigidly so that its top edge lies along the
    grippers' line ``grips (2, 3)`` (left, right; taken in the horizontal, as the towel hangs
    plumb), centred between them, tilted about that edge by ``draw.tilt`` and shifted by
    ``draw.grasp`` in the towel's frame. Returns the moved cloth and its held corners ``(2, 3)``;
    each corner keeps its offset from its gripper from then on."""
    p = cloth.positions
    corners = p[held]
    up = np.array([0.0, 0.0, 1.0])

    def frame(edge: NDArray[np.float64], name: str) -> NDArray[np.float64]:
        e = edge * np.array([1.0, 1.0, 0.0])
        n = np.linalg.norm(e)
        if n < 1e-6:
            raise InvalidArgumentError(f"{name}: the two held points are at the same place", name)
        a = e / n
        return np.column_stack([a, np.cross(up, a), up])

    f0, f1 = frame(corners[0] - corners[1], "held"), frame(grips[0] - grips[1], "grips")
    c, s = np.cos(draw.tilt), np.sin(draw.tilt)
    tilt = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    rot = f1 @ tilt @ f0.T
    # The top edge's middle goes to the grippers' middle; the tilt turns the sheet about it.
    moved = (p - corners.mean(axis=0)) @ rot.T + grips.mean(axis=0) + f1 @ np.asarray(draw.grasp)
    return replace(cloth, vertices=np.ascontiguousarray(moved)), moved[held]
