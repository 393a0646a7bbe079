"""The evaluation protocol on the fake env (hand-computed outcomes), policy loading and its errors."""

from __future__ import annotations

import zipfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from crawler_gym.evaluation import protocol
from crawler_gym.evaluation.protocol import (
    EvaluationError,
    PolicyError,
    evaluate,
    load_policy,
    policy_kind,
    sb3_algorithm,
)
from crawler_gym.evaluation.suites import parse_suite
from tests.fakes import FAKE_LEVEL_SEED, FAKE_SUITE_ENTRIES, QUALIFIED_FAKE_ENV_ID, FakeCrawlerEnv

LEVEL = "tests.fakes:level_policy"
RAISE = "tests.fakes:raise_front_policy"
SEED = FAKE_LEVEL_SEED


def _suite(**extra: Any):
    return parse_suite({"name": "fake", "split": "test", "entries": list(FAKE_SUITE_ENTRIES), **extra})


def test_level_policy_hand_computed() -> None:
    low, high, short = evaluate(LEVEL, _suite(), n_workers=1, progress=False)
    # 0.10 m <= 0.15 m climbable with level flippers: goal after 1.5 m / 0.015 m = 100 steps.
    assert low.success and low.termination_reason == "goal" and low.steps == 100
    assert low.time_to_goal_s == pytest.approx(5.0) and low.duration_s == pytest.approx(5.0)
    assert low.max_abs_roll_rad == pytest.approx(np.radians(30.0) * 0.10)
    assert low.max_abs_pitch_rad == pytest.approx(0.10)
    assert low.episode_return == pytest.approx(100 * 0.015 + 10.0)
    assert low.energy_j == pytest.approx(0.0) and low.energy_source == "info_power"
    assert low.level_seed == SEED and low.terrain == {"family": "step", "height_m": 0.10, "approach_deg": 30.0}
    assert (low.policy, low.suite, low.entry_id, low.family, low.difficulty) == (
        "level_policy",
        "fake",
        "low",
        "step",
        0.2,
    )
    # 0.30 m > 0.15 m: tips over on reaching the step at 0.75 m (step 50).
    assert not high.success and high.tipped_over and high.steps == 50
    assert high.progress == pytest.approx(0.5) and high.max_abs_roll_rad == pytest.approx(1.5)
    assert high.episode_return == pytest.approx(50 * 0.015 - 10.0) and high.time_to_goal_s is None
    # the suite's 30-step limit truncates before the step.
    assert short.truncated and short.termination_reason is None and short.steps == 30
    assert short.progress == pytest.approx(0.3) and short.end_reason == "time_limit"


def test_raise_policy_climbs_and_pays_energy() -> None:
    low, high, _ = evaluate(RAISE, _suite(), n_workers=1, progress=False, name="raise")
    assert low.success and high.success and high.policy == "raise"
    assert high.max_abs_roll_rad == pytest.approx(0.0) and high.max_abs_pitch_rad == pytest.approx(0.30)
    # first step moves both front flippers from 0 to 1: 10 * 2 / 0.05 s = 400 W for 0.05 s = 20 J.
    assert high.energy_j == pytest.approx(20.0)


def test_env_id_filter_and_runs() -> None:
    records = evaluate(
        [LEVEL, RAISE], _suite(), n_workers=1, progress=False, runs=[3, 7], entries=lambda e: e.entry_id == "high"
    )
    assert [(r.run, r.success) for r in records] == [(3, False), (7, True)]
    with pytest.raises(ValueError, match="no entries"):
        evaluate(LEVEL, _suite(), n_workers=1, progress=False, env_id="CrawlerStep-v0")
    with pytest.raises(ValueError, match="one distinct id"):
        evaluate([LEVEL, RAISE], _suite(), n_workers=1, progress=False, runs=[0, 0])


def test_cache_skips_finished_episodes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, episode_calls: list[str]
) -> None:
    calls = episode_calls
    first = evaluate(LEVEL, _suite(), n_workers=1, progress=False, cache_dir=tmp_path)
    assert calls == ["low", "high", "short"]
    # one folder a policy (the factory's name and a hash of its source file), then the code's fingerprint and the suite
    folder = tmp_path / protocol.policy_cache_id(LEVEL) / f"code-{protocol.code_fingerprint()}" / "fake"
    assert protocol.policy_cache_id(LEVEL).startswith("tests.fakes_level_policy-")
    files = sorted(folder.glob("*.json"))
    assert len(files) == 3
    next(f for f in files if f.name.startswith("high__")).unlink()
    calls.clear()
    second = evaluate(LEVEL, _suite(), n_workers=1, progress=False, cache_dir=tmp_path)
    assert calls == ["high"] and second == first
    # A changed entry (other terrain) is not a cache hit.
    changed = parse_suite(
        {"name": "fake", "entries": [{**_entry_dict("low"), "terrain": {"height_m": 0.12, "approach_deg": 30.0}}]}
    )
    calls.clear()
    evaluate(LEVEL, changed, n_workers=1, progress=False, cache_dir=tmp_path)
    assert calls == ["low"]
    # Other code (a changed controller, say) is not a cache hit either.
    monkeypatch.setattr(protocol, "code_fingerprint", lambda: "other-code")
    calls.clear()
    evaluate(LEVEL, _suite(), n_workers=1, progress=False, cache_dir=tmp_path)
    assert calls == ["low", "high", "short"]


def _entry_dict(entry_id: str) -> dict[str, Any]:
    entry = next(e for e in _suite().entries if e.entry_id == entry_id)
    return {
        "id": entry.entry_id,
        "env_id": entry.env_id,
        "family": entry.family,
        "difficulty": entry.difficulty,
        "level_seed": entry.level_seed,
        "terrain": entry.terrain,
    }


@pytest.mark.slow  # two spawned workers import numpy and gymnasium (~3 s)
def test_parallel_workers_give_the_same_records() -> None:
    serial = evaluate(RAISE, _suite(), n_workers=1, progress=False)
    parallel = evaluate(RAISE, _suite(), n_workers=2, progress=False)
    assert parallel == serial


def test_contract_names_through_make_policy() -> None:
    fixed = evaluate("fixed", _suite(), n_workers=1, progress=False)
    assert [r.policy for r in fixed] == ["fixed"] * 3
    random_a = evaluate("random", _suite(), n_workers=1, progress=False)
    random_b = evaluate("random", _suite(), n_workers=1, progress=False)
    assert random_a == random_b  # the random policy is seeded with the level seed
    assert random_a[0].energy_j > 0.0  # random actions move the flippers


def test_mixed_entries_take_the_family_the_env_reports() -> None:
    suite = _suite()
    mixed = replace(suite, entries=(replace(suite.entries[0], family="mixed", env_kwargs={"family": "slope"}),))
    (record,) = evaluate(LEVEL, mixed, n_workers=1, progress=False)
    assert record.family == "slope"


def test_episode_errors_name_the_entry() -> None:
    suite = _suite()
    bad = replace(suite, entries=(replace(suite.entries[0], env_kwargs={"wheels": 6}),))
    with pytest.raises(EvaluationError, match=r"entry 'low'.*wheels"):
        evaluate(LEVEL, bad, n_workers=1, progress=False)


# --- policy specs and loading ----------------------------------------------------------------------


def test_policy_kind() -> None:
    assert policy_kind("geometric") == "name"
    assert policy_kind("baselines/ppo.zip") == "sb3"
    assert policy_kind("my_pkg.policies:make") == "factory"
    with pytest.raises(PolicyError, match=r"unknown policy 'geometrik'.*geometric"):
        policy_kind("geometrik")


def test_load_policy_errors(tmp_path: Path) -> None:
    env = FakeCrawlerEnv()
    with pytest.raises(PolicyError, match="does not exist"):
        load_policy(str(tmp_path / "missing.zip"), env)
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "model.zip").write_bytes(b"")
    with pytest.raises(PolicyError, match=r"is a folder; give the model .zip inside it \(\['model.zip'\]\)"):
        load_policy(str(tmp_path / "run"), env)
    garbage = tmp_path / "garbage.zip"
    garbage.write_bytes(b"this is not a zip file at all")
    with pytest.raises(PolicyError, match="not a zip archive"):
        load_policy(str(garbage), env)
    truncated = tmp_path / "truncated.zip"
    with zipfile.ZipFile(truncated, "w") as archive:
        archive.writestr(
            "data", '{"policy_class": {"__module__": "stable_baselines3.common.policies"}, "clip_range": 1}'
        )
    truncated.write_bytes(truncated.read_bytes()[:-30])
    with pytest.raises(PolicyError, match="corrupt|not a zip"):
        load_policy(str(truncated), env)
    no_data = tmp_path / "nodata.zip"
    with zipfile.ZipFile(no_data, "w") as archive:
        archive.writestr("hello.txt", "hi")
    with pytest.raises(PolicyError, match="no 'data' entry"):
        load_policy(str(no_data), env)
    bad_json = tmp_path / "badjson.zip"
    with zipfile.ZipFile(bad_json, "w") as archive:
        archive.writestr("data", "{oops")
    with pytest.raises(PolicyError, match="corrupt"):
        load_policy(str(bad_json), env)
    with pytest.raises(PolicyError, match="cannot import module 'no_such_module_xyz'"):
        load_policy("no_such_module_xyz:make", env)
    with pytest.raises(PolicyError, match="has no attribute 'nope'"):
        load_policy("tests.fakes:nope", env)
    with pytest.raises(PolicyError, match="returned str, which has no predict"):
        load_policy("builtins:repr", env)
    with pytest.raises(PolicyError, match="failed when called with the env"):
        load_policy("tests.fakes:climbable_height_m", env)
    with pytest.raises(PolicyError, match="unknown policy"):
        load_policy("nosuchpolicy", env)


def test_corrupt_model_fails_before_any_episode(tmp_path: Path) -> None:
    garbage = tmp_path / "agent.zip"
    garbage.write_bytes(b"\x00" * 100)
    with pytest.raises(PolicyError, match="not a zip archive"):
        evaluate(str(garbage), _suite(), n_workers=1, progress=False)


@pytest.mark.slow  # imports torch and builds two SB3 models (~5 s)
def test_sb3_zip_algorithm_detection_and_evaluation(tmp_path: Path) -> None:
    sb3 = pytest.importorskip("stable_baselines3")
    env = gym.make(QUALIFIED_FAKE_ENV_ID, split="test")
    ppo = sb3.PPO("MultiInputPolicy", env, n_steps=64, batch_size=32, seed=0, device="cpu")
    ppo.save(tmp_path / "ppo_agent.zip")
    sac = sb3.SAC("MultiInputPolicy", env, buffer_size=100, learning_starts=0, seed=0, device="cpu")
    sac.save(tmp_path / "sac_agent.zip")
    a2c = sb3.A2C("MultiInputPolicy", env, seed=0, device="cpu")
    a2c.save(tmp_path / "a2c_agent.zip")
    assert sb3_algorithm(tmp_path / "ppo_agent.zip") == ("stable_baselines3", "PPO")
    assert sb3_algorithm(tmp_path / "sac_agent.zip") == ("stable_baselines3", "SAC")
    assert sb3_algorithm(tmp_path / "a2c_agent.zip") == ("stable_baselines3", "A2C")
    records = evaluate(str(tmp_path / "ppo_agent.zip"), _suite(), n_workers=1, progress=False)
    assert [r.policy for r in records] == ["ppo_agent"] * 3
    # deterministic: the same model gives the same episodes, and matches its own predict
    assert evaluate(str(tmp_path / "ppo_agent.zip"), _suite(), n_workers=1, progress=False) == records
    policy = load_policy(str(tmp_path / "ppo_agent.zip"), env)
    obs, _ = env.reset(seed=SEED, options={"level_seed": SEED})
    np.testing.assert_array_equal(policy.predict(obs)[0], ppo.predict(obs, deterministic=True)[0])
    # observation statistics saved beside the model (as crawler-gym train does) are applied
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    run_dir = tmp_path / "run"
    run_dir.mkdir()
    ppo.save(run_dir / "model.zip")
    venv = VecNormalize(DummyVecEnv([lambda: gym.make(QUALIFIED_FAKE_ENV_ID, split="test")]), norm_reward=False)
    venv.reset()
    for _ in range(5):
        venv.step(np.ones((1, 4), dtype=np.float32))
    venv.save(str(run_dir / "vecnormalize.pkl"))
    normalised = load_policy(str(run_dir / "model.zip"), env)
    expected = ppo.predict(venv.normalize_obs(obs), deterministic=True)[0]
    np.testing.assert_array_equal(normalised.predict(obs)[0], expected)
    assert not np.array_equal(expected, ppo.predict(obs, deterministic=True)[0])  # normalising changes the action
    assert normalised.normalizer is not None and not normalised.normalizer.training
    # a model for another action space is refused with a clear message
    full_env = gym.make(QUALIFIED_FAKE_ENV_ID, split="test", control="full")
    with pytest.raises(PolicyError, match="action_space"):
        load_policy(str(tmp_path / "ppo_agent.zip"), full_env)


def test_real_env_smoke() -> None:
    """Once ``import crawler_gym`` registers the real ids, the geometric controller runs a smoke entry."""
    import crawler_gym

    ids = getattr(crawler_gym, "ENV_IDS", ())
    if "CrawlerStep-v0" not in ids:
        pytest.skip("crawler_gym.ENV_IDS does not list CrawlerStep-v0 yet")
    from crawler_gym.evaluation.suites import load_suite

    suite = load_suite("smoke")
    first = next(e for e in suite.entries if e.env_id == "CrawlerStep-v0")
    (record,) = evaluate("geometric", suite, n_workers=1, progress=False, entries=lambda e: e is first)
    assert record.level_seed == first.level_seed and record.steps > 0
    assert record.terrain  # the parameters actually used
    assert 0.0 <= record.progress <= 1.0
    assert record.end_reason in ("goal", "tipped_over", "stuck", "out_of_bounds", "physics_error", "time_limit")
