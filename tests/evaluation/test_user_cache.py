"""The episode cache lives in the user's cache folder: an evaluation run from an empty folder
writes nothing there but its --out."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from crawler_gym.evaluation import user_cache
from crawler_gym.evaluation.user_cache import CACHE_ENV_VAR

TINY_SUITE = """\
name: tiny
split: test
entries:
  - {id: flat, env_id: CrawlerStep-v0, difficulty: 0.0, level_seed: 2147483648, max_episode_steps: 20}
"""

linux_like = pytest.mark.skipif(
    sys.platform in ("darwin", "win32"), reason="the XDG folders are Linux's and other Unixes'"
)


def test_the_environment_variable_names_the_cache_folder(monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_ENV_VAR, str(tmp_path / "mine"))
    assert user_cache.user_cache_dir() == tmp_path / "mine"
    assert user_cache.episode_cache_dir() == tmp_path / "mine" / "episodes"


@linux_like
def test_without_it_the_xdg_cache_home_then_home_cache(monkeypatch, tmp_path):
    monkeypatch.delenv(CACHE_ENV_VAR, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert user_cache.episode_cache_dir() == tmp_path / "xdg" / "crawler_gym" / "episodes"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")  # the XDG spec: a relative path is ignored
    assert user_cache.episode_cache_dir() == tmp_path / "home" / ".cache" / "crawler_gym" / "episodes"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert user_cache.episode_cache_dir() == tmp_path / "home" / ".cache" / "crawler_gym" / "episodes"


def _files(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


@linux_like
@pytest.mark.slow  # one short episode in a fresh interpreter (~4 s)
def test_eval_from_an_empty_folder_writes_only_its_out_and_caches_in_the_user_cache(tmp_path):
    work, home, suite = tmp_path / "work", tmp_path / "home", tmp_path / "tiny.yaml"
    work.mkdir()
    suite.write_text(TINY_SUITE)
    env = {k: v for k, v in os.environ.items() if k not in (CACHE_ENV_VAR, "XDG_CACHE_HOME")}
    env.update(HOME=str(home), MPLBACKEND="Agg")
    argv = [
        sys.executable,
        "-m",
        "crawler_gym.cli",
        "eval",
        "--suite",
        str(suite),
        "--out",
        "out",
        "--no-plots",
        "--no-progress",
        "--workers",
        "1",
    ]
    result = subprocess.run(argv, check=False, cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert _files(work) == ["out/geometric__tiny.episodes.jsonl.xz", "out/geometric__tiny.json"]
    cached = _files(home / ".cache" / "crawler_gym" / "episodes")
    assert len(cached) == 1 and cached[0].startswith("geometric/code-") and cached[0].endswith("__r0.json")
