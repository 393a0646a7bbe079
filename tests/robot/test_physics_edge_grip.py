"""Edge grip (grousers) judged by driving the robot (issue 12: item 1).

The reproduced stalls of the smooth belt are climbed by the reference controller, a scripted
schedule climbs standard stairs, and what is out of reach still is.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401  (registers the envs)
from crawler_gym.control import make_policy
from crawler_gym.robot import DEFAULT_SPEC
from crawler_gym.robot.spec import FIRST_HULL_SPEC
from crawler_gym.sim import Simulation
from crawler_gym.sim.scenarios import CONTROL_DT_S, StairClimbSchedule, StepClimbSchedule, stairs_boxes, step_boxes

PAPER_STEP_SEED_BASE = 2**31 + 900_000  # evaluate.paper_study.suite: test split, task (a)


def _paper_step(
    approach_deg: float, seed_index: int, **env_kwargs
) -> tuple[str, int, dict[str, object], dict[str, object]]:
    level = PAPER_STEP_SEED_BASE + 100 * seed_index + round(approach_deg / 5)
    terrain = {"height_m": 0.30, "approach_deg": approach_deg, "side": "right"}
    return "CrawlerStep-v0", level, {"split": "test", **env_kwargs}, {"difficulty": 0.5, "terrain": terrain}


# The stalls of the smooth belt (issue 12), each on the robot and drive it was recorded with; both
# stall there with the smooth belt of the first model. The step stall rests the hull on the edge: the
# 8 cm belly of the hull of issue 12 item 5 clears that edge, so it is reproduced on the first hull,
# and with the open-loop drive it was found with: with the yaw-rate loop (issue 13) the smooth belt
# of the first model climbs it, and the 55 deg level that stalled beside it (docs/traction.md).
STALLS = {
    # validation stairs, 0.14 m rise: with the paper's h_F the front flipper tips press the riser
    "stairs_dead_point": ("CrawlerStairs-v0", 1073771927, {"split": "validation", "difficulty": 0.3}, {}, DEFAULT_SPEC),
    # the paper's task (a): 0.30 m step at 50 deg, hull and one track on the step's edge
    "step_50deg": (*_paper_step(50.0, 3, yaw_rate_loop=False), FIRST_HULL_SPEC),
}


def _reference_episode(case: str, spec, drive: dict | None = None) -> str | None:
    env_id, level, make_kwargs, options, _ = STALLS[case]
    env = gym.make(env_id, robot_spec=spec, **{**make_kwargs, **(drive or {})})
    try:
        # The reference on the observation's patch, the controller these stalls were recorded with: on the
        # level's map (h_F on 2 cm cells) the smooth belt climbs the stairs level, and on the first hull
        # with the open-loop drive the grousered belt runs out of time at 50 deg (the env's defaults climb).
        policy = make_policy("geometric", env, level_map=None)  # the paper's h_F, on the patch
        obs, info = env.reset(seed=level, options={"level_seed": level, **options})
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs, deterministic=True)[0])
            done = terminated or truncated
        return info["termination_reason"]
    finally:
        env.close()


@pytest.mark.slow  # five episodes of 10-40 s
@pytest.mark.parametrize("case", list(STALLS))
def test_reference_climbs_where_the_smooth_belt_stalls(case: str) -> None:
    robot = STALLS[case][-1]
    # the belt the stall was found on: no grousers, the load at Bullet's contact points (with the
    # calibrated run pressure the smooth belt itself climbs the two step levels)
    smooth = robot.with_changes(grouser_height_m=0.0, run_pressure_gyration_ratio=1.0)
    assert _reference_episode(case, smooth) != "goal"  # it still reproduces
    assert _reference_episode(case, robot) == "goal"
    if robot != DEFAULT_SPEC:
        assert _reference_episode(case, DEFAULT_SPEC, drive={"yaw_rate_loop": None}) == "goal"  # the env's defaults


@pytest.mark.slow  # twenty flights of 6-14 s
def test_scripted_schedule_climbs_standard_stairs() -> None:
    climbed = []
    with Simulation() as sim:
        n = round(CONTROL_DT_S / sim.physics_dt_s)
        for seed in range(20):
            rng = np.random.default_rng(seed)
            rise, run, steps = rng.uniform(0.15, 0.18), rng.uniform(0.25, 0.30), int(rng.integers(3, 6))
            yaw, y0, speed = math.radians(rng.uniform(-5, 5)), rng.uniform(-0.1, 0.1), rng.uniform(0.2, 0.4)
            sim.load_terrain(stairs_boxes(rise, run, steps, start_x_m=1.0))
            schedule = StairClimbSchedule(1.0, rise, run, steps)
            sim.reset_robot((0.0, y0, None), yaw, schedule.initial())
            sim.set_drive(speed, 0.0)
            top_z = steps * rise + DEFAULT_SPEC.pulley_radius_m
            done = False
            for _ in range(round(25.0 / CONTROL_DT_S)):
                state = sim.robot_state()
                past_top = state.position_m[0] > schedule.top_x_m + DEFAULT_SPEC.body_length_m
                if past_top and state.position_m[2] > top_z - 0.02 and abs(state.pitch_rad) < 0.05:
                    done = True
                    break
                sim.set_flipper_targets(schedule(state.position_m, state.pitch_rad))
                sim.step(n)
            climbed.append(done)
    assert sum(climbed) >= 19, f"climbed {sum(climbed)} of 20: {climbed}"


@pytest.mark.slow  # four 15 s drives
@pytest.mark.parametrize("flippers", ["scripted_steep", "front_vertical", "rear_push", "level"])
def test_a_vertical_wall_is_never_climbed(flippers: str) -> None:
    """A 1 m wall: the raised flipper tip reaches r + L_F + r = 0.45 m, the wall's top never."""
    height = 1.0
    schedule = StepClimbSchedule(1.0, height, approach_rad=1.4, rear_push_rad=-1.2)
    policies = {
        "scripted_steep": lambda s: schedule.initial() if s is None else schedule(s.position_m, s.pitch_rad),
        "front_vertical": lambda s: (1.5, 1.5, -0.5, -0.5),
        "rear_push": lambda s: (0.9, 0.9, -1.2, -1.2),
        "level": lambda s: (0.0, 0.0, 0.0, 0.0),
    }
    policy = policies[flippers]
    with Simulation() as sim:
        sim.load_terrain(step_boxes(height, start_x_m=1.0))
        sim.reset_robot((0.0, 0.0, None), 0.0, policy(None))
        sim.set_drive(0.3, 0.0)
        n = round(CONTROL_DT_S / sim.physics_dt_s)
        top = 0.0
        for _ in range(round(15.0 / CONTROL_DT_S)):
            state = sim.robot_state()
            top = max(top, float(state.position_m[2]))
            sim.set_flipper_targets(policy(state))
            sim.step(n)
    assert top < 0.6, f"body centre rose to {top:.2f} m"
