"""Training-only wrappers (``env_wrapper`` in a hyperparameter file): the residual penalty charges what
its docstring says, keeps the reward terms summing to the reward, and bad entries are clear errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml

from crawler_gym.contract import CONTROL_DT_S
from crawler_gym.training.config import load_config, parse_env_wrapper
from crawler_gym.training.wrappers import ResidualPenalty
from tests.training.short_runs import logged_scalars

PATH = "crawler_gym.training.wrappers.ResidualPenalty"


def _residual_env():
    return gym.make("crawler_gym:CrawlerStep-v0", action_mode="residual", max_episode_steps=40)


def test_the_penalty_is_the_mean_absolute_residual_a_second_and_leaves_the_episode_alone():
    plain, wrapped = _residual_env(), ResidualPenalty(_residual_env(), weight=2.0)
    plain.reset(seed=3)
    wrapped.reset(seed=3)
    residuals = [np.array([0.5, -0.5, 0.0, 1.0]), np.array([3.0, -3.0, 0.2, 0.0]), np.zeros(4)]
    for action in residuals:
        obs_p, reward_p, *_ = plain.step(action)
        obs_w, reward_w, _, _, info = wrapped.step(action)
        clipped = np.clip(action, -1, 1)
        expected = -2.0 * np.mean(np.abs(clipped)) * CONTROL_DT_S
        assert info["reward_terms"]["residual"] == pytest.approx(expected)
        assert reward_w == pytest.approx(reward_p + expected)
        assert sum(info["reward_terms"].values()) == pytest.approx(reward_w)
        # the wrapper changes what the agent is paid, never what the robot does
        np.testing.assert_array_equal(obs_w["proprio"], obs_p["proprio"])
    assert expected == 0.0  # a zero residual is free: the reference controller costs nothing extra


def test_the_penalty_refuses_an_env_without_a_residual():
    env = gym.make("crawler_gym:CrawlerStep-v0", action_mode="absolute")
    with pytest.raises(ValueError, match="action_mode='residual'.*'absolute'"):
        ResidualPenalty(env)
    with pytest.raises(ValueError, match="weight=-1"):
        ResidualPenalty(_residual_env(), weight=-1)


def test_env_wrapper_takes_rl_zoo_entries_and_names_what_is_allowed(tmp_path):
    assert parse_env_wrapper(PATH, "f") == [(PATH, {})]
    assert parse_env_wrapper([{PATH: {"weight": 0.5}}], "f") == [(PATH, {"weight": 0.5})]
    with pytest.raises(ValueError, match=r"'rl_zoo3.wrappers.TimeFeatureWrapper' is not one of \['crawler_gym"):
        parse_env_wrapper("rl_zoo3.wrappers.TimeFeatureWrapper", "f")
    with pytest.raises(ValueError, match=r"no argument\(s\) \['wieght'\]; allowed: \['weight'\]"):
        parse_env_wrapper({PATH: {"wieght": 1}}, "f")
    path = tmp_path / "ppo.yml"
    path.write_text(yaml.safe_dump({"default": {"env_wrapper": [{PATH: {"weight": 1.0}, "x": {}}]}}))
    with pytest.raises(ValueError, match=f"{path}:default: env_wrapper entry"):
        load_config("ppo", "CrawlerMixed-v0", path)


@pytest.mark.slow
def test_a_training_with_the_penalty_logs_its_term(tmp_path):
    pytest.importorskip("stable_baselines3")
    from crawler_gym.training.run import TrainArgs, train

    config = tmp_path / "ppo.yml"
    config.write_text(
        yaml.safe_dump(
            {
                "default": {
                    "n_envs": 1,
                    "n_steps": 64,
                    "batch_size": 32,
                    "n_epochs": 1,
                    "policy_kwargs": "dict(net_arch=[32])",
                    "env_kwargs": {"max_episode_steps": 32},
                    "env_wrapper": [{PATH: {"weight": 1.0}}],
                }
            }
        )
    )
    run_dir = train(
        TrainArgs(
            algo="ppo",
            env_id="CrawlerStep-v0",
            timesteps=128,
            action_mode="residual",
            run_dir=str(tmp_path / "run"),
            config_path=str(config),
            eval_freq=64,
            eval_episodes=1,
            progress_bar=False,
            vec_env="dummy",
            curriculum=True,
        )
    )
    values = logged_scalars(run_dir).get("reward_terms/residual", [])
    # a Gaussian policy's sampled residual is never exactly zero, so every episode pays something
    assert values and all(v < 0 for v in values)
    assert yaml.safe_load((run_dir / "config.yml").read_text())["env_wrapper"] == [[PATH, {"weight": 1.0}]]
