"""SB3 model files: which algorithm saved a zip, and what is used beside it (its layout).

* a plain zip: ``<stem>_vecnormalize.pkl`` or ``vecnormalize.pkl`` beside it normalises observations;
* a ``crawler-gym train`` run folder (``args.yml`` / ``config.yml`` beside ``model.zip``, or above
  ``checkpoints/``): the run's ``action_mode`` and ``env_kwargs``, and ``vecnormalize.pkl``;
* rl-zoo: the log folder ``<algo>/<env>_<n>/<env>.zip`` (or ``best_model.zip``,
  ``rl_model_<N>_steps.zip``) with ``<env>/config.yml``, ``args.yml``, ``vecnormalize.pkl``, or the
  hub's flat folder (``config.yml``, ``args.yml``, ``env_kwargs.yml``, ``vec_normalize.pkl`` beside
  the zip). Env kwargs as rl-zoo's ``enjoy`` takes them (``config.yml``'s, replaced by
  ``args.yml``'s, replaced by ``env_kwargs.yml``'s); the statistics when ``normalize`` is set.

Of a model's env kwargs, its interface (:data:`MODEL_ENV_KEYS`) is applied to every suite entry;
the others (reward weights, training noise or randomisation, terrain, difficulty, limits) are the
benchmark's to set, and ignored. Refused, with the file and the reason: an env id that is not a
crawler_gym env, an env kwarg the trained env does not have, rl-zoo's ``env_wrapper``,
``vec_env_wrapper`` or ``frame_stack``, a ``normalize`` without its statistics file, and any YAML
tag but the plain data rl-zoo writes (nothing in a settings file is run; the zip and the
statistics are pickles, loaded only by :mod:`crawler_gym.evaluation.policies`).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
import inspect
import json
import os
import re
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from crawler_gym.contract import ENV_IDS

# Zip-data module of the policy class -> (package, class) of the algorithm that saved it.
_POLICY_MODULE_ALGOS: dict[str, tuple[str, str]] = {
    "stable_baselines3.sac.policies": ("stable_baselines3", "SAC"),
    "stable_baselines3.td3.policies": ("stable_baselines3", "TD3"),
    "stable_baselines3.dqn.policies": ("stable_baselines3", "DQN"),
    "sb3_contrib.tqc.policies": ("sb3_contrib", "TQC"),
    "sb3_contrib.common.recurrent.policies": ("sb3_contrib", "RecurrentPPO"),
    "sb3_contrib.qrdqn.policies": ("sb3_contrib", "QRDQN"),
    "sb3_contrib.crossq.policies": ("sb3_contrib", "CrossQ"),
    "sb3_contrib.trpo.policies": ("sb3_contrib", "TRPO"),
}
# The env settings that are part of a model's interface: what it sees and what its actions mean.
MODEL_ENV_KEYS = ("action_mode", "control", "residual_scale")
# rl-zoo hyperparameters that put something between the env and the model, which is not rebuilt here.
_ZOO_REFUSED = ("env_wrapper", "vec_env_wrapper", "frame_stack")
# SB3's checkpoint names: <prefix>_<N>_steps.zip beside <prefix>_vecnormalize_<N>_steps.pkl
CHECKPOINT_RE = re.compile(r"^(?P<prefix>.+)_(?P<steps>\d+)_steps$")


class PolicyError(ValueError):
    """A policy spec that cannot be resolved or loaded (the message says which and why)."""


def files_digest(files: Sequence[Path]) -> str:
    """Hash of the files' contents and of their names relative to the folder they share (not of where it is)."""
    if not files:
        return ""
    root = Path(os.path.commonpath([p.resolve().parent for p in files]))
    digest = hashlib.sha256()
    for path in files:
        name = path.resolve().relative_to(root).as_posix()
        digest.update(f"{name}\0".encode())
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()[:16]


def existing_zip(spec: str) -> Path:
    path = Path(spec).expanduser()
    if path.is_dir():
        found = sorted(p.name for p in path.glob("*.zip"))
        raise PolicyError(f"{spec!r} is a folder; give the model .zip inside it ({found or 'none there'})")
    if not path.is_file():
        raise PolicyError(f"model file {spec!r} does not exist (an SB3 policy must be a saved .zip)")
    return path


def sb3_algorithm(path: str | Path) -> tuple[str, str]:
    """(package, class name) of the algorithm that saved an SB3 zip, read from its ``data`` entry."""
    path = existing_zip(str(path))
    if not zipfile.is_zipfile(path):
        raise PolicyError(f"model file {str(path)!r} is not a zip archive (corrupt, or not saved by Stable-Baselines3)")
    try:
        with zipfile.ZipFile(path) as archive:
            if "data" not in archive.namelist():
                raise PolicyError(f"model file {str(path)!r} has no 'data' entry: not a Stable-Baselines3 model")
            data = json.loads(archive.read("data").decode("utf-8"))
    except (zipfile.BadZipFile, OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise PolicyError(f"model file {str(path)!r} is corrupt: {error}") from None
    policy_class = data.get("policy_class")
    module = policy_class.get("__module__") if isinstance(policy_class, dict) else None
    if module in _POLICY_MODULE_ALGOS:
        return _POLICY_MODULE_ALGOS[module]
    if module in (
        "stable_baselines3.common.policies",
        "stable_baselines3.ppo.policies",
        "stable_baselines3.a2c.policies",
    ):
        # PPO and A2C share ActorCriticPolicy; only PPO stores a clip range.
        return ("stable_baselines3", "PPO" if "clip_range" in data else "A2C")
    raise PolicyError(
        f"cannot tell which algorithm saved {str(path)!r} (policy class module {module!r}); "
        f"known: PPO, A2C and {sorted(c for _, c in _POLICY_MODULE_ALGOS.values())}"
    )


@dataclass(frozen=True)
class ModelSetup:
    """How an SB3 zip is played: the files used with it and the env kwargs they give."""

    model: Path
    layout: str  # "zip" | "crawler-gym train" | "rl-zoo"
    normalizer: Path | None = None
    settings: tuple[Path, ...] = ()  # the settings files read
    env_kwargs: tuple[tuple[str, Any], ...] = ()  # applied to every suite entry (MODEL_ENV_KEYS only)
    trained_env_id: str | None = None

    @property
    def files(self) -> tuple[Path, ...]:
        return (self.model, *([self.normalizer] if self.normalizer else []), *self.settings)

    def digest(self) -> str:
        """Hash of every file used (the cache key's part for the model)."""
        return files_digest(self.files)

    def stamp(self) -> tuple[tuple[str, int, int], ...]:
        """(path, mtime, size) of every file used: a worker reloads when any of them changed."""
        return tuple((str(p.resolve()), p.stat().st_mtime_ns, p.stat().st_size) for p in self.files)


def model_setup(spec: str | Path) -> ModelSetup:
    """The layout of an SB3 zip and what it takes from the files beside it (see the module docstring).

    Raises :class:`PolicyError` for a missing zip and for a model trained with something the
    evaluator cannot reproduce.
    """
    path = existing_zip(str(spec))
    zoo_dir = zoo_settings_dir(path)
    if zoo_dir is not None or _is_zoo_hub_folder(path.parent):
        return _zoo_setup(path, zoo_dir or path.parent)
    run_dir = next(
        (d for d in _run_dir_candidates(path) if (d / "args.yml").is_file() or (d / "config.yml").is_file()), None
    )
    if run_dir is not None:
        return _train_setup(path, run_dir)
    return ModelSetup(path, "zip", normalizer=_first_file(_normalizer_candidates(path, [path.parent])))


def model_env_kwargs(path: str | Path) -> dict[str, Any]:
    """Env kwargs a model needs (its action mode, control), from the files beside it."""
    return dict(model_setup(path).env_kwargs)


def _run_dir_candidates(path: Path) -> list[Path]:
    # a crawler-gym train checkpoint sits in <run>/checkpoints/, the run's settings one folder up
    return [path.parent, path.parent.parent] if path.parent.name == "checkpoints" else [path.parent]


def _first_file(candidates: Sequence[Path]) -> Path | None:
    return next((c for c in candidates if c.is_file()), None)


def _normalizer_candidates(
    path: Path, folders: Sequence[Path], names: Sequence[str] = ("vecnormalize.pkl",)
) -> list[Path]:
    """A checkpoint's own statistics first (SB3's ``<prefix>_vecnormalize_<N>_steps.pkl``), then the run's."""
    candidates = [path.with_name(f"{path.stem}_vecnormalize.pkl")]
    checkpoint = CHECKPOINT_RE.match(path.stem)
    if checkpoint:
        candidates.insert(0, path.with_name(f"{checkpoint['prefix']}_vecnormalize_{checkpoint['steps']}_steps.pkl"))
    return candidates + [folder / name for folder in folders for name in names]


def _train_setup(path: Path, run_dir: Path) -> ModelSetup:
    config_file, args_file = run_dir / "config.yml", run_dir / "args.yml"
    config = read_settings(config_file) if config_file.is_file() else {}
    args = read_settings(args_file) if args_file.is_file() else {}
    env_kwargs = _mapping(config.get("env_kwargs"), config_file, "env_kwargs")
    env_kwargs.update({k: args[k] for k in MODEL_ENV_KEYS if args.get(k) is not None})
    env_id = args.get("env_id") or config.get("env_id")
    normalizer = _first_file(_normalizer_candidates(path, _run_dir_candidates(path)))
    if config.get("normalize") and normalizer is None:
        raise PolicyError(
            f"{config_file} says the model was trained on normalised observations, but no vecnormalize.pkl is beside {path}"
        )
    settings = tuple(f for f in (config_file, args_file) if f.is_file())
    kwargs = _interface_kwargs(env_kwargs, str(env_id) if env_id else None, (), settings[0])
    return ModelSetup(path, "crawler-gym train", normalizer, settings, kwargs, str(env_id) if env_id else None)


def zoo_settings_dir(path: Path) -> Path | None:
    """rl-zoo's log layout: the one sub-folder beside the zip holding rl-zoo's ``args.yml`` (or, named
    as the zip, its ``config.yml``); a ``crawler-gym train`` run folder beside a zip is not one."""
    folders = [
        d
        for d in sorted(path.parent.iterdir())
        if d.is_dir() and (_is_zoo_args(d / "args.yml") or (d.name == path.stem and (d / "config.yml").is_file()))
    ]
    named = [d for d in folders if d.name == path.stem]
    if named or len(folders) <= 1:
        return (named or folders or [None])[0]
    raise PolicyError(
        f"{path} has several rl-zoo settings folders beside it ({[d.name for d in folders]}); keep the model's only"
    )


def _is_zoo_hub_folder(folder: Path) -> bool:
    """The hub's flat layout: rl-zoo's files beside the zip (its ``args.yml`` names ``env``, ours ``env_id``)."""
    if (folder / "env_kwargs.yml").is_file() or (folder / "vec_normalize.pkl").is_file():
        return True
    return _is_zoo_args(folder / "args.yml")


def _is_zoo_args(args_file: Path) -> bool:
    if not args_file.is_file():
        return False
    args = read_settings(args_file)
    return "env" in args and "env_id" not in args


def _zoo_setup(path: Path, settings_dir: Path) -> ModelSetup:
    config_file, args_file, kwargs_file = (settings_dir / n for n in ("config.yml", "args.yml", "env_kwargs.yml"))
    config = read_settings(config_file) if config_file.is_file() else {}
    args = read_settings(args_file) if args_file.is_file() else {}
    for key in _ZOO_REFUSED:
        if config.get(key):
            raise PolicyError(
                f"{config_file}: {key}={config[key]!r}: the model was trained behind it, and crawler_gym does not "
                "rebuild rl-zoo wrappers or frame stacks; evaluate a model trained without it"
            )
    # as rl-zoo's enjoy: the config's env kwargs, replaced by the command line's (args.yml), replaced by the hub's file
    env_kwargs = _mapping(config.get("env_kwargs"), config_file, "env_kwargs")
    if args.get("env_kwargs") is not None:
        env_kwargs = _mapping(args["env_kwargs"], args_file, "env_kwargs")
    if kwargs_file.is_file():
        from_file = read_settings(kwargs_file)
        env_kwargs = from_file if from_file else env_kwargs
    env_id = args.get("env") or (settings_dir.name if settings_dir != path.parent else None)
    if not env_id:
        raise PolicyError(f"{path}: no rl-zoo args.yml beside it names the env the model was trained on")
    normalize = config.get("normalize", not config_file.is_file())  # no config: statistics beside the model are its own
    names = ("vecnormalize.pkl", "vec_normalize.pkl")
    normalizer = _first_file(_normalizer_candidates(path, [settings_dir], names)) if normalize else None
    if normalize and normalizer is None and config_file.is_file() and _normalizes_obs(normalize, config_file):
        raise PolicyError(f"{config_file}: normalize={normalize!r}, but neither of {list(names)} is in {settings_dir}")
    settings = tuple(f for f in (config_file, args_file, kwargs_file) if f.is_file())
    packages = [str(p) for p in args.get("gym_packages") or []]
    kwargs = _interface_kwargs(env_kwargs, str(env_id), packages, settings[0] if settings else path)
    return ModelSetup(path, "rl-zoo", normalizer, settings, kwargs, str(env_id))


def _normalizes_obs(value: Any, source: Path) -> bool:
    """Whether rl-zoo's ``normalize`` value normalises observations (``true``, or a dict literal)."""
    if isinstance(value, str):
        try:
            value = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            raise PolicyError(f"{source}: normalize={value!r} is neither a bool nor a dict literal") from None
    return bool(value.get("norm_obs", True)) if isinstance(value, dict) else bool(value)


def _mapping(value: Any, source: Path, key: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise PolicyError(f"{source}: {key} is {value!r}; expected a mapping of env kwargs")
    return dict(value)


def _interface_kwargs(
    env_kwargs: dict[str, Any], env_id: str | None, packages: Sequence[str], source: Path
) -> tuple[tuple[str, Any], ...]:
    """The env kwargs a model is scored with: its interface; every kwarg must exist on the trained env."""
    if env_id is not None:
        allowed = _trained_env_parameters(env_id, tuple(packages), source)
        unknown = sorted(set(env_kwargs) - set(allowed))
        if unknown:
            raise PolicyError(
                f"{source}: env kwargs {unknown} are not parameters of {env_id!r}, so its env cannot be rebuilt "
                f"here; its parameters: {list(allowed)}"
            )
    return tuple((k, env_kwargs[k]) for k in MODEL_ENV_KEYS if env_kwargs.get(k) is not None)


# The packages whose envs a model may be scored on, the only ones imported to read an env's
# parameters: crawler_gym's (the protocol tests add the package of their stand-in env).
SCORABLE_ENV_PACKAGES: tuple[str, ...] = ("crawler_gym",)


@functools.lru_cache(maxsize=16)
def _trained_env_parameters(env_id: str, packages: tuple[str, ...], source: Path) -> tuple[str, ...]:
    """Constructor parameters of the crawler_gym env a model was trained on; other envs are refused."""
    import gymnasium as gym

    module, _, name = env_id.rpartition(":")
    importlib.import_module("crawler_gym")
    for package in (*packages, module):
        if package.split(".")[0] in SCORABLE_ENV_PACKAGES:  # registers its ids; no other package is imported here
            importlib.import_module(package)
    spec = gym.registry.get(name)
    entry_point = spec.entry_point if spec is not None else None
    if not isinstance(entry_point, str) or entry_point.split(":")[0].split(".")[0] not in SCORABLE_ENV_PACKAGES:
        raise PolicyError(
            f"{source}: the model was trained on {env_id!r}, which is not a crawler_gym env; it can be scored only on "
            f"what it was trained for. crawler_gym's envs: {list(ENV_IDS)}"
        )
    creator = gym.envs.registration.load_env_creator(entry_point)
    signature = inspect.signature(creator.__init__ if inspect.isclass(creator) else creator)
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(p.name for p in signature.parameters.values() if p.kind in kinds and p.name != "self")


def read_settings(path: Path) -> dict[str, Any]:
    """A settings YAML (ours, or rl-zoo's with its ``OrderedDict`` tags) as plain data; runs nothing."""
    import yaml

    try:
        data = yaml.load(path.read_text(), Loader=_settings_loader())  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as error:
        raise PolicyError(f"{path}: cannot be read as a settings file: {error}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise PolicyError(f"{path}: expected a mapping, got {type(data).__name__}")
    return data


@functools.cache
def _settings_loader() -> type:
    """SafeLoader plus rl-zoo's tags rebuilt as data: ``OrderedDict`` -> dict, tuple -> list, an env name -> str."""
    import yaml

    class SettingsLoader(yaml.SafeLoader):
        pass

    def ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
        if isinstance(node, yaml.SequenceNode):
            args = loader.construct_sequence(node, deep=True)
            return dict(args[0]) if args else {}
        fields = loader.construct_mapping(node, deep=True)
        return {**dict((fields.get("args") or [[]])[0]), **(fields.get("dictitems") or {})}

    def env_name(loader: yaml.SafeLoader, node: yaml.Node) -> str:
        fields = (
            loader.construct_mapping(node, deep=True)
            if isinstance(node, yaml.MappingNode)
            else {"args": loader.construct_sequence(node)}
        )
        return str((fields.get("state") or {}).get("_gym_id") or (fields.get("args") or [""])[0])

    def refuse(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> Any:
        raise yaml.constructor.ConstructorError(
            None, None, f"tag {node.tag!r} would build a Python object; refused", node.start_mark
        )

    SettingsLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", ordered_dict)
    SettingsLoader.add_constructor(
        "tag:yaml.org,2002:python/tuple", lambda loader, node: loader.construct_sequence(node, deep=True)
    )
    SettingsLoader.add_constructor(
        "tag:yaml.org,2002:python/object/new:huggingface_sb3.naming_schemes.EnvironmentName", env_name
    )
    SettingsLoader.add_multi_constructor("tag:yaml.org,2002:python/", refuse)
    return SettingsLoader
