"""Hyperparameter files: ``<algo>.yml``, keyed by env id with a ``default`` entry (rl-zoo format).

The built-in ones are package data (``crawler_gym/data/train/ppo.yml``, ``sac.yml``); the same file
is read by ``python -m rl_zoo3.train --conf-file crawler_gym/data/train/ppo.yml``. Keys are the zoo's
own (``n_timesteps``, ``policy``, ``n_envs``, ``normalize``, ``policy_kwargs``, ``env_kwargs``,
``env_wrapper``: training-only wrappers of :mod:`crawler_gym.training.wrappers`; ``callback``: training
callbacks of :data:`TRAINING_CALLBACKS`) and the algorithm's constructor arguments; anything else is an
error naming the key and what is allowed.
"""

from __future__ import annotations

import ast
import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from crawler_gym.training.wrappers import TRAINING_WRAPPERS
from crawler_gym.usage import import_extra

ALGORITHMS = ("ppo", "sac")
ZOO_KEYS = ("n_timesteps", "policy", "n_envs", "normalize", "policy_kwargs", "env_kwargs", "env_wrapper", "callback")
# The callbacks a config's ``callback`` may name (rl-zoo's key: rl_zoo3.train builds them too).
TRAINING_CALLBACKS = ("crawler_gym.training.callbacks.UpdateThreadsCallback",)
# Package data, so that an installed wheel finds them as well as a checkout.
DEFAULT_CONFIG_DIR = Path(__file__).resolve().parent.parent / "data" / "train"


@dataclass
class TrainConfig:
    algo: str
    env_id: str
    n_timesteps: int
    policy: str
    n_envs: int
    normalize: dict[str, Any] | None
    policy_kwargs: dict[str, Any]
    env_kwargs: dict[str, Any]
    env_wrapper: list[tuple[str, dict[str, Any]]] = field(
        default_factory=list
    )  # (import path, kwargs), innermost first
    callback: list[tuple[str, dict[str, Any]]] = field(default_factory=list)  # (import path, kwargs)
    hyperparams: dict[str, Any] = field(default_factory=dict)
    source: str = ""


def algorithm_class(algo: str):
    if algo not in ALGORITHMS:
        raise ValueError(f"--algo {algo!r} is not one of {ALGORITHMS}")
    stable_baselines3 = import_extra("stable_baselines3", "training")
    return getattr(stable_baselines3, algo.upper())


def load_config(algo: str, env_id: str, path: str | Path | None = None) -> TrainConfig:
    """Read the entry for ``env_id`` (or ``default``) from the algorithm's YAML file and validate it."""
    cls = algorithm_class(algo)
    path = Path(path) if path is not None else DEFAULT_CONFIG_DIR / f"{algo}.yml"
    if not path.is_file():
        raise FileNotFoundError(f"no hyperparameter file at {path}")
    try:
        table = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: not valid YAML: {error}") from None
    if not isinstance(table, dict):
        raise ValueError(f"{path}: the top level must map env ids to hyperparameters")
    entry = table.get(env_id, table.get("default"))
    if entry is None:
        raise ValueError(f"{path} has neither an entry for {env_id!r} nor a 'default' entry")
    return parse_entry(cls, algo, env_id, dict(entry), source=f"{path}:{env_id if env_id in table else 'default'}")


def parse_entry(cls, algo: str, env_id: str, entry: dict[str, Any], source: str = "") -> TrainConfig:
    allowed_hyper = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env", "policy_kwargs"}
    unknown = sorted(set(entry) - set(ZOO_KEYS) - allowed_hyper)
    if unknown:
        raise ValueError(
            f"{source}: unknown key(s) {unknown} for {algo}; allowed: {sorted(set(ZOO_KEYS) | allowed_hyper)}"
        )
    n_timesteps = _positive_int(entry.pop("n_timesteps", 100_000), "n_timesteps", source)
    n_envs = _positive_int(entry.pop("n_envs", 1), "n_envs", source)
    policy = entry.pop("policy", "MultiInputPolicy")
    if policy != "MultiInputPolicy":
        raise ValueError(f"{source}: policy={policy!r}; the crawler's Dict observation needs 'MultiInputPolicy'")
    return TrainConfig(
        algo=algo,
        env_id=env_id,
        n_timesteps=n_timesteps,
        policy=policy,
        n_envs=n_envs,
        normalize=_parse_normalize(entry.pop("normalize", False), source),
        policy_kwargs=_parse_policy_kwargs(entry.pop("policy_kwargs", {}), source),
        env_kwargs=dict(entry.pop("env_kwargs", {}) or {}),
        env_wrapper=parse_env_wrapper(entry.pop("env_wrapper", None), source),
        callback=parse_callback(entry.pop("callback", None), source),
        hyperparams=entry,
        source=source,
    )


def _positive_int(value: Any, name: str, source: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 1 or int(value) != value:
        raise ValueError(f"{source}: {name}={value!r} must be a positive integer")
    return int(value)


def _parse_normalize(value: Any, source: str) -> dict[str, Any] | None:
    """rl-zoo accepts ``true`` or a dict literal string of VecNormalize arguments."""
    if value is False or value is None:
        return None
    if value is True:
        return {"norm_obs": True, "norm_reward": True}
    try:
        parsed = ast.literal_eval(value) if isinstance(value, str) else value
    except (ValueError, SyntaxError) as err:
        raise ValueError(f"{source}: normalize={value!r} is neither a bool nor a dict literal") from err
    if not isinstance(parsed, dict):
        raise ValueError(f"{source}: normalize={value!r} is neither a bool nor a dict literal")
    return parsed


def _parse_policy_kwargs(value: Any, source: str) -> dict[str, Any]:
    """rl-zoo writes policy_kwargs as a Python expression; evaluate it with only ``dict`` and ``nn`` in scope."""
    if isinstance(value, dict):
        _check_extractor(value, source)
        return value
    import torch.nn as nn

    try:
        parsed = eval(value, {"__builtins__": {}, "dict": dict, "nn": nn}, {})  # noqa: S307 (restricted scope)
    except Exception as err:  # noqa: BLE001 - any failure is a config error
        raise ValueError(f"{source}: policy_kwargs={value!r} could not be read: {err}") from err
    if not isinstance(parsed, dict):
        raise ValueError(f"{source}: policy_kwargs={value!r} must evaluate to a dict")
    _check_extractor(parsed, source)
    return parsed


def _check_extractor(policy_kwargs: dict[str, Any], source: str) -> None:
    """A ``features_extractor_class`` given by name must be one of :data:`~.extractors.EXTRACTORS`,
    and its ``features_extractor_kwargs`` arguments of it: refused here, not deep inside SB3."""
    name = policy_kwargs.get("features_extractor_class")
    if not isinstance(name, str):
        return  # absent (SB3's default), or a class given by a Python caller
    from crawler_gym.training.extractors import EXTRACTORS

    if name not in EXTRACTORS:
        raise ValueError(
            f"{source}: policy_kwargs features_extractor_class={name!r} is not one of {sorted(EXTRACTORS)}"
        )
    kwargs = policy_kwargs.get("features_extractor_kwargs", {})
    if not isinstance(kwargs, dict):
        raise ValueError(f"{source}: policy_kwargs features_extractor_kwargs={kwargs!r} must be a dict")
    unknown, allowed = _unknown_arguments(EXTRACTORS[name], kwargs, first="observation_space")
    if unknown:
        raise ValueError(
            f"{source}: features_extractor_kwargs {unknown} are not arguments of {name}; allowed: {allowed}"
        )


def _unknown_arguments(cls: type, kwargs: dict[str, Any], first: str) -> tuple[list[str], list[str]]:
    """The keys of ``kwargs`` that ``cls``'s constructor does not take, and those it does (both sorted),
    leaving out ``self`` and its ``first`` argument, which the caller passes itself."""
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", first}
    return sorted(set(kwargs) - allowed), sorted(allowed)


def parse_env_wrapper(value: Any, source: str) -> list[tuple[str, dict[str, Any]]]:
    """rl-zoo's ``env_wrapper``: a path, or a list of paths and ``{path: kwargs}`` maps, each one of
    :data:`TRAINING_WRAPPERS` with keyword arguments of its constructor. Returns ``[(path, kwargs)]``."""
    return _parse_classes(value, "env_wrapper", TRAINING_WRAPPERS, "env", source)


def parse_callback(value: Any, source: str) -> list[tuple[str, dict[str, Any]]]:
    """rl-zoo's ``callback``, in ``env_wrapper``'s form, each one of :data:`TRAINING_CALLBACKS`."""
    if value is None:
        return []
    from crawler_gym.training import callbacks

    classes = {path: getattr(callbacks, path.rsplit(".", 1)[1]) for path in TRAINING_CALLBACKS}
    return _parse_classes(value, "callback", classes, "self", source)


def _parse_classes(
    value: Any, key: str, classes: dict[str, type], first: str, source: str
) -> list[tuple[str, dict[str, Any]]]:
    if value is None:
        return []
    entries = value if isinstance(value, list) else [value]
    parsed = []
    for entry in entries:
        if isinstance(entry, str):
            path, kwargs = entry, {}
        elif isinstance(entry, dict) and len(entry) == 1:
            ((path, kwargs),) = entry.items()
            kwargs = {} if kwargs is None else kwargs
        else:
            raise ValueError(f"{source}: {key} entry {entry!r} must be a class path or a one-key map {{path: kwargs}}")
        if path not in classes:
            raise ValueError(f"{source}: {key} {path!r} is not one of {sorted(classes)}")
        if not isinstance(kwargs, dict):
            raise ValueError(f"{source}: {key} {path} arguments {kwargs!r} must be a map")
        unknown, allowed = _unknown_arguments(classes[path], kwargs, first=first)
        if unknown:
            raise ValueError(f"{source}: {key} {path} has no argument(s) {unknown}; allowed: {allowed}")
        parsed.append((path, dict(kwargs)))
    return parsed


def resolve_policy_kwargs(policy_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The policy_kwargs for SB3: a features extractor named in the YAML replaced by its class.

    Why names: the config is YAML that ``config.yml`` of a run folder repeats, and a class does not
    survive that; SB3 needs the class, and saves it with the model (so a model loads wherever
    ``crawler_gym`` imports). rl-zoo evaluates policy_kwargs itself and passes a name through, so a
    config that names an extractor is for ``crawler-gym train`` only.
    """
    name = policy_kwargs.get("features_extractor_class")
    if not isinstance(name, str):
        return dict(policy_kwargs)
    from crawler_gym.training.extractors import EXTRACTORS

    _check_extractor(policy_kwargs, "policy_kwargs")
    return {**policy_kwargs, "features_extractor_class": EXTRACTORS[name]}
