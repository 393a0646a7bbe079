"""Conformance of every registered id: checkers, contract info keys, determinism, bad input."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym
from crawler_gym.contract import INFO_KEYS, TERMINATION_REASONS

CONTRACT_INFO_KEYS = {
    "success",
    "termination_reason",
    "progress",
    "roll_rad",
    "pitch_rad",
    "flipper_collisions",
    "reward_terms",
    "terrain",
    "level_seed",
    "base_position_m",
    "yaw_rad",
}
REASONS = {None, "goal", "tipped_over", "stuck", "out_of_bounds", "physics_error"}


def test_contract_info_keys_and_reasons_are_the_documented_ones():
    assert CONTRACT_INFO_KEYS <= set(INFO_KEYS) and len(set(INFO_KEYS)) == len(INFO_KEYS)
    assert set(TERMINATION_REASONS) == REASONS


def test_env_ids_are_the_contract():
    assert crawler_gym.ENV_IDS == (
        "CrawlerStep-v0",
        "CrawlerRandomSteps-v0",
        "CrawlerSlope-v0",
        "CrawlerStairs-v0",
        "CrawlerCorridor-v0",
        "CrawlerMixed-v0",
    )
    for env_id in crawler_gym.ENV_IDS:
        assert gym.spec(env_id).max_episode_steps > 0


@pytest.mark.parametrize("env_id", crawler_gym.ENV_IDS)
def test_gymnasium_check_env(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, difficulty=0.3)
    try:
        check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


@pytest.mark.parametrize("env_id", crawler_gym.ENV_IDS)
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env

    env = gym.make(env_id, difficulty=0.3)
    try:
        check_env(env, warn=True)
    finally:
        env.close()


def test_make_with_module_prefix():
    env = gym.make("crawler_gym:CrawlerStep-v0")
    env.close()


@pytest.mark.parametrize("env_id", crawler_gym.ENV_IDS)
def test_info_has_every_contract_key_in_reset_and_step(env_id):
    env = gym.make(env_id, difficulty=0.5)
    try:
        _, info = env.reset(seed=1)
        assert CONTRACT_INFO_KEYS <= set(info)
        assert list(info) == list(INFO_KEYS)
        for _ in range(5):
            _, reward, _, _, info = env.step(env.action_space.sample())
            assert CONTRACT_INFO_KEYS <= set(info)
            assert list(info) == list(INFO_KEYS)  # exactly the contract's keys, in its order
            assert info["termination_reason"] in REASONS
            assert 0.0 <= info["progress"] <= 1.0
            assert np.isclose(sum(info["reward_terms"].values()), reward, rtol=0, atol=1e-9)
    finally:
        env.close()


def _rollout(env_id: str, seed: int, steps: int, **kwargs):
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    traj = [obs["proprio"].copy()]
    rewards = []
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        traj.append(obs["proprio"].copy())
        rewards.append(r)
        if term or trunc:
            obs, _ = env.reset()
    env.close()
    return np.array(traj), np.array(rewards), info["base_position_m"]


@pytest.mark.slow
def test_same_seed_same_trajectory_for_200_steps():
    a = _rollout("CrawlerMixed-v0", 7, 200)
    b = _rollout("CrawlerMixed-v0", 7, 200)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert a[2] == b[2]
    c = _rollout("CrawlerMixed-v0", 8, 200)
    assert not np.array_equal(a[0], c[0])


def test_same_seed_same_level_and_split_respected():
    env = gym.make("CrawlerStep-v0", split="test")
    _, i1 = env.reset(seed=3)
    _, i2 = env.reset(seed=3)
    assert i1["level_seed"] == i2["level_seed"] and i1["terrain"] == i2["terrain"]
    assert i1["level_seed"] >= 2**31  # the test split's seed range
    with pytest.raises(ValueError, match="split"):
        env.reset(options={"level_seed": 5})  # a train level in a test env
    env.close()


def test_reset_options_place_an_exact_scenario():
    env = gym.make("CrawlerStep-v0")
    _, info = env.reset(seed=0, options={"terrain": {"height_m": 0.3, "approach_deg": 45}, "difficulty": 0.2})
    assert info["terrain"]["height_m"] == pytest.approx(0.3)
    assert info["terrain"]["approach_deg"] == pytest.approx(45)
    env.close()


def test_pickle_roundtrip_gives_the_same_episode():
    env = gym.make("CrawlerStep-v0", difficulty=0.4)
    clone = pickle.loads(pickle.dumps(env))
    o1, _ = env.reset(seed=11)
    o2, _ = clone.reset(seed=11)
    np.testing.assert_array_equal(o1["heightmap"], o2["heightmap"])
    env.close()
    clone.close()


def test_close_twice_is_fine():
    env = gym.make("CrawlerSlope-v0")
    env.reset(seed=0)
    env.close()
    env.close()


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_names_the_index(bad):
    env = gym.make("CrawlerStep-v0")
    env.reset(seed=0)
    action = np.zeros(4, dtype=np.float32)
    action[2] = bad
    with pytest.raises(ValueError, match="index 2"):
        env.step(action)
    env.close()


def test_out_of_range_actions_are_clipped():
    env = gym.make("CrawlerStep-v0", action_mode="absolute")
    env.reset(seed=0)
    env.step(np.full(4, 5.0, dtype=np.float32))
    np.testing.assert_allclose(env.unwrapped.flipper_targets_rad, np.radians(90.0))
    env.close()


def test_unknown_id_kwarg_and_terrain_parameter_are_clear_errors():
    with pytest.raises(gym.error.Error, match="CrawlerStep"):
        gym.make("CrawlerStepp-v0")
    with pytest.raises(TypeError, match=r"\['difficulti'\].*allowed: \['difficulty', 'split'"):
        gym.make("CrawlerStep-v0", difficulti=0.3)
    with pytest.raises(ValueError, match="height_m"):
        gym.make("CrawlerStep-v0", terrain={"heigth_m": 0.3})
    with pytest.raises(ValueError, match="difficulty"):
        gym.make("CrawlerStep-v0", difficulty=1.5)
    with pytest.raises(ValueError, match="action_mode"):
        gym.make("CrawlerStep-v0", action_mode="velocity")
    with pytest.raises(ValueError, match="split"):
        gym.make("CrawlerStep-v0", split="val")


def test_full_control_zero_action_stands_still():
    env = gym.make("CrawlerStep-v0", control="full", difficulty=0.0)
    _, info = env.reset(seed=0)
    start = np.array(info["base_position_m"])
    for _ in range(40):
        _, _, term, _, info = env.step(np.zeros(6, dtype=np.float32))
    assert np.linalg.norm(np.array(info["base_position_m"])[:2] - start[:2]) < 0.01
    env.close()


def test_flippers_mode_drives_the_robot_forward():
    env = gym.make("CrawlerStep-v0", difficulty=0.0, speed_range_mps=(0.3, 0.3))
    _, info = env.reset(seed=0)
    p0 = info["progress"]
    for _ in range(40):  # 2 s
        _, _, term, trunc, info = env.step(np.zeros(4, dtype=np.float32))
    assert info["progress"] > p0
    env.close()


def test_rgb_array_render_is_uint8_image():
    env = gym.make("CrawlerStep-v0", render_mode="rgb_array", render_size=(160, 120))
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (120, 160, 3)
    assert frame.std() > 1.0  # not a blank image
    assert env.metadata["render_fps"] == 20
    env.close()
