"""Gymnasium's own env checker, with its defaults, on every registered id (headless included)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

import crawler_gym
from crawler_gym.envs.crawler_env import CrawlerEnv
from crawler_gym.sim.display import gui_display_available


@pytest.mark.parametrize("env_id", crawler_gym.ENV_IDS)
def test_check_env_passes_with_its_defaults_and_no_warning(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # every warning of the checker is a failure
        check_env(env.unwrapped)  # renders each listed mode, steps, reseeds, closes
    env.close()


def test_an_env_lists_human_only_where_a_window_can_open():
    env = gym.make("CrawlerStep-v0")
    assert CrawlerEnv.metadata["render_modes"] == ["human", "rgb_array"]  # what gym.make reads
    listed = env.metadata["render_modes"]
    assert listed == (["human", "rgb_array"] if gui_display_available() else ["rgb_array"])
    env.close()
