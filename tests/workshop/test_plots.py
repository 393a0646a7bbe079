"""Plots: the numbers behind the traversability map and the family bars, and that PNGs are written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from crawler_gym.evaluation import plots
from crawler_gym.evaluation.metrics import EpisodeRecord


def _rec(
    policy: str, family: str, success: bool, height_m: float | None = None, approach_deg: float | None = None
) -> EpisodeRecord:
    terrain = {} if height_m is None else {"height_m": height_m, "approach_deg": approach_deg}
    return EpisodeRecord(
        policy=policy,
        env_id="CrawlerStep-v0",
        family=family,
        difficulty=0.5,
        level_seed=0,
        terrain=terrain,
        success=success,
        termination_reason="goal" if success else "tipped_over",
        truncated=False,
        progress=1.0 if success else 0.3,
        time_to_goal_s=None,
        max_abs_roll_rad=0.0,
        max_abs_pitch_rad=0.0,
        flipper_collisions=0,
        energy_j=None,
        energy_source=None,
        episode_return=0.0,
        steps=1,
        duration_s=0.05,
    )


def test_success_grid_counts() -> None:
    height = np.array([0.1, 0.12, 0.3, 0.3, -0.2])
    approach = np.array([5.0, 8.0, 45.0, 50.0, 70.0])
    success = np.array([1.0, 0.0, 1.0, 1.0, 0.0])
    h_edges = np.array([-0.4, 0.0, 0.2, 0.4])
    a_edges = np.array([0.0, 30.0, 60.0, 90.0])
    wins, total = plots.success_grid(height, approach, success, h_edges, a_edges)
    np.testing.assert_array_equal(total, [[0, 0, 1], [2, 0, 0], [0, 2, 0]])
    np.testing.assert_array_equal(wins, [[0, 0, 0], [1, 0, 0], [0, 2, 0]])


def test_cell_edges_one_cell_per_paper_angle() -> None:
    edges = plots._cell_edges(np.arange(0.0, 65.0, 5.0), 10.0)
    assert len(edges) == 14
    np.testing.assert_allclose((edges[1:] + edges[:-1]) / 2, np.arange(0.0, 65.0, 5.0))
    single = plots._cell_edges(np.array([0.3, 0.3]), 0.05)
    np.testing.assert_allclose(single, [0.275, 0.325])
    many = plots._cell_edges(np.linspace(0.01, 0.39, 40), 0.05)
    np.testing.assert_allclose(many, np.arange(0.0, 0.401, 0.05))
    # a few scattered values (not on a lattice) are binned, not given one cell each
    scattered = plots._cell_edges(np.array([16.4, 22.1, 38.9, 47.0, 57.3, 66.0]), 10.0)
    np.testing.assert_allclose(scattered, np.arange(10.0, 70.1, 10.0))
    # a lattice with gaps keeps its spacing: 0, 10, 30 deg -> cells at 0, 10, 20, 30
    np.testing.assert_allclose(plots._cell_edges(np.array([0.0, 10.0, 30.0]), 5.0), [-5.0, 5.0, 15.0, 25.0, 35.0])


def test_traversability_map_shows_the_success_rates(tmp_path: Path) -> None:
    # The paper's sweep: climbs up to 45 deg, fails from 50 deg.
    records = [_rec("geometric", "step", a <= 45, 0.30, float(a)) for a in range(0, 65, 5)]
    records.append(_rec("geometric", "slope", True))  # ignored by the map
    fig = plots.traversability_maps({"geometric": records, "fixed": [_rec("fixed", "step", False, 0.3, 0.0)]})
    mesh = fig.axes[0].collections[0]
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).ravel(), [1.0] * 10 + [0.0] * 3)
    fixed_rates = np.ma.masked_invalid(np.asarray(fig.axes[1].collections[0].get_array())).ravel()
    assert fixed_rates[0] == 0.0 and fixed_rates.mask[1:].all()  # one episode, other cells empty
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert labels.count("1/1") == 10 and labels.count("0/1") == 3
    path = plots.save_figure(fig, tmp_path / "sub" / "trav.png")
    assert path.stat().st_size > 10_000 and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_traversability_without_step_records_says_so() -> None:
    fig = plots.traversability_maps({"p": [_rec("p", "slope", True)]})
    assert any("no step episodes" in t.get_text() for t in fig.axes[0].texts)


def test_success_by_family_bars_and_wilson_errors(tmp_path: Path) -> None:
    records = {
        "geometric": [_rec("geometric", "step", i < 8) for i in range(10)] + [_rec("geometric", "slope", True)] * 4,
        "random": [_rec("random", "step", i < 1) for i in range(10)],
    }
    fig = plots.success_by_family(records)
    ax = fig.axes[0]
    heights = [patch.get_height() for patch in ax.patches]
    # bars in policy order: geometric (step, slope), random (step, slope = no episodes -> NaN)
    assert heights[:3] == pytest.approx([0.8, 1.0, 0.1])
    assert np.isnan(heights[3])
    # the step bar of geometric carries the Wilson interval of 8 of 10 (0.490 .. 0.943)
    err_lines = [c for c in ax.collections if hasattr(c, "get_segments")]
    first = err_lines[0].get_segments()[0]
    assert first[0][1] == pytest.approx(0.4901625, abs=1e-6) and first[1][1] == pytest.approx(0.9433178, abs=1e-6)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["step", "slope"]
    plots.save_figure(fig, tmp_path / "fam.png")
    with pytest.raises(ValueError, match="at least one policy"):
        plots.success_by_family({})
