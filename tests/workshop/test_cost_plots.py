"""The success-against-cost figure on hand-made ranking rows."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from crawler_gym.evaluation import plots, ranking  # noqa: E402
from crawler_gym.evaluation.metrics import EpisodeRecord  # noqa: E402
from evaluate.board import cost_plots  # noqa: E402


def _policy(
    policy: str,
    successes: dict[str, list[bool]],
    energy_j: float | None,
    distance_m: float | None = 2.0,
    roll: float | None = 0.1,
) -> list[EpisodeRecord]:
    return [
        EpisodeRecord(
            policy=policy,
            env_id="CrawlerStep-v0",
            family=family,
            difficulty=0.5,
            level_seed=i,
            terrain={},
            success=ok,
            termination_reason="goal" if ok else "stuck",
            truncated=False,
            progress=1.0,
            time_to_goal_s=None,
            max_abs_roll_rad=0.1,
            max_abs_pitch_rad=0.1,
            flipper_collisions=0,
            energy_j=energy_j,
            energy_source=None,
            episode_return=0.0,
            steps=100,
            duration_s=5.0,
            entry_id=f"{family}-{i}",
            distance_driven_m=distance_m,
            max_abs_roll_over_terrain_rad=roll,
        )
        for family, outcomes in successes.items()
        for i, ok in enumerate(outcomes)
    ]


def test_each_row_is_a_point_with_intervals_on_both_axes_and_a_missing_cost_is_named(tmp_path: Path) -> None:
    by_policy = {
        "geometric": _policy("geometric", {"step": [True, True, False, True]}, energy_j=16.0),
        "random": _policy("random", {"step": [True, True, True, True]}, energy_j=200.0),
        "old": _policy("old", {"step": [True, False, False, True]}, energy_j=None, distance_m=None, roll=None),
    }
    rows = ranking.ranking_rows(by_policy, "geometric")
    fig = cost_plots.success_vs_cost(rows, "geometric", "unit")
    energy_ax, roll_ax = fig.axes
    assert energy_ax.get_xscale() == "log" and roll_ax.get_xscale() == "linear"
    for ax in (energy_ax, roll_ax):
        assert len(ax.containers) == 2  # geometric and random; "old" reports no cost
        assert all(c.has_xerr and c.has_yerr for c in ax.containers)
        assert any(t.get_text() == "n/a: old" for t in ax.texts)
    random_point = energy_ax.containers[[c.get_label() for c in energy_ax.containers].index("random")]
    x, y = random_point.lines[0].get_data()
    assert (x[0], y[0]) == pytest.approx((100.0, 100.0))  # 200 J over 2 m; 4 of 4 won
    path = plots.save_figure(fig, tmp_path / "success_vs_cost.png")
    assert path.stat().st_size > 10_000
    with pytest.raises(ValueError, match="no ranked rows"):
        cost_plots.success_vs_cost([], None, "unit")


def test_names_of_rows_close_in_success_and_cost_do_not_overlap() -> None:
    # Three rows within a point of success and a few per cent of energy and roll: at one fixed offset
    # their names print over each other (the leaderboard's reference, residual agent and residual-random).
    by_policy = {
        name: _policy(name, {"step": [True] * 40 + [False] * lost}, energy_j=energy, roll=roll)
        for name, lost, energy, roll in (
            ("geometric", 4, 18.6, 0.138),
            ("residual-ppo-small-scale", 5, 22.4, 0.148),
            ("residual-random", 5, 23.0, 0.150),
            ("sac", 20, 120.0, 0.47),
        )
    }
    fig = cost_plots.success_vs_cost(ranking.ranking_rows(by_policy, "geometric"), "geometric", "unit")
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        boxes = [t.get_window_extent(renderer) for t in ax.texts]
        assert len(boxes) == 4
        assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1 :])
        panel = ax.get_window_extent(renderer)
        assert all(panel.x0 <= b.x0 and b.x1 <= panel.x1 for b in boxes)
