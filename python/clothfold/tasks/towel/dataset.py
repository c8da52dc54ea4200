"""The demonstrations as a motion-capture session records them, and the training set read back.

:func:`record_demonstrations` has the person (:mod:`clothfold.tasks.towel.person`) demonstrate
successful folds in their own scene; the simulated 8-camera capture records the towel's 28
markers into ``demo_NNN.c3d`` and the two hand markers into ``hands_NNN.c3d`` (noise, ghosts,
occlusion by the towel, dropouts); ``demo_NNN.npz`` keeps the ground truth (``times``, the
grips' exact paths ``grips``, ``hand_markers``, ``roll``, the towel's ``truth`` markers and the
person's ``quality``) for diagnosis. The capture-to-robot calibration of the session is drawn
once, with the error of :class:`SessionConfig`, and written to ``manifest.json``.

:func:`load_training_set` builds the paper's fixed-length vectors: O from the cleaned towel
capture; θ, by default (``source="capture"``), from the cleaned hand markers, each moved to its
grip by the marker-to-corner offset seen in the still first frame (the wrist's later roll turns
that offset: an error the capture cannot see) and mapped into the robot's frame by the session's
calibration. ``source="exact"`` takes θ from the exact grip paths instead (diagnosis only).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from clothfold.exceptions import ClothfoldError, InvalidArgumentError
from clothfold.mocap import clean, read_c3d, write_c3d
from clothfold.mocap.capture import Calibration, CaptureConfig, capture
from clothfold.tasks.towel.demonstrator import TOWEL_CAPTURE, Demonstration, TowelTask, demonstrate
from clothfold.tasks.towel.learning import TrainingSet
from clothfold.tasks.towel.person import Person
from clothfold.tasks.towel.rollout import fill_missing
from clothfold.trajectory import to_fixed

__all__ = ["RecordedSet", "SessionConfig", "fill_missing", "load_training_set", "record_demonstrations"]


@dataclass(frozen=True)
class SessionConfig:
    """The recording session.

    Attributes:
        person: the demonstrator.
        calibration_translation: σ per axis of the capture-to-robot calibration's translation
            error, m. 2 mm: registering the capture to the robot by touching ~10 points with a
            tracked tool leaves the capture's ~0.5 mm, the tool tip's ~1 mm and the robot's own
            ~1 mm positioning error in the fit.
        calibration_rotation: σ per axis of its rotation error, rad. 0.2°: the same fit over a
            ~1 m spread of points (2 mm over 1 m is 0.11°, doubled for the point spread here).
    """

    person: Person = field(default_factory=Person)
    calibration_translation: float = 0.002
    calibration_rotation: float = float(np.radians(0.2))


@dataclass(frozen=True)
class RecordedSet:
    """What :func:`record_demonstrations` wrote."""

    directory: Path
    names: list[str]
    attempts: int
    ghosts: int
    missing_samples: int
    calibration: Calibration


def record_demonstrations(
    out: str | Path,
    n: int,
    *,
    seed: int,
    task: TowelTask | None = None,
    config: CaptureConfig | None = None,
    session: SessionConfig | None = None,
    progress: bool = True,
) -> RecordedSet:
    """Generates ``n`` demonstrations the person saw fold (seeded), captures the towel's and the
    hands' markers and writes the files (see the module's doc)."""
    task = task or TowelTask()
    config = config or TOWEL_CAPTURE
    session = session or SessionConfig()
    rng = np.random.default_rng(seed)
    calibration = Calibration.with_error(rng, session.calibration_translation, session.calibration_rotation)
    directory = Path(out)
    directory.mkdir(parents=True, exist_ok=True)
    demos: list[Demonstration] = []
    attempts = 0
    with tqdm(total=n, desc="demonstrations", unit="demo", disable=not progress) as bar:
        while len(demos) < n:
            more, tried = demonstrate(task, min(8, n - len(demos)), rng=rng, person=session.person, max_attempts=80)
            attempts += tried
            demos += more
            bar.update(len(more))
            if not more:
                break
    cloth = task.cloth()
    names, ghosts, missing = [], 0, 0
    for k, demo in enumerate(demos):
        name = f"demo_{k:03d}"
        towel_cap = capture(
            demo.times, demo.markers, vertices=demo.positions, triangles=cloth.triangles, config=config, rng=rng
        )
        hand_cap = capture(
            demo.times, demo.hand_markers, vertices=demo.positions, triangles=cloth.triangles, config=config, rng=rng
        )
        write_c3d(directory / f"{name}.c3d", towel_cap.recording)
        write_c3d(directory / f"hands_{k:03d}.c3d", hand_cap.recording)
        np.savez_compressed(
            directory / f"{name}.npz",
            times=demo.times,
            grips=demo.hands,
            hand_markers=demo.hand_markers,
            roll=demo.roll,
            truth=demo.markers,
            quality=demo.quality,
        )
        names.append(name)
        ghosts += towel_cap.n_ghosts + hand_cap.n_ghosts
        missing += int(towel_cap.missing.sum() + hand_cap.missing.sum())
    manifest = {
        "seed": seed,
        "n": len(names),
        "attempts": attempts,
        "person_success_rate": len(names) / attempts if attempts else None,
        "person": asdict(session.person),
        "calibration": asdict(calibration),
        "calibration_sigma": {
            "translation_m": session.calibration_translation,
            "rotation_rad": session.calibration_rotation,
        },
        "demonstrations": [
            {"name": nm, "duration": float(d.times[-1]), "quality": d.quality}
            for nm, d in zip(names, demos, strict=True)
        ],
        "ghosts": ghosts,
        "missing_samples": missing,
    }
    (directory / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return RecordedSet(directory, names, attempts, ghosts, missing, calibration)


def _manifest(d: Path) -> dict:
    path = d / "manifest.json"
    if not path.is_file():
        raise InvalidArgumentError(f"demos: {d} has no manifest.json (not written by record_demonstrations)", "demos")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InvalidArgumentError(f"demos: {path} is not valid JSON ({exc})", "demos") from exc


def _grips_from_hands(
    hands_c3d: Path, towel_first: NDArray[np.float64], calibration: Calibration, max_jump: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The grips' paths in the robot's frame from the hand capture: cleaned, gaps filled, moved
    by the frame-0 marker-to-corner offset, calibrated."""
    # The hands move up to ~2.5 m/s (2 cm a frame): after a few occluded frames the tracker's
    # gate must be wider than the towel markers' to pick the hand up again.
    cleaned = clean(read_c3d(hands_c3d), n_markers=2, max_jump=max_jump, layout="free", max_gate=0.1)
    times = cleaned.recording.times
    hands, _ = fill_missing(times, cleaned.recording.points, max_run=12)
    # Frame 0 is still and complete: each hand's marker is matched to the nearest towel marker
    # (the corner it holds); the cleaning keeps frame-0 order, so sort the hands left (+y) first.
    order = np.argsort(-hands[0, :, 1])
    hands = hands[:, order]
    corner = towel_first[np.argmin(np.linalg.norm(towel_first[None] - hands[0][:, None], axis=2), axis=1)]
    return times, calibration.apply(hands + (corner - hands[0])[None])


def load_training_set(
    directory: str | Path,
    *,
    source: Literal["capture", "exact"] = "capture",
    max_jump: float = 0.04,
    keep_recordings: bool = False,
) -> TrainingSet:
    """Reads a directory written by :func:`record_demonstrations` (see the module's doc). A
    demonstration whose capture cannot be cleaned completely is skipped and listed, not fatal;
    a missing or unreadable directory, manifest or file is an error naming ``demos``."""
    if source not in ("capture", "exact"):
        raise InvalidArgumentError(f"source: must be 'capture' or 'exact', got {source!r}", "source")
    d = Path(directory)
    if not d.is_dir():
        raise InvalidArgumentError(f"demos: {d} is not a directory", "demos")
    manifest = _manifest(d)
    try:
        calibration = Calibration(**manifest["calibration"])
    except (KeyError, TypeError) as exc:
        raise InvalidArgumentError(f"demos: {d}/manifest.json has no valid calibration ({exc})", "demos") from exc
    obs, acts, names, skipped = [], [], [], []
    recordings: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
    files = sorted(d.glob("demo_*.c3d"))
    if not files:
        raise InvalidArgumentError(f"demos: no demo_*.c3d in {d}", "demos")
    for c3d in files:
        try:
            data = np.load(c3d.with_suffix(".npz"))
            grips_exact, t_exact = data["grips"], data["times"]
        except (OSError, KeyError, ValueError) as exc:
            raise InvalidArgumentError(f"demos: {c3d.with_suffix('.npz')} missing or corrupt ({exc})", "demos") from exc
        hands_file = d / c3d.name.replace("demo_", "hands_")
        if source == "capture" and not hands_file.is_file():
            raise InvalidArgumentError(f"demos: {hands_file} missing", "demos")
        try:
            cleaned = clean(read_c3d(c3d), n_markers=28, max_jump=max_jump)
            if not np.all(np.isfinite(cleaned.recording.points)):
                raise ClothfoldError("gaps left unfilled")
            o = to_fixed(cleaned.recording.times, cleaned.recording.points)
            if source == "capture":
                t, grips = _grips_from_hands(hands_file, cleaned.recording.points[0], calibration, max_jump)
            else:
                t, grips = t_exact, grips_exact
        except ClothfoldError:
            skipped.append(c3d.stem)
            continue
        obs.append(o.ravel())
        acts.append(to_fixed(t, grips).ravel())
        names.append(c3d.stem)
        if keep_recordings:
            recordings.append((cleaned.recording.times, cleaned.recording.points))
    if not names:
        raise InvalidArgumentError(f"demos: no usable demonstrations in {d}", "demos")
    return TrainingSet(np.stack(obs), np.stack(acts), names, skipped, recordings if keep_recordings else None)
