"""The code fingerprint: a hash of the code that decides what an episode does.

It keys the episode cache (:mod:`crawler_gym.evaluation.protocol`) and is stored in every results
file (:mod:`crawler_gym.evaluation.results`), so that the leaderboard can tell whether its rows ran
the same code. It imports nothing of the evaluation package, which both of those use.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

# The code that decides what an episode does, relative to the package: the robot, physics, terrain,
# envs and controllers; the top-level modules (the contract and the env registration; all of them, so
# that a new one is never missed); the runner, its records and the policy loaders; and the
# ``module:factory`` policies of crawler_gym live in ``control`` (its variants). Only library code:
# a policy from outside the package (a paper variant, a test's stand-in env) is keyed by its own
# files (:func:`crawler_gym.evaluation.policies.policy_cache_id`). Reports, figures, the leaderboard
# and the command lines are left out: rewording a report reuses cached episodes.
EPISODE_CODE: tuple[str, ...] = (
    "robot",
    "sim",
    "terrain",
    "envs",
    "control",
    "*.py",
    "evaluation/protocol.py",
    "evaluation/policies.py",
    "evaluation/models.py",
    "evaluation/metrics.py",
    "evaluation/suites.py",
    "evaluation/fingerprint.py",
)


@functools.cache
def code_fingerprint() -> str:
    """Hash of the code that decides an episode (:data:`EPISODE_CODE`): episodes cached under another
    version of it are not reused.

    Why: a built-in policy (``geometric``) is cached by its name, and a residual agent's actions go
    through the controller, so a changed controller, simulator or env must never meet episodes that
    older code produced. Any change to that code invalidates the cache (it is a resume aid, not an archive).
    """
    return source_fingerprint(Path(__file__).resolve().parents[1])


def source_fingerprint(package_root: str | Path) -> str:
    """:func:`code_fingerprint` of the package tree at ``package_root``, not cached (the tests hash edited copies)."""
    root = Path(package_root)
    files: set[Path] = set()
    for pattern in EPISODE_CODE:
        folder = root / pattern
        matched = list(folder.rglob("*.py")) if folder.is_dir() else list(root.glob(pattern))
        if not matched:
            raise RuntimeError(
                f"EPISODE_CODE entry {pattern!r} matches no source under {root}: update the list in {__name__}"
            )
        files.update(matched)
    digest = hashlib.sha256()
    for path in sorted(files):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]
