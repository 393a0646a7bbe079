"""Fixtures shared by the test modules."""

from __future__ import annotations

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
