"""SharedMemoryVecEnv: DummyVecEnv's observations, rewards and infos for the same seeds, its
workers closed with it, a worker's failure reported with the worker, its envs and the cause."""

from __future__ import annotations

import os
import signal
from multiprocessing import shared_memory

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from crawler_gym.training.run import make_vec_env  # noqa: E402
from crawler_gym.training.vec_env import SharedMemoryVecEnv, WorkerError, split_envs  # noqa: E402


class Counter(gym.Env):
    """A cheap env: the observation counts steps; it raises at step ``fail_at`` when asked to."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (3,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def __init__(self, fail_at: int | None = None, episode: int = 5) -> None:
        self.fail_at, self.episode, self.t, self.tag = fail_at, episode, 0, "plain"

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.t = 0
        return self._obs(), {"seed": seed}

    def step(self, action):
        self.t += 1
        if self.fail_at is not None and self.t == self.fail_at:
            raise ValueError(f"counter broke at step {self.t}")
        return self._obs(), float(action.sum()), self.t >= self.episode, False, {"t": self.t}

    def _obs(self) -> np.ndarray:
        return np.array([self.t, self.np_random.random(), 0.0], dtype=np.float32)

    def add(self, x: int) -> int:
        return self.t + x


def counter(fail_at: int | None = None) -> gym.Env:
    return Counter(fail_at)


def test_envs_are_split_contiguously_and_evenly() -> None:
    assert split_envs(16, 2) == [range(0, 8), range(8, 16)]
    assert [len(share) for share in split_envs(16, 3)] == [6, 5, 5]
    assert split_envs(3, 3) == [range(0, 1), range(1, 2), range(2, 3)]
    for bad in (0, 4):
        with pytest.raises(ValueError, match=f"n_workers={bad} must be between 1 and n_envs=3"):
            split_envs(3, bad)


def test_the_same_seeds_give_dummy_vec_envs_observations_rewards_and_infos() -> None:
    # 5 crawler envs over 2 workers (3 + 2), episodes of 12 steps: resets inside the 30 steps compared
    kwargs = {"action_mode": "absolute", "max_episode_steps": 12}
    shared = make_vec_env("CrawlerStep-v0", 5, 7, kwargs, "shared", workers=2)
    dummy = make_vec_env("CrawlerStep-v0", 5, 7, kwargs, "dummy")
    try:
        assert isinstance(shared, SharedMemoryVecEnv) and [len(s) for s in shared.slices] == [3, 2]
        first_shared, first_dummy = shared.reset(), dummy.reset()
        for key in first_dummy:
            np.testing.assert_array_equal(first_shared[key], first_dummy[key])
        rng = np.random.default_rng(0)
        done_seen = 0
        for _ in range(30):
            actions = rng.uniform(-1.0, 1.0, (5, 4)).astype(np.float32)
            obs_s, rew_s, done_s, infos_s = shared.step(actions)
            obs_d, rew_d, done_d, infos_d = dummy.step(actions)
            for key in obs_d:
                np.testing.assert_array_equal(obs_s[key], obs_d[key])
            assert rew_s.dtype == rew_d.dtype == np.float32
            np.testing.assert_array_equal(rew_s, rew_d)
            np.testing.assert_array_equal(done_s, done_d)
            for info_s, info_d in zip(infos_s, infos_d):
                assert info_s.keys() == info_d.keys()
                assert info_s["reward_terms"] == info_d["reward_terms"]
                assert info_s["TimeLimit.truncated"] == info_d["TimeLimit.truncated"]
                if "terminal_observation" in info_d:
                    done_seen += 1
                    for key in obs_d:
                        np.testing.assert_array_equal(
                            info_s["terminal_observation"][key], info_d["terminal_observation"][key]
                        )
                    assert info_s["episode"]["r"] == info_d["episode"]["r"]  # Monitor's episode summary
        assert done_seen == 10  # every env ended two episodes
        assert shared.reset_infos == dummy.reset_infos  # each env's last reset
    finally:
        shared.close()
        dummy.close()


def test_attributes_and_methods_reach_the_envs_named_by_index() -> None:
    env = SharedMemoryVecEnv([counter] * 5, n_workers=2)
    try:
        env.seed(3)  # env i is reset with seed 3 + i, as in DummyVecEnv
        env.reset()
        env.step(np.zeros((5, 2), dtype=np.float32))
        assert env.get_attr("t") == [1] * 5
        env.set_attr("tag", "moved", indices=[1, 4])  # one env of each worker
        assert env.get_attr("tag") == ["plain", "moved", "plain", "plain", "moved"]
        assert env.env_method("add", 10, indices=[0, 3]) == [11, 11]
        assert env.env_is_wrapped(gym.Wrapper) == [False] * 5
        assert env.has_attr("tag") and not env.has_attr("nothing")
        with pytest.raises(AttributeError, match="nothing"):
            env.get_attr("nothing")
        assert [info["seed"] for info in env.reset_infos] == [3, 4, 5, 6, 7]
        for _ in range(5):  # the episodes end and the envs reset themselves, without a seed
            env.step(np.zeros((5, 2), dtype=np.float32))
        assert [info["seed"] for info in env.reset_infos] == [None] * 5
    finally:
        env.close()


def test_close_ends_the_workers_and_frees_the_shared_memory() -> None:
    env = SharedMemoryVecEnv([counter] * 4, n_workers=2)
    env.reset()
    processes, names = list(env.processes), list(env._shared.names)
    env.close()
    assert all(not p.is_alive() for p in processes) and all(p.exitcode == 0 for p in processes)
    for name in names:
        with pytest.raises(FileNotFoundError):
            shared_memory.SharedMemory(name=name)
    env.close()  # twice is harmless


def test_a_worker_error_names_the_worker_its_envs_and_the_cause() -> None:
    fns = [counter, counter, counter, lambda: Counter(fail_at=2)]
    env = SharedMemoryVecEnv(fns, n_workers=2)
    try:
        env.reset()
        env.step(np.zeros((4, 2), dtype=np.float32))
        with pytest.raises(WorkerError, match=r"(?s)worker 1 \(envs 2-3\) failed in 'step'.*counter broke at step 2"):
            env.step(np.zeros((4, 2), dtype=np.float32))
        assert env.get_attr("t")[:2] == [2, 2]  # the pipes are still in step: the other worker answers
    finally:
        env.close()
    assert all(not p.is_alive() for p in env.processes)


def test_a_dead_worker_and_a_failing_env_factory_are_reported() -> None:
    env = SharedMemoryVecEnv([counter] * 2, n_workers=2)
    env.reset()
    os.kill(env.processes[1].pid, signal.SIGKILL)
    env.processes[1].join()
    with pytest.raises(WorkerError, match=r"(?s)worker 1 \(envs 1-1\) failed in .step.:.*died, exit code -9"):
        env.step(np.zeros((2, 2), dtype=np.float32))
    env.close()
    assert not env.processes[0].is_alive()

    def broken() -> gym.Env:
        raise RuntimeError("no such level")

    with pytest.raises(WorkerError, match=r"(?s)worker 0 \(envs 0-0\) failed in 'starting'.*no such level"):
        SharedMemoryVecEnv([broken, counter], n_workers=2)


def test_make_vec_env_takes_the_layout_and_refuses_a_bad_worker_count() -> None:
    env = make_vec_env("CrawlerStep-v0", 3, 0, {"action_mode": "absolute"}, "shared", workers=3)
    try:
        assert [len(s) for s in env.slices] == [1, 1, 1] and len(env.processes) == 3
    finally:
        env.close()
    assert isinstance(make_vec_env("CrawlerStep-v0", 1, 0, {}, "shared"), DummyVecEnv)  # one env: no worker
    with pytest.raises(ValueError, match="workers=3 must be between 1 and n_envs=2"):
        make_vec_env("CrawlerStep-v0", 2, 0, {}, "shared", workers=3)
    with pytest.raises(ValueError, match="vec_env='threads' is not one of"):
        make_vec_env("CrawlerStep-v0", 2, 0, {}, "threads")
