"""The robot: its numbers (RobotSpec), its URDF, and its belt traction model."""

from crawler_gym.robot.belt import BeltModel, BeltParams, skid_steer
from crawler_gym.robot.spec import DEFAULT_SPEC, FLIPPER_NAMES, RobotSpec
from crawler_gym.robot.urdf import write_urdf

__all__ = ["DEFAULT_SPEC", "FLIPPER_NAMES", "BeltModel", "BeltParams", "RobotSpec", "skid_steer", "write_urdf"]
