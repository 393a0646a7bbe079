"""The residual-random baseline (issue 14, item 5): the reference plus a uniform random residual."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401  (registers the envs)
from crawler_gym.control import make_policy, reference_controller


def _obs_and_env(action_mode: str):
    env = gym.make("CrawlerStep-v0", difficulty=0.5, action_mode=action_mode)
    obs, _ = env.reset(seed=3)
    return env, obs


def test_in_residual_mode_its_actions_are_uniform_random_residuals() -> None:
    env, obs = _obs_and_env("residual")
    policy = make_policy("residual-random", env, seed=0)
    actions = np.array([policy.predict(obs)[0] for _ in range(2000)])
    env.close()
    assert actions.shape == (2000, 4) and actions.min() >= -1.0 and actions.max() <= 1.0
    # Uniform on [-1, 1]: mean 0, variance 1/3 (each within 5 standard errors of 2000 draws).
    assert np.all(np.abs(actions.mean(axis=0)) < 5 * np.sqrt(1 / 3 / 2000))
    assert np.all(np.abs(actions.var(axis=0) - 1 / 3) < 0.03)


def test_in_absolute_mode_it_aims_at_the_reference_plus_a_bounded_residual() -> None:
    env, obs = _obs_and_env("absolute")
    spec = env.unwrapped.robot_spec
    reference = reference_controller(spec).flipper_angles_rad(obs)
    policy = make_policy("residual-random", env, seed=0)
    half = 0.5 * (spec.flipper_max_rad - spec.flipper_min_rad)
    bound = env.unwrapped.actions.residual_scale * half
    angles = np.array([policy.flipper_angles_rad(obs) for _ in range(500)])
    env.close()
    offsets = angles - reference
    assert np.all(np.abs(offsets) <= bound + 1e-9)
    assert np.abs(offsets).max() > 0.9 * bound  # it does use its range, not a fixed offset


def test_the_same_seed_gives_the_same_actions_and_another_seed_others() -> None:
    env, obs = _obs_and_env("residual")
    a = [make_policy("residual-random", env, seed=7).predict(obs)[0] for _ in range(2)]
    b = make_policy("residual-random", env, seed=8).predict(obs)[0]
    env.close()
    np.testing.assert_array_equal(a[0], a[1])
    assert not np.array_equal(a[0], b)


def test_it_is_a_leaderboard_baseline() -> None:
    from crawler_gym.evaluation.leaderboard import default_kind

    assert default_kind("residual-random") == "baseline"
    with pytest.raises(ValueError, match="unknown policy 'residual_random'"):
        make_policy("residual_random", None)
