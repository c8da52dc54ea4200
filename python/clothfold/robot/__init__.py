"""Robot models and kinematics: the towel paper's dual-WAM torso and the shirt paper's Baxter.

:mod:`clothfold.robot.models` generates their URDF from the makers' published numbers;
:class:`Robot` (:mod:`~clothfold.robot.kinematics`) wraps one PyBullet DIRECT client for joint
limits, forward kinematics and link poses; :mod:`~clothfold.robot.ik` solves one frame,
:mod:`~clothfold.robot.collisions` finds contacts between the body parts and
:mod:`~clothfold.robot.shapes` hands the collision bodies to the cloth simulator;
:func:`solve_trajectory` (:mod:`~clothfold.robot.joint_trajectory`) turns a Cartesian path of
both grippers into joint motion and reports what could not be followed.
"""

from clothfold.robot.collisions import Collision
from clothfold.robot.description import Joint, Link, RobotModel, Shape
from clothfold.robot.ik import DOWN, IkConfig
from clothfold.robot.joint_trajectory import JointTrajectory, solve_trajectory
from clothfold.robot.kinematics import Robot
from clothfold.robot.models import WamMount, baxter, wam_torso
from clothfold.robot.shapes import LinkShape

__all__ = [
    "DOWN",
    "Collision",
    "IkConfig",
    "Joint",
    "JointTrajectory",
    "Link",
    "LinkShape",
    "Robot",
    "RobotModel",
    "Shape",
    "WamMount",
    "baxter",
    "solve_trajectory",
    "wam_torso",
]
