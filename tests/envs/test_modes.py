"""Action modes and control modes behave as the contract says."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401
from crawler_gym.control import make_policy
from crawler_gym.robot import DEFAULT_SPEC

STEP_45 = {"height_m": 0.2, "approach_deg": 45.0}


def _positions(env_id: str, steps: int, policy_name: str | None, **kwargs) -> np.ndarray:
    env = gym.make(env_id, **kwargs)
    policy = make_policy(policy_name, env) if policy_name else None
    obs, info = env.reset(seed=4, options={"terrain": STEP_45})
    out = [info["base_position_m"]]
    for _ in range(steps):
        action = policy.predict(obs)[0] if policy else np.zeros(env.action_space.shape, np.float32)
        obs, _, term, trunc, info = env.step(action)
        out.append(info["base_position_m"])
        if term or trunc:
            break
    env.close()
    return np.array(out)


@pytest.mark.slow
def test_zero_residual_reproduces_the_controller():
    controller = _positions("CrawlerStep-v0", 150, "geometric", action_mode="absolute")
    residual = _positions("CrawlerStep-v0", 150, None, action_mode="residual")
    assert residual.shape == controller.shape
    # The only difference: the controller's absolute actions pass through the float32 action space
    # (about 1e-7 rad of rounding), the residual base does not.
    np.testing.assert_allclose(residual, controller, rtol=0, atol=1e-4)
    np.testing.assert_array_equal(residual, _positions("CrawlerStep-v0", 150, None, action_mode="residual"))


def test_residual_scale_moves_targets_by_the_documented_amount():
    env = gym.make("CrawlerStep-v0", action_mode="residual", residual_scale=0.5)
    env.reset(seed=0)
    env.step(np.zeros(4, np.float32))
    base = env.unwrapped.flipper_targets_rad
    env.reset(seed=0)
    env.step(np.array([0.25, 0.0, 0.0, 0.0], np.float32))
    moved = env.unwrapped.flipper_targets_rad
    env.close()
    expected = 0.25 * 0.5 * np.radians(90.0)
    assert base[0] + expected < DEFAULT_SPEC.flipper_max_rad  # not clipped, or the check below means nothing
    assert moved[0] - base[0] == pytest.approx(expected, abs=1e-9)
    np.testing.assert_allclose(moved[1:], base[1:])


def test_delta_mode_moves_at_most_the_speed_limit_per_step():
    env = gym.make("CrawlerStep-v0", action_mode="delta")
    env.reset(seed=0)
    step_rad = DEFAULT_SPEC.flipper_max_speed_radps * 0.05
    targets = [env.unwrapped.flipper_targets_rad]
    for _ in range(5):
        env.step(np.ones(4, np.float32))
        targets.append(env.unwrapped.flipper_targets_rad)
    env.step(np.zeros(4, np.float32))
    held = env.unwrapped.flipper_targets_rad
    env.close()
    np.testing.assert_allclose(np.diff(targets, axis=0), step_rad, atol=1e-12)
    np.testing.assert_allclose(held, targets[-1])  # zero = flippers held


@pytest.mark.slow
def test_flipper_joints_follow_absolute_targets():
    env = gym.make("CrawlerStep-v0", action_mode="absolute", difficulty=0.0)
    obs, _ = env.reset(seed=0)
    for _ in range(40):  # 2 s: 45 deg at 57 deg/s needs 0.8 s
        obs, *_ = env.step(np.array([0.5, 0.5, 0.5, 0.5], np.float32))
    env.close()
    np.testing.assert_allclose(obs["proprio"][8:12], np.radians(45.0), atol=np.radians(3.0))


def test_full_control_drives_and_turns_as_commanded():
    env = gym.make("CrawlerStep-v0", control="full", difficulty=0.0)
    _, info = env.reset(seed=0)
    yaw0 = info["yaw_rad"]
    for _ in range(40):  # 2 s turning in place at a quarter of the top yaw rate
        _, _, _, _, info = env.step(np.array([0, 0, 0, 0, 0.0, 0.25], np.float32))
    env.close()
    assert info["yaw_rad"] - yaw0 > 0.1  # positive yaw rate turns left (counter-clockwise)


def test_flipper_energy_counts_work_done_by_the_flipper_motors():
    def energy(action):
        env = gym.make("CrawlerStep-v0", difficulty=0.0, action_mode="absolute")
        env.reset(seed=0)
        for _ in range(30):
            _, _, _, _, info = env.step(np.asarray(action, np.float32))
        env.close()
        return info["flipper_energy_j"], info["time_s"]

    held, t = energy([0.0, 0.0, 0.0, 0.0])
    raised, _ = energy([0.8, 0.8, 0.8, 0.8])  # swing all four up by 72 deg
    assert t == pytest.approx(1.5)
    assert held < 1.0 < raised  # lifting 4 x 1.5 kg by ~0.25 m is >= 3.7 J of work
