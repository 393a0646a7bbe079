"""Simulation wrapper: API contract, terrain replacement, determinism, independence, cleanup."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawler_gym.robot import DEFAULT_SPEC
from crawler_gym.robot.urdf import BODY_LINK, FLIPPER_LINKS, TRACK_LINKS
from crawler_gym.sim import Camera, RobotState, Simulation
from crawler_gym.sim.scenarios import StepClimbSchedule, step_boxes
from crawler_gym.sim.simulation import GRAVITY_MPS2


@pytest.fixture
def sim():
    s = Simulation()
    yield s
    s.close()


def _random_boxes(rng: np.random.Generator, n: int) -> np.ndarray:
    boxes = np.zeros((n, 10))
    boxes[:, 0:2] = rng.uniform(-8, 8, (n, 2))
    boxes[:, 3:6] = rng.uniform(0.05, 0.5, (n, 3))
    boxes[:, 2] = boxes[:, 5]
    yaw = rng.uniform(-math.pi, math.pi, n)
    boxes[:, 8] = np.sin(yaw / 2)
    boxes[:, 9] = np.cos(yaw / 2)
    return boxes


def test_reset_places_the_body_centre(sim: Simulation) -> None:
    sim.reset_robot((1.0, -2.0, 0.3), 0.7, (0.1, -0.2, 0.3, -0.4))
    state = sim.robot_state()
    assert isinstance(state, RobotState)
    np.testing.assert_allclose(state.position_m, [1.0, -2.0, 0.3], atol=1e-9)
    assert state.yaw_rad == pytest.approx(0.7)
    assert state.roll_rad == pytest.approx(0.0, abs=1e-9) and state.pitch_rad == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(state.flipper_angles_rad, [0.1, -0.2, 0.3, -0.4], atol=1e-9)
    np.testing.assert_allclose(state.linear_velocity_mps, 0.0, atol=1e-12)
    assert state.quaternion_xyzw.shape == (4,) and state.flipper_speeds_radps.shape == (4,)
    # z None: resting on the ground plane (track bottoms at z = 0)
    sim.reset_robot((0.0, 0.0, None))
    assert sim.robot_state().position_m[2] == pytest.approx(DEFAULT_SPEC.pulley_radius_m)


def test_load_terrain_replaces_without_growing(sim: Simulation) -> None:
    """(Its speed is measured by `crawler-gym bench --sections terrain`, not asserted here.)"""
    rng = np.random.default_rng(3)
    sim.load_terrain(_random_boxes(rng, 100), rng.random(100) < 0.3)
    bodies = sim.num_bodies
    for _ in range(3):
        sim.load_terrain(_random_boxes(rng, 100), rng.random(100) < 0.3)
        sim.reset_robot((0.0, 0.0, 2.0))
        sim.step(2)
        assert sim.num_bodies == bodies
    sim.load_terrain(np.zeros((0, 10)))
    assert sim.num_bodies == bodies - 1  # only the terrain body went away


@pytest.mark.parametrize(
    "boxes, is_wall, match",
    [
        (np.zeros((2, 9)), None, "shape"),
        (np.array([[0, 0, 0, 1, 1, 0, 0, 0, 0, 1.0]]), None, "half-extents"),
        (np.array([[0, 0, 0, 1, 1, 1, 0, 0, 0, 2.0]]), None, "unit"),
        (np.array([[0, 0, 0, 1, 1, 1, 0, 0, 0, 1.0]]), np.zeros(2, bool), "is_wall"),
        (np.array([[np.nan, 0, 0, 1, 1, 1, 0, 0, 0, 1.0]]), None, "finite"),
    ],
)
def test_load_terrain_rejects_bad_boxes(sim: Simulation, boxes, is_wall, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        sim.load_terrain(boxes, is_wall)


def test_bad_commands_are_rejected(sim: Simulation) -> None:
    with pytest.raises(ValueError, match="flipper angles"):
        sim.set_flipper_targets((0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="finite"):
        sim.set_belt_speeds(math.nan, 0.0)
    with pytest.raises(ValueError, match="n_substeps"):
        sim.step(0)
    with pytest.raises(ValueError, match="unit quaternion"):
        sim.reset_robot((0, 0, 0.1), orientation_xyzw=(0, 0, 0, 0))
    with pytest.raises(ValueError, match="physics_dt_s"):
        Simulation(physics_dt_s=0.0)


def test_commands_are_clipped_to_the_spec(sim: Simulation) -> None:
    sim.set_belt_speeds(5.0, -5.0)
    vmax = DEFAULT_SPEC.belt_max_speed_mps
    assert sim.belt_speeds_mps == (vmax, -vmax)
    sim.set_flipper_targets((3.0, -3.0, 0.5, 0.0))
    np.testing.assert_allclose(
        sim.flipper_targets_rad, [DEFAULT_SPEC.flipper_max_rad, DEFAULT_SPEC.flipper_min_rad, 0.5, 0.0]
    )
    left, right = sim.set_drive(0.3, 0.0)
    assert (left, right) == pytest.approx((0.3, 0.3))


def _episode(sim: Simulation, heading: float) -> np.ndarray:
    """A short climb of a 0.3 m step with the scripted schedule; returns the state history."""
    sim.load_terrain(step_boxes(0.3, start_x_m=1.0))
    schedule = StepClimbSchedule(1.0, 0.3)
    sim.reset_robot((0.0, 0.0, None), heading, schedule.initial())
    sim.set_drive(0.3, 0.05 * heading)
    rows = []
    for _ in range(60):
        state = sim.robot_state()
        sim.set_flipper_targets(schedule(state.position_m, state.pitch_rad))
        sim.step(6)
        rows.append(
            np.concatenate(
                [
                    state.position_m,
                    state.quaternion_xyzw,
                    state.linear_velocity_mps,
                    state.angular_velocity_radps,
                    state.flipper_angles_rad,
                ]
            )
        )
    return np.array(rows)


def test_same_inputs_give_bit_identical_states_whatever_ran_before() -> None:
    with Simulation() as a, Simulation() as b:
        reference = _episode(a, 0.0)
        _episode(b, 0.3)  # a different history in b
        again = _episode(b, 0.0)
        assert np.array_equal(reference, again)
        assert np.array_equal(reference, _episode(a, 0.0))


def test_eight_interleaved_instances_match_solo_runs() -> None:
    headings = np.linspace(-0.3, 0.3, 8)
    with Simulation() as solo:
        expected = [_episode(solo, h)[-1] for h in headings]
    sims = [Simulation() for _ in headings]
    try:
        schedules = [StepClimbSchedule(1.0, 0.3) for _ in sims]
        for s, h, sch in zip(sims, headings, schedules):
            s.load_terrain(step_boxes(0.3, start_x_m=1.0))
            s.reset_robot((0.0, 0.0, None), h, sch.initial())
            s.set_drive(0.3, 0.05 * h)
        last = [None] * len(sims)
        for _ in range(60):
            for i, (s, sch) in enumerate(zip(sims, schedules)):
                state = s.robot_state()
                s.set_flipper_targets(sch(state.position_m, state.pitch_rad))
                s.step(6)
                last[i] = np.concatenate(
                    [
                        state.position_m,
                        state.quaternion_xyzw,
                        state.linear_velocity_mps,
                        state.angular_velocity_radps,
                        state.flipper_angles_rad,
                    ]
                )
        for got, want in zip(last, expected):
            assert np.array_equal(got, want)
    finally:
        for s in sims:
            s.close()


def test_close_is_idempotent_and_final() -> None:
    s = Simulation()
    s.close()
    s.close()
    with pytest.raises(RuntimeError, match="closed"):
        s.step(1)


def test_render_rgb_follows_the_robot(sim: Simulation) -> None:
    sim.reset_robot((3.0, 2.0, None), 1.0)
    image = sim.render_rgb(64, 48)
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8
    assert image.std() > 5.0  # not a blank frame: robot and ground differ


def test_render_rgb_camera_arguments_move_the_view(sim: Simulation) -> None:
    sim.reset_robot((0.0, 0.0, None))
    behind = sim.render_rgb(64, 48, Camera(yaw_offset_deg=0.0, pitch_deg=-12.0, distance_m=1.9, fov_deg=50.0))
    side = sim.render_rgb(64, 48, Camera(yaw_offset_deg=-90.0, pitch_deg=-12.0, distance_m=1.9, fov_deg=50.0))
    sky = sim.render_rgb(64, 48, Camera(target_m=(0.0, 0.0, 30.0), pitch_deg=10.0))
    assert behind.shape == side.shape == (48, 64, 3)
    assert np.abs(behind.astype(int) - side.astype(int)).mean() > 1.0  # another side of the robot
    assert sky.std() < behind.std()  # nothing but the background above the robot
    with pytest.raises(ValueError, match="target_m"):
        Camera(target_m=(0.0, 1.0))
    with pytest.raises(ValueError, match="fov_deg"):
        Camera(fov_deg=0.0)


def test_contact_forces_by_link_carry_the_weight_at_rest(sim: Simulation) -> None:
    sim.reset_robot((0.0, 0.0, None))
    sim.step(240)  # 2 s: settled on the belts' pulleys
    forces = sim.contact_forces_by_link()
    assert set(forces) <= {BODY_LINK, *TRACK_LINKS, *FLIPPER_LINKS}
    assert set(TRACK_LINKS) <= set(forces)  # level flippers on level ground: the tracks carry it
    total = np.sum(list(forces.values()), axis=0)
    assert total[2] == pytest.approx(DEFAULT_SPEC.total_mass_kg * GRAVITY_MPS2, rel=0.01)
    np.testing.assert_allclose(total[:2], 0.0, atol=1e-6)  # flat ground: every normal is vertical
    contacts = sim.robot_contacts()
    assert all(c.normal_force_n >= 0.0 and not c.on_wall for c in contacts)
    np.testing.assert_allclose([c.position_m[2] for c in contacts], 0.0, atol=0.01)  # on the ground plane
    assert sum(c.normal_force_n for c in contacts) == pytest.approx(total[2])


def test_flipper_wall_contacts_counts_flippers_touching_walls(sim: Simulation) -> None:
    outer_y = DEFAULT_SPEC.full_width_m / 2
    wall = np.array([[0.0, outer_y - 0.004 + 0.05, 0.3, 1.0, 0.05, 0.3, 0, 0, 0, 1.0]])  # 4 mm into the left flippers
    sim.load_terrain(wall, np.array([True]))
    sim.reset_robot((0.0, 0.0, None))
    sim.step(1)
    assert sim.flipper_wall_contacts() == 2
    assert sim.robot_body_contacts()["walls"] >= 2
    assert {c.link for c in sim.robot_contacts() if c.on_wall} == {FLIPPER_LINKS[0], FLIPPER_LINKS[2]}
    sim.load_terrain(wall, np.array([False]))
    sim.reset_robot((0.0, 0.0, None))
    sim.step(1)
    assert sim.flipper_wall_contacts() == 0
    # the main tracks are inboard of the flippers: a wall 4 mm clear of the flippers is not touched
    clear = wall.copy()
    clear[0, 1] += 0.008
    sim.load_terrain(clear, np.array([True]))
    sim.reset_robot((0.0, 0.0, None))
    sim.step(1)
    assert sim.robot_body_contacts()["walls"] == 0


def test_timers_split_bullet_and_belt_time(sim: Simulation) -> None:
    sim.reset_robot((0.0, 0.0, None))
    sim.set_drive(0.3, 0.0)
    sim.timers.reset()
    sim.step(12)
    assert sim.timers.substeps == 12
    assert sim.timers.bullet_s > 0 and sim.timers.belt_s > 0
