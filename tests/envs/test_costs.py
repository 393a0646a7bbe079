"""The cost keys of info (envs/costs.py), checked by driving the simulated robot."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401
from crawler_gym.contract import CONTROL_DT_S, PATCH_GRID
from crawler_gym.envs.costs import FootprintPlane
from crawler_gym.robot import DEFAULT_SPEC
from crawler_gym.terrain.elevation import ElevationMap

ACCUMULATED = (
    "flipper_energy_j",
    "flipper_collisions",
    "flipper_wall_contact_s",
    "distance_driven_m",
    "max_abs_roll_over_terrain_rad",
    "rms_roll_over_terrain_rad",
    "max_abs_pitch_over_terrain_rad",
    "rms_pitch_over_terrain_rad",
    "rms_angular_rate_radps",
    "rms_flipper_jerk_radps3",
)
FLAT = {"incline_deg": 0.0, "approach_deg": 0.0}


def _full(*, v: float = 0.0, omega: float = 0.0, flippers=(0.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    return np.array([*flippers, v, omega], dtype=np.float32)


def _sum_of_squares(rms: float, samples: int, per_sample: int = 1) -> float:
    """Undo an RMS over ``samples`` control steps, to take the RMS over a window of them."""
    return rms * rms * samples * per_sample


def test_a_robot_at_rest_costs_nothing_and_reset_starts_from_zero() -> None:
    env = gym.make("CrawlerSlope-v0", control="full", terrain=FLAT)
    _, info = env.reset(seed=0)
    assert all(info[key] == 0 for key in ACCUMULATED)
    for _ in range(40):
        _, _, _, _, info = env.step(_full())
    env.close()
    assert info["time_s"] == pytest.approx(2.0)
    assert info["flipper_energy_j"] < 1e-3
    assert info["distance_driven_m"] < 1e-3 and info["progress_m"] < 1e-3
    assert info["rms_angular_rate_radps"] < 1e-3
    assert info["rms_flipper_jerk_radps3"] < 1e-3
    assert info["max_abs_roll_over_terrain_rad"] < 1e-3 and info["max_abs_pitch_over_terrain_rad"] < 1e-3
    assert info["flipper_wall_contact_s"] == 0.0 and info["flipper_collisions"] == 0


def test_a_flipper_waving_in_free_air_has_the_jerk_of_its_sine_wave() -> None:
    """Front-left flipper at 0.9 + 0.4 sin(2 pi 0.25 t) rad, the others held at 0.9 rad (tips up,
    clear of the ground): the jerk of a sine of amplitude A at omega is A omega^3 sin(...), RMS
    A omega^3 / sqrt(2) = 1.10 rad/s^3 for that flipper and 0 for the held ones."""
    env = gym.make("CrawlerSlope-v0", control="full", terrain=FLAT, stuck_time_s=100.0)
    env.reset(seed=0)
    hold_rad, amplitude_rad, omega = 0.9, 0.4, 2 * math.pi * 0.25
    to_action = 1.0 / DEFAULT_SPEC.flipper_max_rad  # absolute mode: target = a * 90 deg
    sums, energies = {}, {}
    for k in range(1, 201):
        # 2 s to raise the flippers and settle, then the wave
        wave = amplitude_rad * math.sin(omega * (k - 40) * CONTROL_DT_S) if k > 40 else 0.0
        flippers = np.array([hold_rad + wave, hold_rad, hold_rad, hold_rad]) * to_action
        _, _, terminated, truncated, info = env.step(_full(flippers=flippers))
        assert not (terminated or truncated)
        sums[k] = _sum_of_squares(info["rms_flipper_jerk_radps3"], k, per_sample=4)
        energies[k] = info["flipper_energy_j"]
    env.close()
    expected = amplitude_rad * omega**3 / math.sqrt(2)
    steps = 200 - 60  # from 1 s into the wave, past the start of the motion
    assert math.sqrt((sums[200] - sums[60]) / steps) == pytest.approx(expected, rel=0.05)
    assert sums[40] - sums[30] == pytest.approx(0.0, abs=1e-6)  # held: no jerk
    assert energies[200] - energies[60] > 0.5  # the motor works against the flipper's weight and friction
    assert info["rms_angular_rate_radps"] < 0.05  # the body hardly moves


def test_wall_contact_time_grows_with_the_time_pressed_and_events_do_not() -> None:
    """Turning in place in a 0.9 m corridor: the level flippers (1.19 m tip to tip) hit both walls and
    stay pressed there while the belts keep turning."""
    terrain = {"width_m": 0.9, "num_turns": 0, "step_height_m": 0.0}
    env = gym.make("CrawlerCorridor-v0", control="full", terrain=terrain, stuck_time_s=100.0)
    _, info = env.reset(seed=1)
    assert info["flipper_wall_contact_s"] == 0.0
    contact_s, events = {}, {}
    for k in range(1, 121):
        _, _, terminated, _, info = env.step(_full(omega=0.5))
        assert not terminated
        contact_s[k], events[k] = info["flipper_wall_contact_s"], info["flipper_collisions"]
    env.close()
    first = min(k for k in contact_s if contact_s[k] > 0)
    assert first < 20  # 1 s: the flippers reach the walls before turning 0.5 rad
    for pressed in (40, 80, 120):  # every period after the first touch counts
        assert contact_s[pressed] == pytest.approx((pressed - first + 1) * CONTROL_DT_S, abs=CONTROL_DT_S)
    assert contact_s[120] - contact_s[40] == pytest.approx(80 * CONTROL_DT_S)
    assert events[40] >= 1 and events[120] == events[40]  # pressed, not struck again


def test_distance_driven_is_the_path_length_and_progress_m_the_course_metres() -> None:
    env = gym.make("CrawlerSlope-v0", control="full", terrain=FLAT)
    _, info = env.reset(seed=0)
    start = np.array(info["base_position_m"][:2])
    for _ in range(40):  # 2 s straight along the course at half the belt speed (0.3 m/s)
        _, _, _, _, info = env.step(_full(v=0.5))
    straight = np.linalg.norm(np.array(info["base_position_m"][:2]) - start)
    assert straight == pytest.approx(0.6, rel=0.1)
    assert info["distance_driven_m"] == pytest.approx(straight, rel=1e-3)  # a straight line
    assert info["progress_m"] == pytest.approx(straight, abs=0.01)  # along the course
    course_m = env.unwrapped.terrain.course_length_m
    assert info["progress"] == pytest.approx(info["progress_m"] / course_m)

    _, info = env.reset(seed=0)
    yaw0 = info["yaw_rad"]
    for _ in range(60):  # 3 s on an arc
        _, _, _, _, info = env.step(_full(v=0.5, omega=0.1))
    turned = info["yaw_rad"] - yaw0
    chord = np.linalg.norm(np.array(info["base_position_m"][:2]) - start)
    assert turned > 0.3
    # a circular arc is longer than its chord by (theta / 2) / sin(theta / 2)
    assert info["distance_driven_m"] == pytest.approx(chord * (turned / 2) / math.sin(turned / 2), rel=0.01)
    env.close()


def test_the_angular_rate_rms_of_a_steady_turn_is_its_yaw_rate() -> None:
    env = gym.make("CrawlerSlope-v0", control="full", terrain=FLAT)
    _, info = env.reset(seed=0)
    yaw0 = info["yaw_rad"]
    for _ in range(60):
        _, _, _, _, info = env.step(_full(omega=0.5))
    env.close()
    mean_rate = (info["yaw_rad"] - yaw0) / info["time_s"]
    assert mean_rate > 0.4
    assert info["rms_angular_rate_radps"] == pytest.approx(mean_rate, rel=0.1)
    assert info["distance_driven_m"] < 0.2  # the body centre stays near its place while turning


def test_on_a_slope_the_attitude_beyond_the_terrain_stays_small() -> None:
    """Head-on up a 20 deg incline with the flippers level: the body pitches 20 deg, the terrain
    under it too, and only the transitions at the slope's foot leave a few degrees between them."""
    env = gym.make("CrawlerSlope-v0", terrain={"incline_deg": 20.0, "approach_deg": 0.0, "start_distance_m": 0.5})
    env.reset(seed=1)
    pitches, on_slope = [], []
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        pitches.append(info["pitch_rad"])
        if abs(info["terrain_pitch_rad"] + math.radians(20.0)) < 1e-3:
            on_slope.append(info["pitch_rad"] - info["terrain_pitch_rad"])
    env.close()
    assert info["termination_reason"] == "goal"
    assert min(pitches) < math.radians(-19.0)  # nose up the incline (pitch + = nose down)
    assert len(on_slope) > 50  # the fit finds the incline once the tracks are on it...
    # ...while the level rear flippers, 0.29 m behind the tracks, still rest on the flat ground
    # and hold the body a few degrees flatter; once they are up too, the body lies on the incline.
    assert np.max(np.abs(on_slope)) < math.radians(4.0)
    assert np.max(np.abs(on_slope[len(on_slope) // 2 :])) < math.radians(0.5)
    assert info["max_abs_pitch_over_terrain_rad"] < math.radians(7.0)
    assert info["rms_pitch_over_terrain_rad"] < math.radians(2.5)
    assert info["max_abs_roll_over_terrain_rad"] < math.radians(1.0)


def _patch(height, yaw_rad: float = 0.0, centre_xy_m=(0.3, -0.2)) -> np.ndarray:
    """The observation patch (heights relative to nothing) of a world terrain ``height(x, y)``."""
    xs = np.arange(-3.0, 3.0001, 0.02)
    x, y = np.meshgrid(xs, xs, indexing="xy")  # rows along y, as ElevationMap
    elevation = ElevationMap(
        heights_m=height(x, y).astype(np.float32), origin_xy_m=np.array([-3.0, -3.0]), resolution_m=0.02
    )
    cells = PATCH_GRID.cell_centres_base()
    return elevation.sample_rotated_grid(np.asarray(centre_xy_m), yaw_rad, cells[:, 0, 0], cells[0, :, 1])


@pytest.mark.parametrize("yaw_deg", [0.0, 30.0, 135.0])
def test_the_footprint_plane_has_the_attitude_of_a_body_lying_on_it(yaw_deg: float) -> None:
    """World gradient (0.2, -0.1) seen from heading yaw: forward slope b, left slope c; a body lying
    on the plane has pitch -atan(b) and roll atan(c / sqrt(1 + b^2)) (PyBullet's angles)."""
    gx, gy = 0.2, -0.1
    yaw = math.radians(yaw_deg)
    b = gx * math.cos(yaw) + gy * math.sin(yaw)
    c = -gx * math.sin(yaw) + gy * math.cos(yaw)
    roll, pitch = FootprintPlane(DEFAULT_SPEC).roll_pitch_rad(_patch(lambda x, y: 0.5 + gx * x + gy * y, yaw))
    assert pitch == pytest.approx(-math.atan(b), abs=1e-5)
    assert roll == pytest.approx(math.atan(c / math.sqrt(1 + b * b)), abs=1e-5)


@pytest.mark.parametrize("edge_x_m", [0.0, 0.1, -0.2])
def test_the_footprint_plane_over_a_step_edge_is_the_documented_ramp(edge_x_m: float) -> None:
    """A 0.30 m step up at e from the footprint's centre: slope 1.5 h / L (1 - (2 e / L)^2) with L the
    0.64 m of cells along it (the continuous least-squares line; the 16 cells give it within 1.5 deg)."""
    height_m, length_m = 0.30, 0.64
    roll, pitch = FootprintPlane(DEFAULT_SPEC).roll_pitch_rad(
        _patch(lambda x, y: np.where(x > edge_x_m, height_m, 0.0), centre_xy_m=(0.0, 0.0))
    )
    expected = math.atan(1.5 * height_m / length_m * (1 - (2 * edge_x_m / length_m) ** 2))
    assert math.degrees(-pitch) == pytest.approx(math.degrees(expected), abs=1.5)
    assert roll == pytest.approx(0.0, abs=1e-9)


def test_a_robot_too_big_for_the_patch_is_refused() -> None:
    with pytest.raises(ValueError, match="footprint.*does not fit"):
        FootprintPlane(DEFAULT_SPEC.with_changes(body_length_m=2.5))


def test_costs_are_deterministic() -> None:
    def run() -> list[float]:
        env = gym.make("CrawlerStep-v0", difficulty=0.6)
        env.action_space.seed(3)
        _, info = env.reset(seed=3)
        for _ in range(60):
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            if terminated or truncated:
                break
        env.close()
        return [info[key] for key in (*ACCUMULATED, "progress_m", "terrain_roll_rad", "terrain_pitch_rad")]

    first = run()
    assert first == run()
    assert first[ACCUMULATED.index("rms_flipper_jerk_radps3")] > 0  # random flipper targets
