"""Where crawler-gym keeps what it can rebuild (finished episodes): the user's cache folder, never
the current directory or the installed package.

``$CRAWLER_GYM_CACHE`` when set; else the platform's per-user cache folder with ``crawler_gym/``
in it: ``$XDG_CACHE_HOME`` (an absolute path) or ``~/.cache`` on Linux and other Unixes,
``~/Library/Caches`` on macOS, ``%LOCALAPPDATA%`` on Windows. Deleting it loses no result: an
evaluation reruns the episodes it no longer finds.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

CACHE_ENV_VAR = "CRAWLER_GYM_CACHE"


def user_cache_dir() -> Path:
    """The folder of crawler-gym's caches (see the module docstring); not created here."""
    override = os.environ.get(CACHE_ENV_VAR)
    if override:
        return Path(override).expanduser()
    if sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    elif sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    else:
        xdg = os.environ.get("XDG_CACHE_HOME", "")
        base = Path(xdg) if os.path.isabs(xdg) else Path.home() / ".cache"  # the XDG spec ignores a relative one
    return base / "crawler_gym"


def episode_cache_dir() -> Path:
    """Where ``crawler-gym eval`` keeps finished episodes unless given ``--cache-dir``."""
    return user_cache_dir() / "episodes"
