"""Cloth materials in continuum units, and presets for the two garments of the project.

The simulator maps these onto springs (``clothfold_core::cloth::springs``): structural springs
of stiffness ``stretch * A / L**2`` (exactly ``stretch`` on a square grid's inner lines), shear
springs ``shear * A_quad / (2 L**2)`` along both diagonals, and linear bending springs across
every interior edge (or skipping one grid particle) of stiffness ``bending * A / L**4``. Linear
bending springs are Provot's model: they give the sheet a bending resistance of the right order,
not a calibrated bending rigidity.

Sources of the preset numbers (orders of magnitude; no single fabric is modelled):

- Areal density: the textile trade's grams per square metre (GSM) — lightweight terry hand towels
  are sold at about 250-350 g/m², cotton single-jersey T-shirts at 140-180 g/m².
- Stretch, shear and bending: ranges from the Kawabata evaluation system (KES-F) for cotton
  fabrics (Kawabata, *The Standardization and Analysis of Hand Evaluation*, 2nd ed., Textile
  Machinery Society of Japan, 1980; also Kawabata & Niwa, "Fabric performance in clothing and
  clothing manufacture", J. Text. Inst. 80(1), 1989). Tensile: woven cotton extends by ~3-10 %
  and terry by ~10-15 % at 490 N/m (500 gf/cm), single jersey by ~30-60 %; the secant stiffness
  490 N/m / strain gives the ``stretch`` values. Shear stiffness G ≈ 0.5-2 gf/cm/deg
  (≈ 30-110 N/m per radian). Bending rigidity B ≈ 0.02-0.5 gf·cm²/cm (≈ 2e-6 to 5e-5 N·m),
  thick terry at the upper end, jersey at the lower.
- Thickness: KES-F compression thickness of terry ~2-4 mm, of jersey ~0.5-1 mm; the collision
  thickness here is rounded up to a value the contact handling keeps reliably.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from clothfold.exceptions import InvalidArgumentError

__all__ = ["COTTON_TSHIRT", "HAND_TOWEL", "Material"]


@dataclass(frozen=True)
class Material:
    """A sheet's material.

    Attributes:
        areal_density: mass per area (kg/m²), used when a builder is given no total ``mass``.
        stretch: membrane stretch stiffness, force per width per strain (N/m).
        shear: membrane shear stiffness (N/m).
        bending: bending rigidity (N·m).
        damping_time: spring damping as a relaxation time; each spring's damping coefficient is
            ``damping_time * stiffness`` (s).
        thickness: collision thickness (m): half of it is kept from the table and obstacles, all
            of it between layers.
    """

    areal_density: float
    stretch: float
    shear: float
    bending: float
    damping_time: float
    thickness: float

    def __post_init__(self) -> None:
        for name in ("areal_density", "stretch", "shear", "bending", "damping_time", "thickness"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
                raise InvalidArgumentError(f"{name}: must be a finite number >= 0, got {value!r}", name)
        for name in ("areal_density", "stretch"):
            if getattr(self, name) <= 0:
                raise InvalidArgumentError(f"{name}: must be > 0", name)


#: A thin cotton terry hand towel (≈ 0.27 kg/m², terry stretch and bending; see the module docs).
HAND_TOWEL = Material(areal_density=0.27, stretch=4000.0, shear=60.0, bending=3e-5, damping_time=2e-4, thickness=0.004)

#: A cotton single-jersey T-shirt (≈ 0.16 kg/m², a knit's low stretch stiffness; see the module docs).
COTTON_TSHIRT = Material(
    areal_density=0.16, stretch=1000.0, shear=20.0, bending=5e-6, damping_time=2e-4, thickness=0.002
)
