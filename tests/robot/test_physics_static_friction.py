"""Static friction and the brake judged by driving the robot (issue 12: items 2 and 3; issue 29: 4).

A rubber track holds by static friction: braked it does not creep on a slope whatever its heading,
placed there (standing on its lowered flippers too) or braked after driving onto it (astride the
slope's foot, on its flipper tips) or on it; driving across a slope it does not slide downhill, and
a slow command from a braked standstill moves it at once. All judged from the body's positions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawler_gym.sim import Simulation
from crawler_gym.sim.scenarios import CONTROL_DT_S, incline_boxes, pose_on_incline

FOOT_X_M = 1.0  # where incline_boxes' slab rises from the ground
DRIVE_MPS = 0.3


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
@pytest.mark.parametrize("heading_deg", [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0])
def test_braked_robot_holds_at_any_heading(sim: Simulation, incline_deg: float, heading_deg: float) -> None:
    _settled_on_incline(sim, incline_deg, heading_deg)
    start = sim.robot_state().position_m  # from the moment it is put down: settling counts too
    sim.step(round(5.0 / sim.physics_dt_s))
    moved = float(np.linalg.norm(sim.robot_state().position_m - start))
    assert moved <= 0.01, f"moved {moved * 100:.2f} cm in 5 s"


@pytest.mark.parametrize(
    "incline_deg, heading_deg",
    [(0.0, 0.0), (25.0, 0.0), (25.0, 45.0), (25.0, 90.0), (30.0, 0.0), (30.0, 45.0), (30.0, 90.0)],
)
def test_braked_robot_standing_on_its_flippers_holds(sim: Simulation, incline_deg: float, heading_deg: float) -> None:
    # the flippers lowered 0.3 rad: the robot stands on their tips, its load far out (traction guide)
    incline = math.radians(incline_deg)
    sim.load_terrain(incline_boxes(incline, length_m=8.0))
    position, quaternion = pose_on_incline(incline, 3.0, math.radians(heading_deg))
    position += 0.1 * np.array([-math.sin(incline), 0.0, math.cos(incline)])  # clear of the slope: it lands
    sim.reset_robot(position, 0.0, (-0.3, -0.3, -0.3, -0.3), orientation_xyzw=quaternion)
    sim.set_drive(0.0, 0.0)
    sim.step(round(2.0 / sim.physics_dt_s))  # landed and settled
    start = sim.robot_state()
    sim.step(round(5.0 / sim.physics_dt_s))
    end = sim.robot_state()
    moved = float(np.linalg.norm(end.position_m - start.position_m))
    turned = abs(math.degrees((end.yaw_rad - start.yaw_rad + math.pi) % (2 * math.pi) - math.pi))
    assert moved <= 0.01 and turned <= 0.1, f"moved {moved * 100:.2f} cm, turned {turned:.2f} deg in 5 s"


def _drive_holding_heading(sim: Simulation, incline_deg: float, heading_deg: float, until) -> None:
    """Drive at DRIVE_MPS, the heading held at ``heading_deg`` off the slope's fall line (a
    proportional loop on the yaw, as a driver keeps a tracked robot straight), until ``until(x)`` of
    the body centre's x; then brake."""
    incline, heading = math.radians(incline_deg), math.radians(heading_deg)
    yaw_wanted = math.atan2(math.sin(heading), math.cos(heading) * math.cos(incline))  # in the slope's plane
    substeps = round(CONTROL_DT_S / sim.physics_dt_s)
    for _ in range(round(40.0 / CONTROL_DT_S)):
        state = sim.robot_state()
        if until(float(state.position_m[0])):
            break
        error = (yaw_wanted - state.yaw_rad + math.pi) % (2 * math.pi) - math.pi
        sim.set_drive(DRIVE_MPS, float(np.clip(2.0 * error, -0.5, 0.5)))
        sim.step(substeps)
    else:
        raise AssertionError(f"the drive at {heading_deg} deg did not get there in 40 s")
    sim.set_drive(0.0, 0.0)


def _surfaces_touched(sim: Simulation, incline_deg: float) -> set[str]:
    slope_normal_z = math.cos(math.radians(incline_deg))
    return {"ground" if c.normal[2] > (1 + slope_normal_z) / 2 else "slope" for c in sim.robot_contacts()}


def _moved_in_5_s(sim: Simulation) -> float:
    start = sim.robot_state().position_m  # from the brake command: stopping counts too
    sim.step(round(5.0 / sim.physics_dt_s))
    return float(np.linalg.norm(sim.robot_state().position_m - start))


# Where the body centre is braked, in shares of the footprint's half-extent along x past the slope's
# foot: astride the foot (the load on the flipper tips, part on the ground, part on the slope) and on it.
BRAKE_POINTS = {"astride_-0.5": -0.5, "astride_0": 0.0, "astride_+0.5": 0.5, "on_slope_1.5": 1.5}


@pytest.mark.slow  # 40 drives of 2-11 s onto the slope, each with 5 s braked
@pytest.mark.parametrize("incline_deg", [25.0, 30.0])
@pytest.mark.parametrize("heading_deg", [0.0, 15.0, 30.0, 45.0, 60.0])
def test_braked_robot_holds_after_driving_onto_the_slope(
    sim: Simulation, incline_deg: float, heading_deg: float
) -> None:
    # Beyond 60 deg a straight drive, its heading held at up to 0.5 rad/s, turns along the foot of the
    # 30 deg slope and stays on the ground: the next test drives at 75 and 90 deg on the slope.
    heading = math.radians(heading_deg)
    half_length = sim.spec.body_length_m / 2 + sim.spec.flipper_length_m + sim.spec.pulley_radius_m
    reach = half_length * math.cos(heading) + sim.spec.body_width_m / 2 * math.sin(heading)  # half-extent along x
    moved = {}
    for name, share in BRAKE_POINTS.items():
        sim.load_terrain(incline_boxes(math.radians(incline_deg), start_x_m=FOOT_X_M, length_m=8.0, width_m=12.0))
        start_x = FOOT_X_M - reach - 0.15  # on the ground, 15 cm before the foot
        travel = (FOOT_X_M + share * reach - start_x) / math.cos(heading)
        sim.reset_robot((start_x, -travel * math.sin(heading) / 2, None), heading)
        _drive_holding_heading(sim, incline_deg, heading_deg, lambda x, share=share: x >= FOOT_X_M + share * reach)
        touched = _surfaces_touched(sim, incline_deg)
        assert touched == ({"slope"} if share > 1 else {"ground", "slope"}), f"{name}: touches {touched}"
        moved[name] = _moved_in_5_s(sim)
    report = ", ".join(f"{name} {m * 100:.2f} cm" for name, m in moved.items())
    assert max(moved.values()) <= 0.01, f"moved in 5 s braked: {report}"


@pytest.mark.slow  # 14 drives of 2 s on the slope, each with 5 s braked
@pytest.mark.parametrize("incline_deg", [25.0, 30.0])
@pytest.mark.parametrize("heading_deg", [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0])
def test_braked_robot_holds_after_driving_on_the_slope(sim: Simulation, incline_deg: float, heading_deg: float) -> None:
    _settled_on_incline(sim, incline_deg, heading_deg)
    sim.step(round(1.0 / sim.physics_dt_s))  # settled
    start_x = float(sim.robot_state().position_m[0])
    # half a metre along its heading (its x changes by cos(heading) of that; across, drive 2 s)
    run_x = 0.5 * math.cos(math.radians(heading_deg)) * math.cos(math.radians(incline_deg))
    if run_x > 0.05:
        _drive_holding_heading(sim, incline_deg, heading_deg, lambda x: x >= start_x + run_x)
    else:
        sim.set_drive(DRIVE_MPS, 0.0)
        sim.step(round(2.0 / sim.physics_dt_s))
        sim.set_drive(0.0, 0.0)
    moved = _moved_in_5_s(sim)
    assert moved <= 0.01, f"moved {moved * 100:.2f} cm in 5 s braked"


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
