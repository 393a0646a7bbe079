"""The drive's inner loop: the yaw rate the body turns at follows the yaw rate asked for.

A skid-steered track turns slower than its belts' speed difference says: the belts slip sideways,
and how much depends on the footprint (flippers level or raised), the turn radius and the ground
(docs/traction.md: 0.41-0.86 of the no-slip rate on flat ground). Open-loop, the robot reaches a
third of a commanded turn and overshoots every corner. Real tracked robots close a loop on the
gyro; so does this one, once a control period:

    u = feedforward * r + kp * e + ki * integral(e),   e = r - measured yaw rate

``u`` is the yaw rate handed to the no-slip belt mixing (:func:`~crawler_gym.robot.belt.params.skid_steer`),
``r`` the yaw rate asked for. The feedforward is the calibrated slip model (the inverse of the
share of the no-slip rate reached turning in place, flippers raised); the integral takes out what
the footprint and radius add; the proportional term speeds the response.

``u`` is limited to ``slip_bound * |r| + hold_radps`` (and to the belts' no-slip top rate): what the
slowest footprint on flat ground needs for ``r`` (flipper tips down, -0.6 rad, turning at 0.4 m/s
on a 1.5 m radius: 0.13 of the no-slip rate), plus a margin that holds the heading against small disturbances. Beyond it
the body is not slipping but held, by a step edge or a wall, and a larger belt difference only
scrubs the tracks sideways: on a 0.15 m step met at 30 deg an unbounded loop crabbed the robot
33 cm off its line and took 24 s, against 18 cm and 15 s with no loop. While ``u`` is limited the
integral stops growing (anti-windup).

The loop is engaged only while the body lies within ``max_tilt_deg`` of level. Tilted, the robot
is on a step, a slope or a stair, where the yaw it makes is set by the terrain's edges as much as
by belt slip, and holding the heading there fights the climb: with the loop engaged on a 0.15 m
step met at 30 deg the robot stalled on the edge (it climbs with the loop disengaged, turned
head-on by the edge as a driver would let it). Disengaged, the belts get the feedforward alone
and the integral restarts from zero.
The measured yaw rate is the heading change over the last control period: what an integrated gyro
gives, free of the contact chatter of an instantaneous sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from crawler_gym.robot.spec import RobotSpec


@dataclass(frozen=True)
class YawLoopGains:
    """The loop's gains, in one place (measured by tests/test_drive_yaw_loop.py and docs/traction.md)."""

    feedforward: float = 1.5  # 1 / 0.67: the share of the no-slip rate reached turning in place, raised flippers
    kp: float = 1.0  # per (rad/s) of error
    # 1/s: with the slowest footprint (flipper tips down, ~0.15 of no-slip) a step settles in ~1 s;
    # with the fastest (raised, ~0.9) the integral pole stays at 1 - 0.9 * ki * dt = 0.33, stable.
    ki: float = 15.0
    slip_bound: float = 8.0  # 1 / 0.125: the most belt yaw rate per wanted yaw rate the slowest footprint needs
    hold_radps: float = 0.3  # belt yaw rate the loop may use beyond that, e.g. to hold a heading (r = 0)
    max_tilt_deg: float = 5.0  # engaged only this close to level (see the module docstring)

    def __post_init__(self) -> None:
        for name in ("feedforward", "kp", "ki", "slip_bound", "hold_radps", "max_tilt_deg"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"YawLoopGains.{name} must be a finite number >= 0, got {value!r}")


class YawRateLoop:
    """PI loop with feedforward from the yaw rate asked for to the belts' no-slip yaw rate command."""

    def __init__(self, spec: RobotSpec, dt_s: float, gains: YawLoopGains = YawLoopGains()) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
        self.gains = gains
        self.dt_s = float(dt_s)
        self.limit_radps = spec.max_yaw_rate_radps
        self._max_tilt_rad = math.radians(gains.max_tilt_deg)
        self._integral = 0.0

    def reset(self) -> None:
        self._integral = 0.0

    def belt_yaw_rate(self, wanted_radps: float, measured_radps: float, tilt_rad: float = 0.0) -> float:
        """The yaw rate to mix into belt speeds this period, for ``wanted_radps`` with the body
        having turned at ``measured_radps`` over the last period, tilted ``tilt_rad`` from level."""
        g = self.gains
        if tilt_rad > self._max_tilt_rad:
            self._integral = 0.0
            return max(-self.limit_radps, min(self.limit_radps, g.feedforward * wanted_radps))
        error = wanted_radps - measured_radps
        integral = self._integral + error * self.dt_s
        u = g.feedforward * wanted_radps + g.kp * error + g.ki * integral
        limit = min(self.limit_radps, g.slip_bound * abs(wanted_radps) + g.hold_radps)
        if abs(u) > limit:
            u = math.copysign(limit, u)
            if error * u > 0:  # limited and the error pushes further: hold the integral
                integral = self._integral
        self._integral = integral
        return u


def heading_rate_radps(yaw_before_rad: float, yaw_after_rad: float, dt_s: float) -> float:
    """Mean yaw rate over ``dt_s`` from two headings (wrapped: a turn through +-180 deg is small)."""
    turned = (yaw_after_rad - yaw_before_rad + math.pi) % (2 * math.pi) - math.pi
    return turned / dt_s
