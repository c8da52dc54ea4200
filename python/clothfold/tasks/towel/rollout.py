"""One robot rollout of the towel fold, end to end (the architecture's rollout flow):

θ (150 × 7) → gripper targets at 120 Hz → robot IK (reach, limits, speed, collisions)
  → the grippers' achieved paths and the robot's link poses
  → the cloth simulator (towel held at the achieved paths, table and robot body colliding)
  → 28 markers at 120 Hz → observed through the simulated capture and cleaning (or exactly)
  → O (150 × 85) → the reward of Algorithm 1 against the training final frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold.exceptions import ClothfoldError, InvalidArgumentError
from clothfold.learn.power import ACTION_CHANNELS
from clothfold.mocap import clean
from clothfold.mocap.capture import CaptureConfig, capture
from clothfold.registration import reward
from clothfold.robot import Robot
from clothfold.robot.joint_trajectory import JointTrajectory, solve_trajectory
from clothfold.sim import Cloth, Grasp, SimResult, simulate
from clothfold.sim.simulate import SimState
from clothfold.tasks.towel.demonstrator import TOWEL_CAPTURE, TowelTask
from clothfold.trajectory import FIXED_FRAMES, resample_at, to_fixed

__all__ = [
    "ACTION_CHANNELS",
    "Rollout",
    "RolloutConfig",
    "action_hands",
    "execute",
    "fill_missing",
    "observe_rollout",
    "simulate_towel",
]


@dataclass(frozen=True)
class RolloutConfig:
    """How a rollout is executed and observed.

    Attributes:
        observe: ``"capture"`` (as in the paper: the markers go through the simulated capture and
            the cleaning) or ``"exact"`` (the simulator's markers).
        ik_method: ``"numerical"`` (PyBullet IK) or ``"analytic"`` (closed-form WAM IK).
        orientation: gripper orientation for the IK: ``None`` (default) solves the grip's position
            only, since the towel's corner is held as a point and the grip's orientation does not
            enter the cloth model; ``"down"`` also asks for the pinch pointing down, which the
            WAM cannot hold at the top of a swing (14 % of frames unreachable even without speed
            limits), so the wrist flips and the speed limits turn each flip into a lag of up to
            27 cm.
        robot_body: whether the robot's links collide with the towel.
        max_jump: the cleaning's matching gate, m (the towel moves fast during the swing).
        capture: the capture system's settings (the demonstrations' by default).
    """

    observe: Literal["capture", "exact"] = "capture"
    ik_method: Literal["numerical", "analytic"] = "numerical"
    orientation: str | None = None
    robot_body: bool = True
    max_jump: float = 0.04
    capture: CaptureConfig = TOWEL_CAPTURE


@dataclass(frozen=True)
class Rollout:
    """Everything one rollout produced.

    Attributes:
        action: ``(150, 7)`` the executed action θ.
        times: ``(T,)`` s at the task's frame rate.
        targets: ``(T, 2, 3)`` the gripper targets; ``achieved`` what the robot did.
        trajectory: the IK result (joint angles, reach, slowed frames, collisions).
        markers: ``(T, 28, 3)`` the simulator's markers; ``observed`` as the capture saw them.
        observation: ``(150, 85)`` the fixed-length observation O.
        reward: Algorithm 1's reward; ``fold_quality``: ground truth (0-1).
        leftover_samples: marker samples the cleaning could not rebuild, filled here by linear
            interpolation in time (held at the ends) so that O is complete.
        final_positions: ``(N, 3)`` the towel's particles at the end.
        positions: ``(T, N, 3)`` the towel's particles in every frame (for animations).
        final_state: the simulator's state at the end (to continue from, e.g. the finishing
            motion).
    """

    action: NDArray[np.float64] = field(repr=False)
    times: NDArray[np.float64] = field(repr=False)
    targets: NDArray[np.float64] = field(repr=False)
    achieved: NDArray[np.float64] = field(repr=False)
    trajectory: JointTrajectory = field(repr=False)
    markers: NDArray[np.float64] = field(repr=False)
    observed: NDArray[np.float64] = field(repr=False)
    observation: NDArray[np.float64] = field(repr=False)
    reward: float
    leftover_samples: int
    fold_quality: float
    final_positions: NDArray[np.float64] = field(repr=False)
    positions: NDArray[np.float64] = field(repr=False)
    final_state: SimState = field(repr=False)

    @property
    def reachable_fraction(self) -> float:
        """Share of frames and arms the robot reached."""
        return float(self.trajectory.reachable.mean())


def action_hands(action: ArrayLike, frame_rate: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The gripper targets ``(times (T,), hands (T, 2, 3))`` of a fixed-length action ``(150, 7)``
    (or flat ``(1050,)``), resampled at ``frame_rate`` from 0 to its duration."""
    a = np.asarray(action, dtype=np.float64).reshape(-1, ACTION_CHANNELS)
    if a.shape[0] < 2 or not np.all(np.isfinite(a)):
        raise InvalidArgumentError("action: needs >= 2 finite frames of [t, left xyz, right xyz]", "action")
    t = a[:, 0] - a[0, 0]
    if np.any(np.diff(t) <= 0):
        raise InvalidArgumentError("action: its time channel must increase", "action")
    times = np.arange(int(np.floor(t[-1] * frame_rate + 1e-9)) + 1) / frame_rate
    hands = resample_at(t, a[:, 1:], times, method="cubic").reshape(-1, 2, 3)
    return times, hands


def fill_missing(
    times: NDArray[np.float64], points: NDArray[np.float64], max_run: int | None = None
) -> tuple[NDArray[np.float64], int]:
    """Linear interpolation in time of the samples a cleaning left missing (held constant past
    the ends); returns the filled copy and how many samples were filled. A marker never seen,
    or missing for more than ``max_run`` frames in a row, is an error."""
    out = points.copy()
    missing = ~np.isfinite(out).all(axis=2)
    for k in np.flatnonzero(missing.any(axis=0)):
        seen = ~missing[:, k]
        if not seen.any():
            raise ClothfoldError(f"marker {k} was never seen in the capture")
        if max_run is not None:
            edges = np.diff(np.concatenate([[0], (~seen).astype(np.int8), [0]]))
            runs = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
            if runs.max() > max_run:
                raise ClothfoldError(f"marker {k} is missing for {runs.max()} frames in a row")
        for c in range(3):
            out[missing[:, k], k, c] = np.interp(times[missing[:, k]], times[seen], out[seen, k, c])
    return out, int(missing.sum())


def observe_rollout(
    result: SimResult, cloth: Cloth, config: RolloutConfig, rng: np.random.Generator
) -> tuple[NDArray[np.float64], int]:
    """The markers a rollout's observer sees (``config.observe``): the simulator's exact markers,
    or the simulated capture of ``result`` cleaned and its leftover gaps interpolated; returns
    them and how many samples were interpolated."""
    if config.observe == "exact":
        return result.markers, 0
    assert result.positions is not None
    cap = capture(
        result.times,
        result.markers,
        vertices=result.positions,
        triangles=cloth.triangles,
        config=config.capture,
        rng=rng,
    )
    cleaned = clean(cap.recording, n_markers=result.markers.shape[1], max_jump=config.max_jump)
    return fill_missing(result.times, cleaned.recording.points)


def simulate_towel(
    task: TowelTask, cloth: Cloth, robot: Robot, traj: JointTrajectory, duration: float, *, robot_body: bool = True
) -> SimResult:
    """The towel ``cloth`` held at the grippers' achieved paths ``traj`` for ``duration`` seconds
    (markers and positions recorded), the robot's links other than the grippers and hands
    colliding with it when ``robot_body``."""
    scene = task.scene()
    if robot_body:
        grips = {f"{side}_grip" for side in ("left", "right")} | {f"{side}_hand" for side in ("left", "right")}
        bodies = [b for b in robot.collision_bodies(traj.link_poses) if b.name.split("#")[0] not in grips]
        scene = scene.with_robot(bodies)
    # The towel's held corners follow the grippers' real paths, offset as at the start.
    path = traj.achieved - traj.achieved[0] + cloth.positions[task.held]
    return simulate(
        cloth,
        scene,
        [Grasp(particles=task.held, path=path)],
        duration=duration,
        frame_rate=task.frame_rate,
        record=("markers", "positions"),
        substeps=task.substeps,
    )


def execute(
    task: TowelTask,
    robot: Robot,
    action: ArrayLike,
    training_finals: ArrayLike,
    *,
    rng: np.random.Generator,
    config: RolloutConfig | None = None,
) -> Rollout:
    """Executes ``action`` on ``robot`` in the simulated scene and rewards it against
    ``training_finals (S, 28, 3)``. Reach and speed failures are part of the result (the towel
    follows what the grippers really did), and so are samples the cleaning could not rebuild."""
    config = config or RolloutConfig()
    times, targets = action_hands(action, task.frame_rate)
    traj = solve_trajectory(robot, targets, times, orientation=config.orientation, method=config.ik_method, rng=rng)
    cloth = task.cloth()
    result = simulate_towel(task, cloth, robot, traj, float(times[-1]), robot_body=config.robot_body)
    assert result.positions is not None
    observed, leftover = observe_rollout(result, cloth, config, rng)
    observation = to_fixed(result.times, observed, n=FIXED_FRAMES)
    final = observation[-1, 1:].reshape(-1, 3)
    r = reward(training_finals, final)
    return Rollout(
        action=np.asarray(action, dtype=np.float64).reshape(-1, ACTION_CHANNELS),
        times=result.times,
        targets=targets,
        achieved=traj.achieved,
        trajectory=traj,
        markers=result.markers,
        observed=observed,
        observation=observation,
        reward=r,
        leftover_samples=leftover,
        fold_quality=task.quality(cloth, result.positions[-1]),
        final_positions=result.positions[-1],
        positions=result.positions,
        final_state=result.final,
    )
