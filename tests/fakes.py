"""A tiny kinematic stand-in for the crawler envs, for testing the evaluation protocol.

``FakeCrawler-v0`` (``gym.make("tests.fakes:FakeCrawler-v0")`` registers it
from any process, spawned workers included) follows the public contract of
:mod:`crawler_gym.contract`: the constructor kwargs, ``reset(seed, options={"level_seed",
"difficulty", "terrain"})``, the Dict observation and the ``info`` keys the evaluator reads
(``REQUIRED_INFO_KEYS``, and ``flipper_power_w`` for the energy), but its "physics" is a rule
whose outcome can be computed by hand:

* the robot moves ``SPEED_MPS * CONTROL_DT_S`` = 0.015 m a step along a ``COURSE_M`` = 1.5 m course,
  reaching the goal after 100 steps;
* a step of ``height_m`` stands at the course's middle (crossed at step 50); the robot climbs it
  iff ``|height_m| <= 0.15 + 0.25 * clip(mean(front flipper actions), 0, 1)``, else it tips over
  there (``roll_rad`` = 1.5);
* past the step ``roll_rad = radians(approach_deg) * height_m`` and ``pitch_rad = height_m``;
* ``flipper_power_w`` = 10 * sum(|action change|) / dt; a flipper-wall contact is counted each step
  on which any action magnitude exceeds 0.95 in the ``corridor`` family.

Also here: factories for ``package.module:factory`` policy specs (:func:`raise_front_policy`,
:func:`level_policy`).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from crawler_gym.contract import CONTROL_DT_S, HEIGHTMAP_CLIP_M, PATCH_GRID, PROPRIO, PROPRIO_SIZE, SPLIT_RANGES

FAKE_ENV_ID = "FakeCrawler-v0"
QUALIFIED_FAKE_ENV_ID = f"{__name__}:{FAKE_ENV_ID}"
SPEED_MPS = 0.3
COURSE_M = 1.5
STEP_AT_M = 0.75
MAX_EPISODE_STEPS = 150


def climbable_height_m(front_action_mean: float) -> float:
    """The highest step the fake robot climbs with this mean front-flipper action."""
    return 0.15 + 0.25 * float(np.clip(front_action_mean, 0.0, 1.0))


class FakeCrawlerEnv(gym.Env):
    """Kinematic toy with the crawler envs' interface (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": round(1.0 / CONTROL_DT_S)}

    def __init__(
        self,
        difficulty: float | None = None,
        split: str = "train",
        terrain: dict[str, Any] | None = None,
        action_mode: str = "absolute",
        control: str = "flippers",
        render_mode: str | None = None,
        family: str = "step",
    ) -> None:
        if split not in SPLIT_RANGES:
            raise ValueError(f"split={split!r} is not one of {list(SPLIT_RANGES)}")
        self.difficulty, self.split, self.family = difficulty, split, family
        self.terrain_overrides = dict(terrain or {})
        self.action_mode, self.control, self.render_mode = action_mode, control, render_mode
        size = 4 if control == "flippers" else 6
        self.action_space = spaces.Box(-1.0, 1.0, shape=(size,), dtype=np.float32)
        self.observation_space = spaces.Dict(
            {
                "proprio": spaces.Box(-np.inf, np.inf, shape=(PROPRIO_SIZE,), dtype=np.float32),
                "heightmap": spaces.Box(-HEIGHTMAP_CLIP_M, HEIGHTMAP_CLIP_M, shape=PATCH_GRID.shape, dtype=np.float32),
            }
        )
        self.closed = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - {"terrain", "difficulty", "level_seed"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}")
        difficulty = options.get("difficulty", self.difficulty)
        lo, hi = SPLIT_RANGES[self.split]
        level_seed = options.get("level_seed")
        if level_seed is None:
            level_seed = int(self.np_random.integers(lo, hi))
        if not lo <= int(level_seed) < hi:
            raise ValueError(f"level_seed={level_seed} is not in the {self.split!r} split")
        rng = np.random.default_rng(int(level_seed))
        d = float(rng.uniform(0, 1)) if difficulty is None else float(difficulty)
        params = {"height_m": 0.4 * d * float(rng.uniform(0.8, 1.0)), "approach_deg": float(rng.uniform(0.0, 75.0))}
        params.update({**self.terrain_overrides, **dict(options.get("terrain") or {})})
        self.params, self.level_seed, self.episode_difficulty = params, int(level_seed), d
        self.position_m, self.steps, self.collisions = 0.0, 0, 0
        self.previous_action = np.zeros(self.action_space.shape, dtype=np.float64)
        self.roll, self.pitch, self.past_step = 0.0, 0.0, False
        return self._obs(), self._info(None, power_w=0.0)

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(self.action_space.shape), -1.0, 1.0)
        power_w = 10.0 * float(np.sum(np.abs(a - self.previous_action))) / CONTROL_DT_S
        self.previous_action = a
        self.steps += 1
        self.position_m += SPEED_MPS * CONTROL_DT_S
        if self.family == "corridor" and np.any(np.abs(a) > 0.95):
            self.collisions += 1
        reason: str | None = None
        height = float(self.params["height_m"])
        if not self.past_step and self.position_m >= STEP_AT_M - 1e-9:
            if abs(height) <= climbable_height_m(float(np.mean(a[:2]))):
                self.past_step = True
            else:
                self.roll, reason = 1.5, "tipped_over"
        if self.past_step:
            self.roll = math.radians(float(self.params["approach_deg"])) * height
            self.pitch = height
        if reason is None and self.position_m >= COURSE_M - 1e-9:
            reason = "goal"
        reward = (
            SPEED_MPS * CONTROL_DT_S + (10.0 if reason == "goal" else 0.0) - (10.0 if reason == "tipped_over" else 0.0)
        )
        return self._obs(), reward, reason is not None, False, self._info(reason, power_w)

    def _obs(self) -> dict[str, np.ndarray]:
        proprio = np.zeros(PROPRIO_SIZE, dtype=np.float32)
        proprio[PROPRIO["roll"]] = self.roll
        proprio[PROPRIO["pitch"]] = self.pitch
        proprio[PROPRIO["command"]] = (SPEED_MPS, 0.0)
        return {"proprio": proprio, "heightmap": np.zeros(PATCH_GRID.shape, dtype=np.float32)}

    def _info(self, reason: str | None, power_w: float) -> dict[str, Any]:
        return {
            "success": reason == "goal",
            "termination_reason": reason,
            "progress": min(1.0, self.position_m / COURSE_M),
            "roll_rad": self.roll,
            "pitch_rad": self.pitch,
            "flipper_collisions": self.collisions,
            "reward_terms": {"progress": SPEED_MPS * CONTROL_DT_S},
            "terrain": {"family": self.family, **self.params},
            "level_seed": self.level_seed,
            "base_position_m": (self.position_m, 0.0, 0.2),
            "yaw_rad": 0.0,
            "flipper_power_w": power_w,
        }

    def close(self) -> None:
        self.closed += 1


class ConstantPolicy:
    """Always the same action, with the SB3 ``predict`` call."""

    def __init__(self, action: np.ndarray) -> None:
        self.action = np.asarray(action, dtype=np.float32)

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        return self.action.copy(), state


def raise_front_policy(env: gym.Env) -> ConstantPolicy:
    """Front flippers fully raised: the fake robot climbs steps up to 0.40 m."""
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    action[:2] = 1.0
    return ConstantPolicy(action)


def level_policy(env: gym.Env) -> ConstantPolicy:
    """Every flipper level (action 0): the fake robot climbs steps up to 0.15 m."""
    return ConstantPolicy(np.zeros(env.action_space.shape, dtype=np.float32))


# Three test-split levels of the fake env whose outcomes the protocol tests compute by hand: a
# 0.10 m step (level flippers climb it), a 0.30 m one (only raised ones do) and a 0.20 m one cut
# by the entry's own 30-step limit.
FAKE_LEVEL_SEED = 2**31 + 11
FAKE_SUITE_ENTRIES: tuple[dict[str, Any], ...] = (
    {
        "id": "low",
        "env_id": QUALIFIED_FAKE_ENV_ID,
        "family": "step",
        "difficulty": 0.2,
        "level_seed": FAKE_LEVEL_SEED,
        "terrain": {"height_m": 0.10, "approach_deg": 30.0},
    },
    {
        "id": "high",
        "env_id": QUALIFIED_FAKE_ENV_ID,
        "family": "step",
        "difficulty": 0.8,
        "level_seed": FAKE_LEVEL_SEED + 1,
        "terrain": {"height_m": 0.30, "approach_deg": 0.0},
    },
    {
        "id": "short",
        "env_id": QUALIFIED_FAKE_ENV_ID,
        "family": "step",
        "difficulty": 0.5,
        "level_seed": FAKE_LEVEL_SEED + 2,
        "terrain": {"height_m": 0.20, "approach_deg": 60.0},
        "max_episode_steps": 30,
    },
)


def register_fake_env() -> None:
    """Register ``FakeCrawler-v0`` (idempotent)."""
    if FAKE_ENV_ID not in gym.registry:
        gym.register(FAKE_ENV_ID, entry_point=f"{__name__}:FakeCrawlerEnv", max_episode_steps=MAX_EPISODE_STEPS)


register_fake_env()
