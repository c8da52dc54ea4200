"""Recording demonstrations as a motion-capture system would: each simulated demonstration goes
through the simulated 8-camera capture (noise, ghosts, occlusion by the towel itself, dropouts)
into a C3D file, beside the hands' paths (the action) and the ground truth."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from clothfold.mocap import write_c3d
from clothfold.mocap.capture import CaptureConfig, capture
from clothfold.tasks.towel.demonstrator import TOWEL_CAPTURE, Demonstration, TowelTask, demonstrate

__all__ = ["RecordedSet", "record_demonstrations"]


@dataclass(frozen=True)
class RecordedSet:
    """What :func:`record_demonstrations` wrote: one ``demo_NNN.c3d`` (the raw capture) and one
    ``demo_NNN.npz`` (``times``, ``hands`` — the action —, ``truth`` markers, ``quality``) per
    demonstration, and ``manifest.json``."""

    directory: Path
    names: list[str]
    attempts: int
    ghosts: int
    missing_samples: int


def record_demonstrations(
    out: str | Path,
    n: int,
    *,
    seed: int,
    task: TowelTask | None = None,
    config: CaptureConfig | None = None,
    progress: bool = True,
) -> RecordedSet:
    """Generates ``n`` successful demonstrations (seeded), captures each (by default with
    :data:`TOWEL_CAPTURE`) and writes the files."""
    task = task or TowelTask()
    config = config or TOWEL_CAPTURE
    rng = np.random.default_rng(seed)
    directory = Path(out)
    directory.mkdir(parents=True, exist_ok=True)
    with tqdm(total=n, desc="demonstrations", unit="demo", disable=not progress) as bar:
        demos: list[Demonstration] = []
        attempts = 0
        while len(demos) < n:
            more, tried = demonstrate(task, min(8, n - len(demos)), rng=rng, max_attempts=80)
            attempts += tried
            demos += more
            bar.update(len(more))
            if not more:
                break
    cloth = task.cloth()
    names, ghosts, missing = [], 0, 0
    for k, demo in enumerate(demos):
        name = f"demo_{k:03d}"
        cap = capture(
            demo.times, demo.markers, vertices=demo.positions, triangles=cloth.triangles, config=config, rng=rng
        )
        write_c3d(directory / f"{name}.c3d", cap.recording)
        np.savez_compressed(
            directory / f"{name}.npz", times=demo.times, hands=demo.hands, truth=demo.markers, quality=demo.quality
        )
        names.append(name)
        ghosts += cap.n_ghosts
        missing += int(cap.missing.sum())
    manifest = {
        "seed": seed,
        "n": len(names),
        "attempts": attempts,
        "demonstrations": [
            {"name": nm, "duration": float(d.times[-1]), "quality": d.quality}
            for nm, d in zip(names, demos, strict=True)
        ],
        "ghosts": ghosts,
        "missing_samples": missing,
    }
    (directory / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return RecordedSet(directory, names, attempts, ghosts, missing)
