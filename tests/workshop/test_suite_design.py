"""The factorial design of the built-in standard, validation and robustness suites
(evaluate/suite_design.py) and the YAML files generated from it."""

from __future__ import annotations

import itertools
import json
from collections import Counter, defaultdict
from pathlib import Path

import pytest

from crawler_gym.cli import main
from crawler_gym.contract import SPLIT_RANGES
from crawler_gym.evaluation.suites import SUITE_NAMES, load_suite, suites_dir
from evaluate import suite_design
from evaluate.suite_design import GENERATED_SUITES, ROBUSTNESS_CONDITIONS, SEEDS_PER_CELL, suite_yaml

# Written out here rather than read from the design, so that a change of the design shows up as a
# failing test and not only as a different YAML.
FAMILY_ORDER = ("step", "stairs", "slope", "random_steps", "corridor_turns")  # the seed rule's family index
CELLS_PER_FAMILY = {"step": 32, "stairs": 18, "slope": 16, "random_steps": 9, "corridor_turns": 16}
AXES = {  # family: {terrain parameter: its levels}
    "step": {"height_m": (-0.4, -0.3, -0.2, -0.1, 0.1, 0.2, 0.3, 0.4), "approach_deg": (0.0, 25.0, 50.0, 75.0)},
    "stairs": {"direction": ("up", "down"), "rise_m": (0.10, 0.16, 0.22), "approach_deg": (0.0, 20.0, 40.0)},
    "slope": {"incline_deg": (10.0, 20.0, 28.0, 35.0), "approach_deg": (0.0, 30.0, 60.0, 80.0)},
    "random_steps": {"max_height_m": (0.1, 0.2, 0.3), "fill_fraction": (0.5, 0.7, 0.9)},
    "corridor_turns": {"width_m": (0.7, 0.8, 1.0, 1.2), "num_turns": (1, 2), "turn_deg": (45.0, 90.0)},
}
ENV_IDS = {
    "step": "CrawlerStep-v0",
    "stairs": "CrawlerStairs-v0",
    "slope": "CrawlerSlope-v0",
    "random_steps": "CrawlerRandomSteps-v0",
    "corridor_turns": "CrawlerCorridor-v0",
}
# The one-letter prefixes of a cell name's values, by family.
LABELS = {
    "stairs": {"r": "rise_m", "a": "approach_deg"},
    "slope": {"i": "incline_deg", "a": "approach_deg"},
    "random_steps": {"h": "max_height_m", "f": "fill_fraction"},
    "corridor_turns": {"w": "width_m", "n": "num_turns", "t": "turn_deg"},
    "step": {"a": "approach_deg"},
}


def _terrain_of_cell_name(cell: str) -> tuple[str, dict[str, object]]:
    """(family, terrain) read back from a cell name such as ``step-dn0.40-a25`` or ``stairs-up-r0.16-a20``."""
    family, *tokens = cell.split("-")
    terrain: dict[str, object] = {}
    for token in tokens:
        if family == "step" and token[:2] in ("up", "dn"):
            terrain["height_m"] = (1.0 if token[:2] == "up" else -1.0) * float(token[2:])
        elif family == "stairs" and token in ("up", "down"):
            terrain["direction"] = token
        else:
            terrain[LABELS[family][token[0]]] = float(token[1:])
    return family, terrain


def _cells(suite_name: str) -> dict[str, list]:
    """Cell name -> its entries, in file order."""
    out: dict[str, list] = defaultdict(list)
    for entry in load_suite(suite_name).entries:
        out[entry.cell].append(entry)
    return dict(out)


@pytest.mark.parametrize("name", GENERATED_SUITES)
def test_committed_suite_files_are_the_generated_ones(name: str) -> None:
    path = suites_dir() / f"{name}.yaml"
    assert path.read_text() == suite_yaml(name), f"{path} is stale: run `python -m evaluate.suite_design`"


@pytest.mark.parametrize("name", ["standard", "validation"])
def test_factorial_suites_are_full_grids_of_cells_with_the_designed_seeds(name: str) -> None:
    suite = load_suite(name)
    split = "test" if name == "standard" else "validation"
    assert suite.split == split
    cells = _cells(name)
    assert len(suite) == 728 == sum(CELLS_PER_FAMILY.values()) * SEEDS_PER_CELL and SEEDS_PER_CELL == 8
    assert Counter(entries[0].family for entries in cells.values()) == CELLS_PER_FAMILY
    for family, axes in AXES.items():
        grid = [dict(zip(axes, values)) for values in itertools.product(*axes.values())]
        terrains = [
            {k: v for k, v in entries[0].terrain.items() if k in axes}
            for entries in cells.values()
            if entries[0].family == family
        ]
        assert len(grid) == CELLS_PER_FAMILY[family]
        assert sorted(map(json.dumps, terrains)) == sorted(map(json.dumps, grid)), family  # every combination once
    for cell, entries in cells.items():
        assert len(entries) == SEEDS_PER_CELL, cell
        family = entries[0].family
        assert {(e.family, e.env_id, e.difficulty) for e in entries} == {(family, ENV_IDS[family], 0.5)}
        assert len({json.dumps(e.terrain, sort_keys=True) for e in entries}) == 1  # a cell's levels differ only by seed
        assert all(
            e.entry_id == f"{cell}-s{e.level_seed}" and not e.env_kwargs and e.max_episode_steps is None
            for e in entries
        )
    corridors = [e for e in suite.entries if e.family == "corridor_turns"]
    assert all(e.terrain["step_height_m"] == 0.0 for e in corridors)  # task (b): turning, no step inside


@pytest.mark.parametrize("name", ["standard", "validation"])
def test_seeds_follow_the_seed_rule_in_their_split(name: str) -> None:
    base = 2**31 if name == "standard" else 2**30
    split = "test" if name == "standard" else "validation"
    lo, hi = SPLIT_RANGES[split]
    cell_index: dict[str, int] = {}
    per_family: Counter[str] = Counter()
    for cell, entries in _cells(name).items():  # file order: a family's cells in its grid's order
        family = entries[0].family
        cell_index[cell] = per_family[family]
        per_family[family] += 1
        expected = [
            base + 100_000 * FAMILY_ORDER.index(family) + 100 * cell_index[cell] + k for k in range(SEEDS_PER_CELL)
        ]
        assert [e.level_seed for e in entries] == expected, cell
        assert all(lo <= e.level_seed < hi for e in entries)


def test_standard_and_validation_share_cells_but_no_level() -> None:
    standard, validation = _cells("standard"), _cells("validation")
    assert list(standard) == list(validation)
    for cell in standard:
        assert standard[cell][0].terrain == validation[cell][0].terrain
    standard_seeds = {e.level_seed for e in load_suite("standard").entries}
    assert len(standard_seeds) == 728
    assert not standard_seeds & {e.level_seed for e in load_suite("validation").entries}
    for other in ("smoke", "paper"):  # nor a level of another built-in suite
        assert not standard_seeds & {e.level_seed for e in load_suite(other).entries}, other


@pytest.mark.parametrize("name", ["standard", "validation", "robustness"])
def test_cell_names_say_their_terrain(name: str) -> None:
    for entry in load_suite(name).entries:
        cell = entry.cell
        if name == "robustness":  # the cell of the standard suite, then ".<condition>"
            (tag,) = entry.tags
            suffix = "." + tag.removeprefix("condition:")
            assert cell.endswith(suffix)
            cell = cell.removesuffix(suffix)
        family, terrain = _terrain_of_cell_name(cell)
        assert family == entry.family
        overrides = {k: v for k, v in entry.terrain.items() if k != "step_height_m"}
        assert overrides == pytest.approx(terrain), entry.entry_id


def test_robustness_levels_are_standard_levels_under_every_condition() -> None:
    standard = {e.level_seed: e for e in load_suite("standard").entries}
    suite = load_suite("robustness")
    assert suite.split == "test"
    conditions = [c for c, _, _ in ROBUSTNESS_CONDITIONS]
    assert conditions[0] == "nominal" and len(conditions) == 6
    levels: dict[str, list[int]] = defaultdict(list)
    for entry in suite.entries:
        (tag,) = [t for t in entry.tags if t.startswith("condition:")]
        condition = tag.split(":", 1)[1]
        base = standard[entry.level_seed]  # a standard level ...
        assert (entry.env_id, entry.family, entry.difficulty, entry.terrain) == (
            base.env_id,
            base.family,
            base.difficulty,
            base.terrain,
        )
        assert (entry.level_seed - 2**31) % 100 == 0  # seed k = 0 of its cell
        assert entry.cell == f"{base.cell}.{condition}"
        assert entry.env_kwargs == dict(ROBUSTNESS_CONDITIONS[conditions.index(condition)][1])
        levels[condition].append(entry.level_seed)
    assert list(levels) == conditions
    nominal = levels["nominal"]
    assert len(nominal) == len(set(nominal)) == 46
    assert all(seeds == nominal for seeds in levels.values())  # every condition covers the same levels
    assert len(suite) == 46 * 6
    # Every second cell of each family's grid, seed 0.
    for family in FAMILY_ORDER:
        cells = [c for c, entries in _cells("standard").items() if entries[0].family == family]
        picked = {standard[s].cell for s in nominal if standard[s].family == family}
        assert picked == set(cells[::2]), family


def test_robustness_conditions_make_valid_envs() -> None:
    import gymnasium as gym

    import crawler_gym  # noqa: F401

    for _condition, env_kwargs, _ in ROBUSTNESS_CONDITIONS:
        env = gym.make("CrawlerStep-v0", split="test", **env_kwargs)
        env.close()


def test_suites_command_lists_and_writes_them(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["suites"]) == 0
    listed = {row["suite"]: row for row in map(json.loads, capsys.readouterr().out.splitlines())}
    assert set(listed) == set(SUITE_NAMES) == {"smoke", "paper", *GENERATED_SUITES}  # every built-in file, named
    for name in ("standard", "validation"):
        assert listed[name]["episodes"] == 728 and listed[name]["cells_by_family"] == CELLS_PER_FAMILY
    assert listed["standard"]["split"] == "test" and listed["validation"]["split"] == "validation"
    assert listed["robustness"]["episodes"] == 276
    assert suite_design.main(["--out", str(tmp_path)]) == 0  # the workshop regenerates them
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == sorted(f"{name}.yaml" for name in GENERATED_SUITES)
    for name in GENERATED_SUITES:
        assert (tmp_path / f"{name}.yaml").read_text() == (suites_dir() / f"{name}.yaml").read_text()
    assert f"wrote {tmp_path / 'standard.yaml'}" in capsys.readouterr().out


def test_every_cell_lies_in_the_training_distribution() -> None:
    """Held-out levels differ from training ones by their seeds, not their kind: each grid value is one
    the family samples (its sample range, or its difficulty-scaled span), but for the one held-out kind
    suite_design.py names (oblique stairs: CrawlerStairs-v0 samples head-on flights)."""
    from crawler_gym.terrain import parameter_table

    for grid in suite_design.GRIDS:
        table = {p.name: p for p in parameter_table("corridor" if grid.family == "corridor_turns" else grid.family)}
        for axis in grid.axes:
            if (grid.family, axis.param) == ("stairs", "approach_deg"):
                assert table["approach_deg"].sample_range == (0.0, 0.0)  # head-on in training: held out
                continue
            param = table[axis.param]
            for value in axis.values:
                if param.kind == "choice":
                    assert value in param.choices
                    continue
                if param.easy is not None:
                    low, high = sorted((param.easy, param.hard))
                    if axis.param == "height_m":  # |height| is scaled, the sign drawn
                        value = abs(value)
                else:
                    low, high = param.sample_range if param.sample_range is not None else (param.low, param.high)
                assert low - 1e-9 <= value <= high + 1e-9, (grid.family, axis.param, value, (low, high))
