"""A generated dual-arm robot loaded in PyBullet: its lifetime, joint limits, forward kinematics
and link poses.

The other concerns live in their own modules and take a :class:`Robot`:
:mod:`~clothfold.robot.ik` (inverse kinematics of one frame),
:mod:`~clothfold.robot.collisions` (contacts between the body parts) and
:mod:`~clothfold.robot.shapes` (the collision bodies for the cloth simulator); the methods of
the same names here call them.

Each :class:`Robot` owns one PyBullet client in DIRECT mode (no GUI): several coexist in one
process, and each is closed by :meth:`Robot.close` or by leaving a ``with`` block.

Example:
    >>> import numpy as np
    >>> from clothfold.robot import Robot, baxter
    >>> with Robot(baxter()) as robot:
    ...     grips = robot.forward(np.zeros(14))
    >>> np.round(grips[0] - [0, 0, 0.92], 3).tolist()  # left gripper in the torso frame
    [0.815, 1.01, 0.321]
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pybullet as pb
from numpy.typing import ArrayLike, NDArray

from clothfold._checks import as_float_array
from clothfold.bodies import CollisionBody
from clothfold.exceptions import ClothfoldError, InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.robot import collisions as _collisions
from clothfold.robot import ik as _ik
from clothfold.robot import shapes as _shapes
from clothfold.robot.collisions import Collision
from clothfold.robot.description import SIDES, RobotModel
from clothfold.robot.ik import IkConfig
from clothfold.robot.shapes import LinkShape

__all__ = ["Robot"]


class Robot:
    """One generated robot loaded in its own PyBullet DIRECT client.

    Joint vectors are ``(14,)``: the left arm's seven joints base to wrist, then the right's.
    Link poses are ``(L, 7)`` (xyz + quaternion x, y, z, w) of the URDF link frames, in
    :attr:`link_names` order (the root first).
    """

    def __init__(self, model: RobotModel, ik: IkConfig | None = None) -> None:
        if not isinstance(model, RobotModel):
            raise InvalidArgumentError(f"model: expected a RobotModel, got {type(model).__name__}", "model")
        self.model = model
        self.ik = IkConfig() if ik is None else ik
        self._client: int | None = None
        self._client = pb.connect(pb.DIRECT)
        if self._client < 0:
            raise ClothfoldError("PyBullet: could not open a DIRECT client")
        try:
            self._load(model)
        except BaseException:
            self.close()  # never leave a client behind
            raise

    def _load(self, model: RobotModel) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            path = model.write(Path(tmp) / f"{model.name}.urdf")
            try:
                self._body = pb.loadURDF(str(path), useFixedBase=True, physicsClientId=self.client)
            except pb.error as exc:
                raise InvalidArgumentError(f"model: PyBullet could not load its URDF ({exc})", "model") from exc
        n = pb.getNumJoints(self._body, physicsClientId=self._client)
        info = [pb.getJointInfo(self._body, i, physicsClientId=self._client) for i in range(n)]
        #: Link names: the root, then the child link of each PyBullet joint index.
        self.link_names: list[str] = [model.root] + [row[12].decode() for row in info]
        self._link_index = {name: i - 1 for i, name in enumerate(self.link_names)}
        joint_index = {row[1].decode(): row[0] for row in info}
        movable = [row[0] for row in info if row[2] != pb.JOINT_FIXED]
        order = [joint_index[name] for side in SIDES for name in model.arm_joints[side]]
        if sorted(order) != movable:
            raise InvalidArgumentError("model: the arms' 14 joints must be its only movable joints", "model")
        self._pb_joints = order  # PyBullet joint index of each of our 14 joints
        self._ik_slot = np.array([movable.index(j) for j in order])  # where each sits in IK output
        self._grip = [self._link_index[model.grip_links[side]] for side in SIDES]
        limits = [(info[j][8], info[j][9]) for j in order]
        self._limits = np.array(limits, dtype=np.float64)
        self._velocity = np.array([info[j][11] for j in order], dtype=np.float64)
        self._neutral = np.clip(np.array(model.neutral, dtype=np.float64), self._limits[:, 0], self._limits[:, 1])
        moving: list[str] = []
        for joint in model.joints:  # parents come first, so one pass finds every descendant
            if joint.kind == "revolute" or joint.parent in moving:
                moving.append(joint.child)
        #: Links that move with some joint (children of the arm joints and everything beyond).
        self.moving_links: tuple[str, ...] = tuple(moving)
        self._pairs = _collisions.collision_pairs(model, self.moving_links, self._link_index)
        #: Bound on how far a point of the body moves per radian of summed joint change, m.
        self.reach = _collisions.reach_bound(model)

    # --- lifetime ------------------------------------------------------------------------

    def close(self) -> None:
        """Disconnects the PyBullet client (idempotent)."""
        if self._client is not None:
            if pb.isConnected(physicsClientId=self._client):
                pb.disconnect(physicsClientId=self._client)
            self._client = None

    def __enter__(self) -> Robot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: PyBullet may already be gone
            pass

    @property
    def client(self) -> int:
        """The PyBullet client id (raises once closed)."""
        if self._client is None:
            raise ClothfoldError("Robot: the PyBullet client is closed")
        return self._client

    @property
    def body(self) -> int:
        """The PyBullet body id of the robot."""
        return self._body

    # --- limits --------------------------------------------------------------------------

    @property
    def joint_limits(self) -> NDArray[np.float64]:
        """``(14, 2)`` lower and upper joint limits, rad (left arm then right)."""
        return self._limits.copy()

    @property
    def velocity_limits(self) -> NDArray[np.float64]:
        """``(14,)`` maximum joint speeds, rad/s."""
        return self._velocity.copy()

    @property
    def neutral(self) -> NDArray[np.float64]:
        """``(14,)`` the model's neutral pose, the default seed."""
        return self._neutral.copy()

    def arm_slice(self, side: str) -> slice:
        """The slice of a 14-vector holding ``side``'s joints."""
        if side not in SIDES:
            raise InvalidArgumentError(f"side: must be 'left' or 'right', got {side!r}", "side")
        return slice(0, 7) if side == "left" else slice(7, 14)

    # --- forward kinematics --------------------------------------------------------------

    def _q(self, q: ArrayLike, name: str = "q") -> NDArray[np.float64]:
        arr = as_float_array(name, q)
        if arr.shape != (14,):
            raise ShapeError(f"{name}: expected shape (14,), got {arr.shape}", name)
        if not np.all(np.isfinite(arr)):
            raise NonFiniteError(f"{name}: non-finite joint angle", name)
        return arr

    def _set(self, q: NDArray[np.float64]) -> None:
        pb.resetJointStatesMultiDof(self._body, self._pb_joints, [[float(v)] for v in q], physicsClientId=self.client)

    def _grip_pose(self, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        state = pb.getLinkState(self._body, self._grip[k], computeForwardKinematics=1, physicsClientId=self.client)
        return np.array(state[4]), np.array(state[5])

    def forward(self, q: ArrayLike) -> NDArray[np.float64]:
        """``(2, 3)`` positions of the left and right grip frames at joint angles ``q (14,)``."""
        self._set(self._q(q))
        return np.array([self._grip_pose(k)[0] for k in range(2)])

    def grip_poses(self, q: ArrayLike) -> NDArray[np.float64]:
        """``(2, 7)`` poses (xyz + quaternion) of the left and right grip frames."""
        self._set(self._q(q))
        return np.array([np.concatenate(self._grip_pose(k)) for k in range(2)])

    def _current_link_poses(self) -> NDArray[np.float64]:
        pos, orn = pb.getBasePositionAndOrientation(self._body, physicsClientId=self.client)
        states = pb.getLinkStates(
            self._body, list(range(len(self.link_names) - 1)), computeForwardKinematics=1, physicsClientId=self.client
        )
        out = np.empty((len(self.link_names), 7))
        out[0, :3], out[0, 3:] = pos, orn  # the root's inertial frame is its link frame
        for i, state in enumerate(states, 1):
            out[i, :3], out[i, 3:] = state[4], state[5]
        return out

    def link_poses(self, q: ArrayLike) -> NDArray[np.float64]:
        """Link frame poses: ``(L, 7)`` for ``q (14,)``, ``(T, L, 7)`` for ``q (T, 14)``."""
        arr = as_float_array("q", q)
        if arr.ndim == 1:
            self._set(self._q(arr))
            return self._current_link_poses()
        if arr.ndim != 2 or arr.shape[1] != 14:
            raise ShapeError(f"q: expected shape (14,) or (T, 14), got {arr.shape}", "q")
        if not np.all(np.isfinite(arr)):
            raise NonFiniteError("q: non-finite joint angle", "q")
        out = np.empty((arr.shape[0], len(self.link_names), 7))
        for t, row in enumerate(arr):
            self._set(row)
            out[t] = self._current_link_poses()
        return out

    def random_configuration(self, rng: np.random.Generator) -> NDArray[np.float64]:
        """A uniformly random in-limit ``(14,)`` configuration."""
        return rng.uniform(self._limits[:, 0], self._limits[:, 1])

    # --- the other concerns, in their own modules ------------------------------------------

    def solve_arm(
        self,
        side: str,
        target: NDArray[np.float64],
        orientation: NDArray[np.float64] | None,
        seed: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], tuple[float, float]]:
        """:func:`clothfold.robot.ik.solve_arm` for this robot (same arguments)."""
        return _ik.solve_arm(self, side, target, orientation, seed)

    def inverse(
        self,
        targets: ArrayLike,
        orientation: ArrayLike | str | None = None,
        seed: ArrayLike | None = None,
        rng: np.random.Generator | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """:func:`clothfold.robot.ik.inverse` for this robot (same arguments)."""
        return _ik.inverse(self, targets, orientation, seed, rng)

    def collisions(self, q: ArrayLike, margin: float = 0.0) -> list[Collision]:
        """:func:`clothfold.robot.collisions.collisions` for this robot (same arguments)."""
        return _collisions.collisions(self, q, margin)

    def collisions_along(self, q: NDArray[np.float64], margin: float = 0.0) -> list[Collision]:
        """:func:`clothfold.robot.collisions.collisions_along` for this robot (same arguments)."""
        return _collisions.collisions_along(self, q, margin)

    def collision_shapes(self) -> list[LinkShape]:
        """:func:`clothfold.robot.shapes.collision_shapes` of this robot's model."""
        return _shapes.collision_shapes(self.model)

    def collision_bodies(self, link_poses: ArrayLike, friction: float = 0.5) -> list[CollisionBody]:
        """:func:`clothfold.robot.shapes.collision_bodies` for this robot (same arguments)."""
        return _shapes.collision_bodies(self, link_poses, friction)
