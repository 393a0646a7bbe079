"""Models as users bring them: an rl-zoo run (trained here on the fake env, log and hub layouts) and
crawler-gym train run folders, through evaluate() and `crawler-gym eval`."""

from __future__ import annotations

import argparse
import pickle
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

from crawler_gym.evaluation import cli_eval
from crawler_gym.evaluation.policies import load_policy, model_setup
from crawler_gym.evaluation.protocol import evaluate
from crawler_gym.evaluation.results import read_stored
from crawler_gym.training.config import DEFAULT_CONFIG_DIR
from tests.fakes import QUALIFIED_FAKE_ENV_ID
from tests.paths import with_repo_on_path

pytestmark = pytest.mark.slow  # one rl-zoo training (~5 s) and SB3 models (torch)

SUITE_YAML = f"""
name: fakezoo
split: test
entries:
  - {{id: low, env_id: "{QUALIFIED_FAKE_ENV_ID}", family: step, difficulty: 0.2, level_seed: 2147483700, terrain: {{height_m: 0.10, approach_deg: 10.0}}}}
  - {{id: mid, env_id: "{QUALIFIED_FAKE_ENV_ID}", family: step, difficulty: 0.6, level_seed: 2147483701, terrain: {{height_m: 0.25, approach_deg: 40.0}}}}
  - {{id: high, env_id: "{QUALIFIED_FAKE_ENV_ID}", family: step, difficulty: 0.9, level_seed: 2147483702, terrain: {{height_m: 0.35, approach_deg: 70.0}}}}
"""


@pytest.fixture(autouse=True)
def _fake_env_is_scorable(monkeypatch: pytest.MonkeyPatch) -> None:
    """The rl-zoo runs here trained on the stand-in env, outside crawler_gym (scored in this process: --workers 1)."""
    from crawler_gym.evaluation import models

    monkeypatch.setattr(models, "SCORABLE_ENV_PACKAGES", (*models.SCORABLE_ENV_PACKAGES, "tests"))


@pytest.fixture(scope="module")
def zoo_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """``python -m rl_zoo3.train`` on the fake env with ``control: full`` (6 actions) and normalised observations."""
    pytest.importorskip("rl_zoo3")
    torch = pytest.importorskip("torch")
    # pytest's workers already fill the cores: these tiny networks run fastest on one thread (3x here)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("zoo")
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "ppo",
        "--env",
        "FakeCrawler-v0",
        "--gym-packages",
        "tests.fakes",
        "--conf-file",
        str(DEFAULT_CONFIG_DIR / "ppo.yml"),
        "-n",
        "64",
        "--log-folder",
        str(root / "logs"),
        "--eval-freq",
        "-1",
        "--seed",
        "3",
        "--hyperparams",
        "n_steps:64",
        "batch_size:32",
        "n_envs:1",
        "--env-kwargs",
        "control:'full'",
    ]
    result = subprocess.run(
        cmd,
        check=False,
        capture_output=True,
        text=True,
        timeout=600,
        cwd=root,
        env={**with_repo_on_path(), "OMP_NUM_THREADS": "1"},
    )
    assert result.returncode == 0, result.stderr[-3000:]
    model = root / "logs" / "ppo" / "FakeCrawler-v0_1" / "FakeCrawler-v0.zip"
    assert (model.parent / "FakeCrawler-v0" / "vecnormalize.pkl").is_file()
    yield model
    torch.set_num_threads(threads)


@pytest.fixture()
def suite(tmp_path: Path) -> Path:
    path = tmp_path / "fakezoo.yaml"
    path.write_text(SUITE_YAML)
    return path


def _copy(files: dict[str, Path], folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for name, source in files.items():
        shutil.copyfile(source, folder / name)
    return folder


def _train_run(zoo_run: Path, folder: Path) -> Path:
    """The zoo's model in crawler-gym train's run layout: model.zip, vecnormalize.pkl, args.yml, config.yml."""
    _copy({"model.zip": zoo_run, "vecnormalize.pkl": zoo_run.parent / "FakeCrawler-v0" / "vecnormalize.pkl"}, folder)
    (folder / "args.yml").write_text(
        yaml.safe_dump({"algo": "ppo", "env_id": "FakeCrawler-v0", "seed": 0, "action_mode": "absolute"})
    )
    (folder / "config.yml").write_text(
        yaml.safe_dump({"env_kwargs": {"control": "full"}, "normalize": {"norm_obs": True, "norm_reward": False}})
    )
    return folder / "model.zip"


def test_an_rl_zoo_run_is_scored_with_its_normalisation_and_env_settings(
    zoo_run: Path, suite: Path, tmp_path: Path
) -> None:
    records = evaluate(str(zoo_run), str(suite), n_workers=1, progress=False)
    assert [r.policy for r in records] == ["ppo-FakeCrawler-v0_1"] * 3
    # the same model as a plain zip with its statistics beside it and the control given by hand
    stats = zoo_run.parent / "FakeCrawler-v0" / "vecnormalize.pkl"
    plain = _copy({"agent.zip": zoo_run, "agent_vecnormalize.pkl": stats}, tmp_path / "plain") / "agent.zip"
    by_hand = evaluate(
        str(plain), str(suite), n_workers=1, progress=False, env_kwargs={"control": "full"}, name="ppo-FakeCrawler-v0_1"
    )
    assert by_hand == records
    # ... which the statistics change: without them the model acts otherwise
    bare = _copy({"agent.zip": zoo_run}, tmp_path / "bare") / "agent.zip"
    unnormalised = evaluate(
        str(bare), str(suite), n_workers=1, progress=False, env_kwargs={"control": "full"}, name="ppo-FakeCrawler-v0_1"
    )
    assert [r.energy_j for r in unnormalised] != [r.energy_j for r in records]
    policy = load_policy(str(zoo_run), gym.make(QUALIFIED_FAKE_ENV_ID, split="test", control="full"))
    assert policy.normalizer is not None and not policy.normalizer.training


def test_an_rl_zoo_hub_folder_through_the_cli(zoo_run: Path, suite: Path, tmp_path: Path) -> None:
    # the hub's flat layout (rl-zoo's push_to_hub): the zoo's own args.yml and config.yml beside the zip
    settings = zoo_run.parent / "FakeCrawler-v0"
    hub = _copy(
        {
            "ppo-FakeCrawler-v0.zip": zoo_run,
            "config.yml": settings / "config.yml",
            "args.yml": settings / "args.yml",
            "vec_normalize.pkl": settings / "vecnormalize.pkl",
        },
        tmp_path / "hub",
    )
    (hub / "env_kwargs.yml").write_text(yaml.dump({"control": "full"}))
    assert "!!python/object/apply:collections.OrderedDict" in (hub / "args.yml").read_text()  # what rl-zoo writes
    parser = argparse.ArgumentParser()
    cli_eval.add_arguments(parser)
    out = tmp_path / "results"
    argv = [
        "--policy",
        str(hub / "ppo-FakeCrawler-v0.zip"),
        "--suite",
        str(suite),
        "--workers",
        "1",
        "--out",
        str(out),
        "--no-plots",
        "--no-cache",
        "--no-progress",
    ]
    assert cli_eval.run(parser.parse_args(argv)) == 0
    data, raw_records = read_stored(out / "ppo-FakeCrawler-v0__fakezoo.json")
    assert data["metadata"]["env"] == "trained on FakeCrawler-v0"
    assert data["metadata"]["suite_entries"] == ["low", "mid", "high"]
    from_log_layout = [
        r.to_dict() for r in evaluate(str(zoo_run), str(suite), n_workers=1, progress=False, name="ppo-FakeCrawler-v0")
    ]
    assert raw_records == from_log_layout


def test_replaced_statistics_beside_a_model_rerun_its_episodes(zoo_run: Path, suite: Path, tmp_path: Path) -> None:
    model = _train_run(zoo_run, tmp_path / "runs" / "ppo-s0")
    assert model_setup(str(model)).env_kwargs == (("action_mode", "absolute"), ("control", "full"))
    cache = tmp_path / "cache"
    first = evaluate(str(model), str(suite), n_workers=1, progress=False, cache_dir=cache)
    from stable_baselines3.common.vec_env import DummyVecEnv

    stats_file = model.parent / "vecnormalize.pkl"
    stats = pickle.loads(stats_file.read_bytes())
    for running in stats.obs_rms.values():  # other statistics, as from a longer training
        running.mean = running.mean + 0.5
    stats.set_venv(DummyVecEnv([lambda: gym.make(QUALIFIED_FAKE_ENV_ID, split="test", control="full")]))
    stats.save(str(stats_file))
    second = evaluate(str(model), str(suite), n_workers=1, progress=False, cache_dir=cache)
    assert second == evaluate(str(model), str(suite), n_workers=1, progress=False)  # what the new statistics give
    assert [r.energy_j for r in second] != [r.energy_j for r in first]  # not the cached episodes of the old ones


def test_two_train_runs_get_two_results_files(zoo_run: Path, suite: Path, tmp_path: Path) -> None:
    parser = argparse.ArgumentParser()
    cli_eval.add_arguments(parser)
    out = tmp_path / "results"
    for run in ("ppo-absolute-FakeCrawler-v0-s0", "sac-absolute-FakeCrawler-v0-s0"):
        model = _train_run(zoo_run, tmp_path / "runs" / run)
        argv = [
            "--policy",
            str(model),
            "--suite",
            str(suite),
            "--workers",
            "1",
            "--out",
            str(out),
            "--no-plots",
            "--no-cache",
            "--no-progress",
        ]
        assert cli_eval.run(parser.parse_args(argv)) == 0
    stems = ["ppo-absolute-FakeCrawler-v0-s0__fakezoo", "sac-absolute-FakeCrawler-v0-s0__fakezoo"]
    assert sorted(p.name for p in out.iterdir()) == [
        f"{stem}{suffix}" for stem in stems for suffix in (".episodes.jsonl.xz", ".json")
    ]
