"""The robot: its numbers (RobotSpec), its URDF, and its belt traction model."""

from crawler_gym.robot.spec import DEFAULT_SPEC, FLIPPER_NAMES, RobotSpec

__all__ = ["DEFAULT_SPEC", "FLIPPER_NAMES", "RobotSpec"]
