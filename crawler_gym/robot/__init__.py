"""The robot: its numbers (RobotSpec), its URDF, and its belt traction model."""

from typing import Any

from crawler_gym.robot.belt import BeltModel, BeltParams, skid_steer
from crawler_gym.robot.spec import DEFAULT_SPEC, FLIPPER_NAMES, RobotSpec

__all__ = ["DEFAULT_SPEC", "FLIPPER_NAMES", "BeltModel", "BeltParams", "RobotSpec", "skid_steer", "write_urdf"]


def __getattr__(name: str) -> Any:
    # Lazy, so that `python -m crawler_gym.robot.urdf` does not find its module pre-imported.
    if name == "write_urdf":
        from crawler_gym.robot.urdf import write_urdf

        return write_urdf
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
