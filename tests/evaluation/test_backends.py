"""Choosing where episodes run, and the mistakes a user can make there: an unknown backend, Ray not
installed, a Ray address that is malformed or that nothing answers. Each is one line before any
episode runs, with nothing left behind. (Episodes on Ray: tests/evaluation/test_ray.py.)"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from crawler_gym.cli import main
from crawler_gym.evaluation import protocol
from crawler_gym.evaluation.backends import LocalPoolBackend, make_backend
from crawler_gym.evaluation.protocol import evaluate
from crawler_gym.evaluation.suites import parse_suite
from crawler_gym.usage import MissingExtraError
from tests.fakes import QUALIFIED_FAKE_ENV_ID

RAISE = "tests.fakes:raise_front_policy"
SUITE = {
    "name": "fake",
    "split": "test",
    "entries": [
        {
            "id": "low",
            "env_id": QUALIFIED_FAKE_ENV_ID,
            "family": "step",
            "difficulty": 0.2,
            "level_seed": 2**31 + 11,
            "terrain": {"height_m": 0.10},
        },
    ],
}


@pytest.fixture
def counted_episodes(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The entries of the episodes run in this process."""
    calls: list[str] = []
    original = protocol.run_episode
    monkeypatch.setattr(protocol, "run_episode", lambda task: calls.append(task.entry.entry_id) or original(task))
    return calls


def _eval_argv(tmp_path: Path, *extra: str) -> list[str]:
    suite_file = tmp_path / "fake.yaml"
    suite_file.write_text(json.dumps(SUITE))  # JSON is YAML
    return [
        "eval",
        "--policy",
        RAISE,
        "--suite",
        str(suite_file),
        "--out",
        str(tmp_path / "out"),
        "--cache-dir",
        str(tmp_path / "cache"),
        "--no-plots",
        "--no-progress",
        *extra,
    ]


def _one_line_error(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("crawler-gym eval: error: "), stderr
    return lines[0]


def test_the_local_backend_is_the_default_and_unknown_names_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], counted_episodes: list[str]
) -> None:
    backend = make_backend("local", None)
    assert isinstance(backend, LocalPoolBackend) and backend.n_workers == max(1, os.cpu_count() or 1)
    assert evaluate(RAISE, parse_suite(SUITE), n_workers=1, progress=False, backend="local")[0].success
    assert counted_episodes == ["low"]  # n_workers=1: in this process
    with pytest.raises(ValueError, match=r"^unknown backend 'foo'; choose one of \['local', 'ray'\]$"):
        evaluate(RAISE, parse_suite(SUITE), progress=False, backend="foo")
    assert main(_eval_argv(tmp_path, "--backend", "foo")) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "--backend" in line and "'foo'" in line and "local" in line and "ray" in line
    assert counted_episodes == ["low"] and not (tmp_path / "out").exists()


def test_a_missing_ray_is_one_line_naming_the_extra(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, counted_episodes: list[str]
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` fails as where it is not installed
    message = 'the ray backend (--backend ray) needs ray, which is not installed: pip install "crawler-gym[ray]"'
    with pytest.raises(MissingExtraError) as caught:
        evaluate(RAISE, parse_suite(SUITE), progress=False, backend="ray")
    assert str(caught.value) == message
    assert main(_eval_argv(tmp_path, "--backend", "ray")) == 2
    assert _one_line_error(capsys.readouterr().err) == f"crawler-gym eval: error: {message}"
    assert counted_episodes == [] and not list((tmp_path / "out").glob("*.json"))


def _eval_on_ray_address(tmp_path: Path, address: str) -> tuple[subprocess.CompletedProcess[str], float]:
    """``crawler-gym eval --backend ray`` in a fresh process (no Ray connection yet) with ``RAY_ADDRESS``."""
    code = "import sys; from crawler_gym.cli import main; sys.exit(main(sys.argv[1:]))"
    env = {**os.environ, "RAY_ADDRESS": address}
    start = time.monotonic()
    result = subprocess.run(
        [sys.executable, "-c", code, *_eval_argv(tmp_path, "--backend", "ray")],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    return result, time.monotonic() - start


def test_a_ray_address_that_nothing_answers_or_that_is_malformed_is_one_line(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    with socket.socket() as probe:  # a port that was free a moment ago: nothing listens there
        probe.bind(("127.0.0.1", 0))
        closed = f"127.0.0.1:{probe.getsockname()[1]}"
    result, seconds = _eval_on_ray_address(tmp_path, closed)
    assert result.returncode == 2, result.stderr[-2000:]
    line = _one_line_error(result.stderr)
    assert f"cannot reach the Ray cluster at '{closed}' (from RAY_ADDRESS)" in line and "ray start --head" in line
    assert seconds < 30  # not ray.init's minutes of retries
    result, _ = _eval_on_ray_address(tmp_path, "head-node-without-port")
    assert result.returncode == 2, result.stderr[-2000:]
    line = _one_line_error(result.stderr)
    assert "'head-node-without-port' (from RAY_ADDRESS) is not host:port" in line and "10.0.0.5:6379" in line
    assert not list((tmp_path / "out").glob("*.json")) and not list((tmp_path / "cache").rglob("*.json"))
