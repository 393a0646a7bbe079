"""The level's time budget (``time_budget_factor``), ``stuck_time_s=None`` and the stall time
(``info["stall_time_s"]``), checked by driving the simulated robot (envs/termination.py)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import crawler_gym  # noqa: F401  (registers the ids)
from crawler_gym.contract import CONTROL_DT_S
from crawler_gym.envs.registered import ENV_CLASSES
from crawler_gym.envs.termination import STALL_SPELL_S, StuckDetector, TerminationParams, time_budget_s

LEVEL_FLIPPERS = np.zeros(4, dtype=np.float32)  # control="flippers": flippers level, the task's drive
STAND_STILL = np.zeros(6, dtype=np.float32)  # control="full": flippers level, v = omega = 0
# A 0.40 m step met head-on with the flippers held level: the robot drives into the riser and stays
# pinned there (it stops about 3 s after the start at 0.3 m/s, 0.94 m along the course).
WALL = {"height_m": 0.4, "approach_deg": 0.0}
FLAT = {"incline_deg": 0.0, "approach_deg": 0.0}
NO_LIMIT = 100_000  # max_episode_steps: the registered TimeLimit out of the way


def _drive(env, action, steps: int):
    """Step up to ``steps`` times; the infos (reset's first) and the last step's flags."""
    infos = [env.reset(seed=0)[1]]
    terminated = truncated = False
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        if terminated or truncated:
            break
    return infos, terminated, truncated


@pytest.mark.parametrize("factor", [1.0, 2.0, 3.5])
def test_the_budget_is_factor_times_the_course_length_over_the_commanded_speed(factor: float) -> None:
    env = gym.make("CrawlerStairs-v0", time_budget_factor=factor)
    speeds = set()
    for seed in range(3):
        _, info = env.reset(seed=seed)
        speed = info["command"][0]
        speeds.add(round(speed, 6))
        assert speed == env.unwrapped.task_command[0] and 0.2 <= speed <= 0.4
        length = env.unwrapped.terrain.course_length_m
        assert info["time_budget_s"] == pytest.approx(factor * length / speed, rel=1e-12)
        assert info["time_budget_s"] == time_budget_s(length, speed, factor)
        _, _, _, _, step_info = env.step(np.zeros(4, dtype=np.float32))
        assert step_info["time_budget_s"] == info["time_budget_s"]  # fixed for the episode
    assert len(speeds) == 3  # a speed drawn each episode, and the budget follows it
    env.close()


def test_without_a_factor_there_is_no_budget() -> None:
    env = gym.make("CrawlerStep-v0")
    _, info = env.reset(seed=0)
    assert info["time_budget_s"] is None and env.unwrapped.time_budget_factor is None
    assert env.step(LEVEL_FLIPPERS)[4]["time_budget_s"] is None
    env.close()


@pytest.mark.parametrize(
    ("control", "terrain", "action"),
    [("full", {"height_m": 0.1, "approach_deg": 0.0}, STAND_STILL), ("flippers", WALL, LEVEL_FLIPPERS)],
    ids=["standing-still", "pinned-at-a-wall"],
)
def test_a_robot_that_cannot_finish_is_truncated_exactly_at_the_budget(control, terrain, action) -> None:
    env = gym.make(
        "CrawlerStep-v0",
        control=control,
        terrain=terrain,
        stuck_time_s=None,
        time_budget_factor=2.0,
        speed_range_mps=(0.3, 0.3),
        max_episode_steps=NO_LIMIT,
    )
    infos, terminated, truncated = _drive(env, action, steps=2000)
    last = infos[-1]
    budget = last["time_budget_s"]
    assert budget == pytest.approx(2.0 * env.unwrapped.terrain.course_length_m / 0.3)
    assert truncated and not terminated
    assert last["termination_reason"] is None and not last["success"] and last["progress"] < 0.5
    assert budget - 1e-9 <= last["time_s"] < budget + CONTROL_DT_S  # the first control step at or past it
    assert all(info["time_s"] < budget for info in infos[:-1])
    assert len(infos) - 1 == math.ceil(budget / CONTROL_DT_S - 1e-9)
    with pytest.raises(ResetNeeded, match=r"after the episode was truncated .*; call env\.reset\(\)"):
        env.step(action)  # TruncationGuard, outside the env, sees the truncation first
    with pytest.raises(ResetNeeded, match=r"after the episode was truncated \(the level's time budget\)"):
        env.unwrapped.step(action)  # and the env itself refuses it too, naming the budget
    env.reset(seed=1)  # a new episode steps again
    assert env.step(action)[4]["time_s"] == pytest.approx(CONTROL_DT_S)
    env.close()


def test_reaching_the_goal_within_the_budget_is_a_success() -> None:
    env = gym.make(
        "CrawlerSlope-v0", terrain=FLAT, stuck_time_s=None, time_budget_factor=2.0, max_episode_steps=NO_LIMIT
    )
    infos, terminated, truncated = _drive(env, LEVEL_FLIPPERS, steps=2000)
    assert terminated and not truncated and infos[-1]["termination_reason"] == "goal" and infos[-1]["success"]
    assert infos[-1]["time_s"] < infos[-1]["time_budget_s"]
    env.close()


def test_stuck_time_none_never_ends_a_pinned_episode_and_the_default_does() -> None:
    pinned_s = 20.0
    steps = round(pinned_s / CONTROL_DT_S)
    env = gym.make(
        "CrawlerStep-v0", terrain=WALL, speed_range_mps=(0.3, 0.3), stuck_time_s=None, max_episode_steps=NO_LIMIT
    )
    infos, terminated, truncated = _drive(env, LEVEL_FLIPPERS, steps)
    env.close()
    assert not (terminated or truncated) and len(infos) == steps + 1
    assert all(info["termination_reason"] is None for info in infos)
    assert infos[-1]["progress_m"] < 1.0 and infos[-1]["stall_time_s"] > 8.0 + STALL_SPELL_S  # pinned long past 8 s
    default = gym.make("CrawlerStep-v0", terrain=WALL, speed_range_mps=(0.3, 0.3), max_episode_steps=NO_LIMIT)
    assert default.unwrapped.termination.stuck_time_s == 8.0
    stuck, terminated, truncated = _drive(default, LEVEL_FLIPPERS, steps)
    default.close()
    assert terminated and not truncated and stuck[-1]["termination_reason"] == "stuck"
    # The same physics up to there: it ends about 8 s after the robot last made 5 cm of progress.
    assert [i["progress_m"] for i in stuck] == pytest.approx([i["progress_m"] for i in infos[: len(stuck)]])
    assert stuck[-1]["stall_time_s"] == pytest.approx(8.0, abs=CONTROL_DT_S + 1e-9)


def _new_best_times_s(infos) -> list[float]:
    """The times at which the course progress first exceeded the best so far by 5 cm."""
    best, times = infos[0]["progress_m"], [0.0]
    for info in infos[1:]:
        if info["progress_m"] > best + TerminationParams.stuck_progress_m:
            best = info["progress_m"]
            times.append(info["time_s"])
    return times


def test_stall_time_is_the_time_pinned_in_spells_of_two_seconds() -> None:
    env = gym.make(
        "CrawlerStep-v0", terrain=WALL, speed_range_mps=(0.3, 0.3), stuck_time_s=None, max_episode_steps=NO_LIMIT
    )
    infos, _, _ = _drive(env, LEVEL_FLIPPERS, steps=round(15.0 / CONTROL_DT_S))
    env.close()
    times = np.array([i["time_s"] for i in infos])
    stall = np.array([i["stall_time_s"] for i in infos])
    x = np.array([i["base_position_m"][0] for i in infos])
    pinned_at = _new_best_times_s(infos)[-1]  # the last 5 cm of new progress: from then on it is held
    assert 2.0 < pinned_at < 5.0 and x[-1] - x[times.searchsorted(pinned_at)] < 0.05  # it really stopped there
    before = times < pinned_at + STALL_SPELL_S - 1e-9
    assert np.all(stall[before] == 0.0)  # the drive there, and the spell at the wall below 2 s: no stall
    held = times[~before] - pinned_at
    assert stall[~before] == pytest.approx(held, abs=1e-9)  # from 2 s on, the whole spell counts
    assert stall[-1] == pytest.approx(15.0 - pinned_at, abs=1e-9) and stall[-1] > 10.0
    assert np.all(np.diff(stall) >= 0)


def test_an_unobstructed_drive_has_no_stall_time() -> None:
    env = gym.make("CrawlerSlope-v0", terrain=FLAT, stuck_time_s=None, max_episode_steps=NO_LIMIT)
    infos, terminated, _ = _drive(env, LEVEL_FLIPPERS, steps=2000)
    env.close()
    assert terminated and infos[-1]["termination_reason"] == "goal"
    assert all(info["stall_time_s"] == 0.0 for info in infos)


def test_short_spells_do_not_count_and_long_ones_count_whole() -> None:
    """The detector alone: a spell counts once it lasts STALL_SPELL_S, all of it, and stays counted."""
    detector = StuckDetector(TerminationParams(stuck_time_s=None))
    detector.reset(0.0)
    dt = 0.05
    progress = 0.0
    for _ in range(round(1.9 / dt)):  # 1.9 s without progress: not a stall
        assert not detector.update(progress, dt)
    assert detector.stall_time_s == 0.0
    progress += 0.1
    detector.update(progress, dt)  # new progress closes the short spell
    assert detector.stall_time_s == 0.0
    for _ in range(round(3.0 / dt)):  # 3 s held: a stall of 3 s
        assert not detector.update(progress, dt)  # never "stuck" with stuck_time_s=None
    assert detector.stall_time_s == pytest.approx(3.0)
    progress += 0.1
    detector.update(progress, dt)
    assert detector.stall_time_s == pytest.approx(3.0)  # closed, kept
    for _ in range(round(2.5 / dt)):
        detector.update(progress + 0.04, dt)  # less than 5 cm is no progress
    assert detector.stall_time_s == pytest.approx(5.5)
    detector.reset(progress)
    assert detector.stall_time_s == 0.0


def test_stuck_time_none_is_accepted_and_documented() -> None:
    env = ENV_CLASSES["CrawlerStep-v0"](stuck_time_s=None, time_budget_factor=None)
    assert env.termination.stuck_time_s is None and env.time_budget_factor is None
    env = gym.make("CrawlerStep-v0", stuck_time_s=None, time_budget_factor=np.float32(1.5))
    assert env.unwrapped.time_budget_factor == 1.5 and type(env.unwrapped.time_budget_factor) is float
    env.close()
    doc = ENV_CLASSES["CrawlerStep-v0"].__doc__
    assert "stuck_time_s=None" in doc and "time_budget_factor" in doc


@pytest.mark.parametrize(
    ("value", "error", "message"),
    [
        (0.5, ValueError, r"time_budget_factor=0\.5 must be a finite number in \[1, inf\)"),
        (float("nan"), ValueError, r"time_budget_factor=nan must be a finite number in \[1, inf\)"),
        (float("inf"), ValueError, r"time_budget_factor=inf must be a finite number in \[1, inf\)"),
        (True, TypeError, r"time_budget_factor=True \(bool\) must be a finite number in \[1, inf\)"),
        ("2", TypeError, r"time_budget_factor='2' \(str\) must be a finite number in \[1, inf\)"),
    ],
    ids=repr,
)
def test_a_bad_time_budget_factor_names_its_value_and_what_is_allowed(value, error, message) -> None:
    with pytest.raises(error, match=message):
        ENV_CLASSES["CrawlerStep-v0"](time_budget_factor=value)
    with pytest.raises(error, match=message):
        gym.make("CrawlerStep-v0", time_budget_factor=value)
