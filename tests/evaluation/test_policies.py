"""What identifies a policy (its cache key, its default name) and which models are refused before any
episode: on hand-made files, without training anything."""

from __future__ import annotations

import importlib
import json
import sys
import zipfile
from collections import OrderedDict
from pathlib import Path
from typing import Any

import pytest
import yaml

from crawler_gym.evaluation.policies import PolicyError, default_policy_name, model_setup, policy_cache_id, policy_label
from crawler_gym.evaluation.protocol import evaluate
from crawler_gym.evaluation.suites import parse_suite
from tests.fakes import QUALIFIED_FAKE_ENV_ID

SEED = 2**31 + 11


@pytest.fixture(autouse=True)
def _fake_env_is_scorable(monkeypatch: pytest.MonkeyPatch) -> None:
    """The hand-made models here were "trained" on the stand-in env, outside crawler_gym."""
    from crawler_gym.evaluation import models

    monkeypatch.setattr(models, "SCORABLE_ENV_PACKAGES", (*models.SCORABLE_ENV_PACKAGES, "tests"))


FACTORY_CODE = """
import numpy as np
from tests.fakes import ConstantPolicy
from {helpers} import FRONT


def make(env):
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    action[:2] = FRONT
    return ConstantPolicy(action)
"""


def _suite() -> Any:
    # a 0.30 m step: climbed with the front flippers raised (FRONT = 1), not with them level (FRONT = 0)
    entry = {
        "id": "high",
        "env_id": QUALIFIED_FAKE_ENV_ID,
        "family": "step",
        "difficulty": 0.8,
        "level_seed": SEED,
        "terrain": {"height_m": 0.30, "approach_deg": 0.0},
    }
    return parse_suite({"name": "fake", "split": "test", "entries": [entry]})


def _forget(*modules: str) -> None:
    """Drop imported modules, as a new `crawler-gym eval` process starts without them."""
    for name in modules:
        sys.modules.pop(name, None)
    importlib.invalidate_caches()


@pytest.mark.parametrize("layout", ["package", "single file"])
def test_editing_a_factory_or_its_helpers_reruns_its_episodes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, layout: str, episode_calls: list[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(
        sys, "dont_write_bytecode", True
    )  # a stale .pyc of the same second and size would hide the edit
    if layout == "package":
        (tmp_path / "mypol").mkdir()
        (tmp_path / "mypol" / "__init__.py").write_text("")
        agent, helpers, spec, modules = (
            tmp_path / "mypol" / "agent.py",
            tmp_path / "mypol" / "tuning.py",
            "mypol.agent:make",
            ("mypol", "mypol.agent", "mypol.tuning"),
        )
        agent.write_text(FACTORY_CODE.format(helpers="mypol.tuning"))
    else:
        agent, helpers, spec, modules = (
            tmp_path / "my_agent.py",
            tmp_path / "my_tuning.py",
            "my_agent:make",
            ("my_agent", "my_tuning"),
        )
        agent.write_text(FACTORY_CODE.format(helpers="my_tuning"))
    helpers.write_text("FRONT = 0.0\n")
    calls = episode_calls
    cache = tmp_path / "cache"
    (level,) = evaluate(spec, _suite(), n_workers=1, progress=False, cache_dir=cache)
    assert not level.success and level.tipped_over and calls == ["high"]

    helpers.write_text("FRONT = 1.00\n")  # the user's edit: raise the front flippers
    _forget(*modules)
    (raised,) = evaluate(spec, _suite(), n_workers=1, progress=False, cache_dir=cache)
    assert raised.success and calls == ["high", "high"]  # run again, not the cached tip-over
    _forget(*modules)
    assert evaluate(spec, _suite(), n_workers=1, progress=False, cache_dir=cache) == [raised] and calls == [
        "high",
        "high",
    ]

    (tmp_path / "notes.txt").write_text("not code")  # beside, but not the policy's: still a cache hit
    before = policy_cache_id(spec)
    (tmp_path / "notes.txt").write_text("edited")
    assert policy_cache_id(spec) == before


def test_a_factory_that_cannot_be_found_fails_before_any_episode(episode_calls: list[str]) -> None:
    calls = episode_calls
    with pytest.raises(PolicyError, match="cannot import module 'no_such_pkg_xyz.agent'"):
        evaluate("no_such_pkg_xyz.agent:make", _suite(), n_workers=1, progress=False)
    assert calls == []


def test_the_cache_key_holds_the_env_kwargs(tmp_path: Path, episode_calls: list[str]) -> None:
    raise_front = "tests.fakes:raise_front_policy"
    calls = episode_calls
    (step,) = evaluate(raise_front, _suite(), n_workers=1, progress=False, cache_dir=tmp_path)
    # in the corridor family the fake env counts a wall contact each step an action exceeds 0.95
    (corridor,) = evaluate(
        raise_front, _suite(), n_workers=1, progress=False, cache_dir=tmp_path, env_kwargs={"family": "corridor"}
    )
    assert calls == ["high", "high"] and step.flipper_collisions == 0 and corridor.flipper_collisions == 100


# --- the files beside a model ---------------------------------------------------------------------------


def _fake_zip(path: Path) -> Path:
    """An SB3-like zip: enough for the algorithm to be read (PPO), not a loadable model."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr(
            "data", json.dumps({"policy_class": {"__module__": "stable_baselines3.common.policies"}, "clip_range": 0.2})
        )
    return path


def _zoo_yaml(path: Path, data: dict[str, Any]) -> None:
    """As rl-zoo writes config.yml and args.yml: yaml.dump of an OrderedDict of sorted keys."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.dump(OrderedDict(sorted(data.items()))))


def _zoo_run(
    root: Path, config: dict[str, Any] | None = None, args: dict[str, Any] | None = None, stats: bool = True
) -> Path:
    """rl-zoo's log layout: <algo>/<env>_<n>/<env>.zip with <env>/config.yml, args.yml, vecnormalize.pkl."""
    run = root / "logs" / "ppo" / "FakeCrawler-v0_1"
    zip_path = _fake_zip(run / "FakeCrawler-v0.zip")
    settings = run / "FakeCrawler-v0"
    _zoo_yaml(
        settings / "config.yml",
        {
            "normalize": "{'norm_obs': True, 'norm_reward': False}",
            "n_envs": 1,
            "policy": "MultiInputPolicy",
            **(config or {}),
        },
    )
    _zoo_yaml(
        settings / "args.yml",
        {
            "algo": "ppo",
            "env": "FakeCrawler-v0",
            "env_kwargs": {"control": "full"},
            "gym_packages": ["tests.fakes"],
            "seed": 3,
            **(args or {}),
        },
    )
    if stats:
        (settings / "vecnormalize.pkl").write_bytes(b"statistics A")
    return zip_path


def test_the_cache_id_holds_every_file_used_beside_a_model(tmp_path: Path) -> None:
    # crawler-gym train's run folder
    run = tmp_path / "runs" / "ppo-s0"
    model = _fake_zip(run / "model.zip")
    (run / "vecnormalize.pkl").write_bytes(b"statistics A")
    (run / "args.yml").write_text(
        yaml.safe_dump({"algo": "ppo", "env_id": "FakeCrawler-v0", "action_mode": "absolute"})
    )
    (run / "config.yml").write_text(yaml.safe_dump({"env_kwargs": {}, "normalize": {"norm_obs": True}}))
    first = policy_cache_id(str(model))
    (run / "vecnormalize.pkl").write_bytes(b"statistics B")  # new statistics beside the same model
    second = policy_cache_id(str(model))
    (run / "args.yml").write_text(yaml.safe_dump({"algo": "ppo", "env_id": "FakeCrawler-v0", "action_mode": "delta"}))
    third = policy_cache_id(str(model))
    assert len({first, second, third}) == 3
    (run / "summary.json").write_text("{}")  # written by training, not used to play the model
    assert policy_cache_id(str(model)) == third
    assert model_setup(str(model)).env_kwargs == (("action_mode", "delta"),)

    # rl-zoo's log folder: the settings sub-folder's files
    zoo = _zoo_run(tmp_path / "zoo")
    ids = [policy_cache_id(str(zoo))]
    (zoo.parent / "FakeCrawler-v0" / "vecnormalize.pkl").write_bytes(b"statistics B")
    ids.append(policy_cache_id(str(zoo)))
    _zoo_yaml(
        zoo.parent / "FakeCrawler-v0" / "args.yml", {"env": "FakeCrawler-v0", "env_kwargs": {"control": "flippers"}}
    )
    ids.append(policy_cache_id(str(zoo)))
    assert len(set(ids)) == 3
    # the hub's flat layout: env_kwargs.yml beside the zip
    hub = _fake_zip(tmp_path / "hub" / "ppo-FakeCrawler-v0.zip")
    _zoo_yaml(hub.parent / "args.yml", {"env": "FakeCrawler-v0", "env_kwargs": None})
    (hub.parent / "env_kwargs.yml").write_text(yaml.dump({"control": "full"}))
    before = policy_cache_id(str(hub))
    assert model_setup(str(hub)).env_kwargs == (("control", "full"),)
    (hub.parent / "env_kwargs.yml").write_text(yaml.dump({"control": "flippers"}))
    assert policy_cache_id(str(hub)) != before


def test_rl_zoo_settings_are_read(tmp_path: Path) -> None:
    setup = model_setup(str(_zoo_run(tmp_path)))
    assert setup.layout == "rl-zoo" and setup.trained_env_id == "FakeCrawler-v0"
    assert setup.env_kwargs == (("control", "full"),)  # args.yml's env kwargs, the model's interface
    assert setup.normalizer == tmp_path / "logs" / "ppo" / "FakeCrawler-v0_1" / "FakeCrawler-v0" / "vecnormalize.pkl"
    # kwargs that set the task or the training (not the model's interface) are the benchmark's: not applied
    setup = model_setup(
        str(
            _zoo_run(
                tmp_path / "b",
                args={"env_kwargs": {"control": "full", "difficulty": 0.9, "terrain": {"height_m": 0.1}}},
            )
        )
    )
    assert setup.env_kwargs == (("control", "full"),)
    # a checkpoint beside the final model: its own statistics
    checkpoint = _fake_zip(tmp_path / "logs" / "ppo" / "FakeCrawler-v0_1" / "rl_model_5000_steps.zip")
    (checkpoint.parent / "rl_model_vecnormalize_5000_steps.pkl").write_bytes(b"statistics at 5000 steps")
    assert model_setup(str(checkpoint)).normalizer == checkpoint.parent / "rl_model_vecnormalize_5000_steps.pkl"
    # a plain zip beside a crawler-gym train run folder is not an rl-zoo model
    plain = _fake_zip(tmp_path / "c" / "agent.zip")
    (plain.parent / "ppo-s0").mkdir()
    (plain.parent / "ppo-s0" / "args.yml").write_text(yaml.safe_dump({"algo": "ppo", "env_id": "FakeCrawler-v0"}))
    assert model_setup(str(plain)).layout == "zip" and policy_label(str(plain)) == "agent"


@pytest.mark.parametrize(
    ("config", "args", "stats", "message"),
    [
        (
            {"env_wrapper": ["rl_zoo3.wrappers.TimeFeatureWrapper"]},
            {},
            True,
            r"config.yml: env_wrapper=\['rl_zoo3.wrappers.TimeFeatureWrapper'\]: the model was trained behind it",
        ),
        ({"frame_stack": 4}, {}, True, r"frame_stack=4"),
        ({"vec_env_wrapper": "stable_baselines3.common.vec_env.VecMonitor"}, {}, True, r"vec_env_wrapper="),
        (
            {},
            {"env": "Pendulum-v1", "env_kwargs": None},
            True,
            r"trained on 'Pendulum-v1', which is not a crawler_gym env",
        ),
        (
            {},
            {"env_kwargs": {"control": "full", "wheels": 6}},
            True,
            r"env kwargs \['wheels'\] are not parameters of 'FakeCrawler-v0'",
        ),
        ({}, {}, False, r"normalize=.*but neither of \['vecnormalize.pkl', 'vec_normalize.pkl'\] is in"),
    ],
)
def test_what_cannot_be_reproduced_is_refused_before_any_episode(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    config: dict[str, Any],
    args: dict[str, Any],
    stats: bool,
    message: str,
    episode_calls: list[str],
) -> None:
    zip_path = _zoo_run(tmp_path, config, args, stats)
    calls = episode_calls
    with pytest.raises(PolicyError, match=message):
        evaluate(str(zip_path), _suite(), n_workers=1, progress=False)
    assert calls == []


def test_settings_files_run_no_code(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, episode_calls: list[str]) -> None:
    zip_path = _zoo_run(tmp_path)
    marker = tmp_path / "ran"
    (zip_path.parent / "FakeCrawler-v0" / "config.yml").write_text(
        f"!!python/object/apply:os.system ['touch {marker}']\n"
    )
    calls = episode_calls
    with pytest.raises(
        PolicyError, match=r"config.yml: cannot be read as a settings file: .*python/object/apply:os.system.*refused"
    ):
        evaluate(str(zip_path), _suite(), n_workers=1, progress=False)
    assert calls == [] and not marker.exists()


# --- default names ----------------------------------------------------------------------------------------


def test_default_names_tell_runs_apart(tmp_path: Path) -> None:
    def model(*parts: str) -> str:
        return str(_fake_zip(tmp_path.joinpath(*parts)))

    train_runs = [model("runs", f"ppo-residual-CrawlerMixed-v0-s{seed}", "model.zip") for seed in (0, 1)]
    assert [policy_label(p) for p in train_runs] == [
        "ppo-residual-CrawlerMixed-v0-s0",
        "ppo-residual-CrawlerMixed-v0-s1",
    ]
    assert default_policy_name(train_runs) == "ppo-residual-CrawlerMixed-v0"  # one agent, two seeds
    baselines = [model("baselines", "ppo", f"seed{seed}", "model.zip") for seed in (0, 1, 2)]
    assert policy_label(baselines[0]) == "ppo-seed0" and default_policy_name(baselines) == "ppo"
    assert policy_label(model("runs", "sac-a", "best_model.zip")) == "sac-a-best"
    assert policy_label(model("runs", "sac-a", "checkpoints", "model_5000_steps.zip")) == "sac-a-5000_steps"
    assert policy_label(model("agents", "my_agent.zip")) == "my_agent"
    zoo = [str(_zoo_run(tmp_path / "z"))]
    assert policy_label(zoo[0]) == "ppo-FakeCrawler-v0_1"
    other = model("runs", "sac-b", "model.zip")
    assert default_policy_name([train_runs[0], other]) == "ppo-residual-CrawlerMixed-v0-s0+sac-b"
