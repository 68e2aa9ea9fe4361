"""Robot models: RobotSpec, the Go1 and Tiangou descriptions, kinematics, model cards."""

from tiangou.robots.kinematics import MARKER_NAMES, Kinematics, body_leg_ratio, leg_length
from tiangou.robots.spec import JOINT_KINDS, LEG_ORDER, RobotSpec, load_robot

__all__ = ["JOINT_KINDS", "LEG_ORDER", "MARKER_NAMES", "Kinematics", "RobotSpec", "body_leg_ratio", "leg_length", "load_robot"]
