"""A failed ``crawler-gym eval`` leaves nothing behind: no --out, --plots-dir or --cache-dir folder
is created before there is something to write in it."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from crawler_gym.cli import main

TINY_SUITE = """\
name: tiny
split: test
entries:
  - {id: flat, env_id: CrawlerStep-v0, difficulty: 0.0, level_seed: 2147483648, max_episode_steps: 5}
"""
FAILING_POLICY = """\
class Broken:
    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        raise RuntimeError("this policy fails at its first step")


def make(env):
    return Broken()
"""


@pytest.fixture
def work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "tiny.yaml").write_text(TINY_SUITE)
    (tmp_path / "broken_agent.py").write_text(FAILING_POLICY)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "broken_agent", raising=False)
    return tmp_path


def _eval(policy: str, *extra: str) -> list[str]:
    return [
        "eval",
        "--policy",
        policy,
        "--suite",
        "tiny.yaml",
        "--workers",
        "1",
        "--no-progress",
        "--out",
        "out/results",
        "--plots-dir",
        "out/plots",
        "--cache-dir",
        "cache",
        *extra,
    ]


@pytest.mark.parametrize(
    "policy", ["geometrik", "broken_agent:make"], ids=["unknown policy", "policy failing in its episode"]
)
def test_a_failed_eval_creates_no_folder(work: Path, capsys: pytest.CaptureFixture[str], policy: str) -> None:
    assert main(_eval(policy)) == 2
    assert "crawler-gym eval: error:" in capsys.readouterr().err
    assert sorted(p.name for p in work.iterdir() if p.name != "__pycache__") == ["broken_agent.py", "tiny.yaml"]


def test_a_successful_eval_creates_its_folders(work: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(_eval("geometric", "--no-plots")) == 0
    assert (work / "out" / "results" / "geometric__tiny.json").is_file()
    assert len(list((work / "cache").rglob("*.json"))) == 1
    assert not (work / "out" / "plots").exists()  # --no-plots: nothing to write there
