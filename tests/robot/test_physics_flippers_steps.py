"""Flipper joints and step climbing judged by driving the robot (issue 2's acceptance numbers)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawler_gym.robot import DEFAULT_SPEC
from crawler_gym.sim import Simulation
from crawler_gym.sim.scenarios import CONTROL_DT_S, StepClimbSchedule, step_boxes

STEP_X_M = 1.0


def test_flippers_follow_targets_within_the_speed_limit_in_the_air(sim: Simulation) -> None:
    sim.load_terrain(np.zeros((0, 10)))
    sim.reset_robot((0.0, 0.0, 1.0), 0.0)
    sim.client.changeDynamics(sim.robot_id, -1, mass=0.0)  # hold the body still in the air
    target = np.array([1.2, -1.2, 0.6, -0.6])
    sim.set_flipper_targets(target)
    angles = [sim.robot_state().flipper_angles_rad]
    for _ in range(round(2.0 / sim.physics_dt_s)):
        sim.step(1)
        angles.append(sim.robot_state().flipper_angles_rad)
    angles = np.array(angles)
    limit = DEFAULT_SPEC.flipper_max_speed_radps
    window = round(0.25 / sim.physics_dt_s)
    mean_speed = np.abs(angles[window:] - angles[:-window]) / (window * sim.physics_dt_s)
    assert mean_speed.max() <= limit * 1.02
    # the 1.2 rad moves run at the limit: 1.2 s, not much longer
    reached = np.argmax(np.all(np.abs(angles - target) < 0.02, axis=1)) * sim.physics_dt_s
    assert (1.2 - 0.02) / limit <= reached <= 1.2 / limit + 0.3
    np.testing.assert_allclose(angles[-1], target, atol=0.01)


def test_flippers_carry_the_robot_standing_raised(sim: Simulation) -> None:
    sim.load_terrain(np.zeros((0, 10)))
    sim.reset_robot((0.0, 0.0, None), 0.0)
    down = math.radians(-60.0)  # tips down: the four flippers lift the body
    sim.set_flipper_targets((down,) * 4)
    n = round(CONTROL_DT_S / sim.physics_dt_s)
    for _ in range(round(3.0 / CONTROL_DT_S)):
        sim.step(n)
    state = sim.robot_state()
    expected_z = DEFAULT_SPEC.pulley_radius_m + DEFAULT_SPEC.flipper_length_m * math.sin(-down)
    assert state.position_m[2] == pytest.approx(expected_z, abs=0.01)
    np.testing.assert_allclose(state.flipper_angles_rad, down, atol=0.02)
    assert abs(state.pitch_rad) < 0.01 and abs(state.roll_rad) < 0.01
    contacts = sim.robot_body_contacts()
    assert contacts["tracks"] == 0 and contacts["hull"] == 0 and contacts["flippers"] >= 4
    # and it holds there
    sim.step(round(2.0 / sim.physics_dt_s))
    assert sim.robot_state().position_m[2] == pytest.approx(state.position_m[2], abs=0.002)


def _drive_at_step(sim: Simulation, height_m: float, policy, seconds: float = 25.0) -> tuple[bool, float]:
    """Drive head-on at a step face at x = 1 m; returns (climbed, highest body-centre z).

    Climbed: the body centre is a body length past the edge at the step's height plus r, level.
    """
    sim.load_terrain(step_boxes(height_m, start_x_m=STEP_X_M))
    sim.reset_robot((0.0, 0.0, None), 0.0, policy(None))
    sim.set_drive(0.3, 0.0)
    n = round(CONTROL_DT_S / sim.physics_dt_s)
    top = 0.0
    for _ in range(round(seconds / CONTROL_DT_S)):
        state = sim.robot_state()
        top = max(top, float(state.position_m[2]))
        on_top = state.position_m[2] > height_m + DEFAULT_SPEC.pulley_radius_m - 0.02
        if on_top and state.position_m[0] > STEP_X_M + DEFAULT_SPEC.body_length_m and abs(state.pitch_rad) < 0.05:
            return True, top
        sim.set_flipper_targets(policy(state))
        sim.step(n)
    return False, top


def _scripted(height_m: float):
    schedule = StepClimbSchedule(STEP_X_M, height_m)
    return lambda state: schedule.initial() if state is None else schedule(state.position_m, state.pitch_rad)


def _fixed(angles):
    return lambda state: angles


def test_scripted_schedule_climbs_a_30_cm_step(sim: Simulation) -> None:
    climbed, _ = _drive_at_step(sim, 0.30, _scripted(0.30))
    assert climbed


def test_level_flippers_do_not_climb_a_30_cm_step(sim: Simulation) -> None:
    climbed, top = _drive_at_step(sim, 0.30, _fixed((0.0, 0.0, 0.0, 0.0)), seconds=15.0)
    assert not climbed
    assert top < 0.30  # the body never got onto the edge


@pytest.mark.parametrize(
    "name",
    ["scripted", "scripted_steep", "front_raised", "front_vertical", "level", "rear_push"],
)
def test_a_50_cm_step_is_never_climbed(sim: Simulation, name: str) -> None:
    steep = StepClimbSchedule(STEP_X_M, 0.50, approach_rad=1.4, rear_push_rad=-1.2)
    policies = {
        "scripted": _scripted(0.50),
        "scripted_steep": lambda s: steep.initial() if s is None else steep(s.position_m, s.pitch_rad),
        "front_raised": _fixed((0.9, 0.9, 0.0, 0.0)),
        "front_vertical": _fixed((1.5, 1.5, -0.5, -0.5)),
        "level": _fixed((0.0, 0.0, 0.0, 0.0)),
        "rear_push": _fixed((0.9, 0.9, -1.2, -1.2)),
    }
    climbed, _ = _drive_at_step(sim, 0.50, policies[name], seconds=20.0)
    assert not climbed
