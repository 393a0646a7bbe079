"""Why an episode ends. Terminated on goal, tip-over, stuck, out of bounds or a physics error;
truncated by the time limit: Gymnasium's TimeLimit wrapper (``max_episode_steps``), or the level's
own time budget when the env is made with ``time_budget_factor`` (:func:`time_budget_s`).

The stall heuristic ("stuck": no new progress for ``stuck_time_s``) ends training episodes early,
where a pinned robot teaches nothing; the evaluation turns it off (``stuck_time_s=None``) so that a
robot that would have freed itself is not scored as failed, and reads the time it spent stalled
(:attr:`StuckDetector.stall_time_s`) as a cost instead.

The reasons reported in ``info["termination_reason"]`` are :data:`crawler_gym.contract.TERMINATION_REASONS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TerminationParams:
    tip_over_deg: float = 75.0  # tilt of the body's z axis from vertical
    stuck_time_s: float | None = 8.0  # no new best progress for this long; None: never "stuck"
    stuck_progress_m: float = 0.05  # what counts as new progress
    max_speed_mps: float = 15.0  # faster than this is an exploded simulation
    fall_depth_m: float = 1.0  # below the ground plane by this much: out of bounds


# A spell without new progress counts as stall time once it lasts this long: at the slowest command
# (0.2 m/s) a driving robot gains the 5 cm of new progress in 0.25 s, so 2 s is a robot held back
# (pinned on an edge, against a wall, slipping), not one that is slow.
STALL_SPELL_S = 2.0


class StuckDetector:
    """Flags an episode whose best progress along the course has not grown for ``stuck_time_s``,
    and adds up its stall time: the spells of at least :data:`STALL_SPELL_S` without new progress."""

    def __init__(self, params: TerminationParams) -> None:
        self._params = params
        self._best_m = -math.inf
        self._since_s = 0.0
        self._stalled_s = 0.0  # closed spells

    def reset(self, progress_m: float) -> None:
        self._best_m = progress_m
        self._since_s = 0.0
        self._stalled_s = 0.0

    def update(self, progress_m: float, dt_s: float) -> bool:
        """Add one control period; True when the robot is stuck (never with ``stuck_time_s=None``)."""
        if progress_m > self._best_m + self._params.stuck_progress_m:
            self._best_m = progress_m
            if self._since_s >= STALL_SPELL_S:
                self._stalled_s += self._since_s
            self._since_s = 0.0
        else:
            self._since_s += dt_s
        limit = self._params.stuck_time_s
        return limit is not None and self._since_s >= limit

    @property
    def stall_time_s(self) -> float:
        """Seconds since reset spent in spells of at least STALL_SPELL_S without new progress."""
        return self._stalled_s + (self._since_s if self._since_s >= STALL_SPELL_S else 0.0)


def time_budget_s(course_length_m: float, speed_mps: float, factor: float) -> float:
    """The level's time budget: ``factor`` x the time the course takes at the commanded speed."""
    return factor * course_length_m / speed_mps


def tilt_rad(roll_rad: float, pitch_rad: float) -> float:
    """Angle between the body's z axis and the world's vertical."""
    return math.acos(max(-1.0, min(1.0, math.cos(roll_rad) * math.cos(pitch_rad))))


def physics_broken(position_m: np.ndarray, linear_velocity: np.ndarray, params: TerminationParams) -> bool:
    """NaN/inf anywhere, or faster than any real crawler: the simulation exploded."""
    x, y, z = (float(c) for c in position_m)
    vx, vy, vz = (float(c) for c in linear_velocity)
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    return not (math.isfinite(x + y + z) and math.isfinite(speed)) or speed > params.max_speed_mps


def out_of_bounds(
    position_m: np.ndarray, bounds_xy_m: tuple[float, float, float, float], params: TerminationParams
) -> bool:
    x, y, z = (float(c) for c in position_m)
    xmin, xmax, ymin, ymax = bounds_xy_m
    return bool(not (xmin <= x <= xmax and ymin <= y <= ymax) or z < -params.fall_depth_m)
