"""Checks of the env's constructor arguments and reset options, kept out of the env so that its
constructor reads as what it builds.

Every check names the argument, repeats the bad value and says what is allowed: TypeError for a
value of the wrong type, ValueError for a value of the right type outside its range. Numbers may
be Python or numpy scalars (``np.float32(0.5)``, ``np.int64(3)``); bools are refused wherever a
number is expected, because ``True`` as a weight or a seed is a bug, not a value. Checks return the
value converted to a Python ``float``/``int`` so the env never stores numpy scalars.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from crawler_gym.contract import SPLIT_RANGES
from crawler_gym.robot.spec import RobotSpec

RESET_OPTIONS = ("difficulty", "level_seed", "terrain")


def real(name: str, value: Any, low: float, high: float = math.inf, *, low_open: bool = False) -> float:
    """``value`` as a finite float in [low, high] (or (low, high] with ``low_open``)."""
    allowed = f"a finite number in {'(' if low_open else '['}{low:g}, {high:g}{')' if high == math.inf else ']'}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}={value!r} ({type(value).__name__}) must be {allowed}")
    number = float(value)
    too_low = number <= low if low_open else number < low
    if not math.isfinite(number) or too_low or number > high:
        raise ValueError(f"{name}={value!r} must be {allowed}")
    return number


def integer(name: str, value: Any, low: int, high: int | None = None) -> int:
    """``value`` as an int in [low, high) (>= low without ``high``); floats are refused even when
    whole, as a level seed of 3.7 or 3.0 is a bug, not a level."""
    allowed = f"an int >= {low}" if high is None else f"an int in [{low}, {high})"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}={value!r} ({type(value).__name__}) must be {allowed}")
    if int(value) < low or (high is not None and int(value) >= high):
        raise ValueError(f"{name}={value!r} must be {allowed}")
    return int(value)


def choice(name: str, value: Any, allowed: Sequence[Any]) -> Any:
    if not isinstance(value, str) and value is not None:
        raise TypeError(f"{name}={value!r} ({type(value).__name__}) must be one of {list(allowed)}")
    if value not in allowed:
        raise ValueError(f"{name}={value!r} must be one of {list(allowed)}")
    return value


def optional_bool(name: str, value: Any) -> bool | None:
    """None (the default decides) or a bool (numpy's too)."""
    if value is None or isinstance(value, (bool, np.bool_)):
        return None if value is None else bool(value)
    raise TypeError(f"{name}={value!r} ({type(value).__name__}) must be True, False or None")


def difficulty(name: str, value: Any) -> float | None:
    """None (drawn uniformly at every reset) or a number in [0, 1]."""
    return None if value is None else real(name, value, 0.0, 1.0)


def terrain_overrides(name: str, value: Any) -> dict[str, Any]:
    """None or a dict of parameter name -> value; the values are checked by the terrain family's table."""
    if value is None:
        return {}
    if not isinstance(value, Mapping) or not all(isinstance(key, str) for key in value):
        raise TypeError(f"{name}={value!r} must be None or a dict of terrain parameter name -> value")
    return dict(value)


def speed_range(value: Any, spec: RobotSpec) -> tuple[float, float]:
    """(low, high) with 0 < low <= high <= the belts' top speed."""
    top = spec.belt_max_speed_mps
    allowed = f"two numbers (low, high) with 0 < low <= high <= belt_max_speed_mps={top}"
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
        raise TypeError(f"speed_range_mps={value!r} must be {allowed}")
    low = real("speed_range_mps[0]", value[0], 0.0, top, low_open=True)
    high = real("speed_range_mps[1]", value[1], 0.0, top, low_open=True)
    if low > high:
        raise ValueError(f"speed_range_mps={value!r} must be {allowed}")
    return low, high


def render_size(value: Any) -> tuple[int, int]:
    """(width, height) in pixels, two positive ints."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
        raise TypeError(f"render_size={value!r} must be two positive ints (width, height) in pixels")
    width = integer("render_size[0] (width)", value[0], 1)
    height = integer("render_size[1] (height)", value[1], 1)
    return width, height


def robot_spec(value: Any) -> RobotSpec:
    if not isinstance(value, RobotSpec):
        raise TypeError(f"robot_spec={value!r} ({type(value).__name__}) must be a crawler_gym.robot.RobotSpec")
    return value


def reset_options(options: Any, split: str) -> dict[str, Any]:
    """The checked reset options: ``difficulty``, ``level_seed`` (an int of the env's split) and ``terrain``."""
    options = {} if options is None else options
    if not isinstance(options, Mapping):
        raise TypeError(f"options={options!r} must be None or a dict with keys {list(RESET_OPTIONS)}")
    unknown = sorted(str(key) for key in set(options) - set(RESET_OPTIONS))
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; allowed: {list(RESET_OPTIONS)}")
    checked: dict[str, Any] = {"terrain": terrain_overrides("options['terrain']", options.get("terrain"))}
    if "difficulty" in options:
        checked["difficulty"] = difficulty("options['difficulty']", options["difficulty"])
    if options.get("level_seed") is not None:
        seed = integer("options['level_seed']", options["level_seed"], 0, max(hi for _, hi in SPLIT_RANGES.values()))
        low, high = SPLIT_RANGES[split]
        if not low <= seed < high:
            owner = next(name for name, (lo, hi) in SPLIT_RANGES.items() if lo <= seed < hi)
            raise ValueError(
                f"options['level_seed']={seed} belongs to the {owner!r} split, but this env uses "
                f"split={split!r}: its level seeds are ints in [{low}, {high})"
            )
        checked["level_seed"] = seed
    return checked


def seed(value: Any) -> int | None:
    """Gymnasium's reset seed: None or an int >= 0 (numpy ints converted, which Gymnasium itself refuses)."""
    return None if value is None else integer("seed", value, 0)


# Each reward term has its sign built in (reward.py subtracts the penalties), so a weight is a
# magnitude: 0 switches its term off and a negative one would reward what the term penalises
# (driving backwards, tilting, hitting walls, tipping over). Hence every weight is >= 0. The tilt
# thresholds are angles the robot can reach: |roll| up to 180 deg, |pitch| (Bullet's Euler pitch)
# up to 90 deg.
REWARD_RANGES: dict[str, tuple[float, float]] = {
    "progress_weight": (0.0, math.inf),
    "tilt_weight": (0.0, math.inf),
    "roll_threshold_deg": (0.0, 180.0),
    "pitch_threshold_deg": (0.0, 90.0),
    "angular_speed_weight": (0.0, math.inf),
    "effort_weight": (0.0, math.inf),
    "jerk_weight": (0.0, math.inf),
    "collision_weight": (0.0, math.inf),
    "goal_bonus": (0.0, math.inf),
    "tip_over_penalty": (0.0, math.inf),
}


def reward_weights(values: Mapping[str, Any]) -> dict[str, float]:
    return {name: real(name, values[name], *REWARD_RANGES[name]) for name in REWARD_RANGES}


def termination(tip_over_deg: Any, stuck_time_s: Any) -> dict[str, float | None]:
    """The tilt from vertical that ends an episode, in (0, 180] deg (0 would end every episode at its
    first step; 180 never ends one), and the time without progress that does, > 0 s, or None for
    never (the evaluation's setting: stall time is then recorded, not ended on)."""
    return {
        "tip_over_deg": real("tip_over_deg", tip_over_deg, 0.0, 180.0, low_open=True),
        "stuck_time_s": None if stuck_time_s is None else real("stuck_time_s", stuck_time_s, 0.0, low_open=True),
    }


def time_budget_factor(value: Any) -> float | None:
    """None (only the registered time limit) or the budget's multiple of the course's nominal time,
    >= 1: a budget below the time the course takes at the commanded speed cannot be met."""
    return None if value is None else real("time_budget_factor", value, 1.0)
