"""Static friction and the brake judged by driving the robot (issue 12: items 2 and 3).

A rubber track holds by static friction: braked it does not creep on a slope whatever its heading,
driving across a slope it does not slide downhill, and a slow command from a braked standstill
moves it at once. All judged from the body's positions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawler_gym.sim import Simulation
from crawler_gym.sim.scenarios import incline_boxes, pose_on_incline


def _settled_on_incline(
    sim: Simulation, incline_deg: float, heading_deg: float, across_offset_m: float = 0.0, width_m: float = 6.0
) -> None:
    incline = math.radians(incline_deg)
    sim.load_terrain(incline_boxes(incline, length_m=8.0, width_m=width_m))
    position, quaternion = pose_on_incline(incline, 3.0, math.radians(heading_deg))
    position[1] += across_offset_m
    sim.reset_robot(position, 0.0, (0.0, 0.0, 0.0, 0.0), orientation_xyzw=quaternion)
    sim.set_drive(0.0, 0.0)


def _downhill_m(incline_deg: float, displacement: np.ndarray) -> float:
    incline = math.radians(incline_deg)
    return -float(displacement[0] * math.cos(incline) + displacement[2] * math.sin(incline))


@pytest.mark.parametrize("incline_deg", [25.0, 30.0])
@pytest.mark.parametrize("heading_deg", [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0])
def test_braked_robot_holds_at_any_heading(sim: Simulation, incline_deg: float, heading_deg: float) -> None:
    _settled_on_incline(sim, incline_deg, heading_deg)
    start = sim.robot_state().position_m  # from the moment it is put down: settling counts too
    sim.step(round(5.0 / sim.physics_dt_s))
    moved = float(np.linalg.norm(sim.robot_state().position_m - start))
    assert moved <= 0.01, f"moved {moved * 100:.2f} cm in 5 s"


@pytest.mark.parametrize("heading_deg", [90.0, 270.0], ids=["left_side_up", "right_side_up"])
def test_driving_across_25_degrees_does_not_slide_downhill(sim: Simulation, heading_deg: float) -> None:
    # start 2.5 m to one side so that 2 m of driving stays on the 12 m wide slab
    _settled_on_incline(sim, 25.0, heading_deg, across_offset_m=-2.5 if heading_deg == 90.0 else 2.5, width_m=12.0)
    sim.set_drive(0.3, 0.0)
    sim.step(round(0.5 / sim.physics_dt_s))  # up to speed
    start = sim.robot_state().position_m
    sim.step(round(5.0 / sim.physics_dt_s))
    moved = sim.robot_state().position_m - start
    driven = abs(float(moved[1]))
    assert driven >= 1.4, f"drove only {driven:.2f} m in 5 s"
    drift_cm_per_m = _downhill_m(25.0, moved) * 100 / driven
    assert abs(drift_cm_per_m) <= 1.0, f"slid {drift_cm_per_m:.2f} cm downhill per metre driven"


@pytest.mark.parametrize("surface", ["flat", "slope_25_uphill"])
def test_slow_command_from_a_braked_standstill_is_reached_within_a_second(sim: Simulation, surface: str) -> None:
    if surface == "flat":
        sim.load_terrain(np.zeros((0, 10)))
        sim.reset_robot((0.0, 0.0, None), 0.0)
        sim.set_drive(0.0, 0.0)
    else:
        _settled_on_incline(sim, 25.0, 0.0)
    sim.step(round(2.0 / sim.physics_dt_s))  # braked standstill
    command = 0.01
    sim.set_drive(command, 0.0)
    sim.step(round(1.0 / sim.physics_dt_s))
    window = round(0.25 / sim.physics_dt_s)
    speeds = []
    for _ in range(4):  # from 1 s to 2 s after the command, in quarter seconds
        before = sim.robot_state().position_m
        sim.step(window)
        speeds.append(float(np.linalg.norm(sim.robot_state().position_m - before)) / (window * sim.physics_dt_s))
    assert all(abs(v - command) <= 0.1 * command for v in speeds), f"speeds {np.round(speeds, 4)} m/s"
