"""EpisodeRecorder and aggregation against hand-computed episodes."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest

from crawler_gym.evaluation.metrics import (
    EpisodeRecord,
    EpisodeRecorder,
    aggregate,
    difficulty_bucket,
    family_of,
)


def _info(**overrides: Any) -> dict[str, Any]:
    info: dict[str, Any] = {
        "success": False,
        "termination_reason": None,
        "progress": 0.0,
        "roll_rad": 0.0,
        "pitch_rad": 0.0,
        "flipper_collisions": 0,
        "reward_terms": {},
        "terrain": {"height_m": 0.3, "approach_deg": 45.0},
        "level_seed": 2**31 + 5,
        "base_position_m": (0.0, 0.0, 0.2),
        "yaw_rad": 0.0,
    }
    info.update(overrides)
    return info


def _run(recorder: EpisodeRecorder, steps: list[tuple[float, bool, bool, dict[str, Any]]]) -> EpisodeRecord:
    recorder.reset(None, _info())
    for reward, terminated, truncated, info in steps:
        recorder.step(None, reward, terminated, truncated, info)
    assert recorder.done
    return recorder.finish()


def test_successful_episode_hand_computed() -> None:
    recorder = EpisodeRecorder(policy="geometric", env_id="CrawlerStep-v0", family="step", dt_s=0.05, difficulty=0.3)
    steps = [
        (1.0, False, False, _info(progress=0.3, roll_rad=-0.10, pitch_rad=0.20, flipper_power_w=10.0)),
        (2.0, False, False, _info(progress=0.7, roll_rad=0.25, pitch_rad=-0.40, flipper_power_w=-30.0, flipper_collisions=1)),
        (0.5, True, False, _info(progress=1.0, success=True, termination_reason="goal", roll_rad=0.05, pitch_rad=0.1, flipper_power_w=0.0, flipper_collisions=1)),
    ]
    record = _run(recorder, steps)
    assert record.success and record.termination_reason == "goal" and not record.truncated
    assert record.steps == 3
    assert record.episode_return == pytest.approx(3.5)
    assert record.progress == pytest.approx(1.0)
    assert record.time_to_goal_s == pytest.approx(3 * 0.05)
    assert record.duration_s == pytest.approx(0.15)
    assert record.max_abs_roll_rad == pytest.approx(0.25)
    assert record.max_abs_pitch_rad == pytest.approx(0.40)
    assert record.flipper_collisions == 1
    # |10| * 0.05 + |-30| * 0.05 + 0 = 2.0 J
    assert record.energy_j == pytest.approx(2.0) and record.energy_source == "info_power"
    assert record.level_seed == 2**31 + 5  # taken from the reset info
    assert record.terrain == {"height_m": 0.3, "approach_deg": 45.0}
    assert not record.tipped_over and record.end_reason == "goal"


def test_tip_over_episode_with_torque_energy_and_time_key() -> None:
    recorder = EpisodeRecorder(policy="fixed", env_id="CrawlerSlope-v0", family="slope", dt_s=0.05, level_seed=7)
    torques = [[10.0, -10.0, 0.0, 5.0], [0.0, 0.0, 0.0, 0.0]]
    speeds = [[0.5, 0.5, 1.0, -2.0], [1.0, 1.0, 1.0, 1.0]]
    steps = [
        (-0.1, False, False, _info(progress=0.2, roll_rad=0.9, flipper_torques_nm=torques[0], flipper_speeds_radps=speeds[0], time_s=0.05)),
        (-50.0, True, False, _info(progress=0.25, roll_rad=1.6, termination_reason="tipped_over", flipper_torques_nm=torques[1], flipper_speeds_radps=speeds[1], time_s=0.1)),
    ]
    record = _run(recorder, steps)
    assert not record.success and record.tipped_over
    assert record.time_to_goal_s is None
    assert record.level_seed == 7  # the given seed wins over the info's
    assert record.max_abs_roll_rad == pytest.approx(1.6)
    # (5 + 5 + 0 + 10) W * 0.05 s = 1.0 J, then 0
    assert record.energy_j == pytest.approx(1.0) and record.energy_source == "torque_speed"
    assert record.duration_s == pytest.approx(0.1)
    assert record.episode_return == pytest.approx(-50.1)


def test_truncated_episode_cumulative_energy_and_nan_angles() -> None:
    recorder = EpisodeRecorder(policy="random", env_id="CrawlerStep-v0", family="step", dt_s=0.1)
    steps = [
        (0.0, False, False, _info(progress=0.1, roll_rad=0.2, flipper_energy_j=3.0)),
        (0.0, False, True, _info(progress=0.15, roll_rad=float("nan"), pitch_rad=float("nan"), flipper_energy_j=4.5)),
    ]
    record = _run(recorder, steps)
    assert record.truncated and record.termination_reason is None and record.end_reason == "time_limit"
    assert record.energy_j == pytest.approx(4.5) and record.energy_source == "info_energy"
    assert record.max_abs_roll_rad == pytest.approx(0.2) and record.max_abs_pitch_rad == 0.0


def test_no_energy_keys_gives_none() -> None:
    recorder = EpisodeRecorder(policy="p", env_id="CrawlerStep-v0", family="step", dt_s=0.05)
    record = _run(recorder, [(0.0, True, False, _info(termination_reason="stuck"))])
    assert record.energy_j is None and record.energy_source is None


def test_success_reached_before_the_last_step_keeps_first_time() -> None:
    recorder = EpisodeRecorder(policy="p", env_id="CrawlerStep-v0", family="step", dt_s=0.5)
    steps = [
        (0.0, False, False, _info(progress=0.5)),
        (0.0, False, False, _info(progress=1.0, success=True)),
        (0.0, True, False, _info(progress=1.0, success=True, termination_reason="goal")),
    ]
    assert _run(recorder, steps).time_to_goal_s == pytest.approx(1.0)


def test_recorder_rejects_bad_info_and_misuse() -> None:
    recorder = EpisodeRecorder(policy="p", env_id="X-v0", family="step", dt_s=0.05)
    with pytest.raises(RuntimeError, match="before reset"):
        recorder.step(None, 0.0, False, False, _info())
    bad = _info()
    del bad["progress"], bad["roll_rad"]
    with pytest.raises(KeyError, match="progress"):
        recorder.reset(None, bad)
    recorder.reset(None, _info())
    with pytest.raises(ValueError, match="termination_reason"):
        recorder.step(None, 0.0, True, False, _info(termination_reason="exploded"))
    recorder.step(None, 0.0, True, False, _info(termination_reason="stuck"))
    with pytest.raises(RuntimeError, match="ended"):
        recorder.step(None, 0.0, False, False, _info())
    with pytest.raises(ValueError, match="dt_s"):
        EpisodeRecorder(policy="p", env_id="X-v0", family="step", dt_s=0.0)


def test_record_json_round_trip() -> None:
    recorder = EpisodeRecorder(policy="p", env_id="CrawlerStep-v0", family="step", dt_s=0.05, difficulty=0.5)
    record = _run(recorder, [(1.25, True, False, _info(success=True, termination_reason="goal", progress=1.0))])
    data = json.loads(json.dumps(record.to_dict()))
    assert data["return"] == pytest.approx(1.25) and "episode_return" not in data
    assert EpisodeRecord.from_dict(data) == record
    with pytest.raises(ValueError, match="unknown episode record keys"):
        EpisodeRecord.from_dict({**data, "colour": "red"})


def test_difficulty_bucket_and_family() -> None:
    assert difficulty_bucket(0.0) == "0.0-0.2"
    assert difficulty_bucket(0.19999) == "0.0-0.2"
    assert difficulty_bucket(0.2) == "0.2-0.4"
    assert difficulty_bucket(1.0) == "0.8-1.0"
    assert difficulty_bucket(None) == "unset"
    with pytest.raises(ValueError, match="outside"):
        difficulty_bucket(1.5)
    assert family_of("CrawlerCorridor-v0") == "corridor"
    assert family_of("crawler_gym:CrawlerStairs-v0") == "stairs"
    assert family_of("CrawlerMixed-v0", {"family": "slope"}) == "slope"
    with pytest.raises(ValueError, match="family"):
        family_of("Unknown-v0")


def _record(family: str, difficulty: float, success: bool, reason: str | None, progress: float, collisions: int = 0, truncated: bool = False) -> EpisodeRecord:
    return EpisodeRecord(
        policy="p", env_id="E-v0", family=family, difficulty=difficulty, level_seed=0, terrain={},
        success=success, termination_reason=reason, truncated=truncated, progress=progress,
        time_to_goal_s=4.0 if success else None, max_abs_roll_rad=0.1, max_abs_pitch_rad=0.2,
        flipper_collisions=collisions, energy_j=None, energy_source=None, episode_return=0.0, steps=10, duration_s=1.0,
    )


def test_aggregate_by_family_and_bucket() -> None:
    records = [
        _record("step", 0.1, True, "goal", 1.0),
        _record("step", 0.15, True, "goal", 1.0, collisions=2),
        _record("step", 0.1, False, "tipped_over", 0.4),
        _record("step", 0.1, False, None, 0.6, truncated=True),
        _record("step", 0.9, False, "tipped_over", 0.2),
        _record("slope", 0.5, True, "goal", 1.0),
    ]
    summaries = aggregate(records)
    assert [s.key for s in summaries] == [
        {"family": "slope", "bucket": "0.4-0.6"},
        {"family": "step", "bucket": "0.0-0.2"},
        {"family": "step", "bucket": "0.8-1.0"},
    ]
    easy = summaries[1]
    assert easy.episodes == 4 and easy.successes == 2
    assert easy.success.estimate == pytest.approx(0.5)
    # Wilson 2 of 4: centre (0.5 + z^2/8) / (1 + z^2/4), symmetric about 0.5.
    assert easy.success.low + easy.success.high == pytest.approx(1.0)
    assert easy.mean_progress == pytest.approx((1.0 + 1.0 + 0.4 + 0.6) / 4)
    assert easy.tip_overs == 1 and easy.tip_over_rate == pytest.approx(0.25)
    assert easy.termination_counts == {"goal": 2, "time_limit": 1, "tipped_over": 1}
    assert easy.flipper_collisions == 2 and easy.mean_flipper_collisions == pytest.approx(0.5)
    assert easy.mean_time_to_goal_s == pytest.approx(4.0)
    assert easy.mean_energy_j is None
    overall = aggregate(records, by=())
    assert len(overall) == 1 and overall[0].episodes == 6 and overall[0].successes == 3
    assert math.isclose(overall[0].tip_over_rate, 2 / 6)
    json.dumps([s.to_dict() for s in summaries])  # JSON-serialisable
    with pytest.raises(ValueError, match="cannot group by"):
        aggregate(records, by=("colour",))
