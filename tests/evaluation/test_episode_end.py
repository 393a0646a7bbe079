"""Benchmark v1's episode end in the evaluation protocol: crawler_gym's own envs run with
EVALUATION_ENV_KWARGS (no "stuck" end, the level's time budget), a third-party env without them,
suite and caller kwargs override them, and the records carry cell, stall time and budget."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import pytest

import crawler_gym  # noqa: F401  (registers the ids)
from crawler_gym.contract import CONTROL_DT_S, ENV_IDS
from crawler_gym.evaluation.protocol import (
    EVALUATION_ENV_KWARGS,
    EVALUATION_MAX_EPISODE_STEPS,
    EpisodeTask,
    episode_env_kwargs,
    evaluate,
)
from crawler_gym.evaluation.suites import SuiteEntry, load_suite, parse_suite
from tests.fakes import QUALIFIED_FAKE_ENV_ID

LEVEL = "tests.fakes:level_policy"
SEED = 2**31 + 12


def _task(entry: SuiteEntry, env_kwargs: dict[str, Any] | None = None, split: str = "test") -> EpisodeTask:
    return EpisodeTask(
        policy_spec=LEVEL, policy_name="level", suite="t", split=split, entry=entry, env_kwargs=env_kwargs or {}
    )


def _entry(env_id: str = "CrawlerStep-v0", **extra: Any) -> SuiteEntry:
    raw = {"env_id": env_id, "family": "step", "difficulty": 0.5, "level_seed": SEED, **extra}
    (entry,) = parse_suite({"name": "t", "split": "test", "entries": [raw]}).entries
    return entry


def test_the_protocol_outcome_is_off_the_stall_rule_and_on_a_budget_of_two() -> None:
    assert EVALUATION_ENV_KWARGS == {"stuck_time_s": None, "time_budget_factor": 2.0}
    assert EVALUATION_MAX_EPISODE_STEPS * CONTROL_DT_S >= 300.0  # never cuts a budget short


@pytest.mark.parametrize("env_id", [*ENV_IDS, "crawler_gym:CrawlerStairs-v0"])
def test_crawler_envs_get_the_evaluation_kwargs(env_id: str) -> None:
    kwargs = episode_env_kwargs(_task(_entry(env_id)))
    assert kwargs == {**EVALUATION_ENV_KWARGS, "split": "test", "max_episode_steps": EVALUATION_MAX_EPISODE_STEPS}


def test_a_third_party_env_gets_none_of_them() -> None:
    entry = _entry(QUALIFIED_FAKE_ENV_ID)
    assert episode_env_kwargs(_task(entry)) == {"split": "test"}
    assert episode_env_kwargs(_task(_entry(QUALIFIED_FAKE_ENV_ID, max_episode_steps=30))) == {
        "split": "test",
        "max_episode_steps": 30,
    }
    # and its episodes run (the fake env would refuse stuck_time_s / time_budget_factor)
    (record,) = evaluate(
        LEVEL,
        parse_suite(
            {
                "name": "t",
                "split": "test",
                "entries": [
                    {
                        "env_id": QUALIFIED_FAKE_ENV_ID,
                        "family": "step",
                        "difficulty": 0.2,
                        "level_seed": SEED,
                        "terrain": {"height_m": 0.1},
                    }
                ],
            }
        ),
        n_workers=1,
        progress=False,
    )
    assert record.success and record.cell == "step-d0.20"
    assert record.time_budget_s is None and record.stall_time_s is None  # the env reports neither


def test_suite_and_caller_kwargs_override_the_protocol() -> None:
    entry = _entry(env_kwargs={"stuck_time_s": 8.0, "time_budget_factor": None})
    kwargs = episode_env_kwargs(_task(entry))
    assert kwargs == {"stuck_time_s": 8.0, "time_budget_factor": None, "split": "test"}  # the registered time limit
    kwargs = episode_env_kwargs(_task(_entry(), {"time_budget_factor": 3.0, "action_mode": "delta"}))
    assert kwargs["time_budget_factor"] == 3.0 and kwargs["stuck_time_s"] is None and kwargs["action_mode"] == "delta"
    assert kwargs["max_episode_steps"] == EVALUATION_MAX_EPISODE_STEPS
    assert episode_env_kwargs(_task(entry, {"time_budget_factor": 1.5}))["time_budget_factor"] == 1.5  # the caller last
    assert (
        episode_env_kwargs(_task(_entry(max_episode_steps=40)))["max_episode_steps"] == 40
    )  # the entry's own limit wins


def test_the_paper_suite_keeps_the_episode_end_it_was_run_with() -> None:
    from evaluate.paper_study.suite import PAPER_EPISODE_END, paper_suite_data

    assert PAPER_EPISODE_END == {"stuck_time_s": 8.0, "time_budget_factor": None}
    assert paper_suite_data()["defaults"] == {"env_kwargs": PAPER_EPISODE_END}
    suite = load_suite("paper")
    for entry in suite.entries:
        kwargs = episode_env_kwargs(_task(entry))
        assert (kwargs["stuck_time_s"], kwargs["time_budget_factor"]) == (8.0, None), entry.entry_id
        assert "max_episode_steps" not in kwargs  # the registered TimeLimit


def test_records_carry_cell_stall_time_and_the_budget() -> None:
    suite = load_suite("smoke")
    first = next(e for e in suite.entries if e.env_id == "CrawlerStep-v0")
    (record,) = evaluate("geometric", suite, n_workers=1, progress=False, entries=lambda e: e is first)
    assert record.cell == first.cell == f"step-d{first.difficulty:.2f}"
    env = gym.make(first.env_id, **episode_env_kwargs(_task(first)))
    _, info = env.reset(seed=first.level_seed, options=first.reset_options())
    env.close()
    assert record.time_budget_s == pytest.approx(info["time_budget_s"])
    assert record.time_budget_s == pytest.approx(2.0 * env.unwrapped.terrain.course_length_m / info["command"][0])
    assert record.stall_time_s is not None and 0.0 <= record.stall_time_s <= record.duration_s
    assert record.duration_s <= record.time_budget_s + CONTROL_DT_S
    back = type(record).from_dict(record.to_dict())
    assert (back.cell, back.stall_time_s, back.time_budget_s) == (
        record.cell,
        record.stall_time_s,
        record.time_budget_s,
    )


def test_a_pinned_robot_runs_to_its_budget_and_records_the_stall() -> None:
    """Flippers level against a 0.40 m step: under the training default it would end "stuck" after
    8 s; the evaluation lets it run to the level's budget and records how long it was held."""
    suite = parse_suite(
        {
            "name": "wall",
            "split": "test",
            "entries": [
                {
                    "id": "wall",
                    "env_id": "CrawlerStep-v0",
                    "difficulty": 0.5,
                    "level_seed": SEED,
                    "cell": "step-wall",
                    "terrain": {"height_m": 0.4, "approach_deg": 0.0},
                    "env_kwargs": {"speed_range_mps": [0.3, 0.3]},
                },
                {
                    "id": "wall-paper-rule",
                    "env_id": "CrawlerStep-v0",
                    "difficulty": 0.5,
                    "level_seed": SEED,
                    "terrain": {"height_m": 0.4, "approach_deg": 0.0},
                    "env_kwargs": {"speed_range_mps": [0.3, 0.3], "stuck_time_s": 8.0, "time_budget_factor": None},
                },
            ],
        }
    )
    budget, paper_rule = evaluate(LEVEL, suite, n_workers=1, progress=False)
    assert budget.cell == "step-wall" and paper_rule.cell == "step-d0.50"
    assert (
        not budget.success
        and budget.truncated
        and budget.termination_reason is None
        and budget.end_reason == "time_limit"
    )
    assert budget.time_budget_s is not None and budget.time_budget_s > 15.0
    assert budget.time_budget_s <= budget.duration_s < budget.time_budget_s + CONTROL_DT_S
    assert budget.stall_time_s == pytest.approx(budget.duration_s - 3.0, abs=1.0)  # held from about 3 s on
    assert paper_rule.termination_reason == "stuck" and not paper_rule.truncated and paper_rule.time_budget_s is None
    assert paper_rule.stall_time_s == pytest.approx(8.0, abs=CONTROL_DT_S + 1e-9)
