"""The cloth: a triangulated sheet with its material, and markers on it."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold import _core
from clothfold._checks import as_float_array, grid_size
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.sim.materials import HAND_TOWEL, Material

__all__ = ["Cloth", "Markers", "towel", "towel_markers"]

Plane = Literal["xy", "xz", "yz"]


@dataclass(frozen=True, eq=False)
class Markers:
    """K points fixed on the sheet: marker k is ``sum_j weights[k, j] * x[triangles_of[k], j]``.

    Attributes:
        triangles: ``(K,)`` index of the triangle each marker lies on.
        weights: ``(K, 3)`` barycentric coordinates in [0, 1], rows summing to 1.
    """

    triangles: NDArray[np.int64]
    weights: NDArray[np.float64]

    def __post_init__(self) -> None:
        t = np.ascontiguousarray(self.triangles, dtype=np.int64).reshape(-1)
        w = as_float_array("markers", self.weights).reshape(-1, 3) if np.size(self.weights) else np.zeros((0, 3))
        if w.shape[0] != t.shape[0]:
            raise ShapeError(f"markers: {t.shape[0]} triangles but {w.shape[0]} weight rows", "markers")
        t.setflags(write=False)
        w.setflags(write=False)
        object.__setattr__(self, "triangles", t)
        object.__setattr__(self, "weights", w)

    def __len__(self) -> int:
        return int(self.triangles.shape[0])

    @staticmethod
    def empty() -> Markers:
        """No markers."""
        return Markers(np.zeros(0, dtype=np.int64), np.zeros((0, 3)))


@dataclass(frozen=True, eq=False)
class Cloth:
    """A triangulated sheet. Build it with :meth:`grid` or :meth:`from_mesh`.

    Attributes:
        vertices: ``(N, 3)`` rest positions (m).
        triangles: ``(F, 3)`` particle indices, counter-clockwise seen from the normal.
        areal_density: mass per area (kg/m²).
        material: stiffness, damping and thickness.
        grid_shape: ``(nx, ny)`` for a grid sheet (which gets Provot's structural / shear /
            bending springs), ``None`` for a general mesh.
        markers: the points recorded every frame.
    """

    vertices: NDArray[np.float64] = field(repr=False)
    triangles: NDArray[np.int64] = field(repr=False)
    areal_density: float
    material: Material
    grid_shape: tuple[int, int] | None = None
    markers: Markers = field(default_factory=Markers.empty, repr=False)

    def __post_init__(self) -> None:
        v = as_float_array("vertices", self.vertices)
        if v.ndim != 2 or v.shape[1] != 3:
            raise ShapeError(f"vertices: expected shape (N, 3), got {v.shape}", "vertices")
        if not np.all(np.isfinite(v)):
            raise NonFiniteError("vertices: non-finite value", "vertices")
        try:
            t = np.ascontiguousarray(self.triangles, dtype=np.int64)
        except (TypeError, ValueError) as exc:
            raise InvalidArgumentError(f"triangles: cannot be read as integers ({exc})", "triangles") from exc
        if t.ndim != 2 or t.shape[1] != 3:
            raise ShapeError(f"triangles: expected shape (F, 3), got {t.shape}", "triangles")
        v.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "triangles", t)
        object.__setattr__(self, "areal_density", float(self.areal_density))
        self._springs()  # validates the mesh and material in the core, naming the argument

    @classmethod
    def grid(
        cls,
        width: float,
        height: float,
        nx: int,
        ny: int,
        *,
        mass: float | None = None,
        material: Material = HAND_TOWEL,
        origin: ArrayLike = (0.0, 0.0, 0.0),
        plane: Plane = "xy",
        markers: tuple[int, int] | None = (9, 5),
    ) -> Cloth:
        """A ``width x height`` sheet of ``nx x ny`` particles centred on ``origin``.

        Particle ``i + nx * j`` sits at column ``i`` along the plane's first axis and row ``j``
        along its second (``"xy"``: x then y, normal +z; ``"xz"``: normal -y; ``"yz"``: normal +x).
        ``mass`` is the whole sheet's mass (kg), spread by area; without it the material's areal
        density applies. ``markers=(n_w, n_h)`` places the towel ring of ``2 (n_w + n_h)`` edge
        markers (:func:`towel_markers`); ``None`` records none.
        """
        o = as_float_array("origin", origin).reshape(-1)
        if o.shape != (3,):
            raise ShapeError(f"origin: expected shape (3,), got {o.shape}", "origin")
        nx, ny = grid_size(("nx", "ny"), nx, ny)
        v, t = _core.cloth_grid(float(width), float(height), int(nx), int(ny), [float(c) for c in o], plane)
        density = material.areal_density if mass is None else _density(mass, float(width) * float(height))
        cloth = cls(v, t, density, material, (int(nx), int(ny)))
        if markers is not None:
            cloth = cloth.with_markers(towel_markers(cloth, *markers))
        return cloth

    @classmethod
    def from_mesh(
        cls,
        vertices: ArrayLike,
        triangles: ArrayLike,
        *,
        mass: float | None = None,
        material: Material = HAND_TOWEL,
    ) -> Cloth:
        """Any triangulated sheet (a garment, several layers): every triangle edge becomes a
        structural spring and every interior edge a bending spring. ``mass`` is the total (kg)."""
        v = as_float_array("vertices", vertices)
        t = np.asarray(triangles)
        if mass is None:
            return cls(v, t, material.areal_density, material)
        probe = cls(v, t, 1.0, material)
        return cls(v, t, _density(mass, probe.area), material)

    # --- derived quantities -------------------------------------------------------------------

    @property
    def positions(self) -> NDArray[np.float64]:
        """``(N, 3)`` rest positions."""
        return self.vertices

    @property
    def n_particles(self) -> int:
        """Number of particles N."""
        return int(self.vertices.shape[0])

    @property
    def area(self) -> float:
        """Rest area (m²)."""
        v, t = self.vertices, self.triangles
        return float(0.5 * np.linalg.norm(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]), axis=1).sum())

    @property
    def masses(self) -> NDArray[np.float64]:
        """``(N,)`` particle masses (kg)."""
        return self._springs()["mass"]

    @property
    def mass(self) -> float:
        """Total mass (kg)."""
        return float(self.masses.sum())

    def springs(self) -> dict[str, NDArray[Any]]:
        """The springs the simulator uses: ``pairs (S, 2)``, ``rest``, ``stiffness`` (N/m),
        ``damping`` (N s/m) and ``kinds`` (0 structural, 1 shear, 2 bending), each ``(S,)``."""
        s = self._springs()
        return {k: s[k] for k in ("pairs", "rest", "stiffness", "damping", "kinds")}

    def with_markers(self, markers: Markers) -> Cloth:
        """The same cloth recording ``markers``."""
        bad = (markers.triangles < 0) | (markers.triangles >= self.triangles.shape[0])
        if np.any(bad):
            raise InvalidArgumentError("markers: a marker lies on a triangle that does not exist", "markers")
        return replace(self, markers=markers)

    def with_material(self, material: Material) -> Cloth:
        """The same mesh and mass with another material."""
        return replace(self, material=material)

    def locate(self, points: ArrayLike) -> Markers:
        """Markers at ``points`` (P, 3) on the rest sheet: each goes on the triangle nearest to it,
        at the barycentric coordinates of its projection (clipped into the triangle)."""
        p = as_float_array("points", points).reshape(-1, 3)
        v, t = self.vertices, self.triangles
        a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
        tris = np.empty(len(p), dtype=np.int64)
        weights = np.empty((len(p), 3))
        for k, q in enumerate(p):
            w = _barycentric(q, a, b, c)
            w = np.clip(w, 0.0, 1.0)
            w /= w.sum(axis=1, keepdims=True)
            closest = w[:, :1] * a + w[:, 1:2] * b + w[:, 2:] * c
            f = int(np.argmin(np.linalg.norm(closest - q, axis=1)))
            tris[k], weights[k] = f, w[f]
        return Markers(tris, weights)

    def spec(self) -> _core.ClothSpec:
        """The description the native core takes (built once: it holds the springs)."""
        native = self.__dict__.get("_native")
        if native is None:
            m = self.material
            native = _core.ClothSpec(
                self.vertices,
                self.triangles,
                self.areal_density,
                m.stretch,
                m.shear,
                m.bending,
                m.damping_time,
                m.thickness,
                self.grid_shape,
            )
            object.__setattr__(self, "_native", native)
        return native

    def _springs(self) -> dict[str, NDArray[Any]]:
        cache = self.__dict__.get("_spring_cache")
        if cache is None:
            cache = self.spec().springs()
            object.__setattr__(self, "_spring_cache", cache)
        return cache


def _density(mass: float, area: float) -> float:
    try:
        m = float(mass)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(f"mass: must be a number, got {mass!r}", "mass") from exc
    if not (np.isfinite(m) and m > 0):
        raise InvalidArgumentError(f"mass: must be positive and finite, got {mass!r}", "mass")
    return m / area


def _barycentric(q: NDArray[np.float64], a: NDArray[Any], b: NDArray[Any], c: NDArray[Any]) -> NDArray[np.float64]:
    e0, e1, d = b - a, c - a, q - a
    d00, d01, d11 = (e0 * e0).sum(1), (e0 * e1).sum(1), (e1 * e1).sum(1)
    d20, d21 = (d * e0).sum(1), (d * e1).sum(1)
    det = d00 * d11 - d01 * d01
    vv = (d11 * d20 - d01 * d21) / det
    ww = (d00 * d21 - d01 * d20) / det
    return np.column_stack([1.0 - vv - ww, vv, ww])


def _grid_corners(cloth: Cloth) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    if cloth.grid_shape is None:
        raise InvalidArgumentError("cloth: towel markers need a grid cloth (Cloth.grid)", "cloth")
    nx, ny = cloth.grid_shape
    v = cloth.vertices
    return v[0], v[nx - 1] - v[0], v[nx * (ny - 1)] - v[0]


def towel_markers(cloth: Cloth | None = None, n_w: int = 9, n_h: int = 5) -> Markers:
    """The towel paper's edge markers, ``2 (n_w + n_h)`` of them (28 by default), uniformly spaced
    round the four edges with the corners included, in ring order (``docs/conventions.md``).

    Marker 0 is on corner particle 0; the ring runs along the sheet's first axis, then round the
    sheet counter-clockwise seen from its normal; the corners are ring indices ``0, n_w,
    n_w + n_h, 2 n_w + n_h``. ``cloth`` defaults to the default towel (:func:`towel`).
    """
    for name, value in (("n_w", n_w), ("n_h", n_h)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
            raise InvalidArgumentError(f"{name}: must be an int >= 1, got {value!r}", name)
    if cloth is None:
        cloth = towel(markers=None)
    o, a, b = _grid_corners(cloth)
    s = np.arange(n_w) / n_w
    r = np.arange(n_h) / n_h
    ring = np.concatenate(
        [
            o + s[:, None] * a,
            o + a + r[:, None] * b,
            o + a + b - s[:, None] * a,
            o + b - r[:, None] * b,
        ]
    )
    return cloth.locate(ring)


def towel(
    nx: int = 28,
    ny: int = 16,
    *,
    width: float = 0.9,
    height: float = 0.5,
    mass: float | None = None,
    material: Material = HAND_TOWEL,
    origin: ArrayLike = (0.0, 0.0, 0.0),
    plane: Plane = "xy",
    markers: tuple[int, int] | None = (9, 5),
) -> Cloth:
    """The default towel: 0.9 x 0.5 m hand towel with the 28 ring markers (every 0.1 m)."""
    return Cloth.grid(width, height, nx, ny, mass=mass, material=material, origin=origin, plane=plane, markers=markers)
