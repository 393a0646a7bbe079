"""Skid-steer turning as a calibrated parameter (issue 12: item 4), judged by driving the robot.

Target: yaw rate / no-slip yaw rate = 1 / chi with the ICR expansion factor chi = 1.5 measured for
skid-steer robots on hard ground (docs/traction.md), 0.67 turning in place; on a radius the ratio
lies between that and 1 (a Coulomb-friction vehicle slips less the wider it turns).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawler_gym.robot import DEFAULT_SPEC
from crawler_gym.sim import Simulation
from crawler_gym.sim.scenarios import CONTROL_DT_S

TARGET_IN_PLACE = 1.0 / 1.5
TOLERANCE = 0.05
RAISED = (0.5, 0.5, 0.5, 0.5)  # only the main tracks on the ground


def _yaw_ratio(sim: Simulation, v_mps: float, omega_radps: float, seconds: float = 5.0) -> tuple[float, float]:
    """(yaw rate / no-slip yaw rate, mean speed of the body centre) after 1 s to get going."""
    sim.load_terrain(np.zeros((0, 10)))
    sim.reset_robot((0.0, 0.0, None), 0.0, RAISED)
    left, right = sim.set_drive(v_mps, omega_radps)
    n = round(CONTROL_DT_S / sim.physics_dt_s)
    sim.step(round(1.0 / sim.physics_dt_s))
    previous = sim.robot_state().yaw_rad
    turned = distance = 0.0
    for _ in range(round(seconds / CONTROL_DT_S)):
        before = sim.robot_state().position_m
        sim.step(n)
        state = sim.robot_state()
        turned += (state.yaw_rad - previous + math.pi) % (2 * math.pi) - math.pi
        previous = state.yaw_rad
        distance += float(np.linalg.norm(state.position_m[:2] - before[:2]))
    no_slip = (right - left) / DEFAULT_SPEC.skid_track_gauge_m
    return turned / seconds / no_slip, distance / seconds


def test_turning_in_place_reaches_the_measured_share_of_the_no_slip_rate(sim: Simulation) -> None:
    ratio, _ = _yaw_ratio(sim, 0.0, 0.6 / DEFAULT_SPEC.skid_track_gauge_m)
    assert abs(ratio - TARGET_IN_PLACE) <= TOLERANCE, f"yaw rate ratio {ratio:.3f}"


@pytest.mark.slow  # three 6 s drives
@pytest.mark.parametrize("v_mps, radius_m", [(0.2, 0.5), (0.3, 1.0), (0.4, 1.0)])
def test_turning_on_a_radius_slips_less_than_in_place(sim: Simulation, v_mps: float, radius_m: float) -> None:
    ratio, speed = _yaw_ratio(sim, v_mps, v_mps / radius_m)
    assert TARGET_IN_PLACE - TOLERANCE <= ratio <= 0.95, f"yaw rate ratio {ratio:.3f}"
    assert speed >= 0.8 * v_mps, f"speed {speed:.3f} m/s for {v_mps} m/s commanded"


def test_load_at_the_pulleys_turns_as_two_point_support() -> None:
    """The same robot with the load left at Bullet's contact points: B^2 / (B^2 + l^2) = 0.39."""
    with Simulation(spec=DEFAULT_SPEC.with_changes(run_pressure_gyration_ratio=1.0)) as pulleys:
        ratio, _ = _yaw_ratio(pulleys, 0.0, 0.6 / DEFAULT_SPEC.skid_track_gauge_m)
    gauge, run = DEFAULT_SPEC.skid_track_gauge_m, DEFAULT_SPEC.body_length_m
    two_point = gauge**2 / (gauge**2 + run**2)
    assert abs(ratio - two_point) <= TOLERANCE, f"yaw rate ratio {ratio:.3f}, two-point support {two_point:.3f}"


def test_a_pressure_beyond_the_run_is_refused() -> None:
    with pytest.raises(ValueError, match="run_pressure_gyration_ratio must be in"):
        DEFAULT_SPEC.with_changes(run_pressure_gyration_ratio=1.2)
