"""A difficulty curriculum for training (``crawler-gym train --curriculum``; off by default).

legged_gym's terrain curriculum (Rudin et al., "Learning to Walk in Minutes Using Massively Parallel
Deep Reinforcement Learning") moves each robot to a harder terrain row when it walked far enough and
to an easier one when it did not, and sends a robot that solves the hardest row to a random one so
that no row is forgotten. Here the rows are crawler_gym's difficulty in [0, 1]: each training env
keeps its own level, starts at ``start`` and, at the end of every episode,

* goes up by ``step`` when the robot reached the goal,
* goes down by ``step`` when it failed short of ``demote_below_progress`` of the course,
* stays otherwise (it failed late: the level is about right);

a success at the top draws the next level uniformly in [0, 1]. The level reaches the env through
``reset(options={"difficulty": ...})``, so every family of ``CrawlerMixed-v0`` follows it, and a
caller's own ``options["difficulty"]`` still wins. Validation episodes never use it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np


@dataclass(frozen=True)
class CurriculumParams:
    start: float = 0.0
    step: float = 0.1
    demote_below_progress: float = 0.5

    def __post_init__(self) -> None:
        for name, low, high in (("start", 0.0, 1.0), ("step", 1e-6, 1.0), ("demote_below_progress", 0.0, 1.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
                raise ValueError(f"curriculum {name}={value!r} must be a number in [{low:g}, {high:g}]")


class DifficultyCurriculum(gym.Wrapper):
    """The curriculum of the module docstring around one env."""

    def __init__(self, env: gym.Env, params: CurriculumParams | None = None) -> None:
        super().__init__(env)
        self.params = params or CurriculumParams()
        self.difficulty = float(self.params.start)
        # Its own stream for the draws at the top, seeded with the env: the env's stream stays as it was.
        self._rng = np.random.default_rng(0)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        options = dict(options or {})
        options.setdefault("difficulty", self.difficulty)
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            self._update(bool(info.get("success", False)), float(info.get("progress", 0.0)))
        return obs, reward, terminated, truncated, info

    def _update(self, success: bool, progress: float) -> None:
        p = self.params
        if success and self.difficulty >= 1.0 - 1e-9:
            self.difficulty = float(self._rng.uniform(0.0, 1.0))
        elif success:
            self.difficulty = min(1.0, self.difficulty + p.step)
        elif progress < p.demote_below_progress:
            self.difficulty = max(0.0, self.difficulty - p.step)
