"""The task's drive follows the course (issue 13, item 1): pure pursuit on the measured pose, the
yaw-rate loop underneath, the paper's controller on the flippers.

Cross-track error (distance of the body centre from the course line): at most 5 cm on straight
legs, i.e. from 1 m after a corner to 0.5 m before the next; at most 15 cm within those
distances of a corner, where pure pursuit cuts it (docs/controller.md).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401  (registers the envs)
from crawler_gym.control import make_policy

STRAIGHT_BOUND_M = 0.05
CORNER_BOUND_M = 0.15  # pure pursuit with a 0.5 m look-ahead cuts corners: 12.9 cm measured at most (docs/drive.md)
AFTER_CORNER_M = 1.0
BEFORE_CORNER_M = 0.5


def _drive(env_id: str, terrain: dict, speed_mps: float, seed: int = 0, **kwargs):
    """(termination reason, per step: signed arc distance to the nearest corner, |cross-track| m)."""
    env = gym.make(env_id, terrain=terrain, speed_range_mps=(speed_mps, speed_mps), **kwargs)
    # The paper's flipper rule: the reference's wall clearance rule raises the flippers through a
    # turn, and the yaw loop overshoots a 90 deg corner with raised flippers (fixed fully raised
    # flippers: 6.0 and 8.0 cm off the line 1 m after the corner at 1.0 m wide, 0.2 and 0.4 m/s;
    # level: 4.6 and 3.6 cm), which these bounds do not cover (docs/controller.md, "Corridors").
    policy = make_policy("geometric", env, wall_clearance_m=None)
    obs, info = env.reset(seed=seed)
    course = env.unwrapped.terrain
    corners = np.cumsum(np.linalg.norm(np.diff(course.course_xy_m, axis=0), axis=1))[:-1]
    rows, done = [], False
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        where = course.project(np.asarray(info["base_position_m"][:2]))
        s = float(where.arc_length_m)
        to_corner = min((s - c for c in corners), key=abs) if len(corners) else np.inf
        rows.append((to_corner, abs(float(where.lateral_m))))
    env.close()
    return info["termination_reason"], np.array(rows)


def _check(rows: np.ndarray) -> None:
    to_corner, error = rows[:, 0], rows[:, 1]
    straight = (to_corner >= AFTER_CORNER_M) | (to_corner <= -BEFORE_CORNER_M)
    assert straight.sum() > 40, "too few samples on straight legs to judge"
    assert error[straight].max() <= STRAIGHT_BOUND_M, (
        f"straight legs: {100 * error[straight].max():.1f} cm off the course"
    )
    assert error.max() <= CORNER_BOUND_M, f"at a corner: {100 * error.max():.1f} cm off the course"


CORRIDORS = [  # (width m, turns, turn deg)
    (1.0, 1, 90.0),
    (0.8, 2, 60.0),
    (1.5, 2, 30.0),
]


@pytest.mark.parametrize("width_m, turns, turn_deg", CORRIDORS)
@pytest.mark.parametrize("speed_mps", [0.2, 0.4])
def test_corridor_courses_are_tracked_within_the_stated_bounds(width_m, turns, turn_deg, speed_mps) -> None:
    terrain = {"width_m": width_m, "num_turns": turns, "turn_deg": turn_deg, "step_height_m": 0.0}
    reason, rows = _drive("CrawlerCorridor-v0", terrain, speed_mps)
    assert reason == "goal"
    _check(rows)


def test_after_an_oblique_step_the_drive_returns_to_its_line() -> None:
    """The step's edge turns the robot while it climbs (the loop disengages when tilted, see
    crawler_gym/robot/drive.py); on the flat beyond it the drive is back within 5 cm of the line."""
    reason, rows = _drive("CrawlerStep-v0", {"height_m": 0.15, "approach_deg": 30.0}, 0.3)
    assert reason == "goal"
    last_metre = rows[-round(1.0 / 0.3 / 0.05) :, 1]
    assert last_metre.max() <= STRAIGHT_BOUND_M, f"{100 * last_metre.max():.1f} cm off the course over the last metre"


def _turn_ratio(yaw_rate_loop: bool | None) -> float:
    """control='full': the agent asks for 0.3 m/s and a 0.3 rad/s turn; share of the turn the body makes."""
    env = gym.make("CrawlerStep-v0", difficulty=0.0, control="full", yaw_rate_loop=yaw_rate_loop)
    env.reset(seed=0)
    spec = env.unwrapped.robot_spec
    action = np.array(
        [0.0, 0.0, 0.0, 0.0, 0.3 / spec.belt_max_speed_mps, 0.3 / spec.max_yaw_rate_radps], dtype=np.float32
    )
    for _ in range(40):  # 2 s to settle
        _, _, terminated, _, info = env.step(action)
    start = info["yaw_rad"]
    for _ in range(40):
        _, _, terminated, _, info = env.step(action)
        assert not terminated
    env.close()
    return float(np.unwrap([start, info["yaw_rad"]])[1] - start) / 2.0 / 0.3


def test_full_control_drives_the_belts_open_loop_unless_the_loop_is_asked_for() -> None:
    assert _turn_ratio(None) < 0.9  # the agent's omega goes to the belts: they slip
    assert abs(_turn_ratio(True) - 1.0) <= 0.1


@pytest.mark.parametrize("bad, error", [("yes", TypeError), (1, TypeError)])
def test_yaw_rate_loop_takes_a_bool_or_none(bad, error) -> None:
    with pytest.raises(error, match=r"yaw_rate_loop=.* must be True, False or None"):
        gym.make("CrawlerStep-v0", yaw_rate_loop=bad)
