"""The scripted finishing motion after a momentum fold, and its fold error.

The paper leaves the last step to motion planning: once the swing has laid the towel's lower half
flat on the table, the two grippers carry the held corners over it and lay the held half on top,
each held corner onto the far corner below it. Here that is scripted in Cartesian space (the
grippers' path is not passed through the IK): from where the swing ended, each held corner swings
on an arc about the fold line (``lift`` further out at mid-way), on a smooth-step profile, to
``clearance`` above its mirror corner on the table; the grippers then let go and the towel
settles. The result is scored by the fold error as
SoftGym's ClothFold measures it: the mean distance between each particle of the top half and its
mirror particle of the bottom half (0 for a perfect fold).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.sim import Grasp, simulate
from clothfold.sim.simulate import SimState
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.metrics import fold_error, grid_mirror_pairs

__all__ = ["Finish", "FinishConfig", "finish_fold", "mirror_corners"]


@dataclass(frozen=True)
class FinishConfig:
    """The finishing motion.

    Attributes:
        duration: time to carry the held corners over, s.
        lift: extra distance from the fold line at the middle of the carry, m.
        clearance: height above the mirror corners where the grippers let go, m.
        settle: time the towel is left to settle after the release, s.
    """

    duration: float = 2.0
    lift: float = 0.0
    clearance: float = 0.0
    settle: float = 0.6


@dataclass(frozen=True)
class Finish:
    """What the finishing motion produced.

    Attributes:
        fold_error: mean distance between mirror particles at the end, m.
        fold_error_before: the same measure at the end of the swing, m.
        path: ``(T, 2, 3)`` the held corners' scripted path.
        positions: ``(T', N, 3)`` the towel's particles through the finishing motion.
    """

    fold_error: float
    fold_error_before: float
    path: NDArray[np.float64] = field(repr=False)
    positions: NDArray[np.float64] = field(repr=False)


def mirror_corners(task: TowelTask) -> list[int]:
    """The bottom-edge corners each held corner is laid onto, in the order of ``task.held``."""
    return [task.nx - 1, 0]


def finish_fold(
    task: TowelTask, state: SimState, swing_final: NDArray[np.float64], config: FinishConfig | None = None
) -> Finish:
    """Runs the finishing motion from the swing's final simulator ``state`` (its particles
    ``swing_final (N, 3)``) and scores it."""
    config = config or FinishConfig()
    for name in ("duration", "settle"):
        v = getattr(config, name)
        if not (np.isfinite(v) and v > 0):
            raise InvalidArgumentError(f"{name}: must be > 0, got {v}", name)
    x = np.asarray(swing_final, dtype=np.float64)
    n = task.nx * task.ny
    if x.shape != (n, 3) or not np.all(np.isfinite(x)):
        raise InvalidArgumentError(f"swing_final: expected finite ({n}, 3), got {x.shape}", "swing_final")
    held = task.held
    start = x[held]
    goal = x[mirror_corners(task)] + np.array([0.0, 0.0, config.clearance])
    # Each held corner swings over on an arc about the fold line (the middle row's particle in
    # its column): the direction from that pivot turns from where the corner is to where it goes
    # (spherical interpolation), its length goes from the one to the other, with a little lift.
    pivots = x[[i + task.nx * ((task.ny - 1) // 2) for i in (task.nx - 1, 0)]]
    steps = round(config.duration * task.frame_rate)
    s = np.linspace(0.0, 1.0, steps + 1)
    smooth = s * s * (3.0 - 2.0 * s)
    path = np.empty((steps + 1, 2, 3))
    for k in range(2):
        u, v = start[k] - pivots[k], goal[k] - pivots[k]
        lu, lv = np.linalg.norm(u), np.linalg.norm(v)
        if lu < 1e-9 or lv < 1e-9:
            path[:, k] = start[k] + smooth[:, None] * (goal[k] - start[k])
            continue
        a, b = u / lu, v / lv
        omega = float(np.arccos(np.clip(a @ b, -1.0, 1.0)))
        if omega < 1e-6:
            direction = np.repeat(a[None], s.size, axis=0)
        else:
            direction = (np.sin((1.0 - smooth) * omega)[:, None] * a + np.sin(smooth * omega)[:, None] * b) / np.sin(
                omega
            )
        length = lu + smooth * (lv - lu) + config.lift * np.sin(np.pi * s)
        path[:, k] = pivots[k] + direction * length[:, None]
    result = simulate(
        task.cloth(),
        task.scene(),
        [Grasp(particles=held, path=path, release=config.duration)],
        duration=config.duration + config.settle,
        frame_rate=task.frame_rate,
        record=("positions",),
        substeps=task.substeps,
        state=state,
    )
    assert result.positions is not None
    pairs = grid_mirror_pairs(task.nx, task.ny, axis=1)
    return Finish(
        fold_error=fold_error(result.positions[-1], pairs),
        fold_error_before=fold_error(x, pairs),
        path=path,
        positions=result.positions,
    )
