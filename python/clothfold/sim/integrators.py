"""The time-stepping methods of :func:`clothfold.sim.simulate`, one frozen settings object each.

Pass one as ``integrator=`` (``simulate(cloth, integrator=ProjectiveDynamics(iterations=40))``);
the method's name (``"xpbd"``, ``"symplectic_euler"``, ``"pd"``, ``"implicit"``) still selects
it with its default settings.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from clothfold.exceptions import InvalidArgumentError

__all__ = ["ImplicitEuler", "IntegratorSettings", "ProjectiveDynamics", "SymplecticEuler", "Xpbd", "settings_for"]

IntegratorName = Literal["xpbd", "symplectic_euler", "pd", "implicit"]


def _count(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise InvalidArgumentError(f"{name}: must be an int >= 1, got {value!r}", name)
    return int(value)


@dataclass(frozen=True)
class Xpbd:
    """XPBD, one Gauss-Seidel sweep per substep (the production method).

    Attributes:
        long_range_attachments: held particles get tethers to the free ones.
    """

    name: ClassVar[IntegratorName] = "xpbd"
    long_range_attachments: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.long_range_attachments, bool | np.bool_):
            raise InvalidArgumentError(
                f"long_range_attachments: must be a bool, got {self.long_range_attachments!r}",
                "long_range_attachments",
            )


@dataclass(frozen=True)
class SymplecticEuler:
    """Explicit symplectic Euler on the force model (the validation reference; many substeps)."""

    name: ClassVar[IntegratorName] = "symplectic_euler"


@dataclass(frozen=True)
class ProjectiveDynamics:
    """Projective dynamics (Liu et al. 2013): implicit Euler by local-global iterations.

    Attributes:
        iterations: local-global iterations per substep (>= 1).
    """

    name: ClassVar[IntegratorName] = "pd"
    iterations: int = 10

    def __post_init__(self) -> None:
        object.__setattr__(self, "iterations", _count("iterations", self.iterations))


@dataclass(frozen=True)
class ImplicitEuler:
    """Implicit Euler with conjugate gradients (Baraff & Witkin 1998).

    Attributes:
        cg_tolerance: CG stops once the preconditioned residual has fallen to this fraction of its
            start value ...
        cg_max_iterations: ... or after this many iterations (ranges checked by the core).
    """

    name: ClassVar[IntegratorName] = "implicit"
    cg_tolerance: float = 1e-3
    cg_max_iterations: int = 200

    def __post_init__(self) -> None:
        cap, tol = self.cg_max_iterations, self.cg_tolerance
        if isinstance(cap, bool) or not isinstance(cap, int | np.integer):
            raise InvalidArgumentError(f"cg_max_iterations: must be an int, got {cap!r}", "cg_max_iterations")
        if isinstance(tol, bool) or not isinstance(tol, int | float | np.floating):
            raise InvalidArgumentError(f"cg_tolerance: must be a number, got {tol!r}", "cg_tolerance")
        object.__setattr__(self, "cg_max_iterations", int(cap))
        object.__setattr__(self, "cg_tolerance", float(tol))


IntegratorSettings = Xpbd | SymplecticEuler | ProjectiveDynamics | ImplicitEuler

_BY_NAME: dict[str, type[IntegratorSettings]] = {
    c.name: c for c in (Xpbd, SymplecticEuler, ProjectiveDynamics, ImplicitEuler)
}


def settings_for(integrator: IntegratorName | IntegratorSettings) -> IntegratorSettings:
    """The settings object of ``integrator``: itself, or the named method's defaults."""
    if isinstance(integrator, Xpbd | SymplecticEuler | ProjectiveDynamics | ImplicitEuler):
        return integrator
    if not isinstance(integrator, str) or integrator not in _BY_NAME:
        raise InvalidArgumentError(
            f"integrator: must be one of {sorted(_BY_NAME)} or an integrator settings object, got {integrator!r}",
            "integrator",
        )
    return _BY_NAME[integrator]()
