"""EpisodeRecorder and aggregation against hand-computed episodes."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import numpy as np
import pytest

from crawler_gym.contract import INFO_KEYS
from crawler_gym.evaluation.metrics import (
    INFO_COST_KEYS,
    MIN_DISTANCE_FOR_RATES_M,
    EpisodeRecord,
    EpisodeRecorder,
    aggregate,
    difficulty_bucket,
    family_of,
)
from tests.paths import REPO_ROOT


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
        (
            2.0,
            False,
            False,
            _info(progress=0.7, roll_rad=0.25, pitch_rad=-0.40, flipper_power_w=-30.0, flipper_collisions=1),
        ),
        (
            0.5,
            True,
            False,
            _info(
                progress=1.0,
                success=True,
                termination_reason="goal",
                roll_rad=0.05,
                pitch_rad=0.1,
                flipper_power_w=0.0,
                flipper_collisions=1,
            ),
        ),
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
        (
            -0.1,
            False,
            False,
            _info(
                progress=0.2, roll_rad=0.9, flipper_torques_nm=torques[0], flipper_speeds_radps=speeds[0], time_s=0.05
            ),
        ),
        (
            -50.0,
            True,
            False,
            _info(
                progress=0.25,
                roll_rad=1.6,
                termination_reason="tipped_over",
                flipper_torques_nm=torques[1],
                flipper_speeds_radps=speeds[1],
                time_s=0.1,
            ),
        ),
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


def _record(
    family: str,
    difficulty: float,
    success: bool,
    reason: str | None,
    progress: float,
    collisions: int = 0,
    truncated: bool = False,
) -> EpisodeRecord:
    return EpisodeRecord(
        policy="p",
        env_id="E-v0",
        family=family,
        difficulty=difficulty,
        level_seed=0,
        terrain={},
        success=success,
        termination_reason=reason,
        truncated=truncated,
        progress=progress,
        time_to_goal_s=4.0 if success else None,
        max_abs_roll_rad=0.1,
        max_abs_pitch_rad=0.2,
        flipper_collisions=collisions,
        energy_j=None,
        energy_source=None,
        episode_return=0.0,
        steps=10,
        duration_s=1.0,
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


COSTS_AT_END = {
    "flipper_wall_contact_s": 0.35,
    "distance_driven_m": 2.5,
    "progress_m": 2.25,
    "max_abs_roll_over_terrain_rad": 0.2,
    "rms_roll_over_terrain_rad": 0.05,
    "max_abs_pitch_over_terrain_rad": 0.3,
    "rms_pitch_over_terrain_rad": 0.1,
    "rms_angular_rate_radps": 0.4,
    "rms_flipper_jerk_radps3": 12.0,
    "stall_time_s": 3.5,
}


def test_the_recorded_costs_are_contract_keys_every_crawler_env_reports() -> None:
    assert set(INFO_COST_KEYS) <= set(INFO_KEYS)
    assert set(COSTS_AT_END) == set(INFO_COST_KEYS)


def test_costs_are_copied_from_the_last_info_and_divided_by_the_path_driven() -> None:
    recorder = EpisodeRecorder(policy="p", env_id="CrawlerCorridor-v0", family="corridor", dt_s=0.05)
    halfway = {key: value / 2 for key, value in COSTS_AT_END.items()}
    steps = [
        (0.0, False, False, _info(progress=0.5, flipper_energy_j=20.0, time_s=2.0, flipper_collisions=1, **halfway)),
        (
            0.0,
            True,
            False,
            _info(
                progress=1.0,
                success=True,
                termination_reason="goal",
                flipper_energy_j=50.0,
                time_s=4.0,
                flipper_collisions=3,
                **COSTS_AT_END,
            ),
        ),
    ]
    record = _run(recorder, steps)
    for key, value in COSTS_AT_END.items():
        assert getattr(record, key) == value  # the episode's totals: the last info's
    assert record.flipper_collisions_per_m == pytest.approx(3 / 2.5)
    assert record.flipper_wall_contact_s_per_m == pytest.approx(0.35 / 2.5)
    assert record.energy_j_per_m == pytest.approx(50.0 / 2.5)
    assert record.mean_flipper_power_w == pytest.approx(50.0 / 4.0)
    data = json.loads(json.dumps(record.to_dict()))
    assert data["energy_j_per_m"] == pytest.approx(20.0)  # the JSON carries the derived figures...
    assert EpisodeRecord.from_dict(data) == record
    assert EpisodeRecord.from_dict({**data, "energy_j_per_m": 1.0}).energy_j_per_m == pytest.approx(
        20.0
    )  # ...recomputed on reading


def test_an_env_without_cost_keys_gives_none_costs() -> None:
    recorder = EpisodeRecorder(policy="p", env_id="Other-v0", family="step", dt_s=0.05)
    record = _run(recorder, [(0.0, True, False, _info(termination_reason="stuck", flipper_power_w=10.0))])
    assert all(getattr(record, key) is None for key in (*COSTS_AT_END, "flipper_collisions_per_m", "energy_j_per_m"))
    assert record.mean_flipper_power_w == pytest.approx(10.0)  # energy 0.5 J over the one 0.05 s step


def test_a_robot_that_barely_moved_has_no_cost_per_metre() -> None:
    recorder = EpisodeRecorder(policy="p", env_id="CrawlerStep-v0", family="step", dt_s=0.05)
    short = {**COSTS_AT_END, "distance_driven_m": MIN_DISTANCE_FOR_RATES_M / 2}
    record = _run(
        recorder, [(0.0, True, False, _info(termination_reason="stuck", flipper_energy_j=5.0, time_s=8.0, **short))]
    )
    assert record.distance_driven_m == MIN_DISTANCE_FOR_RATES_M / 2
    assert record.flipper_collisions_per_m is None and record.flipper_wall_contact_s_per_m is None
    assert record.energy_j_per_m is None
    assert record.mean_flipper_power_w == pytest.approx(5.0 / 8.0)  # per second it is defined


@pytest.mark.parametrize("value", [float("nan"), -0.1, True, "2.5", [2.5]])
def test_a_cost_that_is_no_number_is_the_envs_error(value: Any) -> None:
    recorder = EpisodeRecorder(policy="p", env_id="Bad-v0", family="step", dt_s=0.05)
    with pytest.raises(ValueError, match=r"info\['distance_driven_m'\].*Bad-v0.*finite number"):
        _run(recorder, [(0.0, True, False, _info(termination_reason="stuck", distance_driven_m=value))])


# The first record of evaluate/results/geometric__standard.json as written before the costs existed.
RECORD_BEFORE_COSTS = {
    "policy": "geometric",
    "env_id": "CrawlerStep-v0",
    "family": "step",
    "difficulty": 0.1,
    "level_seed": 2147483648,
    "terrain": {
        "family": "step",
        "height_m": 0.11320078962241094,
        "approach_deg": 0.8269187187876648,
        "side": "right",
        "down_fraction": 0.5,
        "start_distance_m": 0.9657524318231097,
    },
    "success": True,
    "termination_reason": "goal",
    "truncated": False,
    "progress": 1.0,
    "time_to_goal_s": 10.200000000000001,
    "max_abs_roll_rad": 0.014851373808583836,
    "max_abs_pitch_rad": 0.18835791096454044,
    "flipper_collisions": 0,
    "energy_j": 21.670261404038833,
    "energy_source": "info_energy",
    "steps": 204,
    "duration_s": 10.200000000000001,
    "suite": "standard",
    "entry_id": "step-d0.10-s2147483648",
    "run": 0,
    "return": 86.2279945029116,
}


def test_records_written_before_the_costs_still_load_with_none_costs() -> None:
    record = EpisodeRecord.from_dict(RECORD_BEFORE_COSTS)
    assert all(
        getattr(record, key) is None
        for key in (*COSTS_AT_END, "flipper_collisions_per_m", "flipper_wall_contact_s_per_m", "energy_j_per_m")
    )
    assert record.energy_j == RECORD_BEFORE_COSTS["energy_j"] and record.success
    # its energy and duration were stored: the mean power is derived for it too
    assert record.mean_flipper_power_w == pytest.approx(21.670261404038833 / 10.2)
    summary = aggregate([record, record], by=())[0]
    assert summary.costs["distance_driven_m"] is None and summary.costs["energy_j_per_m"] is None
    assert summary.costs["energy_j"].episodes == 2
    assert summary.costs["energy_j"].mean.estimate == pytest.approx(RECORD_BEFORE_COSTS["energy_j"])


def test_every_maintained_results_file_loads() -> None:
    from crawler_gym.contract import POLICY_NAMES
    from crawler_gym.evaluation.leaderboard import load_results_dir
    from crawler_gym.evaluation.suites import load_suite

    results = load_results_dir(REPO_ROOT / "evaluate" / "results")
    rows = {(r.suite, r.policy) for r in results}
    # every built-in policy has its row on the leaderboard's suites, and every file is complete
    assert {(suite, p) for suite in ("standard", "robustness") for p in POLICY_NAMES} <= rows
    for r in results:
        assert not r.coverage.partial and len(r.records) == len(load_suite(r.suite)) * len(r.metadata["seeds"])
        assert {s.episodes for s in aggregate(r.records, by=())} == {len(r.records)}


def _costly(success: bool, energy_j_per_m: float | None, contact_s: float) -> EpisodeRecord:
    """A record whose energy per metre (2 m driven) and contact time are as given."""
    record = _record("corridor", 0.5, success, "goal" if success else "stuck", 1.0 if success else 0.3)
    energy_j = None if energy_j_per_m is None else 2.0 * energy_j_per_m
    record = dataclasses.replace(
        record, energy_j=energy_j, energy_source="info_energy", distance_driven_m=2.0, flipper_wall_contact_s=contact_s
    )
    assert record.energy_j_per_m == energy_j_per_m
    return record


def test_summaries_give_each_cost_a_mean_with_a_bootstrap_interval() -> None:
    records = [_costly(True, 10.0, 0.0), _costly(True, 14.0, 1.0), _costly(True, None, 0.5), _costly(False, 40.0, 3.0)]
    summary = aggregate(records)[0]
    per_m = summary.costs["energy_j_per_m"]
    assert per_m.episodes == 3 and per_m.mean.estimate == pytest.approx(64.0 / 3)
    assert 10.0 <= per_m.mean.low < per_m.mean.estimate < per_m.mean.high <= 40.0
    success = summary.costs_of_success
    assert success["energy_j_per_m"].episodes == 2 and success["energy_j_per_m"].mean.estimate == pytest.approx(12.0)
    assert success["flipper_wall_contact_s"].mean.estimate == pytest.approx(0.5)
    assert 0.0 <= success["flipper_wall_contact_s"].mean.low < 0.5 < success["flipper_wall_contact_s"].mean.high <= 1.0
    assert summary.costs["flipper_collisions"].episodes == 4  # every record has its events
    assert summary.costs["rms_flipper_jerk_radps3"] is None  # no record has it
    assert aggregate(records)[0] == summary  # the bootstrap is seeded: a summary is a function of its records
    entry = json.loads(json.dumps(summary.to_dict()))["costs_of_success"]["energy_j_per_m"]
    assert (
        entry["episodes"] == 2
        and set(entry["mean"]) == {"estimate", "low", "high"}
        and entry["mean"]["estimate"] == 12.0
    )
    failures_only = aggregate([_costly(False, 40.0, 3.0)])[0]
    assert all(value is None for value in failures_only.costs_of_success.values())


def test_a_crawler_episode_records_every_cost_of_its_info() -> None:
    import gymnasium as gym

    import crawler_gym  # noqa: F401

    env = gym.make(
        "CrawlerSlope-v0", control="full", terrain={"incline_deg": 0.0, "approach_deg": 0.0}, max_episode_steps=40
    )
    recorder = EpisodeRecorder(policy="p", env_id="CrawlerSlope-v0", family="slope", dt_s=0.05)
    recorder.reset(*env.reset(seed=0))
    action = np.array([0.5, 0.5, 0.5, 0.5, 0.5, 0.0], np.float32)  # flippers up by 45 deg, forward at 0.3 m/s
    while not recorder.done:
        *step, info = env.step(action)
        recorder.step(*step, info)
    env.close()
    record = recorder.finish()
    assert record.truncated and record.steps == 40
    assert all(getattr(record, key) == info[key] for key in COSTS_AT_END)
    assert record.distance_driven_m == pytest.approx(0.6, rel=0.1)
    assert record.energy_j == info["flipper_energy_j"] > 1.0  # raising the flippers is work
    assert record.energy_j_per_m == pytest.approx(record.energy_j / record.distance_driven_m)
    assert record.mean_flipper_power_w == pytest.approx(record.energy_j / 2.0)
    assert record.flipper_collisions_per_m == 0.0 and record.flipper_wall_contact_s_per_m == 0.0
