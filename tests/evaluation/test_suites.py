"""Suite files: the built-in suites' shape, and the loader's errors."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from crawler_gym.evaluation.suites import SuiteError, load_suite, parse_suite

TEST_RANGE = (2**31, 2**32)


def test_standard_suite_shape() -> None:
    """Benchmark v1: factorial cells (suite_design.py; the grids themselves: tests/workshop/test_suite_design.py)
    of five families, 8 level seeds a cell, every level at difficulty 0.5 with its cell's overrides."""
    suite = load_suite("standard")
    assert suite.split == "test" and suite.bucket_edges == (0.0, 1.0)
    per_family = Counter(e.family for e in suite.entries)
    assert per_family == {"step": 256, "stairs": 144, "slope": 128, "random_steps": 72, "corridor_turns": 128}
    cells = Counter(e.cell for e in suite.entries)
    assert len(cells) == 91 and set(cells.values()) == {8}
    assert all(e.difficulty == 0.5 and e.terrain and e.cell.startswith(f"{e.family}-") for e in suite.entries)
    assert len({e.level_seed for e in suite.entries}) == len(suite.entries) == 728  # no level repeated
    assert all(TEST_RANGE[0] <= e.level_seed < TEST_RANGE[1] for e in suite.entries)


def test_standard_suite_runs_task_b_as_a_grid_of_corridors_without_a_step() -> None:
    turns = [e for e in load_suite("standard").entries if e.family == "corridor_turns"]
    cells = Counter((e.terrain["width_m"], e.terrain["turn_deg"], e.terrain["num_turns"]) for e in turns)
    widths, angles, counts = ({c[i] for c in cells} for i in range(3))
    assert (len(widths), len(angles), len(counts)) == (4, 2, 2)
    assert set(cells) == {(w, a, n) for w in widths for a in angles for n in counts}  # every combination
    assert set(cells.values()) == {8}
    assert min(widths) <= 0.7 and max(widths) >= 1.2 and angles == {45.0, 90.0}
    assert all(e.terrain["step_height_m"] == 0.0 and e.env_id == "CrawlerCorridor-v0" for e in turns)


def test_smoke_suite_is_small() -> None:
    suite = load_suite("smoke")
    assert len(suite) == 24
    assert Counter(e.family for e in suite.entries) == {"step": 6, "random_steps": 6, "slope": 6, "corridor": 6}
    standard_seeds = {e.level_seed for e in load_suite("standard").entries}
    assert not standard_seeds & {e.level_seed for e in suite.entries}


def test_paper_suite_scenarios() -> None:
    suite = load_suite("paper")
    steps = [e for e in suite.entries if "step_approach" in e.tags]
    assert [e.terrain["approach_deg"] for e in steps] == [float(a) for a in range(0, 65, 5)]
    assert all(e.terrain["height_m"] == pytest.approx(0.30) for e in steps)
    slopes = [e for e in suite.entries if "slope_side" in e.tags]
    assert [e.terrain["incline_deg"] for e in slopes] == [10.0, 15.0, 20.0, 25.0, 30.0, 35.0]
    assert all(e.terrain["approach_deg"] == 80.0 for e in slopes)  # the family's "from the side" maximum
    corridors = [e for e in suite.entries if "corridor_wall" in e.tags]
    assert corridors and all(e.env_id == "CrawlerCorridor-v0" for e in corridors)
    irregular = [e for e in suite.entries if "irregular_side_steps" in e.tags]
    assert irregular and all(e.env_id == "CrawlerRandomSteps-v0" for e in irregular)
    options = steps[9].reset_options()
    assert options == {
        "level_seed": steps[9].level_seed,
        "terrain": {"height_m": 0.3, "approach_deg": 45.0, "side": "right"},
        "difficulty": 0.5,
    }


SUITES_CHECKED = ("paper", "smoke", "standard", "validation", "robustness")


def test_suite_terrain_overrides_are_valid_generator_parameters() -> None:
    """Every override in the built-in suites is accepted by its env's terrain family's parameter table
    (an entry's ``family`` is its reporting label, e.g. ``corridor_turns``; the env id names the generator)."""
    from crawler_gym.evaluation.metrics import ENV_FAMILIES
    from crawler_gym.terrain import PARAMETER_TABLES
    from crawler_gym.terrain.params import resolve_params

    checked = 0
    for name in SUITES_CHECKED:
        for entry in load_suite(name).entries:
            family = ENV_FAMILIES[entry.env_id]
            resolve_params(
                family,
                PARAMETER_TABLES[family],
                np.random.default_rng(entry.level_seed),
                entry.difficulty,
                entry.terrain,
            )
            checked += 1
    assert checked == sum(len(load_suite(name)) for name in SUITES_CHECKED)


def _suite(**overrides: Any) -> dict[str, Any]:
    data: dict[str, Any] = {
        "name": "tiny",
        "split": "test",
        "entries": [{"env_id": "CrawlerStep-v0", "difficulty": 0.5, "level_seed": 2**31 + 1}],
    }
    data.update(overrides)
    return data


def test_parse_minimal_suite_and_defaults() -> None:
    suite = parse_suite(_suite(defaults={"env_kwargs": {"action_mode": "delta"}, "max_episode_steps": 50}))
    (entry,) = suite.entries
    assert entry.entry_id == "step-d0.50-s2147483649"
    assert entry.family == "step"
    assert entry.env_kwargs == {"action_mode": "delta"} and entry.max_episode_steps == 50
    assert entry.content_hash() != parse_suite(_suite()).entries[0].content_hash()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"name": "bad name!"}, "'name'"),
        ({"split": "dev"}, "split='dev'"),
        ({"colour": 1}, r"unknown key\(s\) \['colour'\]"),
        ({"entries": []}, "no scenarios"),
        ({"entries": [{"env_id": "CrawlerStep-v0", "difficulty": 1.5, "level_seed": 2**31}]}, "difficulty must be"),
        ({"entries": [{"env_id": "CrawlerStep-v0", "level_seed": -3}]}, "level_seed must be"),
        ({"entries": [{"env_id": "CrawlerStep-v0", "level_seed": 5}]}, "belongs to the 'train' split"),
        ({"entries": [{"env_id": "Unknown-v0", "level_seed": 2**31}]}, "family"),
        (
            {"entries": [{"env_id": "CrawlerStep-v0", "level_seed": 2**31, "env_kwargs": {"split": "train"}}]},
            "may not set",
        ),
        ({"entries": [{"env_id": "CrawlerStep-v0", "level_seed": 2**31, "max_episode_steps": 0}]}, "max_episode_steps"),
        (
            {
                "entries": [
                    {"env_id": "CrawlerStep-v0", "level_seed": 2**31},
                    {"env_id": "CrawlerStep-v0", "level_seed": 2**31},
                ]
            },
            "appears twice",
        ),
        (
            {
                "entries": None,
                "groups": [{"env_id": "CrawlerStep-v0", "levels": [{"difficulty": 0.2, "level_seeds": []}]}],
            },
            "non-empty",
        ),
    ],
)
def test_parse_errors_name_the_problem(change: dict[str, Any], message: str) -> None:
    with pytest.raises(SuiteError, match=message):
        parse_suite(_suite(**change))


def test_load_suite_errors(tmp_path: Path) -> None:
    with pytest.raises(SuiteError, match="no built-in suite named 'nosuch'"):
        load_suite("nosuch")
    with pytest.raises(SuiteError, match="does not exist"):
        load_suite(tmp_path / "missing.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: [unclosed\n")
    with pytest.raises(SuiteError, match="not valid YAML"):
        load_suite(broken)
    good = tmp_path / "good.yaml"
    good.write_text(
        "name: mine\nentries:\n  - {env_id: CrawlerSlope-v0, difficulty: 0.3, level_seed: 2147483650, terrain: {incline_deg: 20}}\n"
    )
    suite = load_suite(good)
    assert suite.name == "mine" and suite.entries[0].terrain == {"incline_deg": 20}
