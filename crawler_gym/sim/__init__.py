"""One PyBullet client per env: ground, box terrain, the crawler, stepping, contacts, camera."""

from crawler_gym.sim.camera import Camera
from crawler_gym.sim.simulation import (
    DEFAULT_PHYSICS_DT_S,
    DEFAULT_SOLVER_ITERATIONS,
    Simulation,
)
from crawler_gym.sim.state import RobotContact, RobotState, StepTimers

__all__ = [
    "DEFAULT_PHYSICS_DT_S",
    "DEFAULT_SOLVER_ITERATIONS",
    "Camera",
    "RobotContact",
    "RobotState",
    "Simulation",
    "StepTimers",
]
