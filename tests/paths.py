"""Where the tests find the repository and their data, whatever folder a test module sits in."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
TEST_DATA = REPO_ROOT / "tests" / "data"


def with_repo_on_path(environ: dict[str, str] | None = None) -> dict[str, str]:
    """A subprocess's environment in which ``tests`` (the fake env's package) imports as it does here.

    pytest puts the repository root on its own ``sys.path`` (pyproject's ``pythonpath``), not on a
    child's: a command that names ``tests.fakes`` (rl-zoo's ``--gym-packages``) needs it in PYTHONPATH.
    """
    env = dict(os.environ if environ is None else environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO_ROOT), env.get("PYTHONPATH", "")) if p)
    return env
