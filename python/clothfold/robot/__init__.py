"""Robot models and kinematics: the towel paper's dual-WAM torso and the shirt paper's Baxter.

:mod:`clothfold.robot.models` generates their URDF from the makers' published numbers;
:class:`Robot` wraps one PyBullet DIRECT client for forward and inverse kinematics, collisions
and the collision bodies handed to the cloth simulator; :func:`solve_trajectory` turns a
Cartesian path of both grippers into joint motion and reports what could not be followed.
"""

from clothfold.robot.description import Joint, Link, RobotModel, Shape
from clothfold.robot.kinematics import DOWN, Collision, IkConfig, LinkShape, Robot
from clothfold.robot.models import WamMount, baxter, wam_torso

__all__ = [
    "DOWN",
    "Collision",
    "IkConfig",
    "Joint",
    "Link",
    "LinkShape",
    "Robot",
    "RobotModel",
    "Shape",
    "WamMount",
    "baxter",
    "wam_torso",
]
