"""predict() and action-mode handling of every policy in crawler_gym.control, and make_policy."""

from __future__ import annotations

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from crawler_gym.contract import PATCH_GRID, POLICY_NAMES
from crawler_gym.control import (
    FixedPolicy,
    GeometricController,
    RandomPolicy,
    SyncedPolicy,
    make_policy,
)
from crawler_gym.envs.actions import ActionMapper
from crawler_gym.robot.spec import DEFAULT_SPEC
from tests.control.observations import patch_observation

R = DEFAULT_SPEC.pulley_radius_m
X = PATCH_GRID.cell_centres_base()[..., 0]
HALF_RANGE = math.radians(90.0)
DT = 0.05


def make_obs(heights, v_mps=0.3, omega_radps=0.0, flipper_angles_rad=(0.0, 0.0, 0.0, 0.0), pitch_rad=0.0):
    return patch_observation(heights, v_mps, omega_radps, pitch_rad=pitch_rad, flipper_angles_rad=flipper_angles_rad)


FLAT = np.full(PATCH_GRID.shape, -R)
STEP_AHEAD = np.where(X >= 0.46, 0.2, 0.0) - R  # a 0.2 m step 0.235 m ahead of the front joints
STEP_BEHIND = np.where(X <= -0.46, 0.2, 0.0) - R


# Geometric controller: angles -> actions ----------------------------------------------------------
def test_absolute_action_is_angle_over_half_range():
    ctl = GeometricController(action_mode="absolute")
    obs = make_obs(STEP_AHEAD)
    action, state = ctl.predict(obs, state="kept")
    assert state == "kept"
    assert action.dtype == np.float32 and action.shape == (4,)
    np.testing.assert_allclose(action, ctl.flipper_angles_rad(obs) / HALF_RANGE, atol=1e-6)
    assert action[0] > 0.1  # the front flippers rise to the step
    # the env maps it back to the controller's angles
    mapper = ActionMapper(DEFAULT_SPEC, "absolute", "flippers", DT)
    np.testing.assert_allclose(
        mapper.flipper_targets(action, np.zeros(4), None), ctl.flipper_angles_rad(obs), atol=1e-6
    )


def test_delta_action_moves_towards_the_angle_at_the_speed_limit():
    ctl = GeometricController(action_mode="delta", control_dt_s=DT)
    max_step = DEFAULT_SPEC.flipper_max_speed_radps * DT  # 0.05 rad a control period
    current = (0.02, -0.03, 0.0, 0.5)
    action, _ = ctl.predict(make_obs(FLAT, flipper_angles_rad=current))
    # flat ground: the target is 0, so a = -current / max_step, clipped to [-1, 1]
    np.testing.assert_allclose(action, np.clip(-np.array(current) / max_step, -1, 1), atol=1e-5)
    mapper = ActionMapper(DEFAULT_SPEC, "delta", "flippers", DT)
    targets = mapper.flipper_targets(action.astype(np.float64), np.array(current), None)
    np.testing.assert_allclose(targets[:3], 0.0, atol=1e-6)  # within one step: reached
    assert targets[3] == pytest.approx(0.5 - max_step)  # beyond: one full step towards it


def test_residual_action_is_zero():
    ctl = GeometricController(action_mode="residual")
    action, _ = ctl.predict(make_obs(STEP_AHEAD))
    np.testing.assert_array_equal(action, np.zeros(4, dtype=np.float32))
    batch, _ = ctl.predict({k: np.stack([v, v]) for k, v in make_obs(STEP_AHEAD).items()})
    np.testing.assert_array_equal(batch, np.zeros((2, 4), dtype=np.float32))


@pytest.mark.parametrize("mode", ["absolute", "delta", "residual"])
def test_full_control_appends_the_normalised_task_command(mode):
    ctl = GeometricController(action_mode=mode, control="full")
    v, omega = 0.3, -0.8
    action, _ = ctl.predict(make_obs(FLAT, v, omega))
    assert action.shape == (6,)
    assert action[4:] == pytest.approx(
        [v / DEFAULT_SPEC.belt_max_speed_mps, omega / DEFAULT_SPEC.max_yaw_rate_radps], abs=1e-6
    )
    mapper = ActionMapper(DEFAULT_SPEC, mode, "full", DT)
    assert mapper.drive(action.astype(np.float64), (0.0, 0.0)) == pytest.approx((v, omega), abs=1e-6)


def test_predict_accepts_a_batch():
    ctl = GeometricController(control="full")
    obs = [make_obs(FLAT, 0.2), make_obs(STEP_AHEAD, 0.4), make_obs(STEP_BEHIND, 0.3, 0.5)]
    batch = {k: np.stack([o[k] for o in obs]) for k in ("proprio", "heightmap")}
    actions, _ = ctl.predict(batch, episode_start=np.ones(3, dtype=bool))
    assert actions.shape == (3, 6)
    for i, o in enumerate(obs):
        np.testing.assert_allclose(actions[i], ctl.predict(o)[0], atol=1e-6)


# Baselines -------------------------------------------------------------------------------------------
def test_fixed_policy_holds_its_angle():
    pol = FixedPolicy(angle_deg=30.0)
    np.testing.assert_allclose(pol.predict(make_obs(STEP_AHEAD))[0], 30.0 / 90.0, atol=1e-6)
    delta = FixedPolicy(angle_deg=30.0, action_mode="delta")
    at_target = make_obs(FLAT, flipper_angles_rad=(math.radians(30.0),) * 4)
    np.testing.assert_allclose(delta.predict(at_target)[0], 0.0, atol=1e-5)
    with pytest.raises(ValueError, match="angle_deg"):
        FixedPolicy(angle_deg=120.0)


def test_fixed_policy_in_residual_mode_offsets_the_reference():
    reference = np.radians([10.0, 20.0, -10.0, 80.0])
    pol = FixedPolicy(angle_deg=15.0, action_mode="residual", residual_scale=0.25, reference=lambda obs: reference)
    action, _ = pol.predict(make_obs(FLAT))
    reach = 0.25 * HALF_RANGE  # what a residual of 1 adds
    np.testing.assert_allclose(action, np.clip((math.radians(15.0) - reference) / reach, -1, 1), atol=1e-6)
    assert action[3] == -1.0  # 65 deg below the reference: more than a residual can reach


RESIDUAL_ENV = SimpleNamespace(action_mode="residual", control="flippers")


def test_fixed_policy_in_residual_mode_from_make_policy_offsets_the_geometric_reference():
    pol = make_policy("fixed", RESIDUAL_ENV, angle_deg=0.0)
    obs = make_obs(STEP_AHEAD)
    expected = np.clip(-GeometricController().flipper_angles_rad(obs) / (0.25 * HALF_RANGE), -1, 1)
    np.testing.assert_allclose(pol.predict(obs)[0], expected, atol=1e-6)


def test_a_residual_policy_without_a_reference_names_the_fix():
    for kind in (FixedPolicy, SyncedPolicy):
        with pytest.raises(ValueError, match=r"make_policy\(name, env\).*reference_controller"):
            kind(action_mode="residual")
    # the controller is the reference and random actions ignore it: neither needs one
    assert not GeometricController(action_mode="residual").predict(make_obs(STEP_AHEAD))[0].any()
    assert RandomPolicy(seed=0, action_mode="residual").predict(make_obs(FLAT))[0].shape == (4,)


@pytest.mark.parametrize("name", ["fixed", "synced"])
def test_the_env_applies_a_residual_policy_at_the_policy_own_angles(name):
    """Policy and env share one reference: the env's residual targets are the policy's angles."""
    env = gym.make("CrawlerStep-v0", action_mode="residual", residual_scale=2.0)  # reach: the whole range
    obs, _ = env.reset(seed=1, options={"terrain": {"height_m": 0.2, "approach_deg": 20.0}})
    pol = make_policy(name, env, **({"angle_deg": 25.0} if name == "fixed" else {}))
    absolute = make_policy(
        name,
        SimpleNamespace(action_mode="absolute", control="flippers"),
        **({"angle_deg": 25.0} if name == "fixed" else {}),
    )
    for _ in range(15):
        action, _ = pol.predict(obs)
        expected = absolute.flipper_angles_rad(obs)
        obs, *_ = env.step(action)
        np.testing.assert_allclose(env.unwrapped.flipper_targets_rad, expected, atol=1e-5)
    env.close()


def test_synced_policy_flat_ground_is_level():
    np.testing.assert_allclose(SyncedPolicy().flipper_angles_rad(make_obs(FLAT)), 0.0, atol=1e-6)


def test_synced_policy_equals_the_geometric_controller_on_head_on_terrain():
    """A head-on step is laterally uniform: the centre-line copy is the terrain itself."""
    for heights in (STEP_AHEAD, STEP_BEHIND):
        obs = make_obs(heights, 0.3, 0.0)
        np.testing.assert_allclose(
            SyncedPolicy().flipper_angles_rad(obs), GeometricController().flipper_angles_rad(obs), atol=1e-12
        )
    assert SyncedPolicy().flipper_angles_rad(make_obs(STEP_AHEAD))[0] > 0.2  # the front pair rises


def test_synced_policy_drives_left_and_right_together_on_an_oblique_step():
    y = PATCH_GRID.cell_centres_base()[..., 1]
    obs = make_obs(np.where(X - y >= 0.47, 0.25, 0.0) - R, 0.3, 0.6)  # turning, too
    synced = SyncedPolicy().flipper_angles_rad(obs)
    assert synced[0] == synced[1] and synced[2] == synced[3]
    geometric = GeometricController().flipper_angles_rad(obs)
    assert abs(geometric[0] - geometric[1]) > math.radians(10)


def test_synced_policy_ignores_a_side_slope():
    y = PATCH_GRID.cell_centres_base()[..., 1]
    a = math.radians(20.0)
    pol = SyncedPolicy()
    plan = pol.plan(make_obs(y * math.tan(a) - R / math.cos(a)))
    assert plan.target_roll_rad == pytest.approx(0.0, abs=1e-12)
    assert GeometricController().plan(make_obs(y * math.tan(a) - R / math.cos(a))).target_roll_rad > math.radians(19)


def test_synced_policy_in_residual_mode_is_a_residual_on_the_geometric_reference():
    y = PATCH_GRID.cell_centres_base()[..., 1]
    obs = make_obs(np.where(X - y >= 0.47, 0.25, 0.0) - R)
    action, _ = make_policy("synced", RESIDUAL_ENV).predict(obs)
    expected = (SyncedPolicy().flipper_angles_rad(obs) - GeometricController().flipper_angles_rad(obs)) / (
        0.25 * HALF_RANGE
    )
    np.testing.assert_allclose(action, np.clip(expected, -1, 1), atol=1e-6)
    assert np.abs(action).max() > 0.1


def test_random_policy_is_seeded_and_in_bounds():
    obs = make_obs(FLAT)
    a = [RandomPolicy(seed=4).predict(obs)[0] for _ in range(2)]
    np.testing.assert_array_equal(a[0], a[1])
    pol = RandomPolicy(seed=1, control="full")
    many = np.stack([pol.predict(obs)[0] for _ in range(200)])
    assert many.shape == (200, 6) and many.dtype == np.float32
    assert many.min() >= -1 and many.max() <= 1 and many.std(axis=0).min() > 0.4  # uniform on [-1, 1]: std 0.577
    task_drive = RandomPolicy(seed=1, control="full", random_drive=False).predict(make_obs(FLAT, 0.3, 0.6))[0]
    assert task_drive[4:] == pytest.approx(
        [0.3 / DEFAULT_SPEC.belt_max_speed_mps, 0.6 / DEFAULT_SPEC.max_yaw_rate_radps]
    )


# make_policy -----------------------------------------------------------------------------------------
def test_make_policy_unknown_name_lists_the_allowed_ones():
    env = SimpleNamespace(action_mode="absolute", control="flippers")
    with pytest.raises(ValueError) as err:
        make_policy("clever", env)
    for name in POLICY_NAMES:
        assert name in str(err.value)


def test_make_policy_reads_the_env_settings():
    spec = DEFAULT_SPEC.with_changes(flipper_length_m=0.25)
    inner = SimpleNamespace(
        action_mode="delta", control="full", robot_spec=spec, actions=ActionMapper(spec, "delta", "full", 0.1, 0.5)
    )
    env = SimpleNamespace(unwrapped=inner)
    kinds = {"geometric": GeometricController, "fixed": FixedPolicy, "synced": SyncedPolicy, "random": RandomPolicy}
    for name, kind in kinds.items():
        pol = make_policy(name, env)
        assert isinstance(pol, kind)
        assert (pol.action_mode, pol.control, pol.spec, pol.control_dt_s) == ("delta", "full", spec, 0.1)
        assert pol.residual_scale == 0.5
        assert pol.action_size == 6
    assert make_policy("fixed", env, angle_deg=20.0).angle_rad == pytest.approx(math.radians(20.0))


def test_make_policy_infers_control_from_the_action_space():
    env = SimpleNamespace(action_space=gym.spaces.Box(-1, 1, (6,)))
    pol = make_policy("synced", env)
    assert (pol.control, pol.action_mode, pol.spec) == ("full", "absolute", DEFAULT_SPEC)
    with pytest.raises(ValueError, match="size 5"):
        make_policy("synced", SimpleNamespace(action_space=gym.spaces.Box(-1, 1, (5,))))


def test_make_policy_on_a_registered_env_gives_actions_in_its_space():
    import crawler_gym  # noqa: F401  (registers the ids)

    env = gym.make("CrawlerStep-v0", action_mode="delta", control="full")
    try:
        obs, _ = env.reset(seed=0)  # the controllers read the level map at the env's current step
        for name in POLICY_NAMES:
            pol = make_policy(name, env, **({"seed": 0} if name == "random" else {}))
            assert (pol.action_mode, pol.control) == ("delta", "full")
            action, _ = pol.predict(obs)
            assert env.action_space.contains(action), (name, action)
    finally:
        env.close()


def test_make_policy_on_an_sb3_vec_env_and_batched_predict():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env

    import crawler_gym  # noqa: F401

    venv = make_vec_env("CrawlerStep-v0", n_envs=2, env_kwargs={"action_mode": "delta", "control": "full"}, seed=0)
    try:
        pol = make_policy("geometric", venv)
        assert (pol.action_mode, pol.control) == ("delta", "full")
        obs = venv.reset()
        actions, _ = pol.predict(obs, episode_start=np.ones(2, dtype=bool))
        assert actions.shape == (2, 6) and all(venv.action_space.contains(a) for a in actions)
        # observation i is the step of sub-env i: the same action as a controller of that env alone
        single = {k: v[1] for k, v in obs.items()}
        np.testing.assert_allclose(actions[1], make_policy("geometric", venv.envs[1]).predict(single)[0], atol=1e-6)
        with pytest.raises(ValueError, match="reads the level maps of 2 env"):
            pol.predict(single)
    finally:
        venv.close()


def test_the_controller_of_a_subprocess_vec_env_says_where_its_level_maps_are():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    import crawler_gym  # noqa: F401

    venv = make_vec_env(
        "CrawlerStep-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv, vec_env_kwargs={"start_method": "fork"}
    )
    try:
        with pytest.raises(ValueError, match="SubprocVecEnv keeps in other processes.*level_map=None"):
            make_policy("geometric", venv)
        on_patch = make_policy("geometric", venv, level_map=None)  # the observation alone
        obs = venv.reset()
        actions, _ = on_patch.predict(obs)
        assert actions.shape == (2, 4) and np.isfinite(actions).all()
        # The baselines that read no level work on it as they are (absolute mode needs no reference);
        # synced is the controller's plan with paired flippers, so it needs the level too
        for name in ("fixed", "random"):
            actions, _ = make_policy(name, venv).predict(obs)
            assert actions.shape == (2, 4) and np.isfinite(actions).all(), name
        with pytest.raises(ValueError, match="level_map=None"):
            make_policy("synced", venv)
    finally:
        venv.close()


def test_a_controller_bound_to_an_env_needs_its_level():
    env = gym.make("CrawlerStep-v0")
    try:
        policy = make_policy("geometric", env)
        obs = {k: v.sample() * 0 for k, v in env.observation_space.spaces.items()}
        with pytest.raises(RuntimeError, match="call reset"):
            policy.predict(obs)
        with pytest.raises(ValueError, match="has no map_view"):
            GeometricController(level_map=object())
    finally:
        env.close()


def test_variant_factory_is_the_controller_with_its_margin():
    from crawler_gym.control.variants import geometric_margin_1

    env = gym.make("CrawlerStep-v0")
    try:
        policy = geometric_margin_1(env)
        assert isinstance(policy, GeometricController) and policy.expansion_margin_cells == 1.0
        obs, _ = env.reset(seed=0)
        action, _ = policy.predict(obs, deterministic=True)
        assert env.action_space.contains(action)
    finally:
        env.close()
