"""One robot execution under the execution noise: the rollout flow of
:mod:`clothfold.tasks.towel.rollout` with the action jittered by the arms' repeatability and the
towel hanging from where the grippers really start (its start state drawn per execution).

The towel is placed from the grippers' achieved start, not from the scene: a calibration or
grip-offset error in θ moves the towel relative to the table, as it would move a real towel.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from clothfold.exceptions import SimulationError
from clothfold.learn.power import ACTION_CHANNELS
from clothfold.registration import reward
from clothfold.robot import Robot
from clothfold.robot.acceleration import WAM_ACCELERATION, limit_acceleration
from clothfold.robot.joint_trajectory import solve_trajectory
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.noise import ExecutionDraw, ExecutionNoise, start_cloth
from clothfold.tasks.towel.rollout import Rollout, RolloutConfig, action_hands, observe_rollout, simulate_towel
from clothfold.trajectory import FIXED_FRAMES, to_fixed

__all__ = ["Executor", "execute_noisy"]


def execute_noisy(
    task: TowelTask,
    robot: Robot,
    action: ArrayLike,
    training_finals: ArrayLike,
    *,
    draw: ExecutionDraw,
    rng: np.random.Generator,
    config: RolloutConfig | None = None,
    acceleration: ArrayLike | None = WAM_ACCELERATION,
) -> Rollout:
    """Executes ``action`` with the perturbations ``draw`` and rewards it against
    ``training_finals (S, 28, 3)``; ``rng`` drives the IK's restarts and the capture. The
    joints track the IK's path within ``acceleration`` (rad/s² per arm joint; ``None``: the
    speed limits only, as the IK applies them)."""
    config = config or RolloutConfig()
    nominal = np.asarray(action, dtype=np.float64).reshape(-1, ACTION_CHANNELS)
    jittered = nominal + draw.jitter.reshape(nominal.shape) if nominal.shape[0] == FIXED_FRAMES else nominal
    times, targets = action_hands(jittered, task.frame_rate)
    traj = solve_trajectory(robot, targets, times, orientation=config.orientation, method=config.ik_method, rng=rng)
    if acceleration is not None:
        traj = limit_acceleration(robot, traj, acceleration)
    cloth, _ = start_cloth(task.cloth(), task.held, np.asarray(traj.achieved[0]), draw)
    result = simulate_towel(task, cloth, robot, traj, float(times[-1]), robot_body=config.robot_body)
    assert result.positions is not None
    observed, leftover = observe_rollout(result, cloth, config, rng)
    observation = to_fixed(result.times, observed, n=FIXED_FRAMES)
    final = observation[-1, 1:].reshape(-1, 3)
    # The quality is judged on the table, from the towel's own rest shape (rigid placement
    # keeps it).
    return Rollout(
        action=nominal,
        times=result.times,
        targets=targets,
        achieved=traj.achieved,
        trajectory=traj,
        markers=result.markers,
        observed=observed,
        observation=observation,
        reward=reward(training_finals, final),
        leftover_samples=leftover,
        fold_quality=task.quality(cloth, result.positions[-1]),
        final_positions=result.positions[-1],
        positions=result.positions,
        final_state=result.final,
    )


def _digest(action: NDArray[np.float64]) -> str:
    return hashlib.sha256(np.ascontiguousarray(action, dtype=np.float64).tobytes()).hexdigest()[:16]


@dataclass
class Executor:
    """Executes actions on the robot under the noise, one independent random stream per
    execution (``[seed, stream, k]`` for the k-th), and keeps every finished execution on disk:
    ``out/executions.jsonl`` (one record a line) and ``out/exec_KKKK.npz`` (action, achieved
    paths, observation). A run started again over the same directory reads back the executions
    it finds for the same actions in the same order instead of executing them again: the
    learning is deterministic given its seed, so it resumes where it was interrupted.

    Each execution draws its own noise: a real robot's repeatability cannot be replayed, so
    candidates are not given common random numbers.
    """

    task: TowelTask
    robot: Robot
    finals: NDArray[np.float64]
    noise: ExecutionNoise
    config: RolloutConfig
    seed: int
    out: Path
    stream: int = 0xE8EC
    prefix: str = "exec"
    acceleration: tuple[float, ...] | None = WAM_ACCELERATION
    count: int = 0
    records: list[dict[str, Any]] = field(default_factory=list)
    _done: list[dict[str, Any]] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        log = self.out / f"{self.prefix}utions.jsonl"
        if log.exists():
            for line in log.read_text().splitlines():
                try:
                    self._done.append(json.loads(line))
                except json.JSONDecodeError:
                    break  # a line cut by the interruption: executed again
        self._log = log

    def __call__(self, action: NDArray[np.float64], phase: str, entry: int) -> tuple[float, float]:
        """Executes ``action`` once; returns ``(reward, fold quality)``."""
        k = self.count
        digest = _digest(action)
        if k < len(self._done) and self._done[k].get("action") == digest:
            rec = self._done[k]
        else:
            if k < len(self._done):
                self._done = self._done[:k]  # the run diverged from the log: drop the rest
                self._rewrite()
            rng = np.random.default_rng([self.seed, self.stream, k])
            try:
                r = execute_noisy(
                    self.task,
                    self.robot,
                    action,
                    self.finals,
                    draw=self.noise.draw(rng),
                    rng=rng,
                    config=self.config,
                    acceleration=self.acceleration,
                )
            except SimulationError as exc:
                # The grippers flung the towel beyond what the simulator can follow: a failed
                # execution (reward and fold quality 0), recorded with its cause.
                rec = {"execution": k, "phase": phase, "entry": entry, "action": digest, "reward": 0.0}
                rec |= {"fold_quality": 0.0, "reachable": 0.0, "slowed": 0.0, "collisions": 0}
                rec |= {"max_ik_error_m": 0.0, "tracking_error_m": 0.0, "leftover_samples": 0, "error": str(exc)}
                return self._keep(rec)
            np.savez_compressed(
                self.out / f"{self.prefix}_{k:04d}.npz",
                action=r.action,
                achieved=r.achieved,
                observation=r.observation,
            )
            rec = {
                "execution": k,
                "phase": phase,
                "entry": entry,
                "action": digest,
                "reward": r.reward,
                "fold_quality": r.fold_quality,
                "reachable": r.reachable_fraction,
                "slowed": float(r.trajectory.slowed.mean()),
                "collisions": len(r.trajectory.collisions),
                "max_ik_error_m": float(r.trajectory.error.max()),
                "tracking_error_m": float(np.mean(r.trajectory.error)),
                "leftover_samples": r.leftover_samples,
            }
            return self._keep(rec)
        self.count += 1
        self.records.append(rec)
        return float(rec["reward"]), float(rec["fold_quality"])

    def _keep(self, rec: dict[str, Any]) -> tuple[float, float]:
        """Appends a new execution's record to the log (on disk first) and to the run."""
        with self._log.open("a") as f:
            f.write(json.dumps(rec) + "\n")
        self._done.append(rec)
        self.count += 1
        self.records.append(rec)
        return float(rec["reward"]), float(rec["fold_quality"])

    def _rewrite(self) -> None:
        self._log.write_text("".join(json.dumps(r) + "\n" for r in self._done))
