"""Policy specs: what ``crawler-gym eval --policy`` takes, how each is loaded, named and fingerprinted.

* ``geometric``, ``fixed``, ``synced``, ``random``, ``residual-random``: ``crawler_gym.control.make_policy(name, env)``
  (the two random ones seeded with the level seed).
* A Stable-Baselines3 ``.zip`` (the algorithm is read from its ``data``), with the observation
  statistics and env settings beside it: a plain zip, a ``crawler-gym train`` run or an rl-zoo run
  (log or hub layout); :mod:`crawler_gym.evaluation.models` says what each layout gives and what is
  refused before any episode.
* ``package.module:factory``: ``factory(env)`` returns an object with the SB3 ``predict`` call; the
  module is imported with the current folder on ``sys.path``, as ``python -m`` does.

Cache identity (:func:`policy_cache_id`): a name by itself (its code is in the evaluator's code
fingerprint); a zip by the content of the zip and of every file beside it that is used (the
statistics and the settings files read); a factory by the content of its source
(:func:`factory_source_files`).

.. warning:: Loading an SB3 zip or its statistics unpickles Python objects, which can run arbitrary
   code. Only evaluate model files you trust (your own, or ones from a source you trust).
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import os
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from crawler_gym.contract import POLICY_NAMES

# The model files' API, kept importable from here.
from crawler_gym.evaluation.models import (  # noqa: F401
    CHECKPOINT_RE,
    MODEL_ENV_KEYS,
    ModelSetup,
    PolicyError,
    existing_zip,
    files_digest,
    model_env_kwargs,
    model_setup,
    read_settings,
    sb3_algorithm,
    zoo_settings_dir,
)
from crawler_gym.evaluation.results import safe_name
from crawler_gym.usage import import_extra

_FACTORY_RE = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")
_SEED_FOLDER_RE = re.compile(r"^(?:seed|s|run)[-_]?\d+$")
_RUN_SUFFIX_RE = re.compile(r"(?:[-_.](?:seed|s|run)?|seed|run)\d+$")


RANDOM_POLICIES = ("random", "residual-random")  # built-ins seeded with the level seed


# --- specs and names --------------------------------------------------------------------------------


def policy_kind(spec: str) -> str:
    """``"name"``, ``"sb3"`` or ``"factory"``; raises :class:`PolicyError` for anything else."""
    if not isinstance(spec, str) or not spec:
        raise PolicyError(f"a policy spec must be a non-empty string, got {spec!r}")
    if spec in POLICY_NAMES:
        return "name"
    if spec.lower().endswith(".zip") or os.sep in spec or "/" in spec or Path(spec).is_file():
        return "sb3"
    if _FACTORY_RE.match(spec):
        return "factory"
    raise PolicyError(
        f"unknown policy {spec!r}; give one of {list(POLICY_NAMES)}, a path to a Stable-Baselines3 .zip, "
        "or 'package.module:factory' (a callable taking the env)"
    )


def policy_label(spec: str) -> str:
    """Display name of one spec: the name, the factory's name, or for a zip what tells it apart.

    A zip named ``model.zip`` (every ``crawler-gym train`` run), ``best_model.zip`` or a checkpoint
    ``<prefix>_<N>_steps.zip`` is named by its run folder (``runs/ppo-residual-CrawlerMixed-v0-s0``
    -> ``ppo-residual-CrawlerMixed-v0-s0``; ``baselines/ppo/seed0`` -> ``ppo-seed0``), with
    ``-best`` / ``-<N>_steps`` added; an rl-zoo log folder ``<algo>/<env>_<n>/`` gives
    ``<algo>-<env>_<n>``; any other zip its stem.
    """
    kind = policy_kind(spec)
    if kind == "name":
        return spec
    if kind == "factory":
        return spec.rsplit(":", 1)[1]
    path = Path(os.path.abspath(Path(spec).expanduser()))
    stem, folder = path.stem, path.parent
    checkpoint = CHECKPOINT_RE.match(stem)
    suffix = "-best" if stem == "best_model" else f"-{checkpoint['steps']}_steps" if checkpoint else ""
    try:
        zoo = path.is_file() and zoo_settings_dir(path) is not None
    except PolicyError:  # ambiguous: named without it
        zoo = False
    if zoo and folder.parent.name:
        return f"{folder.parent.name}-{folder.name}{suffix}"
    if stem not in ("model", "best_model") and checkpoint is None:
        return stem
    run = folder.parent if folder.name == "checkpoints" else folder
    name = run.name
    if _SEED_FOLDER_RE.match(name) and run.parent.name:
        name = f"{run.parent.name}-{name}"
    return f"{name}{suffix}" if name else stem


def default_policy_name(specs: Sequence[str]) -> str:
    """The name of a policy given as one spec per run: the runs' common label.

    ``runs/ppo-s0/model.zip`` and ``runs/ppo-s1/model.zip`` -> ``ppo`` (a trailing seed or run number
    is dropped when that makes the labels agree); labels that do not agree are joined with ``+``.
    """
    labels = list(dict.fromkeys(policy_label(s) for s in specs))
    if len(labels) == 1:
        return labels[0]
    stems = {_RUN_SUFFIX_RE.sub("", label) for label in labels}
    if len(stems) == 1 and next(iter(stems)):
        return stems.pop()
    return "+".join(labels)


def policy_cache_id(spec: str) -> str:
    """Identity of a policy for the cache (see the module docstring): contents, not paths."""
    kind = policy_kind(spec)
    if kind == "sb3":
        setup = model_setup(spec)
        return safe_name(f"{setup.model.stem}-{setup.digest()}")
    if kind == "factory":
        files = factory_source_files(spec)
        return safe_name(f"{spec}-{files_digest(files)}") if files else safe_name(spec)
    return safe_name(spec)


def factory_source_files(spec: str) -> tuple[Path, ...]:
    """The files whose content identifies a ``module:factory`` policy (in the cache key).

    * a module of a package (``my_pkg.agents:make``): every file under the top-level package's
      folder (``my_pkg/``: code, and data it ships such as weights), but ``__pycache__`` and hidden
      entries;
    * a top-level module file (``my_agent:make``, ``my_agent.py``): that file and the ``.py`` files
      beside it (the helpers it may import), not sub-folders; only the file inside ``site-packages``;
    * a module of crawler_gym itself: its own file (the rest is in the evaluator's code fingerprint);
    * a built-in module: nothing (the name says it all).

    Files read from elsewhere (a path the factory opens) are not covered: keep them in the package.
    """
    module_name = spec.split(":", 1)[0]
    _current_folder_on_path()
    try:
        found = importlib.util.find_spec(module_name)
    except (ImportError, ValueError) as error:
        raise PolicyError(f"cannot import module {module_name!r} of policy {spec!r}: {error}") from None
    if found is None:
        raise PolicyError(
            f"cannot import module {module_name!r} of policy {spec!r}: no module of that name on sys.path (nor in {os.getcwd()})"
        )
    if not found.has_location or not found.origin:
        return ()
    module_file = Path(found.origin).resolve()
    top = module_name.split(".", 1)[0]
    if top == "crawler_gym":
        return (module_file,)
    top_spec = found if top == module_name else importlib.util.find_spec(top)
    locations = list(top_spec.submodule_search_locations or []) if top_spec is not None else []
    if locations:
        files = {
            p.resolve()
            for root in locations
            for p in Path(root).rglob("*")
            if p.is_file() and _is_source(p.relative_to(root))
        }
        return tuple(sorted(files | {module_file}))
    folder = module_file.parent
    if folder.name in ("site-packages", "dist-packages"):
        return (module_file,)
    return tuple(sorted({module_file, *(p.resolve() for p in folder.glob("*.py") if not p.name.startswith("."))}))


def _is_source(relative: Path) -> bool:
    return not any(part == "__pycache__" or part.startswith(".") for part in relative.parts)


# --- SB3 zips -----------------------------------------------------------------------------------------


def policy_env_kwargs(spec: str) -> dict[str, Any]:
    """Env kwargs a policy needs (from the files beside an SB3 zip; empty otherwise)."""
    return model_env_kwargs(spec) if policy_kind(spec) == "sb3" else {}


# --- loading -------------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=4)
def _load_sb3_cached(
    path: str, normalizer_path: str | None, stamp: tuple[tuple[str, int, int], ...]
) -> tuple[Any, Any]:
    """(model, VecNormalize or None); cached per worker so a model loads once, not per episode."""
    del stamp  # part of the cache key only: a replaced zip or statistics file is loaded again
    package, class_name = sb3_algorithm(path)
    if package == "stable_baselines3":  # the train extra; sb3_contrib is the user's to install
        import_extra(package, f"loading the model {path!r}")
    try:
        module = importlib.import_module(package)
        algorithm = getattr(module, class_name)
    except (ImportError, AttributeError) as error:
        raise PolicyError(f"{path!r} was saved by {package}.{class_name}, which cannot be imported: {error}") from None
    try:
        model = algorithm.load(path, device="cpu")
        if os.environ.get("OMP_NUM_THREADS") == "1":
            sys.modules["torch"].set_num_threads(1)
    except Exception as error:  # noqa: BLE001 - SB3 raises many kinds on a damaged file
        raise PolicyError(
            f"cannot load {path!r} with {class_name}.load (corrupt or incompatible file): {error}"
        ) from None
    normalizer = None
    if normalizer_path is not None:
        import pickle

        with open(normalizer_path, "rb") as handle:
            normalizer = pickle.load(handle)  # noqa: S301 - same trust as the model zip (see module doc)
        normalizer.training = False
    return model, normalizer


class SB3Policy:
    """An SB3 model with its observation normalisation, behind the common ``predict`` call."""

    def __init__(self, model: Any, normalizer: Any = None) -> None:
        self.model, self.normalizer = model, normalizer

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs)
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


def _check_spaces(model: Any, env: Any, path: str) -> None:
    for name in ("observation_space", "action_space"):
        ours, theirs = getattr(model, name, None), getattr(env, name)
        if ours is not None and ours != theirs:
            raise PolicyError(
                f"{path!r} was trained with {name} {ours}, but the env has {theirs}; "
                "evaluate it on the env (and action mode / control) it was trained for"
            )


def load_policy(spec: str, env: Any, seed: int | None = None) -> Any:
    """Resolve a policy spec for ``env`` (see the module docstring). ``seed`` seeds ``random``.

    Raises :class:`PolicyError` for an unknown name, a missing or corrupt model file, or a
    factory that cannot be imported or does not return a policy.
    """
    kind = policy_kind(spec)
    if kind == "name":
        from crawler_gym.control import make_policy

        return make_policy(spec, env, seed=seed) if spec in RANDOM_POLICIES else make_policy(spec, env)
    if kind == "sb3":
        setup = model_setup(spec)
        normalizer = str(setup.normalizer.resolve()) if setup.normalizer is not None else None
        model, stats = _load_sb3_cached(str(setup.model.resolve()), normalizer, setup.stamp())
        _check_spaces(model, env, spec)
        return SB3Policy(model, stats)
    module_name, attr = spec.split(":", 1)
    _current_folder_on_path()
    try:
        factory = getattr(importlib.import_module(module_name), attr)
    except ImportError as error:
        raise PolicyError(f"cannot import module {module_name!r} of policy {spec!r}: {error}") from None
    except AttributeError:
        raise PolicyError(f"module {module_name!r} has no attribute {attr!r} (policy {spec!r})") from None
    if not callable(factory):
        raise PolicyError(f"{spec!r} is not callable; a factory takes the env and returns a policy")
    try:
        policy = factory(env)
    except Exception as error:  # noqa: BLE001 - user code
        raise PolicyError(
            f"policy factory {spec!r} failed when called with the env: {type(error).__name__}: {error}"
        ) from error
    if not callable(getattr(policy, "predict", None)):
        raise PolicyError(
            f"{spec!r} returned {type(policy).__name__}, which has no predict(obs, state, episode_start, deterministic)"
        )
    return policy


def _current_folder_on_path() -> None:
    """Find a factory's module in the current folder, as ``python -m`` would (a console script's
    ``sys.path`` starts with its own bin folder instead)."""
    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.insert(0, cwd)
