"""The world around the cloth: table, air, obstacles (robot links), gravity; and grasps."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Generic, Literal, TypeVar

import numpy as np
from numpy.typing import NDArray

from clothfold import _core
from clothfold._checks import as_float_array, bounded, finite_array
from clothfold.bodies import CollisionBody
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError

__all__ = ["Air", "Grasp", "Obstacle", "Scene", "Table"]


@dataclass(frozen=True)
class Table:
    """A horizontal table top with Coulomb friction.

    Attributes:
        top: height of the top (m).
        friction: static friction coefficient μ_s.
        kinetic_friction: kinetic coefficient μ_k ≤ μ_s (``None``: equal to ``friction``).
        extent: ``(x_min, x_max, y_min, y_max)`` of a box table, ``None`` for an unbounded top
            (a half-space, e.g. the floor).
    """

    top: float = 0.0
    friction: float = 0.5
    kinetic_friction: float | None = None
    extent: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "top", bounded("top", self.top, minimum=None))
        object.__setattr__(self, "friction", bounded("friction", self.friction))
        mu_k = self.friction if self.kinetic_friction is None else bounded("kinetic_friction", self.kinetic_friction)
        if mu_k > self.friction:
            raise InvalidArgumentError(
                f"kinetic_friction: must not exceed friction ({self.friction}), got {mu_k}", "kinetic_friction"
            )
        object.__setattr__(self, "kinetic_friction", mu_k)
        if self.extent is not None:
            e = finite_array("extent", self.extent, (4,), "(4,)")
            if not (e[1] > e[0] and e[3] > e[2]):
                raise InvalidArgumentError("extent: must be (x_min, x_max, y_min, y_max) with min < max", "extent")
            object.__setattr__(self, "extent", tuple(float(x) for x in e))

    def spec(self) -> _core.TableSpec:
        """The description the native core takes."""
        mu_k = self.friction if self.kinetic_friction is None else self.kinetic_friction
        return _core.TableSpec(self.top, self.friction, mu_k, self.extent)


@dataclass(frozen=True, eq=False)
class Air:
    """Air acting on every triangle (see ``clothfold_core::cloth::aero``).

    The drag is the normal pressure force ``-1/2 rho C_d A |u.n| (u.n) n`` (u: velocity relative
    to the air), which already holds a flat plate's lift, its component across the flow;
    ``lift`` adds an extra ``C_L`` term perpendicular to ``u``.

    Attributes:
        density: ρ (kg/m³), 1.2 for air at 20 °C.
        drag: C_d of the normal force (a flat plate face-on: 1.17-1.28, Hoerner 1965).
        lift: extra lift coefficient C_L (0 by default).
        velocity: wind (m/s), ``(3,)`` constant or ``(T, 3)`` per output frame.
    """

    density: float = 1.2
    drag: float = 1.2
    lift: float = 0.0
    velocity: NDArray[np.float64] | tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("density", "drag", "lift"):
            object.__setattr__(self, name, bounded(name, getattr(self, name)))
        v = as_float_array("velocity", self.velocity)
        v = v.reshape(1, 3) if v.shape == (3,) else v
        object.__setattr__(self, "velocity", finite_array("velocity", v, (None, 3), "(3,) or (T, 3)"))

    def spec(self) -> _core.AirSpec:
        """The description the native core takes."""
        return _core.AirSpec(self.density, self.drag, self.lift, np.asarray(self.velocity))


ObstacleKind = Literal["capsule", "box", "sphere", "convex_hull", "trimesh"]


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A rigid shape moving through the scene (a parry shape on a rapier kinematic body).

    Attributes:
        kind: ``"capsule"`` (size = radius, length between sphere centres; along local z),
            ``"box"`` (half extents), ``"sphere"`` (radius), ``"convex_hull"`` (``points``) or
            ``"trimesh"`` (``points`` and ``triangles``; solid if closed and consistently
            oriented, otherwise a thin surface).
        poses: ``(T, 7)`` world poses per output frame, xyz + quaternion (x, y, z, w).
        size: the primitive's parameters.
        friction: Coulomb friction of the cloth against it.
        points: ``(P, 3)`` hull points or mesh vertices in the body frame.
        triangles: ``(F, 3)`` mesh triangles.
        name: for reports.
    """

    kind: ObstacleKind
    poses: NDArray[np.float64] = field(repr=False)
    size: tuple[float, ...] = ()
    friction: float = 0.5
    points: NDArray[np.float64] | None = field(default=None, repr=False)
    triangles: NDArray[np.int64] | None = field(default=None, repr=False)
    name: str = ""

    def __post_init__(self) -> None:
        sizes = {"capsule": 2, "box": 3, "sphere": 1, "convex_hull": 0, "trimesh": 0}
        if self.kind not in sizes:
            raise InvalidArgumentError(f"kind: must be one of {sorted(sizes)}, got {self.kind!r}", "kind")
        size = tuple(bounded("size", s, positive=True) for s in self.size)
        if len(size) != sizes[self.kind]:
            raise InvalidArgumentError(
                f"size: a {self.kind} takes {sizes[self.kind]} values, got {self.size!r}", "size"
            )
        object.__setattr__(self, "size", size)
        p = as_float_array("poses", self.poses)
        p = p[None] if p.ndim == 1 else p
        object.__setattr__(self, "poses", finite_array("poses", p, (None, 7), "(T, 7)"))
        if p.shape[0] == 0:
            raise ShapeError("poses: needs at least one row", "poses")
        if np.any(np.abs(np.linalg.norm(p[:, 3:], axis=1) - 1.0) > 1e-6):
            raise InvalidArgumentError("poses: quaternions (columns 3-6) must have unit norm", "poses")
        object.__setattr__(self, "friction", bounded("friction", self.friction))
        if self.kind in ("convex_hull", "trimesh"):
            if self.points is None:
                raise InvalidArgumentError(f"points: a {self.kind} needs points", "points")
            object.__setattr__(self, "points", finite_array("points", self.points, (None, 3), "(P, 3)"))
        if self.kind == "trimesh":
            if self.triangles is None:
                raise InvalidArgumentError("triangles: a trimesh needs triangles", "triangles")
            t = np.ascontiguousarray(self.triangles, dtype=np.int64)
            if t.ndim != 2 or t.shape[1] != 3:
                raise ShapeError(f"triangles: expected shape (F, 3), got {t.shape}", "triangles")
            object.__setattr__(self, "triangles", t)

    @classmethod
    def from_body(cls, body: CollisionBody) -> Obstacle:
        """The obstacle of a robot collision body (:class:`clothfold.bodies.CollisionBody`)."""
        return cls(kind=body.kind, poses=body.poses, size=body.size, friction=body.friction, name=body.name)

    def spec(self) -> _core.ObstacleSpec:
        """The description the native core takes."""
        return _core.ObstacleSpec(self.kind, self.poses, self.friction, list(self.size), self.points, self.triangles)


T = TypeVar("T")


class _either_method(Generic[T]):
    """A method that, called on the class, acts on the class's default instance."""

    def __init__(self, func: Callable[..., T]) -> None:
        self.func = func
        self.__doc__ = func.__doc__

    def __get__(self, instance: Any, owner: type) -> Callable[..., T]:
        target = owner() if instance is None else instance
        return lambda *args, **kwargs: self.func(target, *args, **kwargs)


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything the cloth meets.

    Attributes:
        table: the table (or floor), ``None`` for none.
        air: the air, ``None`` for vacuum.
        obstacles: moving or fixed rigid shapes.
        gravity: (m/s²).
        self_collision: keep the cloth's layers a thickness apart.
    """

    table: Table | None = None
    air: Air | None = None
    obstacles: Sequence[Obstacle] = ()
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    self_collision: bool = False

    def __post_init__(self) -> None:
        g = finite_array("gravity", self.gravity, (3,), "(3,)")
        object.__setattr__(self, "gravity", tuple(float(x) for x in g))
        obstacles = tuple(self.obstacles)
        if not all(isinstance(o, Obstacle) for o in obstacles):
            raise InvalidArgumentError("obstacles: must be Obstacle instances", "obstacles")
        object.__setattr__(self, "obstacles", obstacles)
        if self.table is not None and not isinstance(self.table, Table):
            raise InvalidArgumentError("table: must be a Table or None", "table")
        if self.air is not None and not isinstance(self.air, Air):
            raise InvalidArgumentError("air: must be an Air or None", "air")

    @_either_method
    def with_robot(self, bodies: Iterable[CollisionBody]) -> Scene:
        """This scene (or, called on the class, an empty one) with the robot's collision bodies
        added as obstacles."""
        extra = []
        for b in bodies:
            if not isinstance(b, CollisionBody):
                raise InvalidArgumentError("bodies: must be clothfold.bodies.CollisionBody instances", "bodies")
            extra.append(Obstacle.from_body(b))
        return replace(self, obstacles=(*self.obstacles, *extra))

    def spec(self) -> _core.SceneSpec:
        """The description the native core takes."""
        return _core.SceneSpec(
            self.gravity,
            bool(self.self_collision),
            [o.spec() for o in self.obstacles],
            None if self.table is None else self.table.spec(),
            None if self.air is None else self.air.spec(),
        )


@dataclass(frozen=True, eq=False)
class Grasp:
    """Particles held on a path from ``start`` until ``release``, as hard constraints.

    The path is sampled at the simulation's frame rate from t = 0, one row per output frame, and
    holds its last row past its end. ``(T, 3)``: a rigid gripper — the particles keep the
    offsets from the path point they had when the grasp began (a single particle whose path
    starts at it follows the path exactly). ``(T, n, 3)``: particle k follows ``path[:, k]``.

    Attributes:
        particles: indices of the held particles.
        path: ``(T, 3)`` or ``(T, n, 3)`` (m).
        release: time (s) at which it lets go, ``None`` never.
        start: time (s) at which it takes hold.
    """

    particles: Sequence[int] | NDArray[np.int64]
    path: NDArray[np.float64] = field(repr=False)
    release: float | None = None
    start: float = 0.0

    def __post_init__(self) -> None:
        try:
            p = np.ascontiguousarray(self.particles, dtype=np.int64).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise InvalidArgumentError(f"particles: must be integers ({exc})", "particles") from exc
        if p.size == 0 or np.any(p < 0):
            raise InvalidArgumentError("particles: must be one or more indices >= 0", "particles")
        path = as_float_array("path", self.path)
        if path.ndim == 2:
            path = path[:, None, :]
        if path.ndim != 3 or path.shape[2] != 3 or path.shape[1] not in (1, p.size) or path.shape[0] == 0:
            raise ShapeError(f"path: expected shape (T, 3) or (T, {p.size}, 3), got {np.shape(self.path)}", "path")
        if not np.all(np.isfinite(path)):
            raise NonFiniteError("path: non-finite value", "path")
        path = np.ascontiguousarray(path)
        path.setflags(write=False)
        object.__setattr__(self, "particles", p)
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "start", bounded("start", self.start))
        if self.release is not None:
            r = bounded("release", self.release)
            if r < self.start:
                raise InvalidArgumentError(f"release: must be >= start ({self.start}), got {r}", "release")
            object.__setattr__(self, "release", r)

    def spec(self) -> _core.GraspSpec:
        """The description the native core takes."""
        return _core.GraspSpec(np.asarray(self.particles), self.path, self.start, self.release)
