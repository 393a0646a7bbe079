"""The evaluation protocol: every suite entry in a fresh env, the same loop for every policy.

For each :class:`~crawler_gym.evaluation.suites.SuiteEntry`::

    env = gym.make(entry.env_id, split=suite.split, **entry.env_kwargs, **policy_env_kwargs)
    obs, info = env.reset(seed=entry.level_seed, options=entry.reset_options())
    while not (terminated or truncated):
        action, state = policy.predict(obs, state=state, episode_start=..., deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)

Episodes run in worker processes (``spawn``) or on a Ray cluster (``backend="ray"``, see
:mod:`crawler_gym.evaluation.backends`), so a policy travels as a *spec* string:

* ``geometric``, ``fixed``, ``synced``, ``random``: built in the worker by
  ``crawler_gym.control.make_policy(name, env)`` (``random`` seeded with the level seed);
* a path to a Stable-Baselines3 ``.zip``: the algorithm is read from the zip's ``data``; a
  ``vecnormalize.pkl`` beside it (``<stem>_vecnormalize.pkl`` first) normalises observations as
  in training; an ``args.yml`` beside it (a ``crawler-gym train`` run folder) gives the
  ``action_mode`` and ``control`` the env must use;
* ``package.module:factory``: ``factory(env)`` returns an object with the SB3 ``predict`` call; the
  module is imported with the current folder on ``sys.path``, as ``python -m`` does.

.. warning:: Loading an SB3 zip unpickles Python objects stored in it, which can run arbitrary code.
   Only evaluate model files you trust (your own, or ones from a source you trust).

Results are cached as one JSON per (policy, suite, entry, run) under ``cache_dir``; a re-run skips
episodes already there. The cache key holds the policy (model files by content hash), every field
of the entry and :func:`code_fingerprint`, a hash of the code an episode runs (physics, terrain,
envs, control, this runner; see ``EPISODE_CODE``): a changed env or controller never reuses old
episodes, while editing a report, a plot or the leaderboard keeps them.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import json
import os
import re
import socket
import sys
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from crawler_gym.contract import POLICY_NAMES
from crawler_gym.evaluation.backends import EpisodeBackend, make_backend
from crawler_gym.evaluation.leaderboard import safe_name
from crawler_gym.evaluation.metrics import EpisodeRecord, EpisodeRecorder, family_of
from crawler_gym.evaluation.suites import Suite, SuiteEntry, load_suite
from crawler_gym.usage import import_extra

_FACTORY_RE = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")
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
# The env settings a model is tied to (read from a training run's args.yml / config.yml).
_MODEL_ENV_KEYS = ("action_mode", "control", "residual_scale")


class PolicyError(ValueError):
    """A policy spec that cannot be resolved or loaded (the message says which and why)."""


class EvaluationError(RuntimeError):
    """An episode that could not be run (names the suite entry)."""


# --- policy specs ---------------------------------------------------------------------------------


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
    """Short display name: the name, the zip's stem, or the factory's name."""
    kind = policy_kind(spec)
    if kind == "name":
        return spec
    if kind == "sb3":
        return Path(spec).stem
    return spec.rsplit(":", 1)[1]


def policy_cache_id(spec: str) -> str:
    """Identity of a policy for the cache: a model file by its content, not its path."""
    kind = policy_kind(spec)
    if kind == "sb3":
        path = _existing_zip(spec)
        digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
        return safe_name(f"{path.stem}-{digest}")
    return safe_name(spec)


def _existing_zip(spec: str) -> Path:
    path = Path(spec).expanduser()
    if path.is_dir():
        found = sorted(p.name for p in path.glob("*.zip"))
        raise PolicyError(f"{spec!r} is a folder; give the model .zip inside it ({found or 'none there'})")
    if not path.is_file():
        raise PolicyError(f"model file {spec!r} does not exist (an SB3 policy must be a saved .zip)")
    return path


def sb3_algorithm(path: str | Path) -> tuple[str, str]:
    """(package, class name) of the algorithm that saved an SB3 zip, read from its ``data`` entry."""
    path = _existing_zip(str(path))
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
    if module in ("stable_baselines3.common.policies", "stable_baselines3.ppo.policies", "stable_baselines3.a2c.policies"):
        # PPO and A2C share ActorCriticPolicy; only PPO stores a clip range.
        return ("stable_baselines3", "PPO" if "clip_range" in data else "A2C")
    raise PolicyError(
        f"cannot tell which algorithm saved {str(path)!r} (policy class module {module!r}); "
        f"known: PPO, A2C and {sorted(c for _, c in _POLICY_MODULE_ALGOS.values())}"
    )


def model_env_kwargs(path: str | Path) -> dict[str, Any]:
    """Env settings a model needs (action mode, control), from a training run folder beside it."""
    import yaml

    folder = Path(path).parent
    out: dict[str, Any] = {}
    for name, section in (("config.yml", "env_kwargs"), ("args.yml", None)):
        file = folder / name
        if not file.is_file():
            continue
        try:
            data = yaml.safe_load(file.read_text()) or {}
        except yaml.YAMLError:
            continue
        block = data.get(section, {}) if section else data
        if isinstance(block, dict):
            out.update({k: block[k] for k in _MODEL_ENV_KEYS if block.get(k) is not None})
    return out


def _vecnormalize_file(path: Path) -> Path | None:
    candidates = [path.with_name(f"{path.stem}_vecnormalize.pkl"), path.parent / "vecnormalize.pkl"]
    if path.stem.startswith("model_") and path.stem.endswith("_steps"):
        candidates.insert(0, path.parent / f"model_vecnormalize_{path.stem[6:-6]}_steps.pkl")
    return next((c for c in candidates if c.is_file()), None)


@functools.lru_cache(maxsize=4)
def _load_sb3_cached(path: str, mtime_ns: int, size: int) -> tuple[Any, Any]:
    """(model, VecNormalize or None); cached per worker so a model loads once, not per episode."""
    del mtime_ns, size  # part of the cache key only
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
        raise PolicyError(f"cannot load {path!r} with {class_name}.load (corrupt or incompatible file): {error}") from None
    normalizer = None
    stats_file = _vecnormalize_file(Path(path))
    if stats_file is not None:
        import pickle

        with open(stats_file, "rb") as handle:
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

        return make_policy(spec, env, seed=seed) if spec == "random" else make_policy(spec, env)
    if kind == "sb3":
        path = _existing_zip(spec)
        stat = path.stat()
        model, normalizer = _load_sb3_cached(str(path.resolve()), stat.st_mtime_ns, stat.st_size)
        _check_spaces(model, env, spec)
        return SB3Policy(model, normalizer)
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
        raise PolicyError(f"policy factory {spec!r} failed when called with the env: {type(error).__name__}: {error}") from error
    if not callable(getattr(policy, "predict", None)):
        raise PolicyError(f"{spec!r} returned {type(policy).__name__}, which has no predict(obs, state, episode_start, deterministic)")
    return policy


def _current_folder_on_path() -> None:
    """Find a factory's module in the current folder, as ``python -m`` would (a console script's
    ``sys.path`` starts with its own bin folder instead)."""
    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.insert(0, cwd)


def policy_env_kwargs(spec: str) -> dict[str, Any]:
    """Env kwargs a policy needs (from a training run beside an SB3 zip; empty otherwise)."""
    return model_env_kwargs(_existing_zip(spec)) if policy_kind(spec) == "sb3" else {}


# --- one episode ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EpisodeTask:
    """Everything a worker needs to run one entry (picklable)."""

    policy_spec: str
    policy_name: str
    suite: str
    split: str
    entry: SuiteEntry
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    run: int = 0
    index: int = 0
    single_thread: bool = False


def control_dt_s(env: Any) -> float:
    """Simulated seconds per ``step``: the env's ``control_dt_s`` / ``dt``, else 1 / render_fps."""
    unwrapped = getattr(env, "unwrapped", env)
    for name in ("control_dt_s", "dt"):
        value = getattr(unwrapped, name, None)
        if isinstance(value, (int, float)) and value > 0:
            return float(value)
    fps = (getattr(env, "metadata", None) or {}).get("render_fps")
    if not fps:
        raise EvaluationError(f"cannot tell the control period of {env}: set metadata['render_fps'] or a control_dt_s attribute")
    return 1.0 / float(fps)


def run_episode(task: EpisodeTask) -> EpisodeRecord:
    """Run one suite entry with one policy in a fresh env and return its record."""
    import gymnasium as gym

    if task.single_thread:
        _limit_threads()
    _import_envs()
    entry = task.entry
    kwargs: dict[str, Any] = {**entry.env_kwargs, **task.env_kwargs, "split": task.split}
    if entry.max_episode_steps is not None:
        kwargs["max_episode_steps"] = entry.max_episode_steps
    try:
        env = gym.make(entry.env_id, **kwargs)
    except Exception as error:  # noqa: BLE001 - unknown id, bad kwarg, failing constructor: all reported alike
        raise EvaluationError(
            f"suite {task.suite!r} entry {entry.entry_id!r}: cannot make env {entry.env_id!r} with {kwargs}: "
            f"{type(error).__name__}: {error}"
        ) from error
    try:
        policy = load_policy(task.policy_spec, env, seed=entry.level_seed)
        obs, info = env.reset(seed=entry.level_seed, options=entry.reset_options())
        placed = info.get("level_seed")
        if placed is not None and int(placed) != entry.level_seed:
            raise EvaluationError(
                f"suite {task.suite!r} entry {entry.entry_id!r}: asked for level_seed {entry.level_seed}, the env placed {placed}"
            )
        family = entry.family
        if family == "mixed":  # CrawlerMixed draws a family per level and reports it
            family = family_of(entry.env_id, info.get("terrain")) if isinstance(info.get("terrain"), dict) else family
        recorder = EpisodeRecorder(
            policy=task.policy_name, env_id=entry.env_id, family=family, dt_s=control_dt_s(env),
            difficulty=entry.difficulty, level_seed=entry.level_seed, suite=task.suite, entry_id=entry.entry_id, run=task.run,
        )  # fmt: skip
        recorder.reset(obs, info)
        state: Any = None
        episode_start = np.ones((1,), dtype=bool)
        while not recorder.done:
            action, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=True)
            episode_start = np.zeros((1,), dtype=bool)
            obs, reward, terminated, truncated, info = env.step(action)
            recorder.step(obs, float(reward), terminated, truncated, info)
        return recorder.finish()
    except (PolicyError, EvaluationError):
        raise
    except Exception as error:
        raise EvaluationError(f"suite {task.suite!r} entry {entry.entry_id!r} with policy {task.policy_spec!r}: {type(error).__name__}: {error}") from error
    finally:
        env.close()


def _import_envs() -> None:
    """Register the crawler env ids in this process (``import crawler_gym`` does; a spawned worker starts bare)."""
    importlib.import_module("crawler_gym")


def _limit_threads() -> None:
    """One BLAS / torch thread a worker: the workers already use every core."""
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[name] = "1"
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)


def _run_episode_dict(task: EpisodeTask) -> dict[str, Any]:
    return run_episode(task).to_dict()


def _run_episode_elsewhere(task: EpisodeTask, driver_code: str, driver_policy_ids: dict[str, str]) -> dict[str, Any]:
    """:func:`_run_episode_dict` on a cluster's machine, refused where its code or model file is not the
    driver's: the driver caches the record under its own code fingerprint and policy id."""
    here, host = code_fingerprint(), socket.gethostname()
    if here != driver_code:
        raise EvaluationError(f"crawler_gym on {host} (code {here}) is not the driver's (code {driver_code}): install the same version on every node")
    try:
        policy_id = policy_cache_id(task.policy_spec)
    except PolicyError as error:
        raise PolicyError(f"on {host}: {error}; every node must see the driver's model files at the same path") from None
    if policy_id != driver_policy_ids[task.policy_spec]:
        raise PolicyError(f"policy {task.policy_spec!r} on {host} ({policy_id}) is not the driver's ({driver_policy_ids[task.policy_spec]}): "
                          "every node must see the same model files at the same path")  # fmt: skip
    return _run_episode_dict(task)


# --- the suite --------------------------------------------------------------------------------------


# The code that decides what an episode does, relative to the package: the robot, physics, terrain,
# envs and controllers; the top-level modules (the contract and the env registration; all of them, so
# that a new one is never missed); the runner and its records; and the ``module:factory`` policies
# cached by their name (the paper's variants, the protocol tests' stand-in env). Reports, figures, the
# leaderboard and the command lines are left out: rewording the paper's report reuses cached episodes.
EPISODE_CODE: tuple[str, ...] = (
    "robot", "sim", "terrain", "envs", "control", "*.py",
    "evaluation/protocol.py", "evaluation/metrics.py", "evaluation/suites.py", "evaluation/testing.py",
    "paper/variants.py",
)  # fmt: skip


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
            raise RuntimeError(f"EPISODE_CODE entry {pattern!r} matches no source under {root}: update the list in {__name__}")
        files.update(matched)
    digest = hashlib.sha256()
    for path in sorted(files):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def _cache_file(cache_dir: Path, cache_id: str, suite: str, task: EpisodeTask) -> Path:
    env_part = hashlib.sha256(json.dumps(task.env_kwargs, sort_keys=True).encode()).hexdigest()[:8]
    name = f"{safe_name(task.entry.entry_id)}__{task.entry.content_hash()}__e{env_part}__r{task.run}.json"
    return cache_dir / cache_id / f"code-{code_fingerprint()}" / safe_name(suite) / name


def _read_cache(path: Path) -> EpisodeRecord | None:
    try:
        return EpisodeRecord.from_dict(json.loads(path.read_text())["record"])
    except (OSError, ValueError, KeyError, TypeError):
        return None  # missing or damaged: run the episode again


def _write_cache(path: Path, record: EpisodeRecord, task: EpisodeTask) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps({"policy_spec": task.policy_spec, "entry": task.entry.entry_id, "record": record.to_dict()}))
    tmp.replace(path)


def evaluate(
    policy: str | Sequence[str],
    suite: str | Path | Suite,
    *,
    n_workers: int | None = None,
    cache_dir: str | Path | None = None,
    progress: bool = True,
    name: str | None = None,
    runs: Sequence[int] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    env_id: str | None = None,
    entries: Callable[[SuiteEntry], bool] | None = None,
    backend: str | EpisodeBackend = "local",
) -> list[EpisodeRecord]:
    """Evaluate a policy (or several runs of one) on every entry of a suite.

    Args:
        policy: a policy spec, or one spec per run (e.g. one SB3 zip per training seed).
        suite: a built-in suite name, a YAML path, or a :class:`Suite`.
        n_workers: worker processes (``spawn``); 1 runs in this process. Default: the cores. With
            ``backend="ray"``: the episodes in flight at once (default: no cap).
        cache_dir: where finished episodes are kept (one JSON each); ``None`` disables the cache.
        progress: show a tqdm progress bar.
        name: the policy's name in the records (default: the first spec's label).
        runs: run ids (training seeds) for the specs, default 0, 1, ...
        env_kwargs: extra ``gym.make`` kwargs for every entry (e.g. ``{"action_mode": "residual"}``);
            for an SB3 zip from a ``crawler-gym train`` run folder the run's action mode and control
            are used unless given here.
        env_id: evaluate only the suite's entries of this env id.
        entries: optional filter on the suite's entries.
        backend: where episodes run: ``"local"`` (this machine's processes), ``"ray"`` (a Ray cluster:
            ``RAY_ADDRESS``, else a local Ray instance) or an :class:`EpisodeBackend`. This process
            reads and writes the cache either way, and the records are the same.

    Returns the records in suite order (runs after one another).
    """
    specs = [policy] if isinstance(policy, str) else list(policy)
    if not specs:
        raise PolicyError("no policy given")
    run_ids = list(runs) if runs is not None else list(range(len(specs)))
    if len(run_ids) != len(specs) or len(set(run_ids)) != len(run_ids):
        raise ValueError(f"runs must give one distinct id per policy spec; got {run_ids} for {len(specs)} specs")
    the_suite = suite if isinstance(suite, Suite) else load_suite(suite)
    label = name or policy_label(specs[0])
    if n_workers is not None and int(n_workers) < 1:
        raise ValueError(f"n_workers must be >= 1, got {n_workers!r}")
    runner = make_backend(backend, None if n_workers is None else int(n_workers), announce=progress)
    selected = [e for e in the_suite.entries if (entries is None or entries(e)) and (env_id is None or e.env_id == env_id)]
    if not selected:
        raise ValueError(f"no entries of suite {the_suite.name!r} selected (env_id={env_id!r}); its env ids: {the_suite.env_ids}")

    tasks: list[EpisodeTask] = []
    cache_ids: list[str] = []
    for spec, run in zip(specs, run_ids):
        kind = policy_kind(spec)
        if kind == "sb3":
            sb3_algorithm(spec)  # fail now, in the parent, on a missing or corrupt file
        merged = {**policy_env_kwargs(spec), **dict(env_kwargs or {})}
        cache_id = policy_cache_id(spec)
        for entry in selected:
            tasks.append(
                EpisodeTask(spec, label, the_suite.name, the_suite.split, entry, merged, run, len(tasks), single_thread=runner.parallel)
            )
            cache_ids.append(cache_id)

    results: dict[int, EpisodeRecord] = {}
    todo: list[tuple[EpisodeTask, Path | None]] = []
    cache_root = Path(cache_dir) if cache_dir is not None else None
    for task, cache_id in zip(tasks, cache_ids):
        path = _cache_file(cache_root, cache_id, the_suite.name, task) if cache_root is not None else None
        cached = _read_cache(path) if path is not None and path.is_file() else None
        if cached is not None:
            results[task.index] = _relabel(cached, label)
        else:
            todo.append((task, path))

    paths = {task.index: path for task, path in todo}
    episode: Callable[[EpisodeTask], dict[str, Any]] = _run_episode_dict
    if runner.remote:
        policy_ids = {task.policy_spec: cache_id for task, cache_id in zip(tasks, cache_ids)}
        episode = functools.partial(_run_episode_elsewhere, driver_code=code_fingerprint(), driver_policy_ids=policy_ids)
    bar = _progress_bar(len(tasks), len(results), f"{label} on {the_suite.name}", progress)
    finished = runner.run(episode, [task for task, _ in todo], describe=_describe_task)
    try:
        for task, data in finished:  # as they finish: this process writes the cache and moves the bar
            _finish(results, task, paths[task.index], EpisodeRecord.from_dict(data), bar)
    finally:
        finished.close()  # on an error: cancels the episodes not yet finished
        if bar is not None:
            bar.close()
    return [results[i] for i in sorted(results)]


def _describe_task(task: EpisodeTask) -> str:
    return f"suite {task.suite!r} entry {task.entry.entry_id!r} (run {task.run}) with policy {task.policy_spec!r}"


def _relabel(record: EpisodeRecord, name: str) -> EpisodeRecord:
    if record.policy == name:
        return record
    data = record.to_dict()
    data["policy"] = name
    return EpisodeRecord.from_dict(data)


def _finish(results: dict[int, EpisodeRecord], task: EpisodeTask, path: Path | None, record: EpisodeRecord, bar: Any) -> None:
    results[task.index] = record
    if path is not None:
        _write_cache(path, record, task)
    if bar is not None:
        bar.update(1)
        bar.set_postfix_str(f"success {sum(r.success for r in results.values())}/{len(results)}", refresh=False)


def _progress_bar(total: int, done: int, description: str, enabled: bool) -> Any:
    if not enabled:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, initial=done, desc=description, unit="ep", dynamic_ncols=True)
