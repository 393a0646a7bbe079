"""A reset refused for its options leaves nothing half-done: the next good reset and its steps are
those of an env that never saw the refused one (through gym.make's wrappers, Gymnasium 1.4's
PassiveEnvChecker included)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401  (registers the ids)

BAD_TERRAIN = {"terrain": {"bogus": 1}}


def _rollout(env: gym.Env, seed: int | None, steps: int = 3) -> list[dict[str, np.ndarray]]:
    obs, _ = env.reset(seed=seed)
    observations = [obs]
    for _ in range(steps):
        obs, *_ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        observations.append(obs)
    return observations


def _assert_same(a: list[dict[str, np.ndarray]], b: list[dict[str, np.ndarray]]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        for key in x:
            np.testing.assert_array_equal(x[key], y[key])


@pytest.mark.parametrize("bad_options", [BAD_TERRAIN, {"terrain": {"height_m": 5.0}}], ids=["unknown", "out of range"])
def test_steps_after_a_refused_first_reset_work_and_match_a_fresh_env(bad_options):
    env = gym.make("CrawlerStep-v0")
    with pytest.raises(ValueError, match="height_m|bogus"):
        env.reset(seed=0, options=bad_options)
    after_refusal = _rollout(env, seed=0)  # raised TypeError in the passive checker before the workaround
    fresh = _rollout(gym.make("CrawlerStep-v0"), seed=0)
    _assert_same(after_refusal, fresh)


def test_a_refused_reset_draws_nothing_from_the_env_generator():
    plain, refused = gym.make("CrawlerStep-v0"), gym.make("CrawlerStep-v0")
    plain.reset(seed=3)
    refused.reset(seed=3)
    with pytest.raises(ValueError, match="bogus"):
        refused.reset(options=BAD_TERRAIN)  # unseeded: it would draw the difficulty and the level seed
    _, info_plain = plain.reset()
    _, info_refused = refused.reset()
    assert info_refused["level_seed"] == info_plain["level_seed"]
    assert info_refused["difficulty"] == info_plain["difficulty"]
    _assert_same(_rollout(refused, seed=None), _rollout(plain, seed=None))


def test_the_passive_checker_still_checks_the_first_good_reset():
    env = gym.make("CrawlerStep-v0")
    with pytest.raises(ValueError):
        env.reset(options=BAD_TERRAIN)
    checker = env.env.env.env
    assert isinstance(checker, gym.wrappers.PassiveEnvChecker)
    assert checker.checked_reset is False  # the refused reset does not count as the checked one
    env.reset(seed=0)
    assert checker.checked_reset is True
