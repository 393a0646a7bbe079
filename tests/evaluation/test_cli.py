"""`crawler-gym eval` and `crawler-gym leaderboard` modules, on the fake env."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

import pytest

from crawler_gym.evaluation import cli_eval, cli_leaderboard
from crawler_gym.evaluation.results import read_stored
from crawler_gym.usage import UsageError
from evaluate.board import cli as board_cli
from tests.fakes import QUALIFIED_FAKE_ENV_ID

SUITE_YAML = f"""
name: fakecli
split: test
bucket_edges: [0.0, 0.5, 1.0]
entries:
  - {{id: low, env_id: "{QUALIFIED_FAKE_ENV_ID}", family: step, difficulty: 0.2, level_seed: 2147483700, terrain: {{height_m: 0.10, approach_deg: 10.0}}}}
  - {{id: mid, env_id: "{QUALIFIED_FAKE_ENV_ID}", family: step, difficulty: 0.6, level_seed: 2147483701, terrain: {{height_m: 0.25, approach_deg: 40.0}}}}
  - {{id: high, env_id: "{QUALIFIED_FAKE_ENV_ID}", family: step, difficulty: 0.9, level_seed: 2147483702, terrain: {{height_m: 0.35, approach_deg: 70.0}}}}
"""
LEVEL = "tests.fakes:level_policy"
RAISE = "tests.fakes:raise_front_policy"


def _parse(module, argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    module.add_arguments(parser)
    return parser.parse_args(argv)


def test_modules_import_light() -> None:
    code = (
        "import sys, crawler_gym.evaluation.cli_eval, crawler_gym.evaluation.cli_leaderboard;"
        "print([m for m in ('pybullet', 'torch', 'matplotlib', 'stable_baselines3') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_eval_defaults() -> None:
    args = _parse(cli_eval, [])
    assert args.policy is None and args.suite == "smoke" and args.out == "runs/eval/results"  # untracked


@pytest.mark.slow  # three evaluations and five plots (~4 s)
def test_eval_then_leaderboard(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    suite = tmp_path / "fakecli.yaml"
    suite.write_text(SUITE_YAML)
    common = [
        "--suite",
        str(suite),
        "--workers",
        "1",
        "--out",
        str(tmp_path / "results"),
        "--plots-dir",
        str(tmp_path / "plots"),
        "--cache-dir",
        str(tmp_path / "cache"),
        "--no-progress",
    ]
    for spec, name, kind in [
        (LEVEL, "random", "baseline"),
        (RAISE, "geometric", "reference"),
        (LEVEL, "level", "agent"),
    ]:
        assert cli_eval.run(_parse(cli_eval, ["--policy", spec, "--name", name, "--kind", kind, *common])) == 0
    out = capsys.readouterr().out
    assert "level (agent) on suite 'fakecli': 3 episodes" in out
    # level flippers: 0.10 m climbed, 0.25 and 0.35 m tip over -> 1 of 3 overall
    total_line = next(line for line in out.splitlines() if line.startswith("all "))
    assert " 33.3 % " in total_line and "goal 1, tipped_over 2" in total_line
    data, raw_records = read_stored(tmp_path / "results" / "level__fakecli.json")
    assert data["metadata"]["kind"] == "agent" and data["metadata"]["command"].startswith(
        f"crawler-gym eval --policy {LEVEL} "
    )
    assert [r["success"] for r in raw_records] == [True, False, False]
    assert (tmp_path / "plots" / "level__fakecli_traversability.png").stat().st_size > 5000

    board = tmp_path / "LEADERBOARD.md"
    readme = tmp_path / "README.md"
    readme.write_text("# x\n<!-- leaderboard:start -->\nold\n<!-- leaderboard:end -->\nafter\n")
    largs = [
        "--results-dir",
        str(tmp_path / "results"),
        "--out",
        str(board),
        "--plots-dir",
        str(tmp_path / "lplots"),
        "--readme",
        str(readme),
    ]
    assert board_cli.run(_parse(board_cli, largs)) == 0
    # the fake suite is not 'standard': the README section says so and keeps its surroundings
    assert readme.read_text().startswith("# x\n<!-- leaderboard:start -->") and readme.read_text().endswith("after\n")
    assert "No results for the `standard` suite yet." in readme.read_text() and "old" not in readme.read_text()
    text = board.read_text()
    rows = [
        line
        for line in text.splitlines()
        if any(f" | {kind} | " in line for kind in ("reference", "agent", "baseline"))
    ]
    assert [row.split(" | ")[0].strip("| ") for row in rows[:3]] == ["geometric", "level", "random"]
    assert (tmp_path / "lplots" / "traversability__fakecli.png").is_file()
    assert (tmp_path / "lplots" / "success_by_family__fakecli.png").is_file()
    assert board_cli.run(_parse(board_cli, [*largs, "--check"])) == 0
    board.write_text(text + "edited\n")
    assert board_cli.run(_parse(board_cli, [*largs, "--check"])) == 1

    # --versus: the same headline with another row in the reference's place; it writes nothing
    capsys.readouterr()
    assert board_cli.run(_parse(board_cli, [*largs, "--versus", "random"])) == 0
    rows = [re.split(r"\s{2,}", line.strip()) for line in capsys.readouterr().out.splitlines() if line.startswith("  ")]
    table = {name: (float(success.split()[0]), difference) for name, success, difference in rows}
    assert table["level"][1] == "+0.0 [+0.0, +0.0]"  # the same policy as random: the same episodes
    (geometric, difference), random = table["geometric"], table["random"][0]
    assert geometric > random and float(difference.split()[0]) == pytest.approx(geometric - random, abs=0.051)
    assert board.read_text() == text + "edited\n"
    with pytest.raises(ValueError, match=r"--versus 'nobody' is no row of .*; the rows: geometric, level, random"):
        board_cli.run(_parse(board_cli, [*largs, "--versus", "nobody"]))

    # the wheel's comparison of results files: the same rows, ranked against --reference, nothing written
    capsys.readouterr()
    results = tmp_path / "results"
    assert cli_leaderboard.run(_parse(cli_leaderboard, [str(results)])) == 0
    out = capsys.readouterr().out
    rows = [
        line for line in out.splitlines() if any(f" | {kind} | " in line for kind in ("reference", "agent", "baseline"))
    ]
    assert [row.split(" | ")[0].strip("| ") for row in rows[:3]] == ["geometric", "level", "random"]
    assert "## Suite `fakecli`" in out and "one level a cell leaves the level bootstrap nothing to resample" in out
    assert "difference to `geometric` (points)" in out and "evaluate/" not in out
    files = [str(results / "level__fakecli.json"), str(results / "random__fakecli.json")]
    compared = tmp_path / "compared.md"
    assert cli_leaderboard.run(_parse(cli_leaderboard, [*files, "--reference", "random", "--out", str(compared)])) == 0
    written = compared.read_text()
    assert "difference to `random` (points)" in written and "geometric" not in written
    headline = next(line for line in written.splitlines() if line.startswith("| level | 33.3 %"))
    assert "| +0.0 [+0.0, +0.0] |" in headline  # the same episodes as the reference: no difference at all
    with pytest.raises(
        ValueError, match=r"--reference 'geometric' is no row of the results given; their rows: level, rand"
    ):
        cli_leaderboard.run(_parse(cli_leaderboard, files))
    with pytest.raises(FileNotFoundError, match="no results file or folder 'missing.json'"):
        cli_leaderboard.run(_parse(cli_leaderboard, ["missing.json"]))
    capsys.readouterr()
    assert cli_leaderboard.run(_parse(cli_leaderboard, [files[0], str(results)])) == 0  # a file given twice: one row
    assert capsys.readouterr().out == out
    elsewhere = tmp_path / "elsewhere"  # a copy of the same row (its header and its episodes) in another folder
    elsewhere.mkdir()
    for stored in results.glob("level__fakecli.*"):
        (elsewhere / stored.name).write_bytes(stored.read_bytes())
    copy = elsewhere / "level__fakecli.json"
    with pytest.raises(ValueError, match="both hold policy 'level' on suite 'fakecli'"):
        cli_leaderboard.run(_parse(cli_leaderboard, [str(copy), str(results)]))


def test_eval_keeps_another_policys_results_file(tmp_path: Path) -> None:
    suite = tmp_path / "fakecli.yaml"
    suite.write_text(SUITE_YAML)
    common = [
        "--suite",
        str(suite),
        "--workers",
        "1",
        "--out",
        str(tmp_path / "results"),
        "--no-plots",
        "--no-cache",
        "--no-progress",
        "--name",
        "mine",
    ]
    assert cli_eval.run(_parse(cli_eval, ["--policy", LEVEL, *common])) == 0
    results = tmp_path / "results" / "mine__fakecli.json"
    first = results.read_text()
    with pytest.raises(
        UsageError,
        match=r"mine__fakecli.json holds the results of \['tests.fakes:level_policy'\], not of \['tests.fakes:raise_front_policy'\]: give --name",
    ):
        cli_eval.run(_parse(cli_eval, ["--policy", RAISE, *common]))
    assert results.read_text() == first
    assert cli_eval.run(_parse(cli_eval, ["--policy", LEVEL, *common])) == 0  # the same policy again: replaced


def test_the_cost_table_shows_what_success_cost_by_family() -> None:
    from crawler_gym.evaluation.metrics import EpisodeRecord, aggregate

    def record(family: str, success: bool, energy_j: float, contact_s: float | None) -> EpisodeRecord:
        return EpisodeRecord(
            policy="p",
            env_id="E-v0",
            family=family,
            difficulty=0.5,
            level_seed=0,
            terrain={},
            success=success,
            termination_reason="goal" if success else "stuck",
            truncated=False,
            progress=1.0,
            time_to_goal_s=None,
            max_abs_roll_rad=0.1,
            max_abs_pitch_rad=0.2,
            flipper_collisions=1,
            energy_j=energy_j,
            energy_source="info_energy",
            episode_return=0.0,
            steps=100,
            duration_s=5.0,
            distance_driven_m=2.0,
            flipper_wall_contact_s=contact_s,
            max_abs_roll_over_terrain_rad=0.1,
            max_abs_pitch_over_terrain_rad=0.2,
        )

    records = [
        record("corridor", True, 20.0, 0.5),
        record("corridor", True, 20.0, 0.5),
        record("corridor", False, 90.0, 3.0),
        record("step", True, 10.0, None),
    ]
    lines = cli_eval.format_cost_table(aggregate(records, by=("family",))).splitlines()
    assert lines[0].split()[:4] == ["family", "successes", "energy", "J/m"]
    cells = [cell.strip() for cell in lines[2].split("  ") if cell.strip()]
    # the failure (90 J, 3 s in contact) is left out: 20 J over 2 m, 0.5 s over 2 m, 20 J in 5 s
    assert cells[:5] == ["corridor", "2", "10.0 [10.0, 10.0]", "4.0", "0.250 [0.250, 0.250]"]
    assert cells[5:7] == ["0.500", "5.7 / 11.5"] and cells[7:] == ["n/a", "n/a"]
    step = [cell.strip() for cell in lines[3].split("  ") if cell.strip()]
    assert step[2] == "5.0 [5.0, 5.0]" and step[4] == "n/a"  # an env without contact time
