"""A simulated 8-camera optical capture: what a real system would record of true marker paths.

Faults, as in section IV of the towel paper: Gaussian noise; false positives (ghost points:
reflections near the cloth and elsewhere in the volume, a few per second, some persisting a
few frames); false negatives (a marker is missing while fewer than ``min_cameras`` cameras
see it, the cloth itself occluding it -- rays cast against the cloth's triangles -- plus short
random dropouts); and unlabelled output, each frame an unordered set. The ground truth comes
back too, so every cleaning step can be scored (:func:`score`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold import _core
from clothfold._checks import as_float_array
from clothfold.exceptions import InvalidArgumentError, ShapeError
from clothfold.mocap.recording import Recording, check_times

__all__ = [
    "Calibration",
    "Capture",
    "CaptureConfig",
    "Score",
    "camera_ring",
    "capture",
    "score",
    "vertex_normals",
    "visible_cameras",
]


@dataclass(frozen=True)
class CaptureConfig:
    """The simulated capture system and its faults."""

    noise: float = 0.0005  #: σ (m) of the Gaussian noise per coordinate
    n_cameras: int = 8
    camera_radius: float = 3.0  #: cameras on a horizontal ring (m) ...
    camera_heights: tuple[float, ...] = (2.6, 0.5)  #: ... at these heights (m), in turn
    min_cameras: int = 2  #: a marker is reconstructed only when this many cameras see it
    marker_offset: float = 0.006  #: markers sit this far (m) in front of the cloth's front face
    one_sided: bool = True  #: markers are on the front face: the cloth hides them from behind
    max_view_angle: float = 75.0  #: degrees off the cloth normal a flat marker still reflects
    ghost_rate: float = 4.0  #: ghost events per second
    near_cloth_fraction: float = 0.6  #: share of ghosts that are reflections near the cloth
    near_offset: float = 0.02  #: σ (m) of a near-cloth ghost's offset along the cloth normal
    ghost_clearance: float = 0.08  #: ghosts keep at least this distance (m) from every marker
    persist_probability: float = 0.3  #: chance a ghost lasts several frames ...
    persist_frames: int = 6  #: ... up to this many
    volume: tuple[float, float, float] = (4.0, 4.0, 2.5)  #: capture volume (m), centred, z from 0
    dropout_rate: float = 0.4  #: random dropouts per marker per second ...
    dropout_frames: tuple[int, int] = (1, 8)  #: ... each lasting this many frames (inclusive)
    clean_first_frame: bool = True  #: frame 0 shows every marker and no ghost (the paper's set-up)


@dataclass(frozen=True)
class Calibration:
    """A rigid map from the capture's frame to another (the robot's): ``p' = R p + t``, ``R``
    from the rotation vector ``rotation`` (rad, about the capture's origin), ``t`` =
    ``translation`` (m). The identity when both are zero.

    A calibration is estimated (e.g. by touching points seen by the capture with the robot's
    gripper), so it carries an error; :meth:`with_error` draws one.
    """

    rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("rotation", "translation"):
            v = np.asarray(getattr(self, name), dtype=np.float64)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise InvalidArgumentError(f"{name}: expected 3 finite numbers, got {getattr(self, name)!r}", name)
            object.__setattr__(self, name, tuple(float(x) for x in v))

    @classmethod
    def with_error(cls, rng: np.random.Generator, translation_sigma: float, rotation_sigma: float) -> Calibration:
        """An estimated identity calibration off by a Gaussian error: ``translation_sigma`` (m)
        and ``rotation_sigma`` (rad) per axis."""
        for name, v in (("translation_sigma", translation_sigma), ("rotation_sigma", rotation_sigma)):
            if not (np.isfinite(v) and v >= 0):
                raise InvalidArgumentError(f"{name}: must be a finite number >= 0, got {v!r}", name)
        rot = rng.normal(0.0, rotation_sigma, 3)
        trans = rng.normal(0.0, translation_sigma, 3)
        return cls(tuple(rot), tuple(trans))  # type: ignore[arg-type]

    @property
    def matrix(self) -> NDArray[np.float64]:
        """``(3, 3)`` the rotation (Rodrigues' formula)."""
        r = np.asarray(self.rotation)
        angle = float(np.linalg.norm(r))
        if angle < 1e-300:
            return np.eye(3)
        k = r / angle
        kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * (kx @ kx)

    def apply(self, points: ArrayLike) -> NDArray[np.float64]:
        """Maps points ``(..., 3)`` (NaN stays NaN)."""
        p = as_float_array("points", points)
        if p.shape[-1:] != (3,):
            raise ShapeError(f"points: expected shape (..., 3), got {p.shape}", "points")
        return p @ self.matrix.T + np.asarray(self.translation)


@dataclass(frozen=True, eq=False)
class Capture:
    """A simulated capture and its ground truth.

    ``slot_marker[t, s]`` is the true marker in raw slot ``s`` of frame ``t``, ``-1`` for a
    ghost and ``-2`` for an empty slot; ``occluded`` and ``dropped`` ``(T, K)`` say why a marker
    is missing; ``truth (T, K, 3)`` are the noise-free paths.
    """

    recording: Recording
    truth: NDArray[np.float64]
    slot_marker: NDArray[np.int64]
    occluded: NDArray[np.bool_]
    dropped: NDArray[np.bool_]
    n_ghosts: int

    @property
    def missing(self) -> NDArray[np.bool_]:
        """``(T, K)``: markers absent from the recording."""
        return self.occluded | self.dropped


def camera_ring(config: CaptureConfig) -> NDArray[np.float64]:
    """Camera centres ``(C, 3)`` evenly spaced on the configured ring."""
    a = 2 * np.pi * np.arange(config.n_cameras) / config.n_cameras
    r = config.camera_radius
    h = np.resize(np.array(config.camera_heights, dtype=float), a.size)
    return np.column_stack([r * np.cos(a), r * np.sin(a), h])


def visible_cameras(
    markers: ArrayLike,
    cameras: ArrayLike,
    vertices: ArrayLike,
    triangles: ArrayLike,
    clearance: float = 0.012,
) -> NDArray[np.bool_]:
    """``(T, K, C)``: whether each of the ``cameras (C, 3)`` sees each marker of ``markers (T, K, 3)``: the
    segment from marker to camera must not cross a triangle ``(F, 3)`` of that frame's mesh
    ``vertices (T, N, 3)`` farther than ``clearance`` from the marker (ray cast in the core)."""
    return _core.visible_cameras(
        as_float_array("markers", markers),
        as_float_array("cameras", cameras),
        as_float_array("vertices", vertices),
        np.ascontiguousarray(triangles, dtype=np.int64),
        float(clearance),
    )


def vertex_normals(vertices: NDArray[np.float64], triangles: NDArray[np.int64]) -> NDArray[np.float64]:
    """Unit vertex normals ``(T, N, 3)`` (area-weighted face normals, the triangles' winding
    giving the front side)."""
    a, b, cc = (vertices[:, triangles[:, i]] for i in range(3))
    face = np.cross(b - a, cc - a)
    out = np.zeros_like(vertices)
    for i in range(3):
        np.add.at(out, (slice(None), triangles[:, i]), face)
    return out / np.maximum(np.linalg.norm(out, axis=2, keepdims=True), 1e-300)


def _ghost_events(
    rng: np.random.Generator, n_frames: int, rate: float, config: CaptureConfig
) -> list[tuple[int, int, bool]]:
    """(first frame, frames, near cloth) of each ghost event."""
    count = rng.poisson(config.ghost_rate * n_frames / rate)
    events = []
    for _ in range(count):
        start = int(rng.integers(0, n_frames))
        frames = int(rng.integers(2, config.persist_frames + 1)) if rng.random() < config.persist_probability else 1
        events.append((start, frames, bool(rng.random() < config.near_cloth_fraction)))
    return events


def capture(
    times: ArrayLike,
    markers: ArrayLike,
    *,
    vertices: ArrayLike | None = None,
    triangles: ArrayLike | None = None,
    config: CaptureConfig | None = None,
    rng: np.random.Generator | None = None,
    seed: int | None = None,
) -> Capture:
    """Records true marker paths ``markers (T, K, 3)`` at ``times (T,)`` through the simulated
    system. With per-frame cloth ``vertices (T, N, 3)`` and ``triangles (F, 3)`` the cloth
    occludes markers and near-cloth ghosts lie on it; without, near-cloth ghosts are placed in
    the markers' bounding box. Pass ``rng`` or ``seed`` (same seed, same capture)."""
    c = config or CaptureConfig()
    t = check_times(times, min_frames=1)
    m = as_float_array("markers", markers)
    if m.ndim != 3 or m.shape[2] != 3 or m.shape[0] != t.size:
        raise ShapeError(f"markers: expected shape ({t.size}, K, 3), got {m.shape}", "markers")
    if not np.all(np.isfinite(m)):
        raise InvalidArgumentError("markers: the true paths must be finite", "markers")
    verts = tris = None
    if (vertices is None) != (triangles is None):
        raise InvalidArgumentError("vertices: pass both vertices and triangles, or neither", "vertices")
    if vertices is not None and triangles is not None:
        verts = as_float_array("vertices", vertices)
        if verts.ndim != 3 or verts.shape[0] != t.size or verts.shape[2] != 3:
            raise ShapeError(f"vertices: expected shape ({t.size}, N, 3), got {verts.shape}", "vertices")
        tris = np.ascontiguousarray(triangles, dtype=np.int64)
        if tris.ndim != 2 or tris.shape[1] != 3 or tris.min() < 0 or tris.max() >= verts.shape[1]:
            raise ShapeError("triangles: expected (F, 3) vertex indices within vertices", "triangles")
    if rng is None:
        rng = np.random.default_rng(seed)
    n_frames, k = m.shape[:2]
    rate = float(1.0 / np.median(np.diff(t))) if n_frames > 1 else 120.0
    cams = camera_ring(c)

    occluded = np.zeros((n_frames, k), dtype=bool)
    if verts is not None and tris is not None:
        nearest = np.argmin(np.linalg.norm(verts[0][None, :, :] - m[0][:, None, :], axis=2), axis=1)
        normals = vertex_normals(verts, tris)[:, nearest]
        side = c.marker_offset if c.one_sided else 0.0
        clearance = 0.0 if c.one_sided else c.marker_offset
        seen = visible_cameras(m + side * normals, cams, verts, tris, clearance)
        if c.one_sided:
            to_cam = cams[None, None, :, :] - m[:, :, None, :]
            to_cam /= np.linalg.norm(to_cam, axis=3, keepdims=True)
            seen &= np.einsum("tkci,tki->tkc", to_cam, normals) >= np.cos(np.radians(c.max_view_angle))
        occluded = seen.sum(axis=2) < c.min_cameras
    dropped = np.zeros((n_frames, k), dtype=bool)
    lo, hi = c.dropout_frames
    for j in range(k):
        for _ in range(rng.poisson(c.dropout_rate * n_frames / rate)):
            s = int(rng.integers(0, n_frames))
            dropped[s : s + int(rng.integers(lo, hi + 1)), j] = True
    if c.clean_first_frame:
        occluded[0] = dropped[0] = False

    noisy = m + rng.normal(0.0, c.noise, m.shape)
    ghosts: list[list[NDArray[np.float64]]] = [[] for _ in range(n_frames)]
    lo_box, hi_box = m.reshape(-1, 3).min(0), m.reshape(-1, 3).max(0)
    half = np.array(c.volume) / 2
    n_ghosts = 0
    for start, frames, near in _ghost_events(rng, n_frames, rate, c):
        if near and verts is not None and tris is not None:
            tri = int(rng.integers(0, tris.shape[0]))
            bary = rng.dirichlet(np.ones(3))
            off = rng.normal(0.0, c.near_offset)

            def place(
                f: int, tri: int = tri, bary: NDArray[np.float64] = bary, off: float = off
            ) -> NDArray[np.float64]:
                a, b, cc = verts[f, tris[tri]]
                n = np.cross(b - a, cc - a)
                n /= np.linalg.norm(n) + 1e-300
                return bary @ np.array([a, b, cc]) + off * n
        else:
            fixed = (
                rng.uniform(lo_box, hi_box)
                if near
                else np.array([*rng.uniform(-half[:2], half[:2]), rng.uniform(0, c.volume[2])])
            )

            def place(f: int, fixed: NDArray[np.float64] = fixed) -> NDArray[np.float64]:
                return fixed

        for f in range(start, min(start + frames, n_frames)):
            if f == 0 and c.clean_first_frame:
                continue
            g = place(f)
            if np.min(np.linalg.norm(m[f] - g, axis=1)) < c.ghost_clearance:
                continue
            ghosts[f].append(g)
            n_ghosts += 1

    present = ~(occluded | dropped)
    slots = max(int(present[f].sum()) + len(ghosts[f]) for f in range(n_frames))
    slots = max(slots, k)
    raw = np.full((n_frames, slots, 3), np.nan)
    slot_marker = np.full((n_frames, slots), -2, dtype=np.int64)
    for f in range(n_frames):
        ids = np.flatnonzero(present[f])
        pts = [noisy[f, ids]] + ([np.array(ghosts[f])] if ghosts[f] else [])
        who = np.concatenate([ids, np.full(len(ghosts[f]), -1)])
        allp = np.concatenate(pts) if pts else np.empty((0, 3))
        perm = rng.permutation(who.size)
        raw[f, : who.size] = allp[perm]
        slot_marker[f, : who.size] = who[perm]
    rec = Recording(t, raw, [f"P{i:02d}" for i in range(slots)], rate)
    return Capture(rec, m.copy(), slot_marker, occluded, dropped, n_ghosts)


@dataclass(frozen=True)
class Score:
    """How well a cleaning did against a capture's ground truth."""

    ghosts_in: int
    ghosts_kept: int  #: ghost points that were labelled as markers
    true_removed: int  #: true marker points discarded as ghosts
    label_swaps: int  #: labelled samples that came from the wrong true marker
    fill_errors: NDArray[np.float64]  #: distance (m) to the truth of every filled sample
    unfilled: int

    @property
    def ghosts_removed_fraction(self) -> float:
        """Share of ghost points removed (1.0 = all)."""
        return 1.0 - self.ghosts_kept / self.ghosts_in if self.ghosts_in else 1.0


def score(cap: Capture, source: NDArray[np.int64], points: NDArray[np.float64], methods: NDArray[np.uint8]) -> Score:
    """Scores cleaned ``points (T, K, 3)`` with their raw ``source (T, K)`` slots and ``methods``
    against the capture's ground truth; output marker ``r`` is identified with the true marker
    it was given at frame 0."""
    n_frames, _k = source.shape
    rows = np.arange(n_frames)[:, None]
    true_of = cap.slot_marker[0, source[0]]
    if np.any(true_of < 0):
        raise InvalidArgumentError("source: frame 0 must be labelled from true markers", "source")
    used = np.where(source >= 0, cap.slot_marker[rows, np.maximum(source, 0)], -3)
    ghosts_kept = int(np.sum(used == -1))
    swaps = int(np.sum((used >= 0) & (used != true_of[None, :])))
    labelled = np.zeros_like(cap.slot_marker, dtype=bool)
    tt, rr = np.nonzero(source >= 0)
    labelled[tt, source[tt, rr]] = True
    true_removed = int(np.sum((cap.slot_marker >= 0) & ~labelled))
    filled = (methods != 0) & (methods != 4)
    err = np.linalg.norm(points - cap.truth[:, true_of], axis=2)[filled]
    return Score(cap.n_ghosts, ghosts_kept, true_removed, swaps, err, int(np.sum(methods == 4)))
