"""The cost-aware score on hand-made records: hand-computed values, failures, missing costs, family weights."""

from __future__ import annotations

import math

import pytest

from crawler_gym.evaluation.metrics import EpisodeRecord
from evaluate.board import cost_score

WEIGHT_N = cost_score.ScoreConstants().weight_n


def _record(
    family: str, level: int, success: bool, energy_j_per_m: float | None = 0.0, tilt_deg: float | None = 0.0
) -> EpisodeRecord:
    distance = 2.0
    return EpisodeRecord(
        policy="p",
        env_id="CrawlerStep-v0",
        family=family,
        difficulty=0.5,
        level_seed=level,
        terrain={},
        success=success,
        termination_reason="goal" if success else "stuck",
        truncated=False,
        progress=1.0,
        time_to_goal_s=None,
        max_abs_roll_rad=0.0,
        max_abs_pitch_rad=0.0,
        flipper_collisions=0,
        energy_j=None if energy_j_per_m is None else energy_j_per_m * distance,
        energy_source=None,
        episode_return=0.0,
        steps=100,
        duration_s=5.0,
        entry_id=f"{family}-{level}",
        distance_driven_m=distance,
        max_abs_roll_over_terrain_rad=None if tilt_deg is None else math.radians(tilt_deg),
        max_abs_pitch_over_terrain_rad=None if tilt_deg is None else math.radians(tilt_deg / 2),
    )


def test_episode_score_hand_computed_from_the_robots_weight_and_the_tip_over_limit() -> None:
    assert cost_score.TIP_OVER_DEG == 75.0 and WEIGHT_N == pytest.approx(28.0 * 9.81)
    # flipper work per metre equal to the robot's weight (CoT 1) halves; 15 deg of 75 keeps 0.8
    record = _record("step", 0, True, energy_j_per_m=WEIGHT_N, tilt_deg=15.0)
    assert cost_score.episode_score(record) == pytest.approx(0.5 * 0.8)
    assert cost_score.episode_score(_record("step", 0, True)) == pytest.approx(1.0)  # free and level
    assert cost_score.episode_score(_record("step", 0, True, tilt_deg=80.0)) == 0.0  # beyond the tip-over limit
    assert cost_score.episode_score(_record("step", 0, False, energy_j_per_m=None)) == 0.0  # a failure needs no cost


def test_missing_costs_give_no_score_and_bad_constants_are_an_error() -> None:
    assert cost_score.episode_score(_record("step", 0, True, energy_j_per_m=None)) is None
    assert cost_score.cost_aware_score([_record("step", 0, True), _record("step", 1, True, tilt_deg=None)]) is None
    with pytest.raises(ValueError, match="cot_scale must be a positive number"):
        cost_score.ScoreConstants(cot_scale=0.0)
    with pytest.raises(ValueError, match="no episodes"):
        cost_score.cost_aware_score([])


def test_a_family_weighs_once_and_more_success_at_the_same_cost_scores_higher() -> None:
    records = [_record("step", i, True) for i in range(9)] + [_record("stairs", 0, False)]
    assert cost_score.cost_aware_score(records) == pytest.approx(0.5)  # (1 + 0) / 2, not 9 / 10
    cheap = [_record("step", i, i < 6) for i in range(10)]
    dithering = [_record("step", i, i < 9, energy_j_per_m=2 * WEIGHT_N, tilt_deg=30.0) for i in range(10)]
    more_wins_same_cost = [_record("step", i, i < 8) for i in range(10)]
    assert cost_score.cost_aware_score(more_wins_same_cost) > cost_score.cost_aware_score(cheap)
    # 90 % at CoT 2 and 30 deg: 0.9 x 1/3 x 0.6 = 0.18, below 60 % for free
    assert cost_score.cost_aware_score(dithering) == pytest.approx(0.18)


def test_sensitivity_halves_and_doubles_each_constant_and_renders_every_variant() -> None:
    by_policy = {
        "cheap": [_record("step", i, i < 6) for i in range(10)],
        "dithering": [_record("step", i, i < 9, energy_j_per_m=2 * WEIGHT_N) for i in range(10)],
    }
    table = dict(cost_score.sensitivity(by_policy))
    assert [p for p, _ in table["as fixed"]] == ["cheap", "dithering"]  # 0.6 against 0.9 / 3 = 0.3
    assert dict(table["CoT scale x 2"])["dithering"] == pytest.approx(0.9 / 2)
    text = "\n".join(cost_score.render_sensitivity(by_policy, "unit"))
    assert text.count("\n| ") == 1 + len(cost_score.VARIANTS) and "cheap (0.600), dithering (0.300)" in text
