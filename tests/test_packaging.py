"""The package stands on its own: the core imports no extra, the wheel holds the library and none
of the project's workshop, and installed elsewhere it runs the main commands with its packaged
suites and training configs."""

from __future__ import annotations

import ast
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from crawler_gym.usage import EXTRA_OF_MODULE, MissingExtraError, import_extra

REPO = Path(__file__).resolve().parents[1]
EXTRAS = ("matplotlib", "imageio", "torch", "stable_baselines3", "tensorboard", "panda_gym")
TINY_SUITE = """
name: tiny
split: test
entries:
  - {id: step_h010, env_id: CrawlerStep-v0, difficulty: 0.1, level_seed: 2147483648, terrain: {height_m: 0.1, approach_deg: 0.0}}
"""


def test_make_and_step_import_no_extra() -> None:
    code = (
        "import sys, gymnasium as gym, crawler_gym\n"
        "env = gym.make('CrawlerStep-v0')\n"
        "env.reset(seed=0)\n"
        "env.step(env.action_space.sample())\n"
        f"print([m for m in {EXTRAS!r} if m in sys.modules])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_import_extra_tells_a_missing_extra_from_a_broken_one(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "broken_extra.py").write_text("import a_dependency_that_is_not_there\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in ("missing_extra", "broken_extra"):
        monkeypatch.setitem(EXTRA_OF_MODULE, name, "plot")
    with pytest.raises(
        MissingExtraError, match=r'^a figure needs missing_extra, .*: pip install "crawler-gym\[plot\]"$'
    ):
        import_extra("missing_extra", "a figure")
    # Installed but failing on an import of its own: a bug to see in full, not a missing extra.
    with pytest.raises(ImportError) as caught:
        import_extra("broken_extra", "a figure")
    assert not isinstance(caught.value, MissingExtraError) and caught.value.name == "a_dependency_that_is_not_there"


def _build_wheel(tmp_path: Path) -> Path:
    """A wheel of this checkout, built from a copy so that the checkout gets no build folders."""
    source = tmp_path / "src"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, source / name)
    shutil.copytree(REPO / "crawler_gym", source / "crawler_gym", ignore=shutil.ignore_patterns("__pycache__"))
    # Offline, build with the setuptools already installed; otherwise pip fetches it as for `pip install -e`.
    isolation = ["--no-build-isolation"] if importlib.util.find_spec("setuptools") else []
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            *isolation,
            "-q",
            "-w",
            str(tmp_path / "dist"),
            str(source),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    return next((tmp_path / "dist").glob("crawler_gym-*.whl"))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _build_wheel(tmp_path_factory.mktemp("wheel"))


# The repository's own rooms, which the wheel must not carry (nor name in its code).
REPOSITORY_PATH = re.compile(r"(?<![\w./-])(?:evaluate|baselines|docs)/")


def _code_strings(source: str) -> list[str]:
    """The string constants of a module's code, docstrings left out (they may point to the guides)."""
    tree = ast.parse(source)
    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
        and node.body
        and isinstance(node.body[0], ast.Expr)
        and isinstance(node.body[0].value, ast.Constant)
    }
    return [
        n.value
        for n in ast.walk(tree)
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docstrings
    ]


def test_the_wheel_holds_the_library_and_none_of_the_workshop(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    top = {name.split("/")[0] for name in names}
    assert top == {"crawler_gym", wheel.name.split("-")[0] + "-" + wheel.name.split("-")[1] + ".dist-info"}
    files = [name for name in names if name.startswith("crawler_gym/")]
    # what a user runs: the envs, the protocol, its suites, the training entry and its default configs
    shipped = [
        "envs/crawler_env.py",
        "evaluation/protocol.py",
        "evaluation/cli_leaderboard.py",
        "data/suites/standard.yaml",
        "data/train/ppo.yml",
        "data/train/sac.yml",
        "training/run.py",
        "training/ledger.py",
        "bench/__init__.py",
    ]
    assert [f"crawler_gym/{name}" for name in shipped if f"crawler_gym/{name}" not in files] == []
    # no test fixture, experiment config, board writer, paper study or card writer
    workshop_file = re.compile(
        r"/(experiments|paper|tests?)/|fakes|testing\.py|cards\.py|suite_design|cost_plots|cell_plots|cost_score|robustness\.py"
    )
    workshop = [name for name in files if workshop_file.search(name)]
    assert not workshop, workshop
    sources = {name: zipfile.ZipFile(wheel).read(name).decode() for name in files if name.endswith(".py")}
    assert len(sources) == len(list((REPO / "crawler_gym").rglob("*.py")))
    named = [
        f"{name}: {t!r}" for name, code in sources.items() for t in _code_strings(code) if REPOSITORY_PATH.search(t)
    ]
    assert not named, named
    workshop_import = re.compile(r"^\s*(from|import) (train|evaluate|tests)\b", re.M)
    imports = [name for name, source in sources.items() if workshop_import.search(source)]
    assert not imports, imports


@pytest.mark.slow  # installs the wheel, runs an episode and 512 training steps (~40 s)
def test_a_wheel_installed_elsewhere_runs_eval_train_and_leaderboard(tmp_path: Path, wheel: Path) -> None:
    pytest.importorskip("stable_baselines3")
    site = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
        check=True,
        capture_output=True,
        text=True,
    )
    work = tmp_path / "work"
    work.mkdir()
    suite = tmp_path / "tiny.yaml"  # outside the working directory, which starts empty
    suite.write_text(TINY_SUITE)
    # PYTHONPATH comes before the venv's editable finder, so the wheel's copy is the one imported.
    env = {**os.environ, "PYTHONPATH": str(site), "MPLBACKEND": "Agg"}
    script = str(site / "bin" / "crawler-gym")

    def run(*argv: str) -> str:
        result = subprocess.run([sys.executable, *argv], cwd=work, env=env, capture_output=True, text=True, timeout=600)
        assert result.returncode == 0, (argv, result.stderr[-3000:])
        return result.stdout

    where = run(
        "-c",
        "import crawler_gym; from crawler_gym.evaluation.suites import load_suite; "
        "print(crawler_gym.__file__); print(len(load_suite('smoke')))",
    )
    assert where.splitlines() == [str(site / "crawler_gym" / "__init__.py"), "24"]
    # the main job on its defaults but the suite (one episode) and the cache
    main_job = ["eval", "--policy", "geometric", "--suite", str(suite), "--workers", "1", "--no-progress", "--no-cache"]
    assert "1 episodes" in run(script, *main_job)
    assert (work / "runs" / "eval" / "results" / "geometric__tiny.json").is_file()
    assert sorted(p.name for p in work.iterdir()) == ["runs"]  # nothing else written where it ran
    run(
        script,
        "train",
        "--algo",
        "ppo",
        "--env",
        "CrawlerStep-v0",
        "--timesteps",
        "512",
        "--n-envs",
        "1",
        "--no-progress-bar",
        "--run-dir",
        "runs/ppo",
    )
    assert (work / "runs" / "ppo" / "model.zip").is_file()
    assert "crawler_gym/data/train/ppo.yml" in (work / "runs" / "ppo" / "config.yml").read_text()
    out = run(script, "leaderboard", "runs/eval/results", "--out", "LEADERBOARD.md")
    board = (work / "LEADERBOARD.md").read_text()
    assert "## Suite `tiny`" in board and "| geometric | reference |" in board and board in out
