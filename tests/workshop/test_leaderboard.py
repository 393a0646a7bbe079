"""Results files and the leaderboard on hand-made records with hand-computed scores."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from crawler_gym.evaluation import stats
from crawler_gym.evaluation.leaderboard import (
    COLUMNS,
    ResultsError,
    compute_rows,
    make_metadata,
    normalised_scores,
    read_results,
    results_path,
    task_success_rates,
    write_results,
)
from crawler_gym.evaluation.metrics import EpisodeRecord
from crawler_gym.evaluation.protocol import code_fingerprint
from evaluate.board.render import render_leaderboard


def _episodes(
    policy: str, family: str, difficulty: float, successes: int, total: int = 10, run: int = 0
) -> list[EpisodeRecord]:
    out = []
    for i in range(total):
        ok = i < successes
        out.append(
            EpisodeRecord(
                policy=policy,
                env_id=f"Crawler{family.title()}-v0",
                family=family,
                difficulty=difficulty,
                level_seed=2**31 + i,
                terrain={},
                success=ok,
                termination_reason="goal" if ok else ("tipped_over" if i % 2 else "stuck"),
                truncated=False,
                progress=1.0 if ok else 0.5,
                time_to_goal_s=10.0 if ok else None,
                max_abs_roll_rad=0.1,
                max_abs_pitch_rad=0.2,
                flipper_collisions=1 if i == 0 else 0,
                energy_j=None,
                energy_source=None,
                episode_return=0.0,
                steps=100,
                duration_s=5.0,
                suite="unit",
                run=run,
            )
        )
    return out


# (step, 0.1) (step, 0.9) (slope, 0.5): successes of 10 episodes each
RANDOM = {"step01": 2, "step09": 0, "slope05": 0}
GEOMETRIC = {"step01": 10, "step09": 0, "slope05": 6}
PPO_RUNS = [
    {"step01": 6, "step09": 0, "slope05": 3},
    {"step01": 8, "step09": 0, "slope05": 6},
    {"step01": 10, "step09": 0, "slope05": 9},
]
FIXED = {"step01": 0, "step09": 0, "slope05": 0}


def _policy_records(policy: str, counts: dict[str, int], run: int = 0) -> list[EpisodeRecord]:
    return (
        _episodes(policy, "step", 0.1, counts["step01"], run=run)
        + _episodes(policy, "step", 0.9, counts["step09"], run=run)
        + _episodes(policy, "slope", 0.5, counts["slope05"], run=run)
    )


def _write_all(folder: Path) -> None:
    for policy, kind, runs in [
        ("random", "baseline", [RANDOM]),
        ("geometric", "reference", [GEOMETRIC]),
        ("fixed", "baseline", [FIXED]),
        ("ppo", "agent", PPO_RUNS),
    ]:
        records = [r for run, counts in enumerate(runs) for r in _policy_records(policy, counts, run)]
        meta = make_metadata(
            policy,
            kind,
            "unit",
            seeds=list(range(len(runs))),
            command=f"crawler-gym eval --policy {policy}",
            env="2 envs",
            commit="abc1234",
        )
        write_results(results_path(folder, policy, "unit"), records, meta)


def test_results_round_trip_and_errors(tmp_path: Path) -> None:
    records = _policy_records("geometric", GEOMETRIC)
    meta = make_metadata("geometric", "reference", "unit", [0], "crawler-gym eval", commit="abc1234")
    path = write_results(results_path(tmp_path, "geo/metric x", "unit"), records, meta)
    assert path.name == "geo_metric_x__unit.json"
    loaded = read_results(path)
    assert loaded.records == records and loaded.metadata["git_commit"] == "abc1234"
    assert loaded.metadata["bucket_edges"] == [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    with pytest.raises(ResultsError, match="does not exist"):
        read_results(tmp_path / "nope.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ResultsError, match="not valid JSON"):
        read_results(tmp_path / "bad.json")
    (tmp_path / "other.json").write_text(json.dumps({"format": "something else"}))
    with pytest.raises(ResultsError, match="not a crawler_gym results file"):
        read_results(tmp_path / "other.json")
    with pytest.raises(ValueError, match="kind"):
        make_metadata("x", "champion", "unit", [0], "cmd")


def test_normalised_scores_hand_computed() -> None:
    reference_rates = task_success_rates(_policy_records("geometric", GEOMETRIC))
    assert reference_rates == {("slope", "0.4-0.6"): 0.6, ("step", "0.0-0.2"): 1.0, ("step", "0.8-1.0"): 0.0}
    ppo = [r for run, c in enumerate(PPO_RUNS) for r in _policy_records("ppo", c, run)]
    scores = normalised_scores(ppo, reference_rates)
    assert scores.tasks == (("slope", "0.4-0.6"), ("step", "0.0-0.2"), ("step", "0.8-1.0"))
    # The reference's mean over the three tasks: (0.6 + 1.0 + 0) / 3; each run's rates divided by it.
    assert scores.reference_mean == pytest.approx(1.6 / 3)
    np.testing.assert_allclose(scores.matrix * 1.6 / 3, [[0.3, 0.6, 0.0], [0.6, 0.8, 0.0], [0.9, 1.0, 0.0]])
    # The reference never succeeding: nothing to divide by, no score.
    assert normalised_scores(ppo, {t: 0.0 for t in reference_rates}).matrix.size == 0


def test_normalised_score_is_monotone_where_random_beats_the_reference() -> None:
    # The Atari convention (p - random) / (reference - random) ranks a policy that succeeds more
    # *lower* when random beats the reference; the ratio to the reference never does.
    reference_rates = {("step", "0.0-0.2"): 0.5}
    rates = []
    for successes in (3, 5, 7, 9):
        scores = normalised_scores(_episodes("p", "step", 0.1, successes), reference_rates)
        rates.append(float(scores.matrix.mean()))
    assert rates == pytest.approx([0.6, 1.0, 1.4, 1.8])


def test_rows_scores_sorting_and_improvement(tmp_path: Path) -> None:
    _write_all(tmp_path)
    from crawler_gym.evaluation.leaderboard import load_results_dir

    rows, used = compute_rows(load_results_dir(tmp_path), reps=4000)
    assert [r.policy for r in rows] == ["geometric", "ppo", "random", "fixed"]
    by = {r.policy: r for r in rows}
    # ppo's mean success over runs x tasks (0.3+0.6+0+0.6+0.8+0+0.9+1+0)/9 = 4.2/9, over the reference's 1.6/3
    assert by["ppo"].score.estimate == pytest.approx((4.2 / 9) / (1.6 / 3))
    assert by["ppo"].score_method == "runs" and by["ppo"].seeds == 3
    matrix = np.array([[0.3, 0.6, 0.0], [0.6, 0.8, 0.0], [0.9, 1.0, 0.0]]) / (1.6 / 3)
    expected = stats.mean_interval(matrix, stats.bootstrap_rng(), 4000)
    assert (by["ppo"].score.low, by["ppo"].score.high) == pytest.approx((expected.low, expected.high))
    assert by["geometric"].score.estimate == pytest.approx(1.0) and by["geometric"].score_method == "levels"
    # One run: levels resampled. step 0.1 is 10 of 10 (always 1), step 0.9 0 of 10 (always 0); slope
    # 6 of 10 resamples to Binomial(10, 0.6) / 10, whose 2.5 / 97.5 % quantiles are 0.3 and 0.9.
    assert by["geometric"].score.low == pytest.approx((1.0 + 0.3) / 1.6)
    assert by["geometric"].score.high == pytest.approx((1.0 + 0.9) / 1.6)
    # random: (0.2 + 0 + 0) / 3 over 1.6 / 3
    assert by["random"].score.estimate == pytest.approx(0.2 / 1.6)
    assert by["fixed"].score.estimate == pytest.approx(0.0)
    # pooled success of ppo: (6 + 8 + 10) + 0 + (3 + 6 + 9) of 90
    assert by["ppo"].success.estimate == pytest.approx(42 / 90) and by["ppo"].episodes == 90
    assert by["ppo"].family_success["slope"].estimate == pytest.approx(18 / 30)
    # tip-overs: failures at odd i; geometric step01 none, step09 5 of 10, slope (6..9): 7, 9 -> 7 of 30
    assert by["geometric"].tip_over_rate == pytest.approx(7 / 30)
    assert by["geometric"].flipper_collisions == pytest.approx(3 / 30)
    # Every task counts, step 0.9 too, where every episode of every row fails: a tie there is a
    # probability of improvement of 1/2, whichever other rows are on the board.
    # P(ppo > geometric): step01 runs (.6, .8, 1) vs 1 -> 1/6; slope (.3, .6, .9) vs .6 -> 1/2; step09 -> 1/2
    assert by["ppo"].improvement == pytest.approx((1 / 6 + 0.5 + 0.5) / 3)
    assert used == (("slope", "0.4-0.6"), ("step", "0.0-0.2"), ("step", "0.8-1.0"))
    # A row's numbers are its own and the reference's: without `random` on the board, ppo's are the same.
    alone, _ = compute_rows([r for r in load_results_dir(tmp_path) if r.policy != "random"], reps=4000)
    ppo_alone = next(r for r in alone if r.policy == "ppo")
    assert (ppo_alone.score, ppo_alone.improvement) == (by["ppo"].score, by["ppo"].improvement)


def test_render_leaderboard(tmp_path: Path) -> None:
    _write_all(tmp_path)
    text = render_leaderboard(tmp_path, reps=2000)
    lines = text.splitlines()
    header = next(line for line in lines if line.startswith("| policy | kind"))
    assert header == "| " + " | ".join(COLUMNS) + " |"
    table = lines[lines.index(header) + 2 : lines.index(header) + 6]
    assert [line.split(" | ")[0].strip("| ") for line in table] == ["geometric", "ppo", "random", "fixed"]
    assert "| ppo | agent | 2 envs | 46.7 % [" in text
    assert "0.88 [" in table[1] and "(levels)" in table[0]
    assert "`crawler-gym eval --policy ppo`" in table[1] and "`abc1234`" in table[1]
    assert "Score over 3 cells." in text  # step 0.9 too, where every row fails every level
    # Every file here was written in this process: one code fingerprint, named once.
    assert f"Every row ran under one code fingerprint, `{code_fingerprint()}`" in text
    assert "### How to read it" in text and "`geometric` has the highest headline" in text
    assert "2 of the 3 cells discriminate between these rows; every row always succeeds in 0 and never in 1" in text
    assert "### Success by family" in text and "| policy | step | slope |" in text
    assert f"Generated by `python -m evaluate.board` from `{tmp_path.as_posix()}/*.json`" in text  # the folder it read
    assert render_leaderboard(tmp_path, reps=2000) == text  # deterministic


def test_rows_under_different_code_are_named(tmp_path: Path) -> None:
    _write_all(tmp_path)
    path = results_path(tmp_path, "random", "unit")
    data = json.loads(path.read_text())
    data["metadata"]["code_fingerprint"] = "0123456789ab"
    path.write_text(json.dumps(data))
    text = render_leaderboard(tmp_path, reps=200)
    assert f"**Rows ran under 2 code fingerprints** (`0123456789ab`: `random`; `{code_fingerprint()}`: " in text


def test_render_without_the_reference_has_no_score(tmp_path: Path) -> None:
    records = _policy_records("random", RANDOM)
    write_results(
        results_path(tmp_path, "random", "unit"),
        records,
        make_metadata("random", "baseline", "unit", [0], "cmd", commit="x"),
    )
    text = render_leaderboard(tmp_path)
    assert "n/a" in text and "results for `geometric` on this suite are needed" in text


def test_render_empty_folder_and_missing_folder(tmp_path: Path) -> None:
    assert "No results yet" in render_leaderboard(tmp_path)
    with pytest.raises(ResultsError, match="does not exist"):
        render_leaderboard(tmp_path / "missing")


def test_the_wheels_comparison_ranks_any_results_files_against_a_reference(tmp_path: Path) -> None:
    from crawler_gym.evaluation.leaderboard import load_results_dir, render_comparison

    _write_all(tmp_path)
    text = render_comparison(load_results_dir(tmp_path), reps=2000)
    table = [line for line in text.splitlines() if line.startswith("| ") and " | unit | " not in line][1:5]
    assert [line.split(" | ")[0].strip("| ") for line in table] == ["geometric", "ppo", "random", "fixed"]
    # geometric's mean over the 3 tasks is (1.0 + 0.0 + 0.6) / 3; ppo's 3 runs (0.8, 0, 0.6) over it = 0.875
    assert "| 0.88 [" in table[1] and "Score over 3 cells, normalised by `geometric`." in text
    assert "### Headline: success with each family weighted once (`unit`)" in text and "(docs/benchmark.md)" not in text
    assert "evaluate/" not in text and "plots/" not in text  # no figure, no repository path

    # one level a cell: one run has nothing to resample, three runs keep their interval over runs
    single = tmp_path / "single"
    single.mkdir()
    for policy, kind, runs in [("geometric", "reference", [0]), ("ppo", "agent", [0, 1, 2])]:
        records = [r for run in runs for r in _episodes(policy, "step", 0.1, 1 if run else 0, total=1, run=run)]
        records += [r for run in runs for r in _episodes(policy, "slope", 0.5, 1, total=1, run=run)]
        meta = make_metadata(policy, kind, "unit", seeds=runs, command="c", env="e", commit="abc1234")
        write_results(results_path(single, policy, "unit"), records, meta)
    text = render_comparison(load_results_dir(single), reps=200)
    main_table = [line.split(" | ") for line in text.splitlines() if line.endswith(" | `c` |")]
    scores = {cells[0].strip("| "): cells[4] for cells in main_table}
    # ppo: step 2 of 3 runs, slope 3 of 3 -> (2/3 + 1) / 2 over the reference's (0 + 1) / 2 = 1.67
    assert scores["geometric"] == "n/a" and scores["ppo"].startswith("1.67 [")
    assert "n/a: one run and one level a cell, nothing to resample." in text
