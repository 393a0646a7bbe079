"""Reward terms. Each weight is a constructor argument of the env; each term is reported in
``info["reward_terms"]`` and the terms sum to the reward (a test checks it).

    reward = progress_weight * delta_progress_m
           - tilt_weight * (max(0, |roll| - roll_threshold) + max(0, |pitch| - pitch_threshold))
           - angular_speed_weight * |omega_body|^2 * dt
           - effort_weight * sum(delta_target^2) / max_delta^2 * dt
           - jerk_weight * sum((delta_target - previous_delta_target)^2) / max_delta^2 * dt
           - collision_weight * (new flipper-wall contacts this step)
           + goal_bonus * [reached the goal]
           - tip_over_penalty * [tipped over]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

TERM_NAMES = ("progress", "tilt", "angular_speed", "flipper_effort", "flipper_jerk", "wall_contact", "goal", "tip_over")


@dataclass(frozen=True)
class RewardWeights:
    progress_weight: float = 10.0
    tilt_weight: float = 1.0
    roll_threshold_deg: float = 20.0
    pitch_threshold_deg: float = 35.0
    angular_speed_weight: float = 0.1
    effort_weight: float = 0.02
    jerk_weight: float = 0.02
    collision_weight: float = 1.0
    goal_bonus: float = 50.0
    tip_over_penalty: float = 50.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"reward weight {f.name}={value!r} must be a finite number >= 0")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


def reward_terms(
    w: RewardWeights,
    *,
    delta_progress_m: float,
    roll_rad: float,
    pitch_rad: float,
    angular_velocity: Sequence[float],
    delta_targets_rad: Sequence[float],
    previous_delta_targets_rad: Sequence[float],
    max_delta_rad: float,
    new_wall_contacts: int,
    reached_goal: bool,
    tipped_over: bool,
    dt_s: float,
) -> dict[str, float]:
    """All reward terms of one step, signed (penalties negative). The vectors are sequences of floats
    (lists or arrays): a handful of values, summed in plain Python in NumPy's order (its sums of four
    and its dot products of three or four add left to right), as NumPy's calls cost more than the
    arithmetic."""
    roll_excess = max(0.0, abs(roll_rad) - math.radians(w.roll_threshold_deg))
    pitch_excess = max(0.0, abs(pitch_rad) - math.radians(w.pitch_threshold_deg))
    scale = 1.0 / max_delta_rad**2
    jerk = [d - p for d, p in zip(delta_targets_rad, previous_delta_targets_rad)]
    return {
        "progress": w.progress_weight * delta_progress_m,
        "tilt": -w.tilt_weight * (roll_excess + pitch_excess),
        "angular_speed": -w.angular_speed_weight * _sum_of_squares(angular_velocity) * dt_s,
        "flipper_effort": -w.effort_weight * _sum_of_squares(delta_targets_rad) * scale * dt_s,
        "flipper_jerk": -w.jerk_weight * _sum_of_squares(jerk) * scale * dt_s,
        "wall_contact": -w.collision_weight * new_wall_contacts,
        "goal": w.goal_bonus if reached_goal else 0.0,
        "tip_over": -w.tip_over_penalty if tipped_over else 0.0,
    }


def _sum_of_squares(values: Sequence[float]) -> float:
    total = 0.0
    for v in values:
        total += v * v
    return float(total)


def zero_terms() -> dict[str, float]:
    return dict.fromkeys(TERM_NAMES, 0.0)
