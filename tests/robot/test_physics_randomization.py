"""Domain-randomised physics judged by simulation (issue 12, item 6): the drawn friction decides
whether a flipper tip holds on a riser face, and a drawn mass is what the ground carries."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawler_gym.robot import DEFAULT_SPEC
from crawler_gym.robot.dynamics import RobotDynamics
from crawler_gym.sim import Simulation
from crawler_gym.sim.scenarios import CONTROL_DT_S, step_boxes

RISER_X_M = 1.0


def _drive_into_riser(friction_scale: float, seconds: float = 5.0) -> tuple[float, float, float]:
    """Drive at 0.2 m/s into a 0.30 m riser approached at 45 deg, front flippers raised 0.6 rad so
    that the leading tip meets the face 5 cm below its edge. Its push has as much component along
    the face as against it: the tip holds if mu_s >= tan 45 = 1. Returns the final body-centre
    height and heading (deg), and how far the tip slid along the face in its first second there."""
    with Simulation() as sim:
        sim.set_robot_dynamics(RobotDynamics(friction_scale=friction_scale))
        sim.load_terrain(step_boxes(0.30, start_x_m=RISER_X_M))
        sim.reset_robot((0.2, 0.0, None), math.radians(45.0), (0.6, 0.6, 0.0, 0.0))
        sim.set_drive(0.2, 0.0)
        onset_y = slid = None
        for step in range(round(seconds / CONTROL_DT_S)):
            sim.step(round(CONTROL_DT_S / sim.physics_dt_s))
            tips = [
                c.position_m[1]
                for c in sim.robot_contacts()
                if c.link.startswith("flipper_front") and c.normal[0] < -0.9
            ]
            if tips and onset_y is None:
                onset_y, onset_step = tips[0], step
            elif onset_y is not None and slid is None and step - onset_step == round(1.0 / CONTROL_DT_S):
                slid = tips[0] - onset_y if tips else 0.0  # no contact left: the tip went up the face
        state = sim.robot_state()
        assert onset_y is not None, "the flipper tip never reached the riser face"
        return float(state.position_m[2]), math.degrees(state.yaw_rad), float(slid)


@pytest.mark.slow  # two 5 s drives
def test_flipper_tip_on_a_riser_holds_at_45_degrees_with_mu_1_and_slides_with_mu_0_6() -> None:
    z, heading, slid = _drive_into_riser(1.0)  # mu_s 1.0, mu_k 0.8: the nominal rubber
    assert z > 0.20, f"held tip: the robot climbs (body centre at {z:.3f} m)"
    assert abs(heading - 45.0) < 10.0, f"heading {heading:.1f} deg"
    assert abs(slid) < 0.03, f"the tip slid {slid:.3f} m along the face"
    z, heading, slid = _drive_into_riser(0.6)  # mu_s 0.6, mu_k 0.48: a wet floor
    assert z < 0.10, f"the robot stays on the ground (body centre at {z:.3f} m)"
    assert slid > 0.10, f"the tip slid only {slid:.3f} m along the face"
    assert heading > 60.0, f"sliding, the robot turns along the face: heading {heading:.1f} deg"


@pytest.mark.parametrize("body_mass_scale, flipper_mass_scale", [(1.0, 1.0), (1.5, 1.0), (0.7, 1.6)])
def test_drawn_masses_are_what_the_ground_carries(body_mass_scale: float, flipper_mass_scale: float) -> None:
    dynamics = RobotDynamics(body_mass_scale=body_mass_scale, flipper_mass_scale=flipper_mass_scale)
    with Simulation() as sim:
        sim.set_robot_dynamics(dynamics)
        sim.load_terrain(np.zeros((0, 10)))
        sim.reset_robot((0.0, 0.0, None), 0.0)
        sim.step(240)  # 2 s at rest
        carried = sum(f[2] for f in sim.contact_forces_by_link().values())
    mass = DEFAULT_SPEC.body_mass_kg * body_mass_scale + 4 * DEFAULT_SPEC.flipper_mass_kg * flipper_mass_scale
    assert carried == pytest.approx(mass * 9.81, rel=0.01)


def test_centre_of_mass_offset_moves_the_load_between_front_and_rear() -> None:
    """A forward offset loads the front half: the moment of the ground's normal forces about the
    body centre, divided by the weight, is the centre of mass's x."""

    def load_centre_x(offset_x_m: float) -> float:
        with Simulation() as sim:
            sim.set_robot_dynamics(RobotDynamics(com_offset_m=(offset_x_m, 0.0, 0.0)))
            sim.load_terrain(np.zeros((0, 10)))
            sim.reset_robot((0.0, 0.0, None), 0.0)
            sim.step(240)
            contacts = sim.robot_contacts()
            weight = sum(c.normal_force_n * c.normal[2] for c in contacts)
            return sum(c.normal_force_n * c.normal[2] * c.position_m[0] for c in contacts) / weight

    nominal = load_centre_x(0.0)
    moved = load_centre_x(0.015)
    # com_offset_m moves the body's centre of mass (its 22 kg: the URDF moves the base link's 16 kg
    # by 22/16 of it, the tracks stay); the flippers' 6 kg stay where they are, so the robot's centre
    # of mass, which the load centre measures, moves 22/28 of it: 1.18 cm, not the full 1.5 cm
    assert moved - nominal == pytest.approx(0.015 * DEFAULT_SPEC.body_mass_kg / DEFAULT_SPEC.total_mass_kg, abs=0.002)


def test_a_moved_centre_of_mass_does_not_move_the_reported_body_centre() -> None:
    """Bullet reports the base at its inertial origin, which the offset moves (by 22/16 of it); the
    simulation subtracts the moved origin, so the body centre and its velocity stay the body's."""

    def rest_and_drive(offset: tuple[float, float, float]) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
        with Simulation() as sim:
            sim.set_robot_dynamics(RobotDynamics(com_offset_m=offset))
            sim.load_terrain(np.zeros((0, 10)))
            sim.reset_robot((0.0, 0.0, None), 0.0)
            sim.step(240)
            rest = sim.robot_state()
            sim.set_drive(0.3, 0.0)
            sim.step(120)
            before = sim.robot_state().position_m
            sim.step(1)
            after = sim.robot_state()
            return (
                rest.position_m,
                rest.pitch_rad,
                after.linear_velocity_mps,
                (after.position_m - before) / sim.physics_dt_s,
            )

    nominal, _, _, _ = rest_and_drive((0.0, 0.0, 0.0))
    position, pitch, velocity, moved_per_s = rest_and_drive((0.03, 0.01, 0.003))  # the bounds' corner
    np.testing.assert_allclose(position, nominal, atol=1e-6)
    assert position[2] == pytest.approx(DEFAULT_SPEC.pulley_radius_m, abs=1e-3)  # resting on the tracks
    assert abs(pitch) < 1e-4
    np.testing.assert_allclose(velocity, moved_per_s, atol=0.01)
    assert velocity[0] == pytest.approx(0.3, abs=0.02)
