"""The robustness table (paired differences to the nominal condition) and the per-cell figure, on hand-made records."""

from __future__ import annotations

import pytest

from crawler_gym.evaluation.metrics import EpisodeRecord
from evaluate.board import cell_plots, robustness
from evaluate.suite_design import GRIDS


def _record(policy: str, cell: str, seed: int, success: bool) -> EpisodeRecord:
    return EpisodeRecord(
        policy=policy,
        env_id="CrawlerStep-v0",
        family="step",
        difficulty=0.5,
        level_seed=seed,
        terrain={},
        success=success,
        termination_reason="goal" if success else "tipped_over",
        truncated=False,
        progress=1.0,
        time_to_goal_s=5.0 if success else None,
        max_abs_roll_rad=0.1,
        max_abs_pitch_rad=0.1,
        flipper_collisions=0,
        energy_j=1.0,
        energy_source="info_energy",
        episode_return=0.0,
        steps=100,
        duration_s=5.0,
        suite="robustness",
        entry_id=f"{cell}-s{seed}",
        cell=cell,
    )


def test_a_condition_is_scored_against_nominal_on_the_same_levels() -> None:
    cells = [name for name, _ in GRIDS[0].cells()[:10]]
    nominal = [_record("p", f"{c}.nominal", 7, True) for c in cells]
    noisy = [_record("p", f"{c}.sensor_noise", 7, i >= 3) for i, c in enumerate(cells)]  # loses 3 of the 10 levels
    assert robustness.split_cell(f"{cells[0]}.sensor_noise") == (cells[0], "sensor_noise")
    assert robustness.split_cell("step-up0.30-a25") == ("step-up0.30-a25", None)  # "30-a25" is no condition
    assert robustness.split_cell("step-up0.30-a25.friction_0.6") == ("step-up0.30-a25", "friction_0.6")
    table = robustness.condition_success(nominal + noisy)
    mean, low, high = robustness.paired_effect(table["sensor_noise"], table["nominal"])
    assert mean == pytest.approx(-0.3) and low < mean < high <= 0.0
    text = "\n".join(robustness.render_robustness({"p": nominal + noisy}, "robustness"))
    assert "| policy | nominal | sensor_noise |" in text and "| p | 100.0 % | 70.0 % (-30.0 [" in text
    assert robustness.render_robustness({"p": [_record("p", cells[0], 7, True)]}, "standard") == []


def test_the_cell_figure_has_a_panel_per_family_and_policy(tmp_path) -> None:
    step_cells = [name for name, _ in GRIDS[0].cells()]
    records = {
        p: [_record(p, c, k, (k + i) % 2 == 0) for i, c in enumerate(step_cells) for k in range(2)] for p in ("a", "b")
    }
    assert cell_plots.has_design_cells(records)
    figure = cell_plots.cells_figure(records, {("step", step_cells[0])})
    assert len(figure.axes) == 2  # one family with records x two policies
    rows, cols, position = cell_plots._layout(GRIDS[0])
    assert (len(rows), len(cols)) == (8, 4) and position[step_cells[-1]] == (7, 3)
    assert not cell_plots.has_design_cells({"a": [_record("a", "my-own-cell", 1, True)]})
    with pytest.raises(ValueError, match="no record belongs to a cell"):
        cell_plots.cells_figure({"a": [_record("a", "my-own-cell", 1, True)]}, set())


def test_a_robustness_suite_gets_its_table_on_the_leaderboard_not_a_headline(tmp_path) -> None:
    from crawler_gym.evaluation.results import make_metadata, results_path, write_results
    from evaluate.board.render import render_leaderboard

    cells = [name for name, _ in GRIDS[0].cells()[:4]]
    for policy in ("geometric", "random"):
        records = [
            _record(policy, f"{c}.{condition}", 7, (i + len(policy)) % 3 != 0)
            for condition in ("nominal", "friction_0.6")
            for i, c in enumerate(cells)
        ]
        for r in records:
            r.suite = "unit-robust"
        write_results(
            results_path(tmp_path, policy, "unit-robust"),
            records,
            make_metadata(policy, "baseline", "unit-robust", [0], "cmd", commit="x"),
        )
    text = render_leaderboard(tmp_path, reps=200)
    assert "### Robustness (`unit-robust`)" in text and "| policy | nominal | friction_0.6 |" in text
    assert "### Headline" not in text and "### How to read it" not in text
