"""Belt traction judged by driving the robot (issue 2's acceptance numbers)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawler_gym.robot import DEFAULT_SPEC
from crawler_gym.sim import Simulation
from crawler_gym.sim.scenarios import CONTROL_DT_S, incline_boxes, pose_on_incline


def _run(sim: Simulation, seconds: float) -> None:
    n = round(CONTROL_DT_S / sim.physics_dt_s)
    for _ in range(round(seconds / CONTROL_DT_S)):
        sim.step(n)


def test_flat_ground_speed_and_straightness(sim: Simulation) -> None:
    sim.load_terrain(np.zeros((0, 10)))
    sim.reset_robot((0.0, 0.0, None), 0.0)
    sim.set_drive(0.3, 0.0)
    start = sim.robot_state().position_m
    _run(sim, 5.0)
    moved = sim.robot_state().position_m - start
    mean_speed = moved[0] / 5.0
    assert abs(mean_speed - 0.3) <= 0.03, f"mean speed {mean_speed:.4f} m/s"
    while moved[0] < 1.5:
        sim.step(1)
        moved = sim.robot_state().position_m - start
    assert abs(moved[1]) <= 0.03, f"lateral drift {moved[1]:.4f} m over {moved[0]:.2f} m"


@pytest.mark.parametrize("heading_rad", [0.0, math.radians(30.0)])
def test_straight_drive_does_not_drift_at_any_heading(sim: Simulation, heading_rad: float) -> None:
    sim.load_terrain(np.zeros((0, 10)))
    sim.reset_robot((0.0, 0.0, None), heading_rad)
    sim.set_drive(0.3, 0.0)
    start = sim.robot_state().position_m
    _run(sim, 5.0)
    d = (sim.robot_state().position_m - start)[:2]
    lateral = -d[0] * math.sin(heading_rad) + d[1] * math.cos(heading_rad)
    assert abs(lateral) <= 0.03


def test_turn_in_place(sim: Simulation) -> None:
    """Belts at -0.3 / +0.3 m/s with all flippers raised 0.5 rad (only the main tracks and the
    flippers' joint pulleys on the ground)."""
    sim.load_terrain(np.zeros((0, 10)))
    sim.reset_robot((0.0, 0.0, None), 0.0, (0.5, 0.5, 0.5, 0.5))
    sim.set_belt_speeds(-0.3, 0.3)
    no_slip_rate = 0.6 / DEFAULT_SPEC.skid_track_gauge_m
    n = round(CONTROL_DT_S / sim.physics_dt_s)
    turned, previous, elapsed, drift = 0.0, 0.0, 0.0, 0.0
    while turned < 2 * math.pi and elapsed < 40.0:
        sim.step(n)
        elapsed += CONTROL_DT_S
        state = sim.robot_state()
        turned += (state.yaw_rad - previous + math.pi) % (2 * math.pi) - math.pi
        previous = state.yaw_rad
        drift = max(drift, float(np.linalg.norm(state.position_m[:2])))
    ratio = turned / elapsed / no_slip_rate
    assert turned >= 2 * math.pi, f"turned only {math.degrees(turned):.0f} deg in {elapsed:.0f} s"
    assert 0.3 <= ratio <= 1.0, f"yaw rate ratio {ratio:.3f}"
    assert drift <= 0.10, f"centre drift {drift:.3f} m"


def test_at_rest_on_flat_ground(sim: Simulation) -> None:
    sim.load_terrain(np.zeros((0, 10)))
    sim.reset_robot((0.0, 0.0, None), 0.0)
    sim.set_drive(0.0, 0.0)
    start = sim.robot_state().position_m
    n = round(CONTROL_DT_S / sim.physics_dt_s)
    max_rate = 0.0
    for _ in range(round(10.0 / CONTROL_DT_S)):
        sim.step(n)
        max_rate = max(max_rate, float(np.linalg.norm(sim.robot_state().angular_velocity_radps)))
    assert np.linalg.norm(sim.robot_state().position_m - start) < 0.001
    assert max_rate < 0.01


@pytest.mark.parametrize("heading_rad", [0.0, math.pi / 2, math.pi], ids=["uphill", "sideways", "downhill"])
def test_stopped_belts_hold_on_25_degrees(sim: Simulation, heading_rad: float) -> None:
    incline = math.radians(25.0)
    sim.load_terrain(incline_boxes(incline))
    position, quaternion = pose_on_incline(incline, 2.5, heading_rad)
    sim.reset_robot(position, 0.0, (0.0, 0.0, 0.0, 0.0), orientation_xyzw=quaternion)
    sim.set_drive(0.0, 0.0)
    start = sim.robot_state().position_m
    _run(sim, 5.0)
    slid = float(np.linalg.norm(sim.robot_state().position_m - start))
    assert slid <= 0.01, f"slid {slid * 100:.2f} cm"


def _climb(sim: Simulation, incline_deg: float, flippers: tuple[float, ...], seconds: float = 15.0) -> float:
    """Drive at 0.3 m/s into an incline that starts at x = 1 m; returns the greatest distance the
    body centre got up the slope (metres along it)."""
    incline = math.radians(incline_deg)
    sim.load_terrain(incline_boxes(incline, start_x_m=1.0, length_m=6.0))
    sim.reset_robot((0.0, 0.0, None), 0.0, flippers)
    sim.set_drive(0.3, 0.0)
    n = round(CONTROL_DT_S / sim.physics_dt_s)
    best = -math.inf
    for _ in range(round(seconds / CONTROL_DT_S)):
        sim.step(n)
        p = sim.robot_state().position_m
        best = max(best, (p[0] - 1.0) * math.cos(incline) + (p[2] - DEFAULT_SPEC.pulley_radius_m) * math.sin(incline))
    return best


def test_climbs_30_degrees(sim: Simulation) -> None:
    assert _climb(sim, 30.0, (0.0, 0.0, 0.0, 0.0)) >= 2.0  # more than three body lengths up


@pytest.mark.parametrize("flippers", [(0.0, 0.0, 0.0, 0.0), (0.6, 0.6, 0.0, 0.0), (0.6, 0.6, -0.4, -0.4)])
def test_does_not_climb_45_degrees(sim: Simulation, flippers: tuple[float, ...]) -> None:
    # The front gets onto the foot of the slope, but the robot is never wholly on it: that would
    # put its centre half its full length up the slope.
    assert _climb(sim, 45.0, flippers) <= DEFAULT_SPEC.full_length_m / 2


def test_motor_force_limit_sets_the_acceleration() -> None:
    """From rest towards full speed the belts slip; with a weak motor the push is its limit."""
    from crawler_gym.robot import BeltParams

    limit_n = 40.0
    with Simulation(belt=BeltParams(max_force_n=limit_n)) as weak:
        weak.reset_robot((0.0, 0.0, None), 0.0, (0.0, 0.0, 0.0, 0.0))
        weak.set_drive(DEFAULT_SPEC.belt_max_speed_mps, 0.0)
        weak.step(2)  # the first substep has no normal forces yet (they lag one substep)
        v0 = weak.robot_state().linear_velocity_mps[0]
        weak.step(10)
        acceleration = (weak.robot_state().linear_velocity_mps[0] - v0) / (10 * weak.physics_dt_s)
    expected = 2 * limit_n / DEFAULT_SPEC.total_mass_kg
    assert acceleration == pytest.approx(expected, rel=0.02), f"acceleration {acceleration:.3f} m/s^2"
    # the unlimited motor is friction-limited instead: mu g
    with Simulation() as strong:
        strong.reset_robot((0.0, 0.0, None), 0.0, (0.0, 0.0, 0.0, 0.0))
        strong.set_drive(DEFAULT_SPEC.belt_max_speed_mps, 0.0)
        strong.step(2)
        v0 = strong.robot_state().linear_velocity_mps[0]
        strong.step(3)
        acceleration = (strong.robot_state().linear_velocity_mps[0] - v0) / (3 * strong.physics_dt_s)
    assert acceleration == pytest.approx(DEFAULT_SPEC.belt_friction * 9.81, rel=0.05)
