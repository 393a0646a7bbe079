"""Fixtures shared by the test modules."""

from __future__ import annotations

import os

import pytest

from crawler_gym.evaluation import protocol


@pytest.fixture
def episode_calls(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The entry ids of the episodes the evaluator runs in this process, in order (cached ones are
    not run, so not listed); the list may be cleared between evaluations."""
    calls: list[str] = []
    original = protocol.run_episode

    def counting(task: protocol.EpisodeTask):
        calls.append(task.entry.entry_id)
        return original(task)

    monkeypatch.setattr(protocol, "run_episode", counting)
    return calls


@pytest.fixture(autouse=True, scope="session")
def _user_cache_in_a_temporary_folder(tmp_path_factory: pytest.TempPathFactory):
    """No test writes into the real user cache folder (``crawler-gym eval`` caches there by default);
    set in os.environ, so the commands the tests start in subprocesses inherit it."""
    from crawler_gym.evaluation.user_cache import CACHE_ENV_VAR

    previous = os.environ.get(CACHE_ENV_VAR)
    os.environ[CACHE_ENV_VAR] = str(tmp_path_factory.mktemp("user_cache"))
    yield
    if previous is None:
        os.environ.pop(CACHE_ENV_VAR, None)
    else:
        os.environ[CACHE_ENV_VAR] = previous
