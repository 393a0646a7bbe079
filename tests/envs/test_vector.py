"""Vectorisation, independence and resource use of the envs."""

from __future__ import annotations

import resource

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401  (registers the ids)


@pytest.mark.slow
def test_sb3_subproc_vec_env_with_spawn():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env(
        "crawler_gym:CrawlerStep-v0",
        n_envs=2,
        seed=0,
        vec_env_cls=SubprocVecEnv,
        vec_env_kwargs={"start_method": "spawn"},
    )
    try:
        obs = venv.reset()
        assert obs["heightmap"].shape == (2, 64, 48)
        for _ in range(5):
            obs, rewards, dones, infos = venv.step(np.zeros((2, 4), dtype=np.float32))
        assert rewards.shape == (2,) and all("progress" in i for i in infos)
    finally:
        venv.close()


@pytest.mark.slow
def test_gymnasium_async_make_vec():
    envs = gym.make_vec("CrawlerSlope-v0", num_envs=2, vectorization_mode="async")
    try:
        obs, infos = envs.reset(seed=[1, 2])
        assert obs["proprio"].shape == (2, 18)
        obs, rewards, term, trunc, infos = envs.step(np.zeros((2, 4), dtype=np.float32))
        assert rewards.shape == (2,)
    finally:
        envs.close()


def test_eight_envs_in_one_process_stay_independent():
    def run(env, steps):
        env.reset(seed=5)
        for _ in range(steps):
            obs, *_ = env.step(np.full(4, 0.3, dtype=np.float32))
        return obs["proprio"].copy()

    alone = gym.make("CrawlerStep-v0", difficulty=0.5)
    reference = run(alone, 30)
    alone.close()

    envs = [gym.make("CrawlerStep-v0", difficulty=0.5) for _ in range(8)]
    for i, env in enumerate(envs):
        env.reset(seed=5 if i == 0 else 100 + i)
    # Interleave: env 0 steps while the seven others step with different actions.
    for _ in range(30):
        for i, env in enumerate(envs):
            env.step(np.full(4, 0.3 if i == 0 else -0.5, dtype=np.float32))
    envs[0].reset(seed=5)
    result = run(envs[0], 30)
    for env in envs:
        env.close()
    np.testing.assert_array_equal(result, reference)


@pytest.mark.slow
def test_2000_resets_grow_neither_memory_nor_bodies():
    env = gym.make("CrawlerMixed-v0")
    for i in range(200):
        env.reset(seed=i)
    sim = env.unwrapped.sim
    bodies_before = sim.num_bodies
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for i in range(2000):
        env.reset(seed=i % 200)
    rss_after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert sim.num_bodies <= bodies_before + 0  # the same levels again: not one body more
    assert rss_after <= 1.10 * rss_before
    env.close()
