"""The rl-zoo3 commands of docs/rl_zoo.md, run as written (plus a tiny budget) from an empty folder:
train, enjoy and record_video on CrawlerStep-v0, then the run scored by crawler-gym eval."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.paths import REPO_ROOT

DOC = REPO_ROOT / "docs" / "rl_zoo.md"
# What a quick try adds (the doc says so): a few hundred steps, one rollout of 128.
TINY = {
    "rl_zoo3.train": " -n 256 --hyperparams n_envs:1 n_steps:128 batch_size:64 --eval-freq -1 --device cpu",
    "rl_zoo3.enjoy": " -n 64 --device cpu",
    "rl_zoo3.record_video": " -n 32",
}
TINY_SUITE = """\
name: tiny
split: test
entries:
  - {id: flat, env_id: CrawlerStep-v0, difficulty: 0.0, level_seed: 2147483648, max_episode_steps: 20}
"""


def _documented_commands() -> dict[str, str]:
    """The doc's rl-zoo command lines, by the rl_zoo3 script they run."""
    lines = [line.strip() for line in DOC.read_text().splitlines()]
    found = {}
    for script in TINY:
        (line,) = [
            line for line in lines if line.startswith("python ") and (f"{script} " in line or f"'{script}'" in line)
        ]
        found[script] = line
    return found


def test_the_doc_names_record_videos_workaround_and_the_config_command() -> None:
    commands = _documented_commands()
    assert (
        "--gym-packages crawler_gym" in commands["rl_zoo3.train"]
        and '"$(crawler-gym config ppo)"' in commands["rl_zoo3.train"]
    )
    assert "--gym-packages crawler_gym" in commands["rl_zoo3.enjoy"]
    assert commands["rl_zoo3.record_video"].startswith('python -c "import crawler_gym, runpy;')


@pytest.mark.slow  # an rl-zoo training of 256 steps, a replay and a 32-frame video: three fresh interpreters (~1 min)
def test_the_documented_rl_zoo_commands_run_from_an_empty_folder(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3")
    pytest.importorskip("moviepy")
    bin_dir = str(Path(sys.executable).parent)  # `python` and `crawler-gym` of this interpreter's environment
    env = {**os.environ, "PATH": bin_dir + os.pathsep + os.environ.get("PATH", ""), "MPLBACKEND": "Agg"}
    env.pop("DISPLAY", None)  # as on a headless machine

    def run(command: str) -> str:
        result = subprocess.run(
            ["bash", "-c", command], check=False, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
        )
        assert result.returncode == 0, (command, result.stdout[-2000:], result.stderr[-3000:])
        return result.stdout

    commands = _documented_commands()
    run(commands["rl_zoo3.train"] + TINY["rl_zoo3.train"])
    model = tmp_path / "logs" / "ppo" / "CrawlerStep-v0_1" / "CrawlerStep-v0.zip"
    assert model.is_file() and (model.parent / "CrawlerStep-v0" / "vecnormalize.pkl").is_file()
    assert "Loading logs/ppo/CrawlerStep-v0_1/CrawlerStep-v0.zip" in run(
        commands["rl_zoo3.enjoy"] + TINY["rl_zoo3.enjoy"]
    )
    run(commands["rl_zoo3.record_video"] + TINY["rl_zoo3.record_video"])
    (video,) = (tmp_path / "videos").glob("*.mp4")
    assert video.stat().st_size > 1000
    (tmp_path / "tiny.yaml").write_text(TINY_SUITE)
    out = run(
        f"crawler-gym eval --policy {model.relative_to(tmp_path)} --suite tiny.yaml --workers 1 --no-plots --no-progress"
    )
    assert "1 episodes" in out
