"""The front door: a user's mistake in any subcommand is one line on stderr and exit code 2, never a
traceback, and outputs are checked before any work starts."""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path

import pytest

from crawler_gym.cli import main


def _fails(capsys: pytest.CaptureFixture[str], argv: list[str], *names: str) -> str:
    """Run ``crawler-gym argv``: exit code 2 and one stderr line naming each of ``names``."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"crawler-gym {argv[0]}: error: "), err
    for name in names:
        assert name in lines[0], (name, err)
    return lines[0]


@pytest.fixture
def corrupt_zips(tmp_path: Path) -> list[Path]:
    """A file that is no zip, and a zip that holds no SB3 model."""
    garbage = tmp_path / "garbage.zip"
    garbage.write_bytes(b"not a zip")
    empty = tmp_path / "empty.zip"
    with zipfile.ZipFile(empty, "w") as archive:
        archive.writestr("readme.txt", "no model here")
    return [garbage, empty]


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    path = tmp_path / "a_file"
    path.write_text("x")
    return path


def test_eval_mistakes(tmp_path: Path, capsys: pytest.CaptureFixture[str], corrupt_zips: list[Path]) -> None:
    base = ["--workers", "1", "--out", str(tmp_path / "out"), "--no-plots", "--no-cache", "--no-progress"]
    _fails(capsys, ["eval", "--policy", "geometrik", *base], "geometrik")
    _fails(capsys, ["eval", "--policy", str(tmp_path / "gone.zip"), *base], "gone.zip", "does not exist")
    _fails(capsys, ["eval", "--suite", str(tmp_path / "gone.yaml"), *base], "gone.yaml")
    _fails(capsys, ["eval", "--suite", "nosuch", *base], "nosuch")
    _fails(capsys, ["eval", "--env-kwargs", "{bad json", *base], "--env-kwargs", "{bad json")
    _fails(capsys, ["eval", "--env-kwargs", "[1, 2]", *base], "JSON object")
    _fails(capsys, ["eval", "--policy", "no_such_module_here:make", *base], "no_such_module_here")
    _fails(capsys, ["eval", "--workers", "0", "--no-plots", "--no-cache", "--out", str(tmp_path / "out")], "0")
    for path in corrupt_zips:
        _fails(capsys, ["eval", "--policy", str(path), *base], path.name)
    _fails(capsys, ["eval", "--frobnicate"], "--frobnicate")


def test_eval_checks_its_outputs_before_any_episode(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, a_file: Path
) -> None:
    from crawler_gym.evaluation import protocol

    def no_episodes(*args, **kwargs):
        raise AssertionError("an episode ran before the outputs were checked")

    monkeypatch.setattr(protocol, "evaluate", no_episodes)
    common = ["eval", "--no-progress", "--cache-dir", str(tmp_path / "cache")]
    _fails(capsys, [*common, "--out", str(a_file)], "--out", str(a_file))
    _fails(capsys, [*common, "--out", str(a_file / "below")], "--out", str(a_file / "below"))
    _fails(capsys, [*common, "--out", str(tmp_path / "ok"), "--plots-dir", str(a_file)], "--plots-dir", str(a_file))
    _fails(capsys, ["eval", "--no-progress", "--out", str(tmp_path / "ok"), "--cache-dir", str(a_file)], "--cache-dir")


def test_demo_mistakes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], corrupt_zips: list[Path], a_file: Path
) -> None:
    out = ["--out", str(tmp_path / "d.gif"), "--max-steps", "2", "--size", "32x24"]
    _fails(capsys, ["demo", "--policy", "geometrik", *out], "geometrik")
    _fails(capsys, ["demo", "--env", "CrawlerNope-v0", *out], "CrawlerNope-v0")
    _fails(capsys, ["demo", "--size", "big", "--out", str(tmp_path / "d.gif")], "--size", "big")
    _fails(capsys, ["demo", "--terrain", "{nope", *out], "--terrain", "{nope")
    _fails(capsys, ["demo", "--terrain", '{"height_m": 2.0}', *out], "height_m")
    _fails(capsys, ["demo", "--difficulty", "1.5", *out], "1.5")
    _fails(capsys, ["demo", "--every", "0", *out], "--every")
    _fails(capsys, ["demo", "--policy", str(corrupt_zips[0]), *out], corrupt_zips[0].name)
    _fails(capsys, ["demo", "--out", str(tmp_path), "--max-steps", "2"], "--out", str(tmp_path))
    _fails(capsys, ["demo", "--out", str(a_file / "d.gif"), "--max-steps", "2"], str(a_file))
    _fails(capsys, ["demo", "--gallery", str(a_file)], "--gallery", str(a_file))


def test_terrain_mistakes(tmp_path: Path, capsys: pytest.CaptureFixture[str], a_file: Path) -> None:
    out = ["--out", str(tmp_path / "t.png")]
    _fails(capsys, ["terrain", "--family", "lava", *out], "--family", "lava")
    _fails(capsys, ["terrain", "--difficulty", "1.5", *out], "1.5")
    _fails(capsys, ["terrain", "--terrain", "{oops", *out], "--terrain", "{oops")
    _fails(capsys, ["terrain", "--terrain", '{"nope_m": 1}', *out], "nope_m")
    _fails(capsys, ["terrain", "--seed", "-1", *out], "-1")
    _fails(capsys, ["terrain", "--out", str(a_file / "t.png")], str(a_file))
    assert not (tmp_path / "t.png").exists()


def test_train_mistakes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], corrupt_zips: list[Path], a_file: Path
) -> None:
    base = ["--env", "CrawlerStep-v0", "--run-dir", str(tmp_path / "run")]
    _fails(capsys, ["train", "--algo", "dqn", *base], "--algo", "dqn")
    _fails(capsys, ["train", "--algo", "ppo", "--env", "CrawlerLava-v0"], "CrawlerLava-v0")
    _fails(capsys, ["train", "--algo", "ppo", "--timesteps", "0", *base], "--timesteps")
    _fails(capsys, ["train", "--algo", "ppo", "--eval-envs", "0", *base], "--eval-envs")
    _fails(capsys, ["train", "--algo", "ppo", "--update-threads", "0", *base], "--update-threads")
    _fails(capsys, ["train", "--algo", "ppo", "--resume", str(corrupt_zips[0]), *base], corrupt_zips[0].name)
    _fails(
        capsys,
        ["train", "--algo", "ppo", "--env", "CrawlerStep-v0", "--run-dir", str(a_file)],
        "--run-dir",
        str(a_file),
    )
    pytest.importorskip("stable_baselines3")  # the config is read with the algorithm's arguments
    _fails(capsys, ["train", "--algo", "ppo", "--config", str(tmp_path / "none.yml"), *base], "none.yml")
    (tmp_path / "broken.yml").write_text("default: [unclosed\n")
    _fails(capsys, ["train", "--algo", "ppo", "--config", str(tmp_path / "broken.yml"), *base], "broken.yml")
    assert not (tmp_path / "run" / "model.zip").exists()


def test_leaderboard_mistakes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fails(capsys, ["leaderboard", str(tmp_path / "nothing")], "nothing")
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "broken.json").write_text("{")
    _fails(capsys, ["leaderboard", str(tmp_path / "results")], "broken.json")


@pytest.mark.parametrize("command", ["bench", "suites"])
def test_argument_mistakes_of_every_subcommand(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    _fails(capsys, [command, "--no-such-option"], "--no-such-option")


def test_a_missing_extra_names_what_to_install(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in ("matplotlib", "imageio", "imageio.v3"):
        monkeypatch.setitem(sys.modules, name, None)  # importing it now fails as if it were not installed
    _fails(capsys, ["terrain", "--out", str(tmp_path / "t.png")], "matplotlib", 'pip install "crawler-gym[plot]"')
    _fails(capsys, ["demo", "--out", str(tmp_path / "d.gif")], "imageio", 'pip install "crawler-gym[plot]"')
    _fails(
        capsys,
        ["eval", "--out", str(tmp_path / "r"), "--plots-dir", str(tmp_path / "p")],
        "--no-plots",
        "crawler-gym[plot]",
    )


def test_a_bug_keeps_its_traceback(monkeypatch: pytest.MonkeyPatch) -> None:
    from crawler_gym.terrain import cli as terrain_cli

    def broken(args):
        raise KeyError("a bug, not a user's mistake")

    monkeypatch.setattr(terrain_cli, "run", broken)
    with pytest.raises(KeyError):
        main(["terrain"])
