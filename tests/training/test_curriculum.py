"""The difficulty curriculum: promotion on success, demotion on an early failure, a random level after the top."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from crawler_gym.training.curriculum import CurriculumParams, DifficultyCurriculum
from tests.training.short_runs import logged_scalars


class _Scripted(gym.Env):
    """Ends every episode at its first step with the (success, progress) it is told; records the difficulty it got."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (1,))

    def __init__(self) -> None:
        self.outcome = (True, 1.0)
        self.difficulties: list[float | None] = []

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.difficulties.append((options or {}).get("difficulty"))
        return np.zeros(1, np.float32), {}

    def step(self, action):
        success, progress = self.outcome
        return np.zeros(1, np.float32), 0.0, True, False, {"success": success, "progress": progress}


def _episode(env: DifficultyCurriculum, success: bool, progress: float) -> None:
    env.unwrapped.outcome = (success, progress)
    env.reset()
    env.step(np.zeros(1, np.float32))


def test_success_promotes_an_early_failure_demotes_a_late_one_holds() -> None:
    env = DifficultyCurriculum(_Scripted(), CurriculumParams(start=0.2, step=0.1, demote_below_progress=0.5))
    _episode(env, True, 1.0)
    _episode(env, True, 1.0)
    assert env.difficulty == pytest.approx(0.4)
    _episode(env, False, 0.7)  # failed late: the level is about right
    assert env.difficulty == pytest.approx(0.4)
    _episode(env, False, 0.2)  # failed early: one level down
    assert env.difficulty == pytest.approx(0.3)
    env.reset()
    # each reset asked the env for the level it then held
    assert env.unwrapped.difficulties == pytest.approx([0.2, 0.3, 0.4, 0.4, 0.3])
    for _ in range(5):
        _episode(env, False, 0.0)
    assert env.difficulty == 0.0  # never below the easiest level


def test_a_success_at_the_top_draws_any_level_and_a_caller_level_wins() -> None:
    env = DifficultyCurriculum(_Scripted(), CurriculumParams(start=1.0))
    env.reset(seed=3)
    env.step(np.zeros(1, np.float32))
    assert 0.0 <= env.difficulty < 1.0 and env.difficulty == pytest.approx(np.random.default_rng(3).uniform())
    env.reset(options={"difficulty": 0.9})
    assert env.unwrapped.difficulties[-1] == 0.9


@pytest.mark.parametrize("kwargs", [{"start": 1.5}, {"step": 0.0}, {"demote_below_progress": -0.1}, {"start": True}])
def test_bad_parameters_are_refused_by_name(kwargs) -> None:
    name = next(iter(kwargs))
    with pytest.raises(ValueError, match=f"curriculum {name}="):
        CurriculumParams(**kwargs)


def test_a_crawler_env_gets_the_curriculum_level() -> None:
    import crawler_gym  # noqa: F401

    env = DifficultyCurriculum(gym.make("CrawlerStep-v0"), CurriculumParams(start=0.3))
    _, info = env.reset(seed=0)
    assert info["difficulty"] == pytest.approx(0.3)
    # the step's height follows it: |h| = lerp(0.05, 0.40, u), u within the difficulty's jitter of 0.1
    assert abs(info["terrain"]["height_m"]) <= 0.05 + (0.3 + 0.1) * (0.40 - 0.05) + 1e-9
    env.close()


@pytest.mark.slow
def test_training_with_the_curriculum_logs_its_level(tmp_path) -> None:
    pytest.importorskip("stable_baselines3")
    import yaml

    from crawler_gym.training.run import TrainArgs, train

    config = tmp_path / "ppo.yml"
    config.write_text(
        yaml.safe_dump(
            {
                "default": {
                    "policy": "MultiInputPolicy",
                    "n_envs": 1,
                    "n_steps": 64,
                    "batch_size": 32,
                    "n_epochs": 1,
                    "policy_kwargs": "dict(net_arch=[32])",
                    "env_kwargs": {"max_episode_steps": 32},
                }
            }
        )
    )
    run_dir = train(
        TrainArgs(
            algo="ppo",
            env_id="CrawlerStep-v0",
            timesteps=192,
            run_dir=str(tmp_path / "run"),
            config_path=str(config),
            eval_freq=10_000,
            eval_episodes=1,
            checkpoint_freq=10_000,
            progress_bar=False,
            vec_env="dummy",
            curriculum=True,
        )
    )
    assert yaml.safe_load((run_dir / "args.yml").read_text())["curriculum"] is True
    values = logged_scalars(run_dir).get("crawler/difficulty", [])
    # 32-step episodes end out of time, short of the goal: the level starts at 0 and stays there (without
    # the curriculum each episode would draw its difficulty uniformly in [0, 1])
    assert values and max(values) == pytest.approx(0.0)
