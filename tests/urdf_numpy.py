"""Plain numpy references for the robot tests: a URDF joint chain read from the URDF text, and
the standard DH product. Neither uses PyBullet or clothfold's kinematics."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def homogeneous(r: np.ndarray, p: np.ndarray) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = r, p
    return m


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


class UrdfChain:
    """Forward kinematics straight from URDF text: T_child = T_parent * origin * rot(axis, q)."""

    def __init__(self, urdf: str) -> None:
        root = ET.fromstring(urdf)
        self.joints = []
        children = set()
        for j in root.findall("joint"):
            origin = j.find("origin")
            xyz = np.array([float(v) for v in origin.get("xyz").split()])
            rpy = [float(v) for v in origin.get("rpy").split()]
            axis = j.find("axis")
            self.joints.append(
                {
                    "name": j.get("name"),
                    "type": j.get("type"),
                    "parent": j.find("parent").get("link"),
                    "child": j.find("child").get("link"),
                    "origin": homogeneous(rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0]), xyz),
                    "axis": None if axis is None else np.array([float(v) for v in axis.get("xyz").split()]),
                }
            )
            children.add(j.find("child").get("link"))
        self.root = next(link.get("name") for link in root.findall("link") if link.get("name") not in children)

    def frames(self, angles: dict[str, float]) -> dict[str, np.ndarray]:
        """World 4x4 frame of every link; ``angles`` maps revolute joint names to radians."""
        out = {self.root: np.eye(4)}
        pending = list(self.joints)
        while pending:
            for j in list(pending):
                if j["parent"] in out:
                    m = out[j["parent"]] @ j["origin"]
                    if j["type"] == "revolute":
                        m = m @ homogeneous(axis_angle(j["axis"], angles[j["name"]]), np.zeros(3))
                    out[j["child"]] = m
                    pending.remove(j)
        return out


def dh_standard(theta: float, a: float, alpha: float, d: float) -> np.ndarray:
    """T = Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])
