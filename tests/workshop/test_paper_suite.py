"""The paper suite: the committed YAML is what evaluate.paper_study.suite generates, and the reproduction extends it."""

from __future__ import annotations

import pytest

from crawler_gym.evaluation.suites import load_suite, parse_suite, suites_dir
from crawler_gym.terrain.seeds import split_of
from evaluate.paper_study.suite import (
    CORRIDOR_TURNS,
    CORRIDOR_WIDTHS_M,
    REPRODUCTION_SEEDS,
    STEP_ANGLES_DEG,
    SUITE_SEEDS,
    TASKS,
    level_seed,
    paper_suite_data,
    paper_suite_yaml,
    task_of,
    write_paper_suite,
)


def test_committed_suite_is_the_generated_one():
    committed = (suites_dir() / "paper.yaml").read_text()
    assert committed == paper_suite_yaml(), (
        "crawler_gym/data/suites/paper.yaml is stale: run python -m evaluate.paper_study --write-suite"
    )


def test_written_suite_loads_and_matches_the_data(tmp_path):
    path = write_paper_suite(tmp_path / "paper.yaml")
    suite = load_suite(path)
    data = paper_suite_data()
    assert [e.entry_id for e in suite.entries] == [e["id"] for e in data["entries"]]
    assert [e.level_seed for e in suite.entries] == [e["level_seed"] for e in data["entries"]]


def test_reproduction_suite_extends_the_built_in_one():
    built_in = {e.entry_id: e for e in load_suite("paper").entries}
    extended = {e.entry_id: e for e in parse_suite(paper_suite_data(REPRODUCTION_SEEDS)).entries}
    assert set(built_in) < set(extended)
    for entry_id, entry in built_in.items():
        other = extended[entry_id]
        assert (other.level_seed, other.terrain, other.difficulty) == (
            entry.level_seed,
            entry.terrain,
            entry.difficulty,
        )


def test_seeds_are_distinct_test_levels_and_counts_follow_the_request():
    suite = parse_suite(paper_suite_data(REPRODUCTION_SEEDS))
    seeds = [e.level_seed for e in suite.entries]
    assert len(set(seeds)) == len(seeds)
    assert {split_of(s) for s in seeds} == {"test"}
    steps = [e for e in suite.entries if task_of(e.tags) == "step_approach"]
    assert len(steps) == len(STEP_ANGLES_DEG) * REPRODUCTION_SEEDS["step_approach"]
    assert sorted({e.terrain["approach_deg"] for e in steps}) == list(STEP_ANGLES_DEG)
    assert level_seed("slope_side", 4, 0) == next(
        e.level_seed for e in suite.entries if e.entry_id == "slope_i30_a80_s0"
    )
    built_in = load_suite("paper")
    corridor_cells = len(CORRIDOR_WIDTHS_M) * len(CORRIDOR_TURNS)
    assert len(built_in.entries) == sum(SUITE_SEEDS[t] * n for t, n in zip(TASKS, (13, corridor_cells, 6, 5)))


@pytest.mark.parametrize(
    "seeds, match",
    [({"step": 2}, "unknown task"), ({"slope_side": 0}, "slope_side"), ({"corridor_wall": 2.5}, "corridor_wall")],
)
def test_bad_seed_counts_raise(seeds, match):
    with pytest.raises(ValueError, match=match):
        paper_suite_data(seeds)
