"""Closed-form inverse kinematics of the 7-DoF WAM with the redundant joint J3 sampled.

The WAM's J1-J3 axes meet at the shoulder and J5-J7 at the wrist. With J3 fixed the other six
joints have a closed form: the grasp pose fixes the wrist centre ``W = p - (d7 + grasp) z``;
the shoulder-wrist distance fixes J4 (two roots, independent of J3); the direction of ``W``
fixes J2 then J1 (two roots); the remaining wrist rotation ``R_4^7 = Rz(q5) Ry(q6) Rz(q7)`` is a
ZYZ Euler decomposition (two roots). Sampling J3 gives a family of exact solutions; the one
chosen is the collision-free one closest to the previous configuration (the towel paper's way
of resolving the redundancy).

Derivation in DH frame 0 (the shoulder), with ``A = 0.045``, ``B = 0.3``, ``L = 0.55``:
``|W|^2 = 2A^2 + B^2 + L^2 + 2A(B + L) sin q4 + 2(LB - A^2) cos q4`` and
``W = Rz(q1) Ry(q2) Rz(q3) (A - A cos q4 + B sin q4, 0, L + A sin q4 + B cos q4)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pybullet as pb
from numpy.typing import NDArray

from clothfold.exceptions import InvalidArgumentError
from clothfold.robot._geometry import rpy_to_matrix
from clothfold.robot.collisions import CLEARANCE_QUERY
from clothfold.robot.description import SIDES
from clothfold.robot.models import WAM_DH, WAM_GRASP_OFFSET, WAM_SHOULDER_HEIGHT

if TYPE_CHECKING:
    from clothfold.robot.kinematics import Robot

__all__ = ["WamAnalyticIk", "wam_dh_forward", "wam_ik_candidates"]

_A, _B, _L = WAM_DH[2][0], WAM_DH[4][2], WAM_DH[2][2]
_TOOL = WAM_DH[6][2] + WAM_GRASP_OFFSET
_K0 = 2 * _A**2 + _B**2 + _L**2

_P = 2 * _A * (_B + _L)
_Q = 2 * (_L * _B - _A**2)


def _dh(theta: NDArray[np.float64], a: float, alpha: float, d: float) -> NDArray[np.float64]:
    """Standard DH transforms ``(N, 4, 4)`` for angles ``theta (N,)``."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    m = np.zeros((theta.shape[0], 4, 4))
    m[:, 0, 0], m[:, 0, 1], m[:, 0, 2], m[:, 0, 3] = ct, -st * ca, st * sa, a * ct
    m[:, 1, 0], m[:, 1, 1], m[:, 1, 2], m[:, 1, 3] = st, ct * ca, -ct * sa, a * st
    m[:, 2, 1], m[:, 2, 2], m[:, 2, 3] = sa, ca, d
    m[:, 3, 3] = 1.0
    return m


def wam_dh_forward(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Grasp frames ``(N, 4, 4)`` in DH frame 0 of configurations ``q (N, 7)``."""
    q = np.atleast_2d(q)
    m = np.broadcast_to(np.eye(4), (q.shape[0], 4, 4)).copy()
    for i, (a, alpha, d) in enumerate(WAM_DH):
        m = m @ _dh(q[:, i], a, alpha, d)
    m[:, :3, 3] += m[:, :3, 2] * WAM_GRASP_OFFSET
    return m


def _wrap_variants(q: NDArray[np.float64], limits: NDArray[np.float64]) -> NDArray[np.float64]:
    """Every ``q`` with joints shifted by multiples of 2 pi that lands within the limits.

    Angles are first wrapped to [-pi, pi); each joint whose range reaches beyond that (the
    WAM's J5) also gets copies shifted by -2 pi and +2 pi.
    """
    q = (q + np.pi) % (2 * np.pi) - np.pi
    for j in np.flatnonzero((limits[:, 0] < -np.pi) | (limits[:, 1] >= np.pi)):
        q = np.concatenate([q, q, q])
        n = q.shape[0] // 3
        q[n : 2 * n, j] -= 2 * np.pi
        q[2 * n :, j] += 2 * np.pi
    return q[((q >= limits[:, 0]) & (q <= limits[:, 1])).all(axis=1)]


def wam_ik_candidates(
    position: NDArray[np.float64], rotation: NDArray[np.float64], q3: NDArray[np.float64], limits: NDArray[np.float64]
) -> NDArray[np.float64]:
    """All in-limit closed-form solutions ``(M, 7)`` reaching a grasp pose in DH frame 0.

    Args:
        position: ``(3,)`` grasp point in DH frame 0 (the shoulder).
        rotation: ``(3, 3)`` grasp frame orientation in DH frame 0.
        q3: ``(S,)`` sampled values of the redundant joint J3.
        limits: ``(7, 2)`` joint limits.
    """
    w = position - _TOOL * rotation[:, 2]
    d = (w @ w - _K0) / np.hypot(_P, _Q)
    if abs(d) > 1.0:
        return np.empty((0, 7))
    phi, base = np.arctan2(_Q, _P), np.arcsin(d)
    # Every branch at once: rows are (q4 root) x (q2 root) x (q3 sample).
    s = q3.shape[0]
    q4 = np.repeat(np.array([base - phi, np.pi - base - phi, base - phi, np.pi - base - phi]), s)
    sign2 = np.repeat(np.array([1.0, 1.0, -1.0, -1.0]), s)
    q3 = np.tile(q3, 4)
    ux0 = _A - _A * np.cos(q4) + _B * np.sin(q4)
    uz = _L + _A * np.sin(q4) + _B * np.cos(q4)
    ux, uy = ux0 * np.cos(q3), ux0 * np.sin(q3)
    cos2 = w[2] / np.hypot(ux, uz)
    q2 = sign2 * np.arccos(np.clip(cos2, -1.0, 1.0)) - np.arctan2(ux, uz)
    a = np.cos(q2) * ux + np.sin(q2) * uz
    q1 = np.arctan2(w[1], w[0]) - np.arctan2(uy, a)
    sel = (np.abs(cos2) <= 1.0) & (np.hypot(a, uy) > 1e-9)
    head = np.column_stack([q1, q2, q3, q4])[sel]
    if head.shape[0] == 0:
        return np.empty((0, 7))
    # R_0^4 = Rz(q1) Ry(q2) Rz(q3) Ry(q4); the wrist rotation R_4^7 = Rz(q5) Ry(q6) Rz(q7) (ZYZ).
    r04 = _rz(head[:, 0]) @ _ry(head[:, 1]) @ _rz(head[:, 2]) @ _ry(head[:, 3])
    wrist = np.swapaxes(r04, 1, 2) @ rotation
    c6 = np.clip(wrist[:, 2, 2], -1.0, 1.0)
    head = np.concatenate([head, head])
    wrist = np.concatenate([wrist, wrist])
    s6 = np.repeat(np.array([1.0, -1.0]), c6.shape[0])
    q6 = s6 * np.arccos(np.concatenate([c6, c6]))
    q5 = np.arctan2(wrist[:, 1, 2] * s6, wrist[:, 0, 2] * s6)
    q7 = np.arctan2(wrist[:, 2, 1] * s6, -wrist[:, 2, 0] * s6)
    good = np.abs(np.sin(q6)) > 1e-9
    return _wrap_variants(np.column_stack([head, q5, q6, q7])[good], limits)


def _rz(t: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(t), np.sin(t)
    m = np.zeros((t.shape[0], 3, 3))
    m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1], m[:, 2, 2] = c, -s, s, c, 1.0
    return m


def _ry(t: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(t), np.sin(t)
    m = np.zeros((t.shape[0], 3, 3))
    m[:, 0, 0], m[:, 0, 2], m[:, 2, 0], m[:, 2, 2], m[:, 1, 1] = c, s, -s, c, 1.0
    return m


class WamAnalyticIk:
    """Frame-by-frame closed-form IK of a :func:`clothfold.robot.models.wam_torso` robot.

    Attributes:
        samples: J3 values tried within ``local_span`` of the previous J3, plus
            ``global_samples`` over its whole range.
        singular_margin, singular_weight: the wrist-singularity penalty: candidates with
            ``|sin q6| < singular_margin`` cost up to ``singular_weight`` more (a step ten
            percent over the speed limit costs 1).
    """

    def __init__(
        self,
        robot: Robot,
        samples: int = 12,
        global_samples: int = 8,
        local_span: float = 0.025,
        singular_margin: float = 0.3,
        singular_weight: float = 1.0,
        limit_margin: float = 0.3,
    ) -> None:
        if robot.model.dh is None:
            raise InvalidArgumentError("robot: the closed-form IK needs a WAM model (wam_torso)", "robot")
        self.robot = robot
        self.samples, self.global_samples, self.local_span = samples, global_samples, local_span
        self.singular_margin, self.singular_weight = singular_margin, singular_weight
        self.limit_margin = limit_margin
        self._limits = robot.joint_limits
        lo3, hi3 = self._limits[2]
        self._local = np.linspace(-local_span, local_span, samples)
        self._grid = np.linspace(lo3, hi3, global_samples)
        self._grid_first = np.linspace(lo3, hi3, 4 * global_samples)
        self._velocity = robot.velocity_limits
        self._bases = [self._dh0_frame(side) for side in SIDES]
        model = robot.model
        self._arm_links = [
            [robot.link_names.index(n) - 1 for n in robot.moving_links if model.link(n).shapes and model.groups[n] == s]
            for s in SIDES
        ]
        self._pairs = robot._pairs
        self._checked: NDArray[np.float64] | None = None  # the configuration of the last clearance query
        self._clearance = 0.0

    def _dh0_frame(self, side: str) -> NDArray[np.float64]:
        """DH frame 0 (the shoulder) of ``side``'s arm in the world, from the model's fixed joints."""
        model = self.robot.model
        chain = []
        link = f"{side}_base"
        while link != model.root:
            joint = next(j for j in model.joints if j.child == link)
            chain.append(joint)
            link = joint.parent
        m = np.eye(4)
        for joint in reversed(chain):
            step = np.eye(4)
            step[:3, :3], step[:3, 3] = rpy_to_matrix(joint.rpy), joint.xyz
            m = m @ step
        shoulder = np.eye(4)
        shoulder[2, 3] = WAM_SHOULDER_HEIGHT
        return m @ shoulder

    def _cost(self, cand: NDArray[np.float64], previous: NDArray[np.float64] | None, dt: float) -> NDArray[np.float64]:
        """The cost of moving from ``previous`` to each candidate in ``dt``.

        ``ratio`` is the largest joint step over what the speed limit allows: steps beyond the
        limit cost ten times their excess; among the allowed ones the candidate farthest from
        the wrist singularity (J6 = 0, where J5 and J7 align and would have to spin fast) wins,
        up to ``singular_margin``, then the smallest step.
        """
        near = np.maximum(0.0, self.singular_margin - np.abs(np.sin(cand[:, 5]))) / self.singular_margin
        room = np.minimum(cand - self._limits[:7, 0], self._limits[:7, 1] - cand).min(axis=1)
        cramped = np.maximum(0.0, self.limit_margin - room) / self.limit_margin
        cost = self.singular_weight * near + self.singular_weight * cramped
        if previous is None:
            return cost
        ratio = np.max(np.abs(cand - previous) / (self._velocity[:7] * dt), axis=1)
        return cost + 10.0 * np.maximum(0.0, ratio - 1.0) + 0.01 * ratio

    def _clear(self, q: NDArray[np.float64]) -> bool:
        """Whether ``q`` is collision-free, from one PyBullet query or, without any, from the last.

        A query measures the clearance (smallest distance of a checked pair, up to
        ``CLEARANCE_QUERY``); a point of an arm moves by at most ``robot.reach * sum |dq|`` when the
        joints move by ``dq``, so while that bound stays below the clearance measured at the
        last query, ``q`` is certainly collision-free and no query is needed.
        """
        if self._checked is not None and self.robot.reach * float(np.abs(q - self._checked).sum()) < self._clearance:
            return True
        robot = self.robot
        robot._set(q)
        clearance = CLEARANCE_QUERY
        for point in pb.getClosestPoints(robot.body, robot.body, CLEARANCE_QUERY, physicsClientId=robot.client):
            if (min(point[3], point[4]), max(point[3], point[4])) in self._pairs:
                clearance = min(clearance, float(point[8]))
        if clearance <= 0.0:
            self._checked = None
            return False
        self._checked, self._clearance = q.copy(), clearance
        return True

    def _collides(self, q: NDArray[np.float64], k: int) -> bool:
        robot = self.robot
        robot._set(q)
        for link in self._arm_links[k]:
            # Queried beyond contact: at a zero threshold PyBullet misses shallow box-box overlaps.
            for point in pb.getClosestPoints(
                robot.body, robot.body, CLEARANCE_QUERY, link, physicsClientId=robot.client
            ):
                pair = (min(point[3], point[4]), max(point[3], point[4]))
                if point[8] <= 0.0 and pair in self._pairs:
                    return True
        return False

    def solve_frame(
        self,
        targets: NDArray[np.float64],
        quats: NDArray[np.float64],
        previous: NDArray[np.float64],
        first: bool = False,
        dt: float = 1.0 / 120.0,
    ) -> NDArray[np.float64]:
        """Both arms' joints for one frame: the collision-free solution closest to ``previous``.

        ``targets`` ``(2, 3)`` and ``quats`` ``(2, 4)`` are the grip poses in the world.
        An arm without any in-limit closed-form solution (out of reach) takes the numerical
        solver's best effort from ``previous``; the trajectory then reports the remaining error.
        """
        q = previous.copy()
        ranked: list[tuple[int, NDArray[np.float64]]] = []
        for k, side in enumerate(SIDES):
            arm = self.robot.arm_slice(side)
            base = self._bases[k]
            x, y, z, w = (float(v) for v in quats[k])
            rot_world = np.array(
                [
                    [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
                ]
            )
            pos = base[:3, :3].T @ (targets[k] - base[:3, 3])
            rot = base[:3, :3].T @ rot_world
            lo3, hi3 = self._limits[arm][2]
            grid = self._grid_first if first else self._grid
            q3 = np.clip(np.concatenate([previous[arm][2] + self._local, grid]), lo3, hi3)
            cand = wam_ik_candidates(pos, rot, q3, self._limits[arm])
            if len(cand) == 0:
                # Out of the closed form's reach (or limits): the numerical solver's best effort,
                # so the arm still stretches towards the target; the trajectory reports the error.
                q[arm] = self.robot.solve_arm(side, targets[k], quats[k], q)[0][arm]
                continue
            cand = cand[np.argsort(self._cost(cand, None if first else previous[arm], dt))[:8]]
            q[arm] = cand[0]
            ranked.append((k, cand))
        if not ranked or self._clear(q):
            return q  # the closest solutions of both arms are collision-free
        for k, cand in ranked:
            arm = self.robot.arm_slice(SIDES[k])
            for row in cand:
                trial = q.copy()
                trial[arm] = row
                if not self._collides(trial, k):
                    q[arm] = row
                    break
        return q
