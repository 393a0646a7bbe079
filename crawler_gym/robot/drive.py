"""The drive's inner loop: the yaw rate the body turns at follows the yaw rate asked for.

A skid-steered track turns slower than its belts' speed difference says: the belts slip sideways,
and how much depends above all on the footprint. Open-loop, the first drive reached a third of a
commanded turn and overshot every corner. Real tracked robots calibrate a slip model and close a
loop on the gyro; this one does both, once a control period:

    u = (r + kp * e + ki * integral(e)) / share(flippers),   e = r - measured yaw rate

``u`` is the yaw rate handed to the no-slip belt mixing
(:func:`~crawler_gym.robot.belt.params.skid_steer`), ``r`` the yaw rate asked for. ``share`` is the
slip model, :data:`TURNING_SHARE`: the share of the no-slip rate the body reaches on flat ground, by
the mean flipper angle, measured open-loop (flipper tips down, the robot stands on its flipper
pulleys and turns at 0.13-0.32 of it; level, 0.39-0.42; raised, 0.68-1.0, higher on wider turns).
The trim, in yaw rate asked for, goes through the same model, so the loop sees a plant gain near 1
whatever the footprint (0.7-1.4: the model's error over radii) and one pair of gains serves all
of them; the integral takes out what the radius and the ground add. The measured yaw rate is the heading change over the last control period: what an
integrated gyro gives, free of the contact chatter of an instantaneous sample.

Two guards keep the loop from fighting the terrain:

* **Authority**: the trim is at most ``trim_fraction`` of ``r`` plus ``hold_radps`` (and ``u`` never
  past the belts' no-slip top rate); the integral stops growing at the bound (anti-windup). A body that turns much less than the model says is not
  slipping more but held, by a block's edge, a step or a wall, and a larger belt difference only
  scrubs the tracks sideways and takes the push off the inner belt: on random blocks an unbounded
  loop reversed the inner belt against a block edge and stalled levels the open-loop drive climbs.
* **Open ground only**: engaged while the body lies within ``max_tilt_deg`` of level and touches
  nothing but the ground and walls (the env tells it: a contact with a block, a step, a stair, a
  slope; a flipper grazing a corridor wall while turning is what the loop must turn through). On or against an obstacle the terrain's edges turn the robot as much as belt slip, and
  holding the heading there fights the climb: on a 0.15 m step met at 30 deg the robot stalled on
  the edge, and on the validation suite's random blocks (100 levels) the loop engaged everywhere
  reached 78 of them, bounded 83, against 94 for the open-loop drive. Disengaged, the belts get
  the yaw rate asked for as the first, open-loop drive gave it (91 of the 100 levels, 3 fewer than
  that drive and none more; with the slip model's command instead, 88) and the integral restarts
  from zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from crawler_gym.robot.spec import RobotSpec

# Share of the no-slip yaw rate reached on flat ground, open-loop, by the mean flipper angle (rad,
# + tips up); the default robot at 0.2 m/s on a 0.5 m radius (in place and on 1-1.5 m radii within
# 0.02 with the tips down, within 0.05 level; raised, 0.68 in place to 1.0 on a 1.5 m radius).
TURNING_SHARE: tuple[tuple[float, float], ...] = (
    (-1.4, 0.32),
    (-1.2, 0.25),
    (-0.9, 0.18),
    (-0.6, 0.15),
    (-0.3, 0.13),
    (0.0, 0.40),
    (0.3, 0.74),
    (1.5, 0.71),
)


@dataclass(frozen=True)
class YawLoopGains:
    """The loop's constants, in one place (measured by tests/robot/test_drive_yaw_loop.py; the drive guide)."""

    # With the plant gain g in [0.7, 1.4] and the measurement one period late: kp * g < 1 keeps the
    # proportional loop from ringing (kp = 1 rang at period 2 with raised flippers), and the integral
    # pole 1 - ki * dt * g in [0.58, 0.79] settles a step in 3-7 periods.
    kp: float = 0.3  # per (rad/s) of error
    ki: float = 6.0  # 1/s
    trim_fraction: float = 0.5  # the loop's authority: this fraction of the yaw rate asked for ...
    hold_radps: float = 0.1  # ... plus this, e.g. to hold a heading (r = 0)
    max_tilt_deg: float = 5.0  # engaged only this close to level (see the module docstring)

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "trim_fraction", "hold_radps", "max_tilt_deg"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"YawLoopGains.{name} must be a finite number >= 0, got {value!r}")


_ANGLES, _SHARES = zip(*TURNING_SHARE)


def turning_share(mean_flipper_rad: float) -> float:
    """The slip model: share of the no-slip yaw rate reached on flat ground (:data:`TURNING_SHARE`).

    ``np.interp(mean_flipper_rad, angles, shares)`` in plain floats (the env asks once a step, where
    NumPy's call costs ten times the arithmetic): the same segment, the same formula, so the same
    bits (``tests/robot/test_drive_yaw_loop.py`` compares them), the end values outside the table.
    """
    x = float(mean_flipper_rad)
    if x != x:
        return x
    angles, shares = _ANGLES, _SHARES
    if x < angles[0]:
        return shares[0]
    last = len(angles) - 1
    if x >= angles[last]:
        return shares[last]
    j = 0
    while angles[j + 1] <= x:  # the last angle <= x: the segment np.interp takes
        j += 1
    if angles[j] == x:
        return shares[j]
    slope = (shares[j + 1] - shares[j]) / (angles[j + 1] - angles[j])
    return slope * (x - angles[j]) + shares[j]


class YawRateLoop:
    """Slip-model feedforward and a bounded PI loop from the wanted yaw rate to the belts' command."""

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

    def belt_yaw_rate(
        self,
        wanted_radps: float,
        measured_radps: float,
        mean_flipper_rad: float = 0.0,
        tilt_rad: float = 0.0,
        on_obstacle: bool = False,
    ) -> float:
        """The yaw rate to mix into belt speeds this period, for ``wanted_radps`` with the body
        having turned at ``measured_radps`` over the last period, its flippers at
        ``mean_flipper_rad`` on average, tilted ``tilt_rad`` from level, touching a terrain box
        (``on_obstacle``) or not."""
        g = self.gains
        share = turning_share(mean_flipper_rad)
        if on_obstacle or tilt_rad > self._max_tilt_rad:
            self._integral = 0.0
            return _clip(wanted_radps, self.limit_radps)
        error = wanted_radps - measured_radps
        integral = self._integral + error * self.dt_s
        trim = g.kp * error + g.ki * integral
        authority = g.trim_fraction * abs(wanted_radps) + g.hold_radps
        if abs(trim) > authority:
            trim = math.copysign(authority, trim)
            if error * trim > 0:  # at the bound and the error pushes further: hold the integral
                integral = self._integral
        self._integral = integral
        return _clip((wanted_radps + trim) / share, self.limit_radps)


def _clip(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


def heading_rate_radps(yaw_before_rad: float, yaw_after_rad: float, dt_s: float) -> float:
    """Mean yaw rate over ``dt_s`` from two headings (wrapped: a turn through +-180 deg is small)."""
    turned = (yaw_after_rad - yaw_before_rad + math.pi) % (2 * math.pi) - math.pi
    return turned / dt_s
