"""The ``crawler-gym`` command as a user meets it: defaults in ``--help``, GIFs at the control rate,
a factory found in the current folder, and default outputs that leave the tracked files alone."""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import sys
from pathlib import Path

import pytest

from crawler_gym.cli import _SUBCOMMANDS, _build_parser, main
from evaluate.board.cli import main as board_main
from tests.fakes import QUALIFIED_FAKE_ENV_ID

REPO = Path(__file__).resolve().parents[1]
FAKE_SUITE = f"""
name: fakefront
split: test
entries:
  - {{id: low, env_id: "{QUALIFIED_FAKE_ENV_ID}", family: step, difficulty: 0.2, level_seed: 2147483700, terrain: {{height_m: 0.10, approach_deg: 10.0}}}}
  - {{id: high, env_id: "{QUALIFIED_FAKE_ENV_ID}", family: step, difficulty: 0.9, level_seed: 2147483702, terrain: {{height_m: 0.35, approach_deg: 70.0}}}}
"""
FACTORY_FILE = """
from tests.fakes import level_policy


def make(env):
    return level_policy(env)
"""


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = _build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


# Subcommands without options: ``suites`` lists the built-in suites.
WITHOUT_OPTIONS = {"suites"}
# Subcommands whose options all default to None (``config``: --copy); those must still be explained
# in the help ("default: ...").
WITHOUT_VALUE_DEFAULTS = {"config"}


@pytest.mark.parametrize("command", list(_SUBCOMMANDS))
def test_help_shows_every_default(command: str) -> None:
    sub = _subparsers()[command]
    text = " ".join(sub.format_help().split())
    shown = [a for a in sub._actions if a.nargs != 0 and a.default not in (None, argparse.SUPPRESS)]
    if command in WITHOUT_OPTIONS:
        assert [a.dest for a in sub._actions if a.option_strings] == ["help"], command
        return
    if command in WITHOUT_VALUE_DEFAULTS:
        assert not shown, command
        unset = [a for a in sub._actions if a.nargs != 0 and a.default is None and a.option_strings]
        assert unset and all("default" in (a.help or "") for a in unset), command
        return
    assert shown, command
    for action in shown:
        assert f"(default: {action.default})" in text or "default" in (action.help or ""), (command, action.dest)


def test_gif_plays_at_the_control_rate(tmp_path: Path) -> None:
    import gymnasium as gym
    from PIL import Image

    import crawler_gym  # noqa: F401

    render_fps = gym.make("CrawlerStep-v0").unwrapped.metadata["render_fps"]
    out = tmp_path / "demo.gif"
    every = 3
    assert main(["demo", "--max-steps", "9", "--every", str(every), "--size", "48x36", "--out", str(out)]) == 0
    durations = []
    with Image.open(out) as gif:
        for index in range(gif.n_frames):
            gif.seek(index)
            durations.append(gif.info["duration"])
    assert render_fps == 20  # a control period of 0.05 s
    assert durations == [round(1000 * every / render_fps)] * 4  # the first frame, then one per 3 steps


def test_factory_module_in_the_current_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "my_agent.py").write_text(FACTORY_FILE)
    (tmp_path / "fake.yaml").write_text(FAKE_SUITE)
    monkeypatch.chdir(tmp_path)
    # As a console script sees it: neither '' nor the current folder on the path.
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path), os.getcwd())])
    monkeypatch.delitem(sys.modules, "my_agent", raising=False)
    argv = [
        "eval",
        "--policy",
        "my_agent:make",
        "--suite",
        "fake.yaml",
        "--workers",
        "1",
        "--no-cache",
        "--no-plots",
        "--no-progress",
    ]
    assert main(argv) == 0
    assert (tmp_path / "runs" / "eval" / "results" / "make__fakefront.json").is_file()


def _tree_digest(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_the_main_job_on_defaults_leaves_the_leaderboard_checked(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    shutil.copytree(REPO / "evaluate", tmp_path / "evaluate", ignore=shutil.ignore_patterns("cache"))
    (tmp_path / "fake.yaml").write_text(FAKE_SUITE)
    monkeypatch.chdir(tmp_path)
    tracked = _tree_digest(tmp_path / "evaluate")
    assert main(["eval", "--suite", "fake.yaml", "--workers", "1", "--no-progress"]) == 0  # default outputs
    assert (tmp_path / "runs" / "eval" / "results" / "geometric__fakefront.json").is_file()
    assert list((tmp_path / "runs" / "eval" / "plots").glob("geometric__fakefront_*.png"))
    after = {k: v for k, v in _tree_digest(tmp_path / "evaluate").items() if not k.startswith("cache/")}
    assert after == tracked
    assert board_main(["--check"]) == 0
