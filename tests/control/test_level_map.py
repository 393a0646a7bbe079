"""The controller on the level's grid map (``make_policy(..., env)``, the env's residual reference)
against the same controller on the observation's patch (``GeometricController()``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401  (registers the ids)
from crawler_gym.control import GeometricController, make_policy


def _drive(env: gym.Env, policy, seed: int, options: dict, steps: int = 10_000) -> dict:
    obs, info = env.reset(seed=seed, options=options)
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            break
    return info


def test_on_flat_ground_the_level_map_and_the_patch_give_the_same_plan():
    """Both read the same terrain: on flat ground at rest the flippers stay flat and the targets agree."""
    env = gym.make("CrawlerStep-v0")
    try:
        obs, _ = env.reset(seed=0, options={"terrain": {"start_distance_m": 1.0}})  # the step is 1 m ahead
        on_level, on_patch = make_policy("geometric", env).plan(obs), GeometricController().plan(obs)
        for plan in (on_level, on_patch):
            np.testing.assert_allclose(plan.flipper_angles_rad, 0.0, atol=np.radians(0.5))
        np.testing.assert_allclose(on_level.target_z_m, on_patch.target_z_m, atol=2e-3)
        np.testing.assert_allclose(on_level.target_pitch_rad, on_patch.target_pitch_rad, atol=np.radians(0.2))
    finally:
        env.close()


def test_the_controller_on_the_level_is_the_envs_residual_reference():
    """``geometric`` in absolute mode and a zero residual drive the same trajectory, to the bit."""
    options = {"terrain": {"height_m": 0.3, "approach_deg": 30.0}}
    ends = []
    for mode in ("absolute", "residual"):
        env = gym.make("CrawlerStep-v0", action_mode=mode)
        try:
            ends.append(_drive(env, make_policy("geometric", env), 0, options))
        finally:
            env.close()
    assert ends[0]["termination_reason"] == "goal"
    assert ends[0]["base_position_m"] == ends[1]["base_position_m"] and ends[0]["time_s"] == ends[1]["time_s"]


def test_the_level_map_carries_the_observations_height_noise_and_the_reference_does_not():
    env = gym.make("CrawlerStep-v0", heightmap_noise_m=0.02)
    try:
        env.reset(seed=3)
        unwrapped = env.unwrapped
        observed, _, _ = unwrapped.level_map().map_view()
        error = observed.heights_m - unwrapped.terrain.elevation.heights_m
        assert error.std() == pytest.approx(0.02, rel=0.02) and abs(error.mean()) < 1e-3
        level = {"level_seed": unwrapped.terrain.level_seed, "difficulty": unwrapped._episode_difficulty}
        env.reset(seed=11, options=level)  # another episode of the level: its map's error again
        np.testing.assert_array_equal(unwrapped.level_map().map_view()[0].heights_m, observed.heights_m)
    finally:
        env.close()
    clean = gym.make("CrawlerStep-v0")
    try:
        clean.reset(seed=3)
        assert clean.unwrapped.level_map().map_view()[0] is clean.unwrapped.terrain.elevation
    finally:
        clean.close()


def test_the_maps_noise_leaves_the_envs_own_draws_alone(monkeypatch):
    """The observations' noise is the same whether or not the map draws its own."""
    from crawler_gym.terrain.elevation import ElevationMap

    def episode() -> list:
        env = gym.make("CrawlerStep-v0", heightmap_noise_m=0.02, proprio_noise_std=0.02)
        try:
            obs, _ = env.reset(seed=5)
            return [obs] + [env.step(np.zeros(4, np.float32))[0] for _ in range(3)]
        finally:
            env.close()

    with_map_noise = episode()
    monkeypatch.setattr(ElevationMap, "with_noise", lambda self, std_m, rng: self)  # a map without its noise
    for with_map, without in zip(with_map_noise, episode()):
        np.testing.assert_array_equal(with_map["proprio"], without["proprio"])
        np.testing.assert_array_equal(with_map["heightmap"], without["heightmap"])


def test_the_residual_reference_ignores_the_sensor_noise():
    """The env's residual reference reads the true map (as it read the clean observation before)."""
    options = {"terrain": {"height_m": 0.3, "approach_deg": 30.0}}
    ends = []
    for noise in (0.0, 0.02):
        env = gym.make("CrawlerStep-v0", action_mode="residual", heightmap_noise_m=noise)
        try:
            obs, _ = env.reset(seed=0, options=options)
            info = {}
            for _ in range(10_000):
                obs, _, terminated, truncated, info = env.step(np.zeros(4, np.float32))
                if terminated or truncated:
                    break
            ends.append(info)
        finally:
            env.close()
    assert ends[0]["base_position_m"] == ends[1]["base_position_m"]


def test_the_level_map_is_cheaper_than_the_patch_because_its_layers_are_computed_once():
    """Not a timing: the layers of a level are built when a level first meets the controller, and
    reused for every step of it (each step only looks values up)."""
    env = gym.make("CrawlerStep-v0")
    try:
        policy = make_policy("geometric", env)
        obs, _ = env.reset(seed=0)
        policy.predict(obs)
        first = policy.level_layers(env.unwrapped.terrain.elevation)
        obs, *_ = env.step(policy.predict(obs)[0])
        policy.predict(obs)
        assert policy.level_layers(env.unwrapped.terrain.elevation) is first
        env.reset(seed=1)
        assert policy.level_layers(env.unwrapped.terrain.elevation) is not first  # a new level, new layers
    finally:
        env.close()


def test_the_controller_gets_the_level_map_as_an_argument_not_the_env():
    """make_policy passes ``env.unwrapped.level_map()`` (a LevelMap) as ``level_map``; the env itself
    is no level map, and a controller given the same level map explicitly plans the same."""
    from crawler_gym.contract import LEVEL_MAP_POLICIES, POLICY_NAMES
    from crawler_gym.control import LevelMap

    env = gym.make("CrawlerStep-v0")
    try:
        level_map = env.unwrapped.level_map()
        assert isinstance(level_map, LevelMap) and not isinstance(env.unwrapped, LevelMap)
        bound, explicit = make_policy("geometric", env), GeometricController(level_map=level_map)
        obs, _ = env.reset(seed=2, options={"terrain": {"height_m": 0.3, "start_distance_m": 0.5}})
        for _ in range(40):
            np.testing.assert_array_equal(bound.flipper_angles_rad(obs), explicit.flipper_angles_rad(obs))
            obs, *_ = env.step(bound.predict(obs)[0])
        elevation, position, yaw = level_map.map_view()
        assert elevation is env.unwrapped.terrain.elevation  # no height noise: the level's own map
        assert position == tuple(env.unwrapped.sim.robot_state().position_m) and isinstance(yaw, float)
    finally:
        env.close()
    env = gym.make("CrawlerStep-v0")
    try:
        readers = tuple(name for name in POLICY_NAMES if getattr(make_policy(name, env), "reads_level_map", False))
    finally:
        env.close()
    assert readers == LEVEL_MAP_POLICIES == ("geometric", "synced", "residual-random")
