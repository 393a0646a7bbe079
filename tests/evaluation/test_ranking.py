"""The leaderboard's headline (family-weighted success, paired bootstrap) and success costs on hand-made records."""

from __future__ import annotations

import math

import pytest

from crawler_gym.evaluation import ranking
from crawler_gym.evaluation.metrics import EpisodeRecord


def _record(
    policy: str,
    family: str,
    level: int,
    success: bool,
    energy_j: float | None = 10.0,
    distance_m: float | None = 2.0,
    roll: float | None = 0.1,
) -> EpisodeRecord:
    return EpisodeRecord(
        policy=policy,
        env_id="CrawlerStep-v0",
        family=family,
        difficulty=0.5,
        level_seed=1000 + level,
        terrain={},
        success=success,
        termination_reason="goal" if success else "stuck",
        truncated=False,
        progress=1.0 if success else 0.4,
        time_to_goal_s=5.0 if success else None,
        max_abs_roll_rad=0.1,
        max_abs_pitch_rad=0.1,
        flipper_collisions=1,
        energy_j=energy_j,
        energy_source="info_energy" if energy_j is not None else None,
        episode_return=0.0,
        steps=100,
        duration_s=5.0,
        suite="unit",
        entry_id=f"{family}-{level}",
        distance_driven_m=distance_m,
        max_abs_roll_over_terrain_rad=roll,
    )


def _policy(policy: str, successes: dict[str, list[bool]], **kwargs: float | None) -> list[EpisodeRecord]:
    return [
        _record(policy, family, i, ok, **kwargs)
        for family, outcomes in successes.items()
        for i, ok in enumerate(outcomes)
    ]


def test_a_family_weighs_once_whatever_its_number_of_levels() -> None:
    # 90 step levels all won, 10 stair levels all lost: pooled 90 %, family-weighted 50 %
    records = _policy("p", {"step": [True] * 90, "stairs": [False] * 10})
    assert ranking.family_weighted_success(records) == pytest.approx(0.5)
    assert sum(r.success for r in records) / len(records) == pytest.approx(0.9)
    with pytest.raises(ValueError, match="no episodes"):
        ranking.family_weighted_success([])


def test_paired_bootstrap_holds_the_estimate_and_equal_policies_differ_by_exactly_zero() -> None:
    outcomes = {"step": [i % 3 != 0 for i in range(30)], "stairs": [i % 2 == 0 for i in range(12)]}
    headlines = ranking.paired_headlines(
        {"ref": _policy("ref", outcomes), "twin": _policy("twin", outcomes)}, reference="ref", reps=2000
    )
    twin = headlines["twin"]
    assert twin.success.estimate == pytest.approx((20 / 30 + 6 / 12) / 2)
    assert twin.success.low <= twin.success.estimate <= twin.success.high
    assert twin.success.high - twin.success.low > 0.05  # 42 levels leave real uncertainty
    # the same levels score both policies in every replicate: identical policies differ by 0 in each
    assert (twin.difference.estimate, twin.difference.low, twin.difference.high) == (0.0, 0.0, 0.0)
    assert twin.levels == 42


def test_paired_difference_is_narrower_than_unpaired_and_excludes_zero_for_a_consistent_gain() -> None:
    base = {"step": [i % 2 == 0 for i in range(40)], "stairs": [i % 4 == 0 for i in range(20)]}
    better = {
        f: [ok or i % 8 == 1 for i, ok in enumerate(v)] for f, v in base.items()
    }  # wins every level the base wins, and more
    headlines = ranking.paired_headlines(
        {"ref": _policy("ref", base), "better": _policy("better", better)}, "ref", reps=4000
    )
    diff, ref, new = headlines["better"].difference, headlines["ref"].success, headlines["better"].success
    assert diff.estimate == pytest.approx(new.estimate - ref.estimate)
    assert diff.low <= diff.estimate <= diff.high
    assert diff.low > 0.0  # never worse on a level: every resample shows the gain
    assert diff.high - diff.low < (new.high - new.low)  # pairing removes the shared level variation


def test_paired_headline_uses_only_the_levels_every_policy_ran_and_is_deterministic() -> None:
    full = _policy("a", {"step": [True, False, True, False]})
    short = _policy("b", {"step": [True, True]})  # levels 0 and 1 only
    headlines = ranking.paired_headlines({"a": full, "b": short}, "a", reps=500)
    assert headlines["a"].levels == 2 and headlines["a"].success.estimate == pytest.approx(0.5)
    assert ranking.paired_headlines({"a": full, "b": short}, "a", reps=500) == headlines
    with pytest.raises(ValueError, match="share no test level"):
        ranking.paired_headlines({"a": full, "c": _policy("c", {"stairs": [True]})}, "a")
    with pytest.raises(ValueError, match="reference 'zz' is not among"):
        ranking.paired_headlines({"a": full}, "zz")


def test_success_cost_is_the_mean_over_successful_episodes_only() -> None:
    records = [
        _record("p", "step", 0, True, energy_j=4.0),
        _record("p", "step", 1, True, energy_j=8.0),
        _record("p", "step", 2, False, energy_j=400.0),
    ]
    cost = ranking.success_cost(records, "energy_j_per_m", reps=500)
    assert cost.estimate == pytest.approx((2.0 + 4.0) / 2)  # J over 2 m driven; the failure's 200 J/m left out
    assert 2.0 <= cost.low <= cost.estimate <= cost.high <= 4.0


def test_missing_costs_are_none_and_render_as_na() -> None:
    old = _policy("old", {"step": [True, True]}, energy_j=None, distance_m=None, roll=None)
    costs = ranking.success_costs(old, reps=100)
    assert costs["energy_j_per_m"] is None and costs["max_abs_roll_over_terrain_rad"] is None
    assert ranking.format_cost(costs["energy_j_per_m"], ranking.COST_COLUMNS[0]) == "n/a"
    assert (
        ranking.success_cost(_policy("lost", {"step": [False]}), "energy_j_per_m") is None
    )  # no success: nothing to cost
    rows = ranking.ranking_rows({"geometric": _policy("geometric", {"step": [True, True]}), "old": old}, "geometric")
    text = "\n".join(ranking.render_ranking(rows, "geometric", "unit"))
    old_line = next(line for line in text.splitlines() if line.startswith("| old |"))
    assert old_line.count("n/a") == 3  # energy, max roll, max pitch in the headline table
    with pytest.raises(ValueError, match="unknown cost field 'speed'"):
        ranking.success_cost(old, "speed")


def test_costs_show_in_their_units_with_degrees_for_attitude() -> None:
    records = _policy("p", {"step": [True] * 4}, roll=math.radians(12.0))
    rows = ranking.ranking_rows({"p": records}, None)
    roll = next(c for c in ranking.COST_COLUMNS if c.field == "max_abs_roll_over_terrain_rad")
    assert ranking.format_cost(rows[0].costs[roll.field], roll) == "12.0 [12.0, 12.0]"
    assert ranking.headline_text(rows[0].headline) == ("100.0 % [100.0, 100.0]", "n/a")


def _in_cell(records: list[EpisodeRecord], cell_of) -> list[EpisodeRecord]:
    for r in records:
        r.cell = cell_of(r)
    return records


def test_the_headline_counts_every_cell_and_a_new_row_moves_no_other_pair() -> None:
    # step: cell "easy" (levels 0-9) won by both everywhere, "hard" (10-19) split; stairs: all lost by both.
    def cell(r: EpisodeRecord) -> str:
        return f"{r.family}-{'easy' if r.family == 'step' and int(r.entry_id.split('-')[1]) < 10 else 'hard'}"

    ref = _in_cell(_policy("ref", {"step": [True] * 10 + [i % 2 == 0 for i in range(10)], "stairs": [False] * 8}), cell)
    other = _in_cell(
        _policy("other", {"step": [True] * 10 + [i % 4 == 0 for i in range(10)], "stairs": [False] * 8}), cell
    )
    by_policy = {"ref": ref, "other": other}
    assert ranking.discriminating_cells(by_policy) == {("step", "step-hard")}
    rows = {r.policy: r for r in ranking.ranking_rows(by_policy, "ref")}
    ref_row, other_row = rows["ref"].headline, rows["other"].headline
    # every cell, each family once: (15/20 + 0/8) / 2 against (13/20 + 0/8) / 2
    assert ref_row.success.estimate == pytest.approx(0.375) and other_row.success.estimate == pytest.approx(0.325)
    assert other_row.difference.estimate == pytest.approx(-0.05)
    assert (other_row.levels, other_row.cells, other_row.cells_shown, other_row.families) == (
        28,
        3,
        3,
        ("stairs", "step"),
    )
    # A third row that fails the easy step cell and wins the stairs: both cells now discriminate, and
    # neither the difference of `other` to `ref` nor its interval moves (counting only discriminating
    # cells, it moved from -0.20 to -0.05: the easy step cell and the stairs family came in).
    third = _in_cell(_policy("third", {"step": [False] * 10 + [True] * 10, "stairs": [True] * 8}), cell)
    with_third = {r.policy: r for r in ranking.ranking_rows({**by_policy, "third": third}, "ref")}
    assert with_third["other"].headline.difference == other_row.difference
    assert with_third["other"].headline.success == other_row.success
    # A chosen subset of cells is still counted when asked for; none at all counts every level.
    hard = ranking.paired_headlines(by_policy, "ref", reps=200, cells={("step", "step-hard")})
    assert hard["other"].difference.estimate == pytest.approx(-0.2) and hard["other"].cells == 1
    twins = ranking.paired_headlines({"ref": ref, "twin": ref}, "ref", reps=200, cells=set())
    assert twins["twin"].levels == 28 and twins["twin"].difference.estimate == 0.0


def test_the_reading_guide_states_what_the_numbers_show() -> None:
    ref = _policy("ref", {"step": [i % 2 == 0 for i in range(40)]}, energy_j=4.0)
    better = _policy("better", {"step": [True] * 40}, energy_j=80.0)
    by_policy = {"ref": ref, "better": better}
    text = "\n".join(ranking.reading_guide(ranking.ranking_rows(by_policy, "ref"), "ref", by_policy))
    assert "`better` has the highest headline, 100.0 %" in text
    assert "above the reference with the paired interval of the difference above 0: `better`" in text
    assert "`better`'s successes cost 40.0 J of flipper work per metre against 2.0 (20.0 x)" in text
    assert "5.7 deg of largest roll beyond the terrain against 5.7 for `ref`'s" in text
