"""What the simulation reports: the robot's state, its contact points and the step timers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RobotState:
    """The robot's state in the world frame (body centre, not centre of mass)."""

    position_m: np.ndarray  # (3,) body centre (on the pulley-axis line)
    quaternion_xyzw: np.ndarray  # (4,)
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    linear_velocity_mps: np.ndarray  # (3,) of the body centre
    angular_velocity_radps: np.ndarray  # (3,)
    flipper_angles_rad: np.ndarray  # (4,) FLIPPER_NAMES order
    flipper_speeds_radps: np.ndarray  # (4,)
    flipper_torques_nm: np.ndarray  # (4,) applied by the joint motors in the last substep


@dataclass(frozen=True)
class RobotContact:
    """One contact point between the robot and the world (:meth:`Simulation.robot_contacts`)."""

    link: str  # the robot's link: BODY_LINK (the hull), a TRACK_LINKS or a FLIPPER_LINKS name
    position_m: np.ndarray  # (3,) the point on the robot, world frame
    normal: np.ndarray  # (3,) unit contact normal, pointing from the world into the robot
    normal_force_n: float
    on_wall: bool  # the other body is a wall box


@dataclass
class StepTimers:
    """Wall time spent in Bullet's stepSimulation and in the belt model since the last reset."""

    substeps: int = 0
    bullet_s: float = 0.0
    belt_s: float = 0.0

    def reset(self) -> None:
        self.substeps = 0
        self.bullet_s = 0.0
        self.belt_s = 0.0
