"""``crawler-gym config``: the built-in training configs reachable from an installed wheel."""

from __future__ import annotations

from pathlib import Path

import pytest

from crawler_gym.cli import main
from crawler_gym.training.config import DEFAULT_CONFIG_DIR


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_it_prints_the_installed_config_path(algo: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["config", algo]) == 0
    printed = Path(capsys.readouterr().out.strip())
    assert printed == DEFAULT_CONFIG_DIR / f"{algo}.yml" and printed.is_absolute() and printed.is_file()
    assert "default:" in printed.read_text()  # the rl-zoo layout: keyed by env id, with a default


def test_copy_writes_the_file_once_and_never_replaces_an_edited_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "configs" / "new"  # created
    assert main(["config", "ppo", "--copy", str(folder)]) == 0
    copy = folder / "ppo.yml"
    assert capsys.readouterr().out.strip() == str(copy)
    assert copy.read_bytes() == (DEFAULT_CONFIG_DIR / "ppo.yml").read_bytes()
    copy.write_text("# mine\n")
    assert main(["config", "ppo", "--copy", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert (
        err
        == f"crawler-gym config: error: --copy {str(folder)!r}: {copy} exists; edit it, delete it, or choose another folder"
    )
    assert copy.read_text() == "# mine\n"


def test_a_copy_is_what_train_reads(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("stable_baselines3")
    from crawler_gym.training.config import load_config

    assert main(["config", "sac", "--copy", str(tmp_path)]) == 0
    capsys.readouterr()
    built_in = load_config("sac", "CrawlerStep-v0")
    copied = load_config("sac", "CrawlerStep-v0", tmp_path / "sac.yml")
    assert copied.hyperparams == built_in.hyperparams and copied.n_timesteps == built_in.n_timesteps


def test_bad_arguments_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["config", "td3"]) == 2
    assert "invalid choice: 'td3' (choose from 'ppo', 'sac')" in capsys.readouterr().err
    a_file = tmp_path / "file"
    a_file.write_text("")
    assert main(["config", "ppo", "--copy", str(a_file)]) == 2
    assert "is not a folder" in capsys.readouterr().err
