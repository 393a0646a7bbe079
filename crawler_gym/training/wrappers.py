"""Training-only env wrappers, named in a hyperparameter file's ``env_wrapper`` key (rl-zoo's format;
read by :func:`crawler_gym.training.config.parse_env_wrapper`).

A wrapper here shapes what an agent is trained on, never what an episode does: evaluation runs the
plain env, so these modules are outside the evaluation's code fingerprint and adding one re-scores
no leaderboard row.

:class:`ResidualPenalty` charges a residual agent for departing from the reference controller:

    reward -= weight * mean(|residual_i|, i = the four flippers) * control_dt

The env's own effort terms charge the *changes* of the flipper targets; they leave a residual that
holds the flippers away from the controller's angles for free, and such an offset costs energy on
every family while it helps only where the controller fails (docs/training.md). The L1 form pulls a
residual to exactly zero where it does not pay for itself, rather than only shrinking it. The term
is added to ``info["reward_terms"]`` as ``residual`` so that the terms still sum to the reward.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from crawler_gym.contract import CONTROL_DT_S

RESIDUAL_TERM = "residual"


class ResidualPenalty(gym.Wrapper):
    """The residual penalty of the module docstring, around a ``action_mode="residual"`` env."""

    def __init__(self, env: gym.Env, weight: float = 1.0) -> None:
        super().__init__(env)
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not math.isfinite(weight) or weight < 0:
            raise ValueError(f"ResidualPenalty weight={weight!r} must be a finite number >= 0")
        mode = getattr(env.unwrapped, "action_mode", None)
        if mode != "residual":
            raise ValueError(f"ResidualPenalty needs action_mode='residual'; this env has action_mode={mode!r}")
        self.weight = float(weight)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        # The env has validated the action (finite, right shape); the residual is its clipped flipper part.
        residual = np.clip(np.asarray(action, dtype=np.float64)[:4], -1.0, 1.0)
        term = -self.weight * float(np.mean(np.abs(residual))) * CONTROL_DT_S
        info = {**info, "reward_terms": {**info.get("reward_terms", {}), RESIDUAL_TERM: term}}
        return obs, float(reward) + term, terminated, truncated, info


# The wrappers a config may name, by their import path (the path is what rl-zoo imports).
TRAINING_WRAPPERS: dict[str, type[gym.Wrapper]] = {f"{__name__}.{cls.__name__}": cls for cls in (ResidualPenalty,)}


def apply_wrappers(env: gym.Env, wrappers: list[tuple[str, dict[str, Any]]]) -> gym.Env:
    """``env`` inside each parsed wrapper in order (the first is innermost, as in rl-zoo)."""
    for path, kwargs in wrappers:
        env = TRAINING_WRAPPERS[path](env, **kwargs)
    return env
