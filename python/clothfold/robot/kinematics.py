"""Kinematics of a generated dual-arm robot in PyBullet: joint limits, forward kinematics, link
poses, inverse kinematics of one frame, collisions between the body parts, and the collision
bodies for the cloth simulator.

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

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as pb
from numpy.typing import ArrayLike, NDArray

from clothfold._arrays import as_float_array
from clothfold.bodies import CollisionBody
from clothfold.exceptions import ClothfoldError, InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.robot._geometry import quat_multiply, quat_to_matrix, rpy_to_matrix
from clothfold.robot.description import SIDES, RobotModel

__all__ = ["CLEARANCE_QUERY", "DOWN", "Collision", "IkConfig", "LinkShape", "Robot", "resolve_orientation"]


@dataclass(frozen=True)
class IkConfig:
    """Settings of the numerical (PyBullet) inverse kinematics of one frame.

    Attributes:
        nullspace_iterations: iterations of the first solve, with null-space rest poses (the
            neutral pose) and the joint limits; 0 skips it.
        refine_iterations: iterations of each refining solve, without null-space terms (they
            cost accuracy); PyBullet stops early at ``residual``.
        refine_rounds: refining solves at most, each clamped to the limits and checked by
            forward kinematics, until within ``tolerance``.
        residual: PyBullet's residual threshold of the refining solve, m.
        tolerance: position error (m) that counts as reached.
        angle_tolerance: orientation error (rad) that counts as reached, when an orientation
            is asked for.
        restarts: random in-limit seeds tried after the given seed fails (single-frame solves).
        damping: PyBullet's joint damping of the solve.
    """

    nullspace_iterations: int = 5
    refine_iterations: int = 30
    refine_rounds: int = 4
    residual: float = 1e-6
    tolerance: float = 1e-3
    angle_tolerance: float = 1e-2
    restarts: int = 30
    damping: float = 0.01

    def __post_init__(self) -> None:
        for name in ("nullspace_iterations", "refine_iterations", "refine_rounds", "restarts"):
            value = getattr(self, name)
            if not isinstance(value, int | np.integer) or value < 0:
                raise InvalidArgumentError(f"{name}: must be an int >= 0, got {value!r}", name)
        if self.refine_rounds < 1 or self.refine_iterations < 1:
            raise InvalidArgumentError("refine_rounds: at least one refining solve is needed", "refine_rounds")
        for name in ("residual", "tolerance", "angle_tolerance", "damping"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidArgumentError(f"{name}: must be > 0, got {value!r}", name)


@dataclass(frozen=True)
class LinkShape:
    """A primitive collision shape fixed to a link: what :meth:`Robot.collision_bodies` moves.

    ``local_pose`` ``(7,)`` is the shape frame in the link frame (xyz + quaternion x, y, z, w);
    ``kind`` and ``size`` follow :mod:`clothfold.bodies`.
    """

    name: str
    link: str
    kind: str
    size: tuple[float, ...]
    local_pose: NDArray[np.float64]


@dataclass(frozen=True)
class Collision:
    """Two body parts closer than the margin at one frame (``distance < 0``: interpenetrating)."""

    frame: int
    link_a: str
    link_b: str
    distance: float


#: How far beyond the margin collision queries look, m: they measure the clearance up to there
#: (and at a zero threshold PyBullet misses shallow box-box overlaps).
CLEARANCE_QUERY = 0.15

#: The default grip orientation: the pinch pointing down (grip z along world -z) with the grip
#: x axis along world +y, the towel edge between the two hands. Quaternion (x, y, z, w).
DOWN = np.array([np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0])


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
        self._pairs = self._collision_pairs()
        self.reach = self._reach_bound()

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

    # --- inverse kinematics of one frame ---------------------------------------------------

    def _error(
        self, q: NDArray[np.float64], k: int, target: NDArray[np.float64], orientation: NDArray[np.float64] | None
    ) -> tuple[float, float]:
        self._set(q)
        state = pb.getLinkState(self._body, self._grip[k], computeForwardKinematics=1, physicsClientId=self.client)
        (px, py, pz), orn = state[4], state[5]
        dist = math.sqrt((px - target[0]) ** 2 + (py - target[1]) ** 2 + (pz - target[2]) ** 2)
        return dist, 0.0 if orientation is None else _angle_between(orn, orientation)

    def _score(self, err: tuple[float, float]) -> float:
        """One number to compare solutions: errors in units of their tolerances."""
        return max(err[0] / self.ik.tolerance, err[1] / self.ik.angle_tolerance)

    def _pb_ik(
        self,
        k: int,
        q: NDArray[np.float64],
        target: NDArray[np.float64],
        orientation: NDArray[np.float64] | None,
        iterations: int,
        residual: float,
        nullspace: bool,
    ) -> NDArray[np.float64]:
        current = np.empty(14)
        current[self._ik_slot] = q
        kwargs: dict[str, Any] = {
            "currentPositions": current.tolist(),
            "maxNumIterations": int(iterations),
            "residualThreshold": float(residual),
            "jointDamping": [self.ik.damping] * 14,
            "physicsClientId": self.client,
        }
        if orientation is not None:
            kwargs["targetOrientation"] = orientation.tolist()
        if nullspace:
            lo, hi = np.empty(14), np.empty(14)
            lo[self._ik_slot], hi[self._ik_slot] = self._limits[:, 0], self._limits[:, 1]
            rest = np.empty(14)
            rest[self._ik_slot] = self._neutral
            kwargs.update(lowerLimits=lo.tolist(), upperLimits=hi.tolist(), jointRanges=(hi - lo).tolist())
            kwargs["restPoses"] = rest.tolist()
        # Never solver=IK_SDLS: it crashes the process (ROBOTS.md); the default is damped least squares.
        sol = np.array(pb.calculateInverseKinematics(self._body, self._grip[k], target.tolist(), **kwargs))
        out = q.copy()
        arm = self.arm_slice(SIDES[k])
        out[arm] = sol[self._ik_slot][arm]
        return out

    def solve_arm(
        self,
        side: str,
        target: NDArray[np.float64],
        orientation: NDArray[np.float64] | None,
        seed: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], tuple[float, float]]:
        """Numerical IK of one arm from ``seed (14,)``; returns the clamped ``q`` and its
        ``(position error m, orientation error rad)`` by forward kinematics.

        Null-space rest poses first, then refining solves without them, each clamped to the
        joint limits and verified by forward kinematics. Only ``side``'s joints change.
        """
        k = SIDES.index(side)
        lo, hi = self._limits[:, 0], self._limits[:, 1]
        q = seed.copy()
        if self.ik.nullspace_iterations:
            q = np.clip(self._pb_ik(k, q, target, orientation, self.ik.nullspace_iterations, 1e-5, True), lo, hi)
        best, best_err = q, self._error(q, k, target, orientation)
        for _ in range(self.ik.refine_rounds):
            if best_err[0] <= 0.01 * self.ik.tolerance and best_err[1] <= 0.01 * self.ik.angle_tolerance:
                break
            q = np.clip(
                self._pb_ik(k, q, target, orientation, self.ik.refine_iterations, self.ik.residual, False), lo, hi
            )
            err = self._error(q, k, target, orientation)
            if self._score(err) < self._score(best_err):
                best, best_err = q, err
        return best, best_err

    def random_configuration(self, rng: np.random.Generator) -> NDArray[np.float64]:
        """A uniformly random in-limit ``(14,)`` configuration."""
        return rng.uniform(self._limits[:, 0], self._limits[:, 1])

    def inverse(
        self,
        targets: ArrayLike,
        orientation: ArrayLike | str | None = None,
        seed: ArrayLike | None = None,
        rng: np.random.Generator | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """IK of one frame for both arms, from ``seed`` (default the neutral pose) with up to
        :attr:`IkConfig.restarts` random restarts per arm while the target is not reached.

        Args:
            targets: ``(2, 3)`` grip positions, left then right.
            orientation: ``None`` (position only), ``"down"`` or quaternions ``(4,)``/``(2, 4)``.
            seed: ``(14,)`` starting configuration.
            rng: generator for the restarts (default: seeded with 0).

        Returns:
            ``q (14,)`` in the limits and ``errors (2,)``, the position errors by forward kinematics.
        """
        pts = as_float_array("targets", targets)
        if pts.shape != (2, 3):
            raise ShapeError(f"targets: expected shape (2, 3), got {pts.shape}", "targets")
        if not np.all(np.isfinite(pts)):
            raise NonFiniteError("targets: non-finite value", "targets")
        quats = resolve_orientation(orientation, 1)
        q = self._neutral.copy() if seed is None else np.clip(self._q(seed, "seed"), *self._limits.T)
        rng = np.random.default_rng(0) if rng is None else rng
        errors = np.empty(2)
        for k, side in enumerate(SIDES):
            arm = self.arm_slice(side)
            quat = None if quats is None else quats[0, k]
            best, err = self.solve_arm(side, pts[k], quat, q)
            for _ in range(self.ik.restarts):
                if err[0] <= self.ik.tolerance and err[1] <= self.ik.angle_tolerance:
                    break
                start = q.copy()
                start[arm] = self.random_configuration(rng)[arm]
                cand, cerr = self.solve_arm(side, pts[k], quat, start)
                if self._score(cerr) < self._score(err):
                    best, err = cand, cerr
            q[arm] = best[arm]
            errors[k] = err[0]
        return q, errors

    def solve_trajectory(
        self, targets: ArrayLike, times: ArrayLike, orientation: ArrayLike | str | None = "down", **options: Any
    ) -> Any:
        """:func:`clothfold.robot.trajectory.solve_trajectory` for this robot (same arguments)."""
        from clothfold.robot.trajectory import solve_trajectory

        return solve_trajectory(self, targets, times, orientation, **options)

    # --- collisions ----------------------------------------------------------------------

    def _reach_bound(self) -> float:
        """An upper bound on the distance of any point of a moving shape from any joint axis of
        its arm (m): the chain of joint offsets from the arm's first joint plus the shape's extent.

        So when the joints change by ``dq``, no point of the body moves farther than
        ``reach * sum |dq|``.
        """
        along: dict[str, float] = {}
        for joint in self.model.joints:
            if joint.parent in along:
                along[joint.child] = along[joint.parent] + float(np.linalg.norm(joint.xyz))
            elif joint.kind == "revolute":
                along[joint.child] = 0.0
        reach = 0.0
        for name, d in along.items():
            for shape in self.model.link(name).shapes:
                if shape.kind == "capsule":
                    extent = shape.size[1] / 2 + shape.size[0]
                else:
                    extent = float(np.linalg.norm(shape.size)) if shape.kind == "box" else shape.size[0]
                reach = max(reach, d + float(np.linalg.norm(shape.xyz)) + extent)
        return reach

    def _collision_pairs(self) -> set[tuple[int, int]]:
        """PyBullet link-index pairs checked: arm against the other arm, arm against the torso."""
        groups = self.model.groups
        moving = set(self.moving_links)
        shaped = [link.name for link in self.model.links if link.shapes]
        pairs = set()
        for i, a in enumerate(shaped):
            for b in shaped[i + 1 :]:
                ga, gb = groups[a], groups[b]
                if ga == gb or (a not in moving and b not in moving):
                    continue
                if "torso" in (ga, gb):
                    arm_link, side = (b, gb) if ga == "torso" else (a, ga)
                    if arm_link in self.model.torso_exempt.get(side, ()):
                        continue
                ia, ib = self._link_index[a], self._link_index[b]
                pairs.add((min(ia, ib), max(ia, ib)))
        return pairs

    def _current_collisions(self, frame: int, margin: float, reach: float = 0.0) -> tuple[list[Collision], float]:
        """Checked pairs closer than ``margin`` at the current joint state, and the clearance:
        the smallest distance of a checked pair, measured up to ``margin + reach``."""
        found: dict[tuple[int, int], float] = {}
        clearance = margin + reach
        for point in pb.getClosestPoints(self._body, self._body, margin + reach, physicsClientId=self.client):
            pair = (min(point[3], point[4]), max(point[3], point[4]))
            if pair in self._pairs:
                d = float(point[8])
                clearance = min(clearance, d)
                if d <= margin:
                    found[pair] = min(found.get(pair, np.inf), d)
        contacts = [
            Collision(frame, self.link_names[a + 1], self.link_names[b + 1], d) for (a, b), d in sorted(found.items())
        ]
        return contacts, clearance

    def collisions_along(self, q: NDArray[np.float64], margin: float = 0.0) -> list[Collision]:
        """Contacts closer than ``margin`` at every row of ``q (T, 14)``.

        One PyBullet query measures the clearance (up to ``margin +`` :data:`CLEARANCE_QUERY`); no point of the
        body moves farther than :attr:`reach` times the summed joint changes, so frames whose
        bound since the last query stays below that clearance minus the margin cannot hold a
        contact and are not queried.
        """
        contacts: list[Collision] = []
        checked: NDArray[np.float64] | None = None
        clearance = 0.0
        for t, row in enumerate(q):
            if checked is not None and self.reach * float(np.abs(row - checked).sum()) < clearance - margin:
                continue
            self._set(row)
            found, clearance = self._current_collisions(t, margin, CLEARANCE_QUERY)
            contacts += found
            checked = row
        return contacts

    def collisions(self, q: ArrayLike, margin: float = 0.0) -> list[Collision]:
        """Pairs of body parts (arm-arm, arm-torso) closer than ``margin`` at ``q (14,)``."""
        if not (np.isfinite(margin) and margin >= 0):
            raise InvalidArgumentError(f"margin: must be >= 0, got {margin}", "margin")
        self._set(self._q(q))
        # Queried beyond the margin: at a zero threshold PyBullet misses shallow box-box overlaps.
        return self._current_collisions(0, margin, CLEARANCE_QUERY)[0]

    # --- collision bodies for the simulator ----------------------------------------------

    def collision_shapes(self) -> list[LinkShape]:
        """Every primitive shape with its link and its link-to-shape transform, in model order
        (the order of :meth:`collision_bodies`)."""
        out = []
        for link in self.model.links:
            for i, shape in enumerate(link.shapes):
                local = np.concatenate(
                    [np.array(shape.xyz, dtype=np.float64), _matrix_to_quat(rpy_to_matrix(shape.rpy))]
                )
                local.setflags(write=False)
                name = link.name if len(link.shapes) == 1 else f"{link.name}#{i}"
                out.append(LinkShape(name, link.name, shape.kind, shape.size, local))
        return out

    def collision_bodies(self, link_poses: ArrayLike, friction: float = 0.5) -> list[CollisionBody]:
        """The robot's primitive shapes as :class:`clothfold.bodies.CollisionBody`, moving with
        ``link_poses`` (``(T, L, 7)`` or ``(L, 7)``, e.g. :attr:`JointTrajectory.link_poses`).

        The shapes are those of the URDF (one description for both); each body is named
        ``"{link}"`` or ``"{link}#{i}"`` when a link carries several shapes.
        """
        poses = as_float_array("link_poses", link_poses)
        if poses.ndim == 2:
            poses = poses[None]
        if poses.ndim != 3 or poses.shape[1:] != (len(self.link_names), 7):
            raise ShapeError(
                f"link_poses: expected shape (T, {len(self.link_names)}, 7), got {poses.shape}", "link_poses"
            )
        if not np.all(np.isfinite(poses)):
            raise NonFiniteError("link_poses: non-finite value", "link_poses")
        bodies = []
        for shape in self.collision_shapes():
            frames = poses[:, self.link_names.index(shape.link)]
            world = np.empty((poses.shape[0], 7))
            world[:, :3] = frames[:, :3] + quat_to_matrix(frames[:, 3:]) @ shape.local_pose[:3]
            quat = quat_multiply(frames[:, 3:], np.broadcast_to(shape.local_pose[3:], (poses.shape[0], 4)))
            world[:, 3:] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
            bodies.append(CollisionBody(shape.name, shape.kind, shape.size, world, friction))
        return bodies


def _angle_between(a: Any, b: Any) -> float:
    """Rotation angle between two unit quaternions (x, y, z, w), in plain floats (the hot path)."""
    ax, ay, az, aw = (float(v) for v in a)
    bx, by, bz, bw = (float(v) for v in b)
    # the vector part and scalar part of conj(a) * b
    vx = aw * bx - bw * ax - (ay * bz - az * by)
    vy = aw * by - bw * ay - (az * bx - ax * bz)
    vz = aw * bz - bw * az - (ax * by - ay * bx)
    w = aw * bw + ax * bx + ay * by + az * bz
    return 2.0 * math.atan2(math.sqrt(vx * vx + vy * vy + vz * vz), abs(w))


def _matrix_to_quat(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternion (x, y, z, w) of a rotation matrix (Shepperd's method)."""
    tr = np.trace(m)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s])
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = np.empty(4)
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
        q[3] = (m[k, j] - m[j, k]) / s
    return q / np.linalg.norm(q)


def resolve_orientation(orientation: ArrayLike | str | None, frames: int) -> NDArray[np.float64] | None:
    """Grip orientations as ``(frames, 2, 4)`` unit quaternions, or ``None`` for position only.

    Accepts ``None``, ``"down"`` (:data:`DOWN` for both hands), a quaternion ``(4,)``, one per
    hand ``(2, 4)`` or one per frame and hand ``(frames, 2, 4)``.
    """
    if orientation is None:
        return None
    if isinstance(orientation, str):
        if orientation != "down":
            raise InvalidArgumentError(
                f"orientation: unknown preset {orientation!r} (use 'down' or None)", "orientation"
            )
        return np.broadcast_to(DOWN, (frames, 2, 4)).copy()
    quats = as_float_array("orientation", orientation)
    if quats.shape not in ((4,), (2, 4), (frames, 2, 4)):
        raise ShapeError(f"orientation: expected (4,), (2, 4) or ({frames}, 2, 4), got {quats.shape}", "orientation")
    if not np.all(np.isfinite(quats)):
        raise NonFiniteError("orientation: non-finite value", "orientation")
    norms = np.linalg.norm(quats, axis=-1, keepdims=True)
    if np.any(norms < 1e-9):
        raise InvalidArgumentError("orientation: zero quaternion", "orientation")
    return np.broadcast_to(quats / norms, (frames, 2, 4)).copy()
