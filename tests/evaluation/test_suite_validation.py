"""A suite is validated whole when it is loaded: an entry's terrain parameter outside its family's
range is refused before the first episode, naming the entry, the value and the allowed range."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from crawler_gym.cli import main
from crawler_gym.evaluation.suites import SUITE_NAMES, SuiteError, load_suite, parse_suite
from crawler_gym.terrain.registry import check_overrides

FIRST_TEST_SEED = 2**31
OUT_OF_RANGE = "stairs.approach_deg=50 is outside the allowed range [0, 45] deg"


def _suite(bad_entry: dict) -> dict:
    """27 good stairs episodes, then the bad entry (the 28th), as in the report that found it."""
    return {
        "name": "mine",
        "split": "test",
        "groups": [
            {
                "env_id": "CrawlerStairs-v0",
                "terrain": {"approach_deg": 30},
                "levels": [{"difficulty": 0.5, "level_seeds": [FIRST_TEST_SEED + k for k in range(27)]}],
            }
        ],
        "entries": [
            {
                "id": "steep",
                "env_id": "CrawlerStairs-v0",
                "difficulty": 0.5,
                "level_seed": FIRST_TEST_SEED + 99,
                **bad_entry,
            }
        ],
    }


def test_an_out_of_range_entry_is_refused_at_load_naming_entry_value_and_range(tmp_path: Path) -> None:
    path = tmp_path / "mine.yaml"
    path.write_text(json.dumps(_suite({"terrain": {"approach_deg": 50}})))  # JSON is YAML
    with pytest.raises(SuiteError) as caught:
        load_suite(path)
    message = str(caught.value)
    assert message == f"{path}: entry 'steep' (CrawlerStairs-v0): " + OUT_OF_RANGE


@pytest.mark.parametrize(
    ("env_id", "terrain", "fragment"),
    [
        ("CrawlerStairs-v0", {"bogus": 1}, "unknown stairs parameter(s) ['bogus']; allowed: ['rise_m', "),
        (
            "CrawlerStairs-v0",
            {"direction": "sideways"},
            "stairs.direction='sideways' is not allowed; choose one of ['up', 'down']",
        ),
        ("CrawlerStep-v0", {"height_m": 0.9}, "step.height_m=0.9 is outside the allowed range"),
        (
            "CrawlerMixed-v0",
            {"stairs": {"approach_deg": 50}},
            "stairs.approach_deg=50 is outside the allowed range [0, 45] deg",
        ),
        ("CrawlerMixed-v0", {"proportions": {"lava": 1}}, "mixed.proportions: unknown family ['lava']"),
        ("crawler_gym:CrawlerStairs-v0", {"num_steps": 2.5}, "stairs.num_steps must be an integer in [2, 8], got 2.5"),
    ],
)
def test_every_kind_of_bad_terrain_parameter_is_one_line_at_load(env_id: str, terrain: dict, fragment: str) -> None:
    with pytest.raises(SuiteError) as caught:
        parse_suite(_suite({"env_id": env_id, "terrain": terrain}), source="mine.yaml")
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"mine.yaml: entry 'steep' ({env_id}): ")
    assert fragment in message


def test_eval_refuses_the_suite_before_its_first_episode(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], episode_calls: list[str]
) -> None:
    path = tmp_path / "mine.yaml"
    path.write_text(json.dumps(_suite({"terrain": {"approach_deg": 50}})))
    argv = [
        "eval",
        "--suite",
        str(path),
        "--workers",
        "1",
        "--no-plots",
        "--no-progress",
        "--out",
        str(tmp_path / "out"),
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    expected = f"crawler-gym eval: error: {path}: entry 'steep' (CrawlerStairs-v0): " + OUT_OF_RANGE
    assert err.splitlines() == [expected]
    assert episode_calls == []


@pytest.mark.parametrize("name", SUITE_NAMES)
def test_the_built_in_suites_pass_the_check(name: str) -> None:
    assert len(load_suite(name)) > 0


def test_check_overrides_returns_the_normalised_values() -> None:
    assert check_overrides("stairs", {"num_steps": 3.0, "approach_deg": 45}) == {"num_steps": 3, "approach_deg": 45.0}
    mixed = check_overrides("mixed", {"proportions": {"step": 1}, "step": {"height_m": 0.2}})
    assert mixed == {"proportions": {"step": 1}, "step": {"height_m": 0.2}}
