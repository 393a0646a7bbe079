"""Fixtures of the tests that judge the robot by driving it in the simulator."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from crawler_gym.sim import Simulation


@pytest.fixture(scope="module")
def sim() -> Iterator[Simulation]:
    """One Simulation for each test module that uses it (module scope, as each module had it); its
    tests load their own terrain and reset the robot before they drive."""
    s = Simulation()
    yield s
    s.close()
