"""User mistakes on the command line: the errors ``crawler-gym`` reports in one line (exit code 2)
and the checks the subcommands make before they start work.

Subcommands raise these (or ``ValueError`` / ``FileNotFoundError``); ``crawler_gym.cli.main`` prints
the message. Anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
from pathlib import Path
from types import ModuleType
from typing import Any

# Optional dependency groups of pyproject.toml: the module a feature imports -> the extra that installs it.
EXTRA_OF_MODULE: dict[str, str] = {
    "matplotlib": "plot",
    "imageio": "plot",
    "stable_baselines3": "train",
    "torch": "train",
    "tensorboard": "train",
    "tqdm": "train",
    "rich": "train",
    "ray": "ray",
    "panda_gym": "bench",
}


class UsageError(Exception):
    """A command called wrongly (a bad option value, an output that cannot be written)."""


class MissingExtraError(UsageError, ImportError):
    """An optional dependency that is not installed; the message names the extra to install."""


def import_extra(module: str, purpose: str) -> ModuleType:
    """Import ``module`` of an optional extra, or raise :class:`MissingExtraError` saying what to install."""
    try:
        return importlib.import_module(module)
    except ImportError as error:
        top = module.split(".")[0]
        if error.name is None or error.name.split(".")[0] != top:
            raise  # the extra is there but broken: a real bug, keep the traceback
        extra = EXTRA_OF_MODULE[top]
        raise MissingExtraError(
            f'{purpose} needs {top}, which is not installed: pip install "crawler-gym[{extra}]"'
        ) from None


def json_object(text: str) -> dict[str, Any]:
    """An argparse ``type``: a JSON object (``'{"height_m": 0.3}'``), else a one-line error."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise argparse.ArgumentTypeError(f"not valid JSON ({error.msg} at column {error.colno}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object ({{...}}), got {text!r}")
    return value


def output_dir(path: str | Path, option: str) -> Path:
    """Create the folder ``path`` names (given as ``option``) or say why it cannot hold outputs."""
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise UsageError(f"{option} {str(path)!r} is not a folder (it, or a folder above it, is a file)") from None
    except PermissionError:
        raise UsageError(f"{option} {str(path)!r} cannot be created: permission denied") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {str(path)!r} is not writable")
    return folder


def writable_dir(path: str | Path, option: str) -> Path:
    """Say why the folder ``path`` names (given as ``option``) could not hold outputs, without creating it.

    Why: a command checks its outputs before its work starts, and one that fails in between must not
    leave an empty folder behind; the writer creates the folder when it has something to write.
    """
    folder = Path(path)
    existing = folder
    while not existing.exists() and existing.parent != existing:  # the nearest folder that is there
        existing = existing.parent
    if not existing.is_dir():
        raise UsageError(f"{option} {str(path)!r} is not a folder (it, or a folder above it, is a file)")
    if not os.access(existing, os.W_OK | os.X_OK):
        problem = "is not writable" if existing == folder else "cannot be created: permission denied"
        raise UsageError(f"{option} {str(path)!r} {problem}")
    return folder


def output_file(path: str | Path, option: str) -> Path:
    """Check that the file ``path`` (given as ``option``) can be written: its folder exists or can be made."""
    file = Path(path)
    if file.is_dir() or str(path).endswith(("/", os.sep)):
        raise UsageError(f"{option} {str(path)!r} is a folder; give a file name")
    output_dir(file.parent, f"the folder of {option}")
    return file
