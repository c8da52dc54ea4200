"""The robot's and the scene's rigid shapes as drawable geometry: link-fixed primitives read from
a :class:`clothfold.robot.RobotModel`, their world poses from link poses ``(T, L, 7)``, and
triangle meshes of capsules, boxes and spheres.

Shapes follow :mod:`clothfold.bodies`: a capsule ``(radius, length)`` runs along its local z
axis, centred, ``length`` between the sphere centres; a box ``(hx, hy, hz)`` holds half extents;
a sphere ``(radius,)``. Poses are xyz + quaternion (x, y, z, w), as everywhere in the package.
The meshes are closed and outward-oriented (counter-clockwise seen from outside), which the
video's shading relies on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from clothfold._checks import as_float_array
from clothfold.exceptions import InvalidArgumentError, ShapeError

__all__ = ["Primitive", "compose_poses", "primitive_mesh", "robot_primitives", "transform_points", "vertex_normals"]


@dataclass(frozen=True)
class Primitive:
    """A primitive shape fixed in a frame: a robot link's (``link`` names it) or the world's
    (``link == ""``, ``local_pose`` then its world pose).

    Attributes:
        name: unique name, ``"{link}"`` or ``"{link}#{i}"`` when a link holds several shapes.
        link: the link it is fixed to, ``""`` for a fixed obstacle.
        kind: ``"capsule"``, ``"box"`` or ``"sphere"``.
        size: the shape's parameters (module docs), m.
        local_pose: ``(7,)`` the shape frame in the link frame.
        rgba: display colour, 0-1.
    """

    name: str
    link: str
    kind: str
    size: tuple[float, ...]
    local_pose: NDArray[np.float64] = field(repr=False)
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)

    def __post_init__(self) -> None:
        sizes = {"capsule": 2, "box": 3, "sphere": 1}
        if self.kind not in sizes:
            raise InvalidArgumentError(f"kind: must be one of {sorted(sizes)}, got {self.kind!r}", "kind")
        if len(self.size) != sizes[self.kind] or not all(np.isfinite(s) and s > 0 for s in self.size):
            raise InvalidArgumentError(f"size: {self.kind} needs {sizes[self.kind]} positive values", "size")
        pose = np.asarray(self.local_pose, dtype=np.float64)
        if pose.shape != (7,) or not np.all(np.isfinite(pose)):
            raise ShapeError(f"local_pose: expected 7 finite values, got shape {pose.shape}", "local_pose")


def robot_primitives(model: object) -> list[Primitive]:
    """Every collision primitive of a robot model (its ``links``, each with ``shapes`` holding
    ``kind``, ``size``, ``xyz``, ``rpy`` in the URDF ``<origin>`` convention), in model order."""
    links = getattr(model, "links", None)
    if links is None:
        raise InvalidArgumentError(f"model: expected a RobotModel, got {type(model).__name__}", "model")
    out = []
    for link in links:
        for i, shape in enumerate(link.shapes):
            # URDF rpy: fixed-axis roll, pitch, yaw, i.e. Rz(yaw) Ry(pitch) Rx(roll) = extrinsic "xyz".
            quat = Rotation.from_euler("xyz", shape.rpy).as_quat()
            local = np.concatenate([np.asarray(shape.xyz, dtype=np.float64), quat])
            name = link.name if len(link.shapes) == 1 else f"{link.name}#{i}"
            out.append(Primitive(name, link.name, shape.kind, tuple(shape.size), local, tuple(link.rgba)))
    return out


def compose_poses(frames: ArrayLike, local: ArrayLike) -> NDArray[np.float64]:
    """World poses ``(..., 7)`` of a shape at ``local (7,)`` in frames at ``frames (..., 7)``."""
    f = as_float_array("frames", frames)
    loc = as_float_array("local", local)
    if f.shape[-1:] != (7,) or loc.shape != (7,):
        raise ShapeError(f"frames, local: expected (..., 7) and (7,), got {f.shape}, {loc.shape}", "frames")
    flat = f.reshape(-1, 7)
    rot = Rotation.from_quat(flat[:, 3:])
    out = np.empty_like(flat)
    out[:, :3] = flat[:, :3] + rot.apply(loc[:3])
    out[:, 3:] = (rot * Rotation.from_quat(loc[3:])).as_quat()
    return out.reshape(f.shape)


def transform_points(pose: ArrayLike, points: ArrayLike) -> NDArray[np.float64]:
    """``points (P, 3)`` given in the frame ``pose (7,)``, in the world."""
    p = as_float_array("pose", pose)
    if p.shape != (7,):
        raise ShapeError(f"pose: expected shape (7,), got {p.shape}", "pose")
    return p[:3] + Rotation.from_quat(p[3:]).apply(np.asarray(points, dtype=np.float64))


def _sphere_rings(radius: float, rings: int, segments: int, z_offsets: Sequence[float]) -> NDArray[np.float64]:
    """Vertex rings of a sphere split at its equator, the upper half raised by ``z_offsets[1]``
    and the lower by ``z_offsets[0]`` (a capsule; a sphere has both 0)."""
    phi = np.linspace(0.0, np.pi, 2 * rings + 1)  # from the top pole down
    theta = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    out = []
    for k, ph in enumerate(phi):
        z = radius * np.cos(ph) + (z_offsets[1] if k <= rings else z_offsets[0])
        r = radius * np.sin(ph)
        out.append(np.stack([r * np.cos(theta), r * np.sin(theta), np.full(segments, z)], axis=1))
        if k == rings and z_offsets[0] != z_offsets[1]:  # the capsule's cylinder: a second equator
            out.append(out[-1] + [0.0, 0.0, z_offsets[0] - z_offsets[1]])
    return np.concatenate(out)


def _ring_triangles(n_rings: int, segments: int) -> NDArray[np.int64]:
    """Triangles joining consecutive rings of ``segments`` vertices, top to bottom, facing out."""
    tris = []
    for k in range(n_rings - 1):
        a = k * segments + np.arange(segments)
        b = k * segments + (np.arange(segments) + 1) % segments
        c, d = a + segments, b + segments
        tris.append(np.stack([a, c, d], axis=1))
        tris.append(np.stack([a, d, b], axis=1))
    tri = np.concatenate(tris)
    return tri.astype(np.int64)


def _box_mesh(half: Sequence[float], max_edge: float | None) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Each face of a box as a grid of cells no longer than ``max_edge`` (one cell if ``None``):
    small faces let a painter's-algorithm renderer order the box against what lies on it."""
    h = np.asarray(half, dtype=np.float64)
    verts, tris = [], []
    for a in range(3):
        for sign in (1.0, -1.0):
            u, v = ((a + 1) % 3, (a + 2) % 3) if sign > 0 else ((a + 2) % 3, (a + 1) % 3)  # u x v = sign e_a
            nu, nv = (1, 1) if max_edge is None else (max(1, int(np.ceil(2 * h[i] / max_edge))) for i in (u, v))
            gu, gv = np.meshgrid(np.linspace(-h[u], h[u], nu + 1), np.linspace(-h[v], h[v], nv + 1), indexing="ij")
            face = np.zeros((gu.size, 3))
            face[:, a], face[:, u], face[:, v] = sign * h[a], gu.ravel(), gv.ravel()
            i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
            c = (i * (nv + 1) + j).ravel() + sum(len(f) for f in verts)
            tris += [np.stack([c, c + nv + 1, c + nv + 2], 1), np.stack([c, c + nv + 2, c + 1], 1)]
            verts.append(face)
    return np.concatenate(verts), np.concatenate(tris).astype(np.int64)


def primitive_mesh(
    kind: str, size: Sequence[float], segments: int = 12, max_edge: float | None = None
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A closed triangle mesh ``(vertices (V, 3), triangles (F, 3))`` of a primitive in its own
    frame, faces counter-clockwise seen from outside. ``segments`` vertices go round a circle;
    a box's faces are split into cells no longer than ``max_edge`` (m) when it is given."""
    if not (isinstance(segments, int) and segments >= 4):
        raise InvalidArgumentError(f"segments: must be an int >= 4, got {segments!r}", "segments")
    if max_edge is not None and not (np.isfinite(max_edge) and max_edge > 0):
        raise InvalidArgumentError(f"max_edge: must be > 0, got {max_edge!r}", "max_edge")
    if kind == "box":
        return _box_mesh(size, max_edge)
    if kind not in ("capsule", "sphere"):
        raise InvalidArgumentError(f"kind: must be capsule, box or sphere, got {kind!r}", "kind")
    radius = float(size[0])
    half = 0.5 * float(size[1]) if kind == "capsule" else 0.0
    rings = max(2, segments // 4)
    v = _sphere_rings(radius, rings, segments, (-half, half))
    tri = _ring_triangles(len(v) // segments, segments)
    p = v[tri]
    area = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    return v, tri[area > 1e-12 * radius * radius]  # the poles' rings make zero-area triangles


def vertex_normals(positions: ArrayLike, triangles: ArrayLike) -> NDArray[np.float64]:
    """Area-weighted unit vertex normals ``(..., N, 3)`` of a triangle mesh with vertices
    ``(..., N, 3)`` (one frame or many); a vertex of no triangle gets a zero normal."""
    x = np.asarray(positions, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    p = x[..., tri, :]
    face = np.cross(p[..., 1, :] - p[..., 0, :], p[..., 2, :] - p[..., 0, :])
    normals = np.zeros_like(x)
    flat, faces = normals.reshape(-1, *x.shape[-2:]), face.reshape(-1, *face.shape[-2:])
    for corner in range(3):
        np.add.at(flat, (slice(None), tri[:, corner]), faces)
    length = np.linalg.norm(normals, axis=-1, keepdims=True)
    return normals / np.where(length > 0, length, 1.0)
