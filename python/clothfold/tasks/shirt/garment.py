"""A short-sleeve shirt as a two-layer triangulated garment, with the shirt paper's markers.

The shirt is cut from a flat pattern: a body of ``body_width x body_length`` with a sleeve of
``sleeve_length x armhole`` at each top side, on a square grid of spacing ``spacing``. The front
and the back panel are the same pattern, one above the other; they share the vertices of the
seams (so the seams are joined exactly) and nothing else:

- the shoulder seams: the top edge of body and sleeve outside the neck opening;
- the side seams: the body's sides below the armholes;
- the sleeve seams: the sleeves' lower (underarm) edges.

What stays open are the neck, the waist hem and the two sleeve ends: the garment's surface has
exactly four boundary loops. Every triangle of the front panel is oriented with its normal out of
the front face, every triangle of the back panel out of the back face, so a triangle's normal is
the outside of the shirt where it lies (used to tell which face of a marker can be seen).

Pattern coordinates ``(s, v)``: ``s`` across the shirt, positive towards the shirt's right side,
``v`` up from the hem. Markers (the paper's, in this order): both waist hem points of the front
and of the back, both shoulders of the front, and the collar centre of the back; see
:data:`MARKER_NAMES`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.sim import COTTON_TSHIRT, Cloth, Markers, Material

__all__ = ["MARKER_NAMES", "Garment", "ShirtPattern", "boundary_loops", "edge_counts", "shirt_garment"]

#: The seven markers, in the order of :attr:`Garment.markers` (sides are the shirt's own).
MARKER_NAMES: tuple[str, ...] = (
    "front_waist_left",
    "front_waist_right",
    "back_waist_left",
    "back_waist_right",
    "front_shoulder_left",
    "front_shoulder_right",
    "back_collar",
)


@dataclass(frozen=True)
class ShirtPattern:
    """The flat pattern of the shirt (metres).

    Attributes:
        body_width: width of the body panel (side seam to side seam).
        body_length: hem to shoulder line.
        sleeve_length: how far each sleeve reaches beyond the body's side.
        armhole: height of the sleeve (its opening), measured down from the shoulder line.
        neck_width: width of the neck opening on the shoulder line.
        spacing: grid spacing of the mesh; every dimension above must be a multiple of it.
        layer_gap: distance between the two panels in the flat garment.
        material: the fabric.
    """

    body_width: float = 0.40
    body_length: float = 0.56
    sleeve_length: float = 0.16
    armhole: float = 0.16
    neck_width: float = 0.16
    spacing: float = 0.04
    layer_gap: float = 0.004
    material: Material = field(default=COTTON_TSHIRT)

    def cells(self) -> tuple[int, int, int, int, int]:
        """Grid counts ``(half body, body rows, sleeve columns, armhole rows, half neck)``."""
        out = []
        for name, value, parts in (
            ("body_width", self.body_width, 2),
            ("body_length", self.body_length, 1),
            ("sleeve_length", self.sleeve_length, 1),
            ("armhole", self.armhole, 1),
            ("neck_width", self.neck_width, 2),
        ):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidArgumentError(f"{name}: must be a positive number, got {value!r}", name)
            if not (isinstance(self.spacing, int | float) and math.isfinite(self.spacing) and self.spacing > 0):
                raise InvalidArgumentError(f"spacing: must be a positive number, got {self.spacing!r}", "spacing")
            n = value / (parts * self.spacing)
            if abs(n - round(n)) > 1e-6 or round(n) < 1:
                raise InvalidArgumentError(
                    f"{name}: must be a positive multiple of {parts} x spacing "
                    f"({parts * self.spacing:g} m), got {value}",
                    name,
                )
            out.append(round(n))
        half, rows, sleeve, arm, neck = out
        if arm >= rows:
            raise InvalidArgumentError("armhole: must be shorter than body_length", "armhole")
        if neck >= half:
            raise InvalidArgumentError("neck_width: must be narrower than body_width", "neck_width")
        if not (math.isfinite(self.layer_gap) and self.layer_gap > 0):
            raise InvalidArgumentError(f"layer_gap: must be > 0, got {self.layer_gap!r}", "layer_gap")
        return half, rows, sleeve, arm, neck


@dataclass(frozen=True, eq=False)
class Garment:
    """The flat shirt: its mesh in pattern coordinates and what each vertex is.

    Attributes:
        pattern: the pattern it was cut from.
        uv: ``(N, 2)`` pattern coordinates ``(s, v)`` of every particle.
        layer: ``(N,)`` +1 back panel, -1 front panel, 0 seam (shared by both).
        triangles: ``(F, 3)``, the front panel's first (``n_front`` of them).
        n_front: number of front-panel triangles.
        markers: the seven markers (:data:`MARKER_NAMES`) as barycentric points.
        marker_layer: ``(7,)`` +1 for a marker on the back panel, -1 on the front.
        marker_uv: ``(7, 2)`` pattern coordinates of the markers.
    """

    pattern: ShirtPattern
    uv: NDArray[np.float64] = field(repr=False)
    layer: NDArray[np.int64] = field(repr=False)
    triangles: NDArray[np.int64] = field(repr=False)
    n_front: int
    markers: Markers = field(repr=False)
    marker_layer: NDArray[np.int64] = field(repr=False)
    marker_uv: NDArray[np.float64] = field(repr=False)

    @property
    def n_particles(self) -> int:
        """Number of particles."""
        return int(self.uv.shape[0])

    def place(
        self, origin: NDArray[np.float64], across: NDArray[np.float64], up: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """World positions ``(N, 3)`` of the flat garment: pattern point ``(s, v)`` of a panel at
        ``origin + s across + v up + offset normal``, where ``normal = across x up`` points out of
        the back panel and the front panel lies ``layer_gap / 2`` behind the seams."""
        a = np.asarray(across, dtype=np.float64)
        u = np.asarray(up, dtype=np.float64)
        n = np.cross(a, u)
        offset = 0.5 * self.pattern.layer_gap * self.layer
        return np.asarray(origin, dtype=np.float64) + self.uv[:, :1] * a + self.uv[:, 1:] * u + offset[:, None] * n

    def cloth(self, origin: NDArray[np.float64], across: NDArray[np.float64], up: NDArray[np.float64]) -> Cloth:
        """The garment as a :class:`clothfold.sim.Cloth` placed by :meth:`place`, recording the
        markers."""
        cloth = Cloth.from_mesh(self.place(origin, across, up), self.triangles, material=self.pattern.material)
        return cloth.with_markers(self.markers)


def _boundary_edges(triangles: NDArray[np.int64]) -> dict[tuple[int, int], int]:
    count: dict[tuple[int, int], int] = {}
    for tri in triangles:
        for k in range(3):
            a, b = int(tri[k]), int(tri[(k + 1) % 3])
            key = (a, b) if a < b else (b, a)
            count[key] = count.get(key, 0) + 1
    return count


def shirt_garment(pattern: ShirtPattern | None = None) -> Garment:
    """Builds the two-panel shirt mesh of ``pattern`` (see the module docs)."""
    p = ShirtPattern() if pattern is None else pattern
    half, rows, sleeve, arm, neck = p.cells()
    h = p.spacing
    cols = 2 * (half + sleeve)  # cells across, sleeve tip to sleeve tip
    # active cells (i across from the left sleeve tip, j up from the hem)
    active = np.zeros((cols, rows), dtype=bool)
    active[sleeve : sleeve + 2 * half, :] = True
    active[:sleeve, rows - arm :] = True
    active[sleeve + 2 * half :, rows - arm :] = True

    def vertex_on_pattern(i: int, j: int) -> bool:
        return any(0 <= ci < cols and 0 <= cj < rows and active[ci, cj] for ci in (i - 1, i) for cj in (j - 1, j))

    def is_open(i: int, j: int) -> bool:
        """Whether grid vertex (i, j) is strictly inside an open edge (neck, hem, sleeve end)."""
        centre = sleeve + half
        if j == rows and abs(i - centre) < neck:  # neck
            return True
        if j == 0 and sleeve < i < sleeve + 2 * half:  # waist hem
            return True
        return (i in (0, cols)) and rows - arm < j < rows  # sleeve ends

    def is_seam(i: int, j: int) -> bool:
        """On the pattern's outline and not inside an open edge."""
        if is_open(i, j):
            return False
        cells = [0 <= ci < cols and 0 <= cj < rows and active[ci, cj] for ci in (i - 1, i) for cj in (j - 1, j)]
        return any(cells) and not all(cells)

    index: dict[tuple[int, int, int], int] = {}
    uv: list[tuple[float, float]] = []
    layer: list[int] = []

    def vid(i: int, j: int, side: int) -> int:
        key = (i, j, 0 if is_seam(i, j) else side)
        if key not in index:
            index[key] = len(uv)
            uv.append(((i - sleeve - half) * h, j * h))
            layer.append(key[2])
        return index[key]

    tris: dict[int, list[tuple[int, int, int]]] = {-1: [], 1: []}
    for side in (-1, 1):
        for i in range(cols):
            for j in range(rows):
                if not active[i, j]:
                    continue
                a, b, c, d = vid(i, j, side), vid(i + 1, j, side), vid(i + 1, j + 1, side), vid(i, j + 1, side)
                # alternate the diagonal so the mesh has no preferred direction
                quad = [(a, b, c), (a, c, d)] if (i + j) % 2 == 0 else [(a, b, d), (b, c, d)]
                for t in quad:
                    # (s, v) counter-clockwise = normal out of the back face; the front is reversed
                    tris[side].append(t if side == 1 else (t[0], t[2], t[1]))
    assert all(vertex_on_pattern(i, j) for (i, j, _s) in index)
    triangles = np.array(tris[-1] + tris[1], dtype=np.int64)
    uv_arr = np.array(uv, dtype=np.float64)
    layer_arr = np.array(layer, dtype=np.int64)

    # The markers, on the panel (layer) they are stuck to, just inside the hem / shoulder / neck.
    w2 = p.body_width / 2
    top = p.body_length
    marker_uv = np.array(
        [
            (-(w2 - h), 0.5 * h),
            (w2 - h, 0.5 * h),
            (-(w2 - h), 0.5 * h),
            (w2 - h, 0.5 * h),
            (-(w2 - h), top - 0.5 * h),
            (w2 - h, top - 0.5 * h),
            (0.0, top - 0.5 * h),
        ]
    )
    # s > 0 is the shirt's right; "left" markers sit at s < 0.
    marker_layer = np.array([-1, -1, 1, 1, -1, -1, 1], dtype=np.int64)
    marker_tris = np.empty(len(marker_uv), dtype=np.int64)
    marker_w = np.empty((len(marker_uv), 3))
    offset = len(tris[-1])
    for k, (q, side) in enumerate(zip(marker_uv, marker_layer, strict=True)):
        panel = np.arange(len(tris[side])) + (0 if side == -1 else offset)
        f, w = _locate_2d(uv_arr, triangles[panel], q)
        marker_tris[k], marker_w[k] = panel[f], w
    return Garment(
        pattern=p,
        uv=uv_arr,
        layer=layer_arr,
        triangles=triangles,
        n_front=len(tris[-1]),
        markers=Markers(marker_tris, marker_w),
        marker_layer=marker_layer,
        marker_uv=marker_uv,
    )


def _locate_2d(
    uv: NDArray[np.float64], triangles: NDArray[np.int64], q: NDArray[np.float64]
) -> tuple[int, NDArray[np.float64]]:
    """The triangle containing pattern point ``q`` and its barycentric weights."""
    a, b, c = uv[triangles[:, 0]], uv[triangles[:, 1]], uv[triangles[:, 2]]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    l1 = ((q[0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (q[1] - a[:, 1])) / det
    l2 = ((b[:, 0] - a[:, 0]) * (q[1] - a[:, 1]) - (q[0] - a[:, 0]) * (b[:, 1] - a[:, 1])) / det
    w = np.column_stack([1.0 - l1 - l2, l1, l2])
    inside = np.flatnonzero(np.all(w >= -1e-12, axis=1))
    if not len(inside):
        raise InvalidArgumentError(f"marker at {tuple(q)} is off the pattern", "pattern")
    f = int(inside[0])
    return f, np.clip(w[f], 0.0, 1.0) / np.clip(w[f], 0.0, 1.0).sum()


def boundary_loops(triangles: NDArray[np.int64]) -> list[list[int]]:
    """The loops of edges that belong to one triangle only, each as a vertex list."""
    edges = [e for e, n in _boundary_edges(triangles).items() if n == 1]
    nbr: dict[int, list[int]] = {}
    for a, b in edges:
        nbr.setdefault(a, []).append(b)
        nbr.setdefault(b, []).append(a)
    seen: set[int] = set()
    loops = []
    for start in sorted(nbr):
        if start in seen:
            continue
        loop, prev, cur = [start], -1, start
        seen.add(start)
        while True:
            nxt = [n for n in nbr[cur] if n != prev]
            if not nxt or nxt[0] == start:
                break
            prev, cur = cur, nxt[0]
            if cur in seen:
                break
            seen.add(cur)
            loop.append(cur)
        loops.append(loop)
    return loops


def edge_counts(triangles: NDArray[np.int64]) -> dict[tuple[int, int], int]:
    """How many triangles each (sorted) edge belongs to."""
    return _boundary_edges(triangles)
