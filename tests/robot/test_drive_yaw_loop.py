"""The drive's inner yaw-rate loop (issue 13, item 1), judged by driving the robot on flat ground.

The body's measured yaw rate (heading change over each 1 s window, after 2 s to settle) must
stay within 10 % of the yaw rate asked for, at 0.2-0.4 m/s, with the flippers anywhere from
tips down to raised. Open-loop the same commands reach 0.4-0.9 of it (the belts slip).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawler_gym.contract import CONTROL_DT_S
from crawler_gym.robot import DEFAULT_SPEC
from crawler_gym.robot.drive import YawLoopGains, YawRateLoop, heading_rate_radps, turning_share
from crawler_gym.sim import Simulation

SETTLE_S = 2.0
WINDOW_S = 1.0
TOLERANCE = 0.10


def _window_ratios(
    sim: Simulation, v_mps: float, yaw_rate: float, flipper_rad: float, closed_loop: bool, seconds: float = 6.0
) -> np.ndarray:
    """Measured / wanted yaw rate over consecutive 1 s windows after the settling time."""
    flippers = (flipper_rad,) * 4
    sim.load_terrain(np.zeros((0, 10)))
    sim.reset_robot((0.0, 0.0, None), 0.0, flippers)
    sim.set_flipper_targets(flippers)
    loop = YawRateLoop(DEFAULT_SPEC, CONTROL_DT_S)
    substeps = round(CONTROL_DT_S / sim.physics_dt_s)
    measured, previous = 0.0, sim.robot_state().yaw_rad
    rates = []
    for _ in range(round(seconds / CONTROL_DT_S)):
        sim.set_drive(v_mps, loop.belt_yaw_rate(yaw_rate, measured, flipper_rad) if closed_loop else yaw_rate)
        sim.step(substeps)
        yaw = sim.robot_state().yaw_rad
        measured, previous = heading_rate_radps(previous, yaw, CONTROL_DT_S), yaw
        rates.append(measured)
    per_window = round(WINDOW_S / CONTROL_DT_S)
    steady = np.array(rates[round(SETTLE_S / CONTROL_DT_S) :])
    return steady.reshape(-1, per_window).mean(axis=1) / yaw_rate


# Flipper angles: tips down on their pulleys (the longest footprint), down, level, raised, near vertical.
FLIPPERS_RAD = (-1.2, -0.6, 0.0, 0.5, 1.2)


@pytest.mark.parametrize("flipper_rad", FLIPPERS_RAD)
@pytest.mark.parametrize("v_mps", [0.2, 0.4])
def test_steady_turns_on_a_1_5_m_radius_track_the_wanted_yaw_rate(sim, flipper_rad: float, v_mps: float) -> None:
    ratios = _window_ratios(sim, v_mps, v_mps / 1.5, flipper_rad, closed_loop=True)
    assert np.all(np.abs(ratios - 1.0) <= TOLERANCE), f"measured / wanted over 1 s windows: {np.round(ratios, 3)}"


@pytest.mark.parametrize("flipper_rad", [0.0, 0.5])
def test_tight_turns_track_the_wanted_yaw_rate(sim, flipper_rad: float) -> None:
    """0.2 m/s on a 0.5 m radius and 0.4 m/s on 1 m: open-loop 0.73-0.86 of the command (docs/traction.md)."""
    for v_mps, radius_m in ((0.2, 0.5), (0.4, 1.0)):
        ratios = _window_ratios(sim, v_mps, v_mps / radius_m, flipper_rad, closed_loop=True)
        assert np.all(np.abs(ratios - 1.0) <= TOLERANCE), f"{v_mps} m/s, {radius_m} m: {np.round(ratios, 3)}"


def test_turning_in_place_tracks_the_wanted_yaw_rate(sim) -> None:
    ratios = _window_ratios(sim, 0.0, 0.8, 0.0, closed_loop=True)
    assert np.all(np.abs(ratios - 1.0) <= TOLERANCE), f"{np.round(ratios, 3)}"


def test_without_the_loop_the_belts_slip_short_of_the_command(sim) -> None:
    """The reason for the loop: flippers level, 0.3 m/s on a 1 m radius, open-loop."""
    ratios = _window_ratios(sim, 0.3, 0.3, 0.0, closed_loop=False)
    assert ratios.mean() < 0.9, f"open-loop reached {ratios.mean():.3f} of the command"


def test_the_loop_trims_the_model_within_its_authority_and_stops_winding_up() -> None:
    loop = YawRateLoop(DEFAULT_SPEC, CONTROL_DT_S)
    gains = YawLoopGains()
    bound = (0.5 + gains.trim_fraction * 0.5 + gains.hold_radps) / turning_share(0.0)
    for _ in range(200):  # a body held by a wall: it does not turn at all
        u = loop.belt_yaw_rate(0.5, 0.0, 0.0)
    assert u == pytest.approx(bound)
    # Once the body turns as asked, the command falls back at once: no wound-up integral to unwind.
    u = loop.belt_yaw_rate(0.5, 0.5, 0.0)
    assert u < bound - 0.2, f"command {u:.2f} rad/s after the bound, bound {bound:.2f}"


def test_tilted_or_on_an_obstacle_the_belts_get_the_yaw_rate_asked_for() -> None:
    """Off open ground the terrain turns the robot: the drive is the first, open-loop one."""
    loop = YawRateLoop(DEFAULT_SPEC, CONTROL_DT_S)
    assert loop.belt_yaw_rate(0.3, 0.0, 0.5, tilt_rad=math.radians(10)) == pytest.approx(0.3)
    assert loop.belt_yaw_rate(0.3, 0.0, 0.5, on_obstacle=True) == pytest.approx(0.3)
    assert loop.belt_yaw_rate(0.3, 0.0, 0.5) > 0.3 / turning_share(0.5)  # on open ground: the model and a trim


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, "1", True])
def test_bad_gains_are_refused_naming_the_gain(bad) -> None:
    with pytest.raises(ValueError, match=r"YawLoopGains\.ki must be a finite number >= 0"):
        YawLoopGains(ki=bad)


def test_heading_rate_wraps_through_180_degrees() -> None:
    assert heading_rate_radps(math.pi - 0.01, -math.pi + 0.01, 0.1) == pytest.approx(0.2)


def test_the_slip_model_is_numpys_interpolation_bit_for_bit() -> None:
    """turning_share interpolates in plain floats: the same numbers as np.interp over the table,
    at its angles, between them, beyond both ends and for a NaN."""
    from crawler_gym.robot.drive import TURNING_SHARE

    angles, shares = zip(*TURNING_SHARE)
    rng = np.random.default_rng(0)
    points = [*angles, *(math.nextafter(a, -math.inf) for a in angles), *(math.nextafter(a, math.inf) for a in angles)]
    points += [-0.0, 0.0, -10.0, 10.0, math.inf, -math.inf, *rng.uniform(-2.0, 2.0, 2000).tolist()]
    for x in points:
        assert turning_share(x).hex() == float(np.interp(x, angles, shares)).hex(), x
    assert math.isnan(turning_share(math.nan)) and math.isnan(float(np.interp(math.nan, angles, shares)))
