"""What a Gymnasium user can get wrong: stepping outside an episode, bad arguments and reset
options, and asking for the GUI on a machine without a display."""

from __future__ import annotations

import inspect
import os
import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import crawler_gym  # noqa: F401  (registers the ids)
from crawler_gym.envs import CrawlerEnv
from crawler_gym.envs.registered import ENV_CLASSES
from crawler_gym.robot.spec import DEFAULT_SPEC

ENV_ID = "CrawlerStep-v0"
ZERO_ACTION = np.zeros(4, dtype=np.float32)
STUCK_AT_ONCE = {"stuck_time_s": 0.05}  # no 5 cm of progress in one control step: terminated "stuck"


def _bare(**kwargs) -> CrawlerEnv:
    """The env class itself, without gym.make's PassiveEnvChecker, OrderEnforcing and TimeLimit."""
    return ENV_CLASSES[ENV_ID](**kwargs)


# --- step outside an episode -----------------------------------------------------------------
@pytest.mark.parametrize("make", [_bare, lambda **kw: gym.make(ENV_ID, **kw)], ids=["bare", "gym.make"])
def test_step_before_the_first_reset_raises_reset_needed(make):
    env = make()
    with pytest.raises(ResetNeeded, match=r"before .*reset\(\)"):
        env.step(ZERO_ACTION)
    env.close()


@pytest.mark.parametrize("make", [_bare, lambda **kw: gym.make(ENV_ID, **kw)], ids=["bare", "gym.make"])
def test_step_after_terminated_raises_until_reset(make):
    env = make(**STUCK_AT_ONCE)
    env.reset(seed=0)
    _, _, terminated, truncated, info = env.step(ZERO_ACTION)
    assert terminated and not truncated and info["termination_reason"] == "stuck"
    with pytest.raises(ResetNeeded, match=r"after the episode terminated \(stuck\); call env\.reset\(\)"):
        env.step(ZERO_ACTION)
    env.reset(seed=1)
    assert env.step(ZERO_ACTION)[2]  # a new episode steps again (and is stuck again at once)
    env.close()


def test_the_goal_bonus_is_paid_once(monkeypatch):
    """The issue's symptom: a step after reaching the goal paid the bonus again."""
    monkeypatch.setattr(CrawlerEnv, "_termination_reason", lambda self, state, progress_m: "goal")
    env = _bare(difficulty=0.0)
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(ZERO_ACTION)
    assert terminated and info["reward_terms"]["goal"] == env.weights.goal_bonus
    with pytest.raises(ResetNeeded, match=r"terminated \(goal\)"):
        env.step(ZERO_ACTION)
    env.close()


def test_step_after_truncated_raises_until_reset():
    env = gym.make(ENV_ID, difficulty=0.0, max_episode_steps=2)
    env.reset(seed=0)
    assert env.step(ZERO_ACTION)[3] is False
    _, _, terminated, truncated, _ = env.step(ZERO_ACTION)
    assert truncated and not terminated
    with pytest.raises(ResetNeeded, match=r"truncated \(time limit\); call env\.reset\(\)"):
        env.step(ZERO_ACTION)
    env.reset(seed=0)
    assert env.step(ZERO_ACTION)[3] is False
    env.close()


def test_vector_envs_autoreset_across_the_guard():
    """Gymnasium's vector envs reset a sub-env on the step after its episode ended, never step it."""
    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="sync", difficulty=0.0, max_episode_steps=2)
    envs.reset(seed=0)
    for _ in range(5):
        envs.step(np.zeros((2, 4), dtype=np.float32))
    envs.close()


def test_a_failed_reset_leaves_the_env_usable_for_a_correct_one():
    env = _bare(difficulty=0.5)
    env.reset(seed=0)
    env.step(ZERO_ACTION)
    position = env.sim.robot_state().position_m.copy()
    with pytest.raises(ValueError, match="level_seed"):
        env.reset(options={"level_seed": 2**31})  # refused before anything changed
    np.testing.assert_array_equal(env.sim.robot_state().position_m, position)
    env.step(ZERO_ACTION)  # the episode it had is still running
    with pytest.raises(ValueError, match="height_m"):
        env.reset(options={"terrain": {"height_m": 9.0}})  # refused by the terrain generator, before anything changed
    position = env.sim.robot_state().position_m.copy()
    env.step(ZERO_ACTION)  # the episode it had is still running, as after the refusal above
    assert not np.array_equal(env.sim.robot_state().position_m, position)
    _, info = env.reset(seed=3, options={"terrain": {"height_m": 0.2}})
    assert info["terrain"]["height_m"] == pytest.approx(0.2)
    _, reference = _bare(difficulty=0.5).reset(seed=3, options={"terrain": {"height_m": 0.2}})
    assert info == reference  # the failures left nothing behind
    env.step(ZERO_ACTION)
    env.close()


# --- constructor arguments -------------------------------------------------------------------
BAD_ARGUMENTS = [
    # (argument, bad value, exception, fragment of the message)
    ("difficulty", 1.5, ValueError, r"difficulty=1\.5 must be a finite number in \[0, 1\]"),
    ("difficulty", float("nan"), ValueError, r"difficulty=nan must be a finite"),
    ("difficulty", "hard", TypeError, r"difficulty='hard' \(str\)"),
    ("difficulty", True, TypeError, r"difficulty=True \(bool\)"),
    ("split", "val", ValueError, r"split='val' must be one of \['train', 'validation', 'test'\]"),
    ("split", 1, TypeError, r"split=1 \(int\) must be one of"),
    ("terrain", {"heigth_m": 0.3}, ValueError, r"unknown step parameter\(s\) \['heigth_m'\]"),
    ("terrain", {"height_m": float("nan")}, ValueError, r"step\.height_m must be finite"),
    ("terrain", [("height_m", 0.3)], TypeError, r"terrain=.* must be None or a dict"),
    (
        "action_mode",
        "velocity",
        ValueError,
        r"action_mode='velocity' must be one of \['absolute', 'delta', 'residual'\]",
    ),
    ("control", "both", ValueError, r"control='both' must be one of \['flippers', 'full'\]"),
    ("control", None, ValueError, r"control=None must be one of"),
    ("render_mode", "rgb", ValueError, r"render_mode='rgb' must be one of \['human', 'rgb_array', None\]"),
    ("speed_range_mps", (0.4, 0.2), ValueError, r"0 < low <= high <= belt_max_speed_mps=0\.6"),
    ("speed_range_mps", (0.0, 0.2), ValueError, r"speed_range_mps\[0\]=0\.0 must be a finite number in \(0, 0\.6\]"),
    ("speed_range_mps", (0.2, 5.0), ValueError, r"speed_range_mps\[1\]=5\.0"),
    ("speed_range_mps", (0.2, float("inf")), ValueError, r"speed_range_mps\[1\]=inf"),
    ("speed_range_mps", 0.3, TypeError, r"speed_range_mps=0\.3 must be two numbers"),
    ("residual_scale", 0.0, ValueError, r"residual_scale=0\.0 must be a finite number in \(0, 2\]"),
    ("residual_scale", float("nan"), ValueError, r"residual_scale=nan"),
    ("heightmap_noise_m", -0.01, ValueError, r"heightmap_noise_m=-0\.01 must be a finite number in \[0, inf\)"),
    ("proprio_noise_std", float("inf"), ValueError, r"proprio_noise_std=inf must be a finite"),
    ("progress_weight", -1.0, ValueError, r"progress_weight=-1\.0 must be a finite number in \[0, inf\)"),
    ("tilt_weight", float("nan"), ValueError, r"tilt_weight=nan"),
    ("roll_threshold_deg", 200.0, ValueError, r"roll_threshold_deg=200\.0 must be a finite number in \[0, 180\]"),
    ("pitch_threshold_deg", 95.0, ValueError, r"pitch_threshold_deg=95\.0 must be a finite number in \[0, 90\]"),
    ("angular_speed_weight", -0.1, ValueError, r"angular_speed_weight=-0\.1"),
    ("effort_weight", "0.02", TypeError, r"effort_weight='0\.02' \(str\)"),
    ("jerk_weight", float("inf"), ValueError, r"jerk_weight=inf"),
    ("collision_weight", -1, ValueError, r"collision_weight=-1 must be"),
    ("goal_bonus", True, TypeError, r"goal_bonus=True \(bool\)"),
    ("tip_over_penalty", -50.0, ValueError, r"tip_over_penalty=-50\.0"),
    ("tip_over_deg", 0, ValueError, r"tip_over_deg=0 must be a finite number in \(0, 180\]"),
    ("tip_over_deg", 181.0, ValueError, r"tip_over_deg=181\.0"),
    ("stuck_time_s", -1, ValueError, r"stuck_time_s=-1 must be a finite number in \(0, inf\)"),
    ("stuck_time_s", float("nan"), ValueError, r"stuck_time_s=nan"),
    ("stuck_time_s", 0.0, ValueError, r"stuck_time_s=0\.0"),
    (
        "stuck_time_s",
        "8",
        TypeError,
        r"stuck_time_s='8' \(str\) must be a finite number in \(0, inf\)",
    ),  # None is allowed: never "stuck"
    ("time_budget_factor", 0.5, ValueError, r"time_budget_factor=0\.5 must be a finite number in \[1, inf\)"),
    ("time_budget_factor", True, TypeError, r"time_budget_factor=True \(bool\)"),  # more in test_time_budget.py
    (
        "robot_spec",
        {"body_length_m": 0.45},
        TypeError,
        r"robot_spec=.* \(dict\) must be a crawler_gym\.robot\.RobotSpec",
    ),
    ("render_size", (0, 120), ValueError, r"render_size\[0\] \(width\)=0 must be an int >= 1"),
    ("render_size", (160, 120.0), TypeError, r"render_size\[1\] \(height\)=120\.0 \(float\) must be an int"),
    ("render_size", 160, TypeError, r"render_size=160 must be two positive ints"),
    ("domain_randomization", "wild", ValueError, r"domain_randomization='wild' is no named range set"),
    ("yaw_rate_loop", "on", TypeError, r"yaw_rate_loop='on' \(str\) must be True, False or None"),
    ("yaw_rate_loop", 1, TypeError, r"yaw_rate_loop=1 \(int\) must be True, False or None"),
    (
        "domain_randomization",
        {"gravity": (0.9, 1.1)},
        ValueError,
        r"unknown domain_randomization parameter\(s\) \['gravity'\]",
    ),
    (
        "domain_randomization",
        {"friction_scale": 1.0},
        ValueError,
        r"domain_randomization\['friction_scale'\] must be a pair",
    ),
]


def test_the_table_covers_every_constructor_argument():
    parameters = set(inspect.signature(CrawlerEnv.__init__).parameters) - {"self", "unknown"}
    assert {name for name, *_ in BAD_ARGUMENTS} == parameters


@pytest.mark.parametrize(("name", "value", "error", "message"), BAD_ARGUMENTS, ids=lambda v: repr(v)[:30])
def test_a_bad_argument_names_itself_its_value_and_what_is_allowed(name, value, error, message):
    with pytest.raises(error, match=message):
        _bare(**{name: value})
    with pytest.raises(error, match=message):  # gym.make keeps the type and the message
        gym.make(ENV_ID, **{name: value})


NUMPY_ARGUMENTS = {
    "difficulty": np.float32(0.5),
    "terrain": {"height_m": np.float32(0.2), "approach_deg": np.int64(30)},
    "speed_range_mps": (np.float32(0.25), np.float64(0.35)),
    "residual_scale": np.float32(0.5),
    "heightmap_noise_m": np.float64(0.0),
    "proprio_noise_std": np.float32(0.0),
    "progress_weight": np.float32(5.0),
    "tilt_weight": np.int64(2),
    "roll_threshold_deg": np.float32(25.0),
    "pitch_threshold_deg": np.int32(40),
    "angular_speed_weight": np.float16(0.5),
    "effort_weight": np.float64(0.01),
    "jerk_weight": np.float32(0.0),
    "collision_weight": np.int64(1),
    "goal_bonus": np.float32(20.0),
    "tip_over_penalty": np.float32(20.0),
    "tip_over_deg": np.int64(80),
    "stuck_time_s": np.float32(4.0),
    "time_budget_factor": np.float64(2.0),
    "render_size": (np.int64(64), np.int32(48)),
}


def test_numpy_scalars_are_accepted_and_stored_as_python_numbers():
    env = _bare(render_mode="rgb_array", robot_spec=DEFAULT_SPEC, **NUMPY_ARGUMENTS)
    assert env.difficulty == 0.5 and type(env.difficulty) is float
    assert env.speed_range_mps == (pytest.approx(0.25), pytest.approx(0.35))
    assert all(type(v) is float for v in env.speed_range_mps)
    assert env.render_size == (64, 48) and all(type(v) is int for v in env.render_size)
    assert env.weights.tilt_weight == 2.0 and type(env.weights.tilt_weight) is float
    assert env.termination.tip_over_deg == 80.0 and env.termination.stuck_time_s == 4.0
    assert env.time_budget_factor == 2.0 and type(env.time_budget_factor) is float
    _, info = env.reset(seed=np.int64(4), options={"level_seed": np.int64(12), "difficulty": np.float32(0.25)})
    assert (info["level_seed"], info["difficulty"]) == (12, 0.25)
    assert info["terrain"]["height_m"] == pytest.approx(0.2)
    env.step(ZERO_ACTION)
    assert env.render().shape == (48, 64, 3)
    env.close()


# --- reset options ---------------------------------------------------------------------------
BAD_RESET_OPTIONS = [
    ({"level_seed": 3.7}, TypeError, r"options\['level_seed'\]=3\.7 \(float\) must be an int in \[0, 4294967296\)"),
    ({"level_seed": 3.0}, TypeError, r"options\['level_seed'\]=3\.0 \(float\)"),
    ({"level_seed": True}, TypeError, r"options\['level_seed'\]=True \(bool\)"),
    ({"level_seed": np.bool_(True)}, TypeError, r"\(bool_?\)"),
    ({"level_seed": "7"}, TypeError, r"options\['level_seed'\]='7' \(str\)"),
    ({"level_seed": -1}, ValueError, r"options\['level_seed'\]=-1 must be an int in \[0, 4294967296\)"),
    ({"level_seed": 2**32}, ValueError, r"options\['level_seed'\]=4294967296 must be an int"),
    (
        {"level_seed": 2**30},
        ValueError,
        r"=1073741824 belongs to the 'validation' split, but this env uses split='train': its level seeds are ints in \[0, 1073741824\)",
    ),
    ({"difficulty": 1.01}, ValueError, r"options\['difficulty'\]=1\.01 must be a finite number in \[0, 1\]"),
    ({"difficulty": float("nan")}, ValueError, r"options\['difficulty'\]=nan"),
    ({"difficulty": "0.5"}, TypeError, r"options\['difficulty'\]='0\.5' \(str\)"),
    ({"terrain": 0.3}, TypeError, r"options\['terrain'\]=0\.3 must be None or a dict"),
    ({"terrain": {"height_m": 0.9}}, ValueError, r"step\.height_m=0\.9 is outside the allowed range"),
    ({"terrain": {"hieght_m": 0.2}}, ValueError, r"unknown step parameter\(s\) \['hieght_m'\]"),
    (
        {"seed": 3},
        ValueError,
        r"unknown reset option\(s\) \['seed'\]; allowed: \['difficulty', 'level_seed', 'terrain'\]",
    ),
]


@pytest.mark.parametrize(("options", "error", "message"), BAD_RESET_OPTIONS, ids=lambda v: repr(v)[:30])
def test_a_bad_reset_option_names_itself_its_value_and_what_is_allowed(options, error, message):
    env = _bare()
    with pytest.raises(error, match=message):
        env.reset(seed=0, options=options)
    env.reset(seed=0)  # and the env still resets
    env.close()


@pytest.mark.parametrize(
    ("seed", "error", "message"),
    [
        (-1, ValueError, r"seed=-1 must be an int >= 0"),
        (1.5, TypeError, r"seed=1\.5 \(float\)"),
        (True, TypeError, r"seed=True \(bool\)"),
    ],
)
def test_a_bad_seed_is_refused(seed, error, message):
    env = _bare()
    with pytest.raises(error, match=message):
        env.reset(seed=seed)
    env.close()


def test_options_must_be_a_dict():
    env = _bare()
    with pytest.raises(TypeError, match=r"options=\['difficulty'\] must be None or a dict"):
        env.reset(options=["difficulty"])
    env.close()


def test_a_level_seed_of_the_env_split_is_accepted_as_a_numpy_int():
    env = _bare(split="test")
    _, info = env.reset(seed=0, options={"level_seed": np.uint32(2**31 + 5)})
    assert info["level_seed"] == 2**31 + 5 and type(info["level_seed"]) is int
    env.close()


# --- no display ------------------------------------------------------------------------------
HEADLESS_SCRIPT = textwrap.dedent(
    """
    import gymnasium as gym
    import crawler_gym
    from gymnasium.utils.env_checker import check_env
    from crawler_gym.sim import Simulation

    attempts = {
        "make": lambda: gym.make("CrawlerStep-v0", render_mode="human"),
        "check_env": lambda: check_env(gym.make("CrawlerStep-v0").unwrapped),
        "human_listed": lambda: print("human listed:", "human" in gym.make("CrawlerStep-v0").metadata["render_modes"]),
        "simulation": lambda: Simulation(gui=True),
    }
    for name, attempt in attempts.items():
        try:
            attempt()
            print(name, "NO ERROR")
        except RuntimeError as error:
            print(name, "RuntimeError:", error)
    print("process survived")
    """
)


@pytest.mark.parametrize("display", [None, ":99"], ids=["no DISPLAY", "unreachable DISPLAY"])
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the X11 display probe is Linux's")
def test_human_render_without_a_display_raises_instead_of_ending_the_process(display):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    if display is not None:
        env["DISPLAY"] = display  # nothing listens there: PyBullet would print "cannot connect" and exit
    run = subprocess.run([sys.executable, "-c", HEADLESS_SCRIPT], env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    lines = run.stdout.splitlines()
    assert lines[-1] == "process survived"
    # Where no window can open, an env lists only rgb_array, so Gymnasium's check_env (which makes each listed mode) passes.
    assert "check_env NO ERROR" in lines and "human listed: False" in lines
    for name in ("make", "simulation"):
        (line,) = [line for line in lines if line.startswith(name + " ")]
        assert "RuntimeError:" in line and "DISPLAY" in line
        assert "render_mode='rgb_array'" in line and "PyBullet DIRECT with its Tiny renderer" in line
