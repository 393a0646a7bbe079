"""The height-map features extractors (CNN, pooling): shapes, selection from the YAML, training, saving, loading."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402

import crawler_gym  # noqa: E402,F401  (registers the ids)
from crawler_gym.contract import PATCH_GRID, PROPRIO_SIZE  # noqa: E402
from crawler_gym.training.config import load_config, resolve_policy_kwargs  # noqa: E402
from crawler_gym.training.extractors import EXTRACTORS, HeightmapCNN, HeightmapPool  # noqa: E402

CNN_KWARGS = "dict(features_extractor_class='HeightmapCNN', features_extractor_kwargs=dict(features_dim=16, channels=[4, 8]), net_arch=[16])"


@pytest.fixture(scope="module")
def space() -> gym.spaces.Dict:
    env = gym.make("CrawlerStep-v0")
    space = env.observation_space
    env.close()
    return space


def test_features_are_the_terrain_code_then_the_proprio_vector(space) -> None:
    extractor = HeightmapCNN(space)
    assert extractor.features_dim == 64 + PROPRIO_SIZE
    torch.manual_seed(0)
    obs = {"heightmap": torch.randn(3, *PATCH_GRID.shape), "proprio": torch.randn(3, PROPRIO_SIZE)}
    features = extractor(obs)
    assert features.shape == (3, 64 + PROPRIO_SIZE)
    torch.testing.assert_close(features[:, 64:], obs["proprio"])  # proprio passes unchanged
    assert (features[:, :64] >= 0).all()  # the ReLU'd terrain code
    # the code depends on the map: another map, another code
    other = extractor({**obs, "heightmap": obs["heightmap"] + torch.linspace(0, 1, PATCH_GRID.shape[0])[:, None]})
    assert not torch.allclose(other[:, :64], features[:, :64])
    # 64 x 48 -> 16 x 12 (4 x 4 patches, 8 channels) -> 8 x 6 (16 channels)
    assert extractor.cnn(obs["heightmap"].unsqueeze(1)).shape == (3, 16 * 8 * 6)
    assert sum(p.numel() for p in extractor.parameters()) == (16 * 8 + 8) + (8 * 16 * 9 + 16) + (768 * 64 + 64)


def test_sizes_are_arguments_and_bad_ones_are_refused(space) -> None:
    small = HeightmapCNN(space, features_dim=8, channels=(4,))
    assert small.features_dim == 8 + PROPRIO_SIZE
    assert small.cnn(torch.zeros(2, 1, *PATCH_GRID.shape)).shape == (2, 4 * 16 * 12)
    deep = HeightmapCNN(space, channels=(8, 16, 32))
    assert deep.cnn(torch.zeros(2, 1, *PATCH_GRID.shape)).shape == (2, 32 * 4 * 3)
    with pytest.raises(ValueError, match="channels"):
        HeightmapCNN(space, channels=())
    with pytest.raises(ValueError, match="features_dim"):
        HeightmapCNN(space, features_dim=0)
    with pytest.raises(ValueError, match="heightmap"):
        HeightmapCNN(gym.spaces.Dict({"proprio": space["proprio"]}))


def test_pooling_keeps_each_squares_mean_and_its_highest_cell(space) -> None:
    extractor = HeightmapPool(space)
    rows, cols = PATCH_GRID.shape
    squares = (rows // 4) * (cols // 4)
    assert extractor.features_dim == 2 * squares + PROPRIO_SIZE and not list(extractor.parameters())
    heightmap = torch.zeros(2, rows, cols)
    heightmap[0, 5, 9] = 0.32  # one tall cell in square (1, 2) of the first map: a step's edge
    heightmap[1, :, : cols // 2] = 0.1  # the second map: a 0.1 m ledge over its left half
    proprio = torch.arange(2 * PROPRIO_SIZE, dtype=torch.float32).reshape(2, PROPRIO_SIZE)
    features = extractor({"heightmap": heightmap, "proprio": proprio})
    mean, high = (
        features[:, :squares].reshape(2, rows // 4, cols // 4),
        features[:, squares : 2 * squares].reshape(2, rows // 4, cols // 4),
    )
    assert mean[0, 1, 2].item() == pytest.approx(0.32 / 16) and high[0, 1, 2].item() == pytest.approx(0.32)
    assert mean[0].sum().item() == pytest.approx(0.32 / 16) and high[0].sum().item() == pytest.approx(0.32)
    torch.testing.assert_close(mean[1, :, : cols // 8], torch.full((rows // 4, cols // 8), 0.1))
    torch.testing.assert_close(mean[1, :, cols // 8 :], torch.zeros(rows // 4, cols // 8))
    torch.testing.assert_close(features[:, 2 * squares :], proprio)
    assert HeightmapPool(space, cell=8).features_dim == 2 * (rows // 8) * (cols // 8) + PROPRIO_SIZE
    for bad in (0, 5, 2.0):
        with pytest.raises(ValueError, match=f"cell={bad!r}"):
            HeightmapPool(space, cell=bad)


def _config(tmp_path: Path, policy_kwargs: str) -> Path:
    entry = {
        "policy": "MultiInputPolicy",
        "n_envs": 1,
        "normalize": "{'norm_obs': True, 'norm_reward': False}",
        "n_steps": 64,
        "batch_size": 32,
        "n_epochs": 1,
        "policy_kwargs": policy_kwargs,
    }
    path = tmp_path / "ppo.yml"
    path.write_text(yaml.safe_dump({"default": entry}))
    return path


def test_the_yaml_names_the_extractor_and_an_unknown_name_is_a_clear_error(tmp_path) -> None:
    cfg = load_config("ppo", "CrawlerStep-v0", _config(tmp_path, CNN_KWARGS))
    assert cfg.policy_kwargs["features_extractor_class"] == "HeightmapCNN"  # a name: config.yml repeats it
    assert resolve_policy_kwargs(cfg.policy_kwargs)["features_extractor_class"] is HeightmapCNN
    assert set(EXTRACTORS) == {"HeightmapCNN", "HeightmapPool"}
    with pytest.raises(ValueError, match=r"'HeightMapCNN' is not one of \['HeightmapCNN', 'HeightmapPool'\]"):
        load_config("ppo", "CrawlerStep-v0", _config(tmp_path, "dict(features_extractor_class='HeightMapCNN')"))
    bad_kwargs = "dict(features_extractor_class='HeightmapCNN', features_extractor_kwargs=dict(depth=3))"
    with pytest.raises(
        ValueError, match=r"\['depth'\] are not arguments of HeightmapCNN; allowed: \['channels', 'features_dim'\]"
    ):
        load_config("ppo", "CrawlerStep-v0", _config(tmp_path, bad_kwargs))


@pytest.mark.slow  # 256 PPO steps
def test_trains_through_crawler_gym_train_then_loads_and_predicts(tmp_path) -> None:
    from stable_baselines3 import PPO

    from crawler_gym.cli import main
    from crawler_gym.evaluation.policies import load_policy

    run_dir = tmp_path / "cnn"
    argv = [
        "train",
        "--algo",
        "ppo",
        "--env",
        "CrawlerStep-v0",
        "--config",
        str(_config(tmp_path, CNN_KWARGS)),
        "--timesteps",
        "256",
        "--run-dir",
        str(run_dir),
        "--eval-freq",
        "100000",
        "--eval-episodes",
        "1",
        "--checkpoint-freq",
        "1000",
        "--no-progress-bar",
    ]
    assert main(argv) == 0
    assert (
        yaml.safe_load((run_dir / "config.yml").read_text())["policy_kwargs"]["features_extractor_class"]
        == "HeightmapCNN"
    )
    model = PPO.load(run_dir / "model.zip")
    assert model.num_timesteps == 256
    extractor = model.policy.features_extractor
    assert isinstance(extractor, HeightmapCNN) and extractor.features_dim == 16 + PROPRIO_SIZE
    env = gym.make("CrawlerStep-v0")
    obs, _ = env.reset(seed=3)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0)
    # and through the evaluator's loader, with the run's observation statistics
    policy = load_policy(str(run_dir / "model.zip"), env)
    evaluated, _ = policy.predict(obs, deterministic=True)
    env.close()
    assert evaluated.shape == env.action_space.shape and np.isfinite(evaluated).all()
