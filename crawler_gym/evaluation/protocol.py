"""The evaluation protocol: every suite entry in a fresh env, the same loop for every policy.

For each :class:`~crawler_gym.evaluation.suites.SuiteEntry`::

    env = gym.make(entry.env_id, split=suite.split, **EVALUATION_ENV_KWARGS, **entry.env_kwargs, **policy_env_kwargs)
    obs, info = env.reset(seed=entry.level_seed, options=entry.reset_options())
    while not (terminated or truncated):
        action, state = policy.predict(obs, state=state, episode_start=..., deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)

Episodes run in worker processes (``spawn``) or on a Ray cluster (``backend="ray"``, see
:mod:`crawler_gym.evaluation.backends`), so a policy travels as a *spec* string: a built-in name, a
Stable-Baselines3 ``.zip`` (plain, a ``crawler-gym train`` run or an rl-zoo run, with the
normalisation and env settings beside it) or ``package.module:factory``; see
:mod:`crawler_gym.evaluation.policies` for what each takes and refuses.

.. warning:: Loading an SB3 zip unpickles Python objects stored in it, which can run arbitrary code.
   Only evaluate model files you trust (your own, or ones from a source you trust).

Results are cached as one JSON per (policy, suite, entry, run) under ``cache_dir``; a re-run skips
episodes already there. The cache key holds everything that decides an episode: the policy
(:func:`~crawler_gym.evaluation.policies.policy_cache_id`: a model by the content of its zip and of
every file used beside it, a factory by its source files), every field of the suite entry, the
split and the env kwargs the episode is made with, the run, and :func:`code_fingerprint`, a hash
of the code an episode runs (physics, terrain, envs, control, this runner and the policy loader;
see ``EPISODE_CODE``): a changed env or controller never reuses old episodes, while editing a
report, a plot or the leaderboard keeps them.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import json
import os
import socket
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from crawler_gym.contract import ENV_IDS
from crawler_gym.evaluation.backends import EpisodeBackend, make_backend
from crawler_gym.evaluation.fingerprint import EPISODE_CODE, code_fingerprint, source_fingerprint  # noqa: F401
from crawler_gym.evaluation.metrics import EpisodeRecord, EpisodeRecorder, family_of

# The policy specs' API, kept importable from here where it lived first.
from crawler_gym.evaluation.policies import (  # noqa: F401
    PolicyError,
    SB3Policy,
    default_policy_name,
    load_policy,
    model_env_kwargs,
    policy_cache_id,
    policy_env_kwargs,
    policy_kind,
    policy_label,
    sb3_algorithm,
)
from crawler_gym.evaluation.results import atomic_write_text, safe_name
from crawler_gym.evaluation.suites import Suite, SuiteEntry, load_suite


class EvaluationError(RuntimeError):
    """An episode that could not be run (names the suite entry)."""


class EvaluationInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`evaluate`, once the backend has stopped its workers: ``finished`` of
    ``total`` episodes were done (kept in the cache when ``cached``, so a rerun resumes there)."""

    def __init__(self, finished: int, total: int, cached: bool) -> None:
        self.finished, self.total, self.cached = finished, total, cached
        kept = "are cached, rerun to resume" if cached else "are not kept (no cache)"
        super().__init__(f"{finished} of {total} episodes finished {kept}")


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
        raise EvaluationError(
            f"cannot tell the control period of {env}: set metadata['render_fps'] or a control_dt_s attribute"
        )
    return 1.0 / float(fps)


# The episode outcome of the evaluation (benchmark v1), for crawler_gym's own envs: success is the
# goal reached, not tipped over, within the level's time budget of 2 x its course length over the
# commanded speed (the nominal time; the registered fixed limits were 1.2-5.9 x it, by level), and a
# stall does not end the episode: a robot pinned for 8 s that would free itself later is not a failure
# of the policy, so the stall heuristic is off and the stall time is recorded. A suite's or the
# caller's env kwargs override these (the paper's reproduction keeps the stall rule it was run with).
EVALUATION_ENV_KWARGS: dict[str, Any] = {"stuck_time_s": None, "time_budget_factor": 2.0}
# The registered TimeLimit must not cut a budget short: the longest course of the built-in suites
# (7.4 m, a random-block field) takes 37 s at 0.2 m/s, so its budget is 74 s (a corridor with three
# turns of a user's suite about twice that); this cap only guards a runaway episode.
EVALUATION_MAX_EPISODE_STEPS = 10_000  # 500 s at 20 Hz


def episode_env_kwargs(task: EpisodeTask) -> dict[str, Any]:
    """The ``gym.make`` kwargs of a task's episode: the protocol's outcome (crawler_gym's envs only;
    a third-party env gets none of it), the suite entry's, then the caller's and the policy's."""
    entry = task.entry
    own_env = entry.env_id.split(":", 1)[-1] in ENV_IDS
    kwargs: dict[str, Any] = {
        **(EVALUATION_ENV_KWARGS if own_env else {}),
        **entry.env_kwargs,
        **task.env_kwargs,
        "split": task.split,
    }
    if entry.max_episode_steps is not None:
        kwargs["max_episode_steps"] = entry.max_episode_steps
    elif own_env and kwargs.get("time_budget_factor") is not None:
        kwargs["max_episode_steps"] = EVALUATION_MAX_EPISODE_STEPS
    return kwargs


def run_episode(task: EpisodeTask) -> EpisodeRecord:
    """Run one suite entry with one policy in a fresh env and return its record."""
    import gymnasium as gym

    if task.single_thread:
        _limit_threads()
    _import_envs()
    entry = task.entry
    kwargs = episode_env_kwargs(task)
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
            policy=task.policy_name,
            env_id=entry.env_id,
            family=family,
            dt_s=control_dt_s(env),
            difficulty=entry.difficulty,
            level_seed=entry.level_seed,
            suite=task.suite,
            entry_id=entry.entry_id,
            run=task.run,
            cell=entry.cell,
        )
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
        raise EvaluationError(
            f"suite {task.suite!r} entry {entry.entry_id!r} with policy {task.policy_spec!r}: {type(error).__name__}: {error}"
        ) from error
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
        raise EvaluationError(
            f"crawler_gym on {host} (code {here}) is not the driver's (code {driver_code}): install the same version on every node"
        )
    try:
        policy_id = policy_cache_id(task.policy_spec)
    except PolicyError as error:
        raise PolicyError(
            f"on {host}: {error}; every node must see the driver's model files at the same path"
        ) from None
    if policy_id != driver_policy_ids[task.policy_spec]:
        raise PolicyError(
            f"policy {task.policy_spec!r} on {host} ({policy_id}) is not the driver's ({driver_policy_ids[task.policy_spec]}): "
            "every node must see the same model files at the same path"
        )
    return _run_episode_dict(task)


# --- the suite --------------------------------------------------------------------------------------


def _cache_file(cache_dir: Path, cache_id: str, suite: str, task: EpisodeTask) -> Path:
    # what gym.make gets besides the entry's own fields: the env kwargs (the policy's and the caller's) and the split
    made_with = {"env_kwargs": task.env_kwargs, "split": task.split}
    env_part = hashlib.sha256(json.dumps(made_with, sort_keys=True).encode()).hexdigest()[:8]
    name = f"{safe_name(task.entry.entry_id)}__{task.entry.content_hash()}__e{env_part}__r{task.run}.json"
    return cache_dir / cache_id / f"code-{code_fingerprint()}" / safe_name(suite) / name


def _read_cache(path: Path) -> EpisodeRecord | None:
    try:
        return EpisodeRecord.from_dict(json.loads(path.read_text())["record"])
    except (OSError, ValueError, KeyError, TypeError):
        return None  # missing or damaged: run the episode again


def _write_cache(path: Path, record: EpisodeRecord, task: EpisodeTask) -> None:
    # atomic, under a temporary name of its own: two evaluations may share a cache folder
    atomic_write_text(
        path, json.dumps({"policy_spec": task.policy_spec, "entry": task.entry.entry_id, "record": record.to_dict()})
    )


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
        name: the policy's name in the records (default: :func:`~crawler_gym.evaluation.policies.default_policy_name`).
        runs: run ids (training seeds) for the specs, default 0, 1, ...
        env_kwargs: extra ``gym.make`` kwargs for every entry (e.g. ``{"action_mode": "residual"}``);
            for an SB3 zip of a ``crawler-gym train`` or rl-zoo run the model's action mode and
            control (from the files beside it) are used unless given here.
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
    label = name or default_policy_name(specs)
    if n_workers is not None and int(n_workers) < 1:
        raise ValueError(f"n_workers must be >= 1, got {n_workers!r}")
    runner = make_backend(backend, None if n_workers is None else int(n_workers), announce=progress)
    selected = [
        e for e in the_suite.entries if (entries is None or entries(e)) and (env_id is None or e.env_id == env_id)
    ]
    if not selected:
        raise ValueError(
            f"no entries of suite {the_suite.name!r} selected (env_id={env_id!r}); its env ids: {the_suite.env_ids}"
        )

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
                EpisodeTask(
                    spec,
                    label,
                    the_suite.name,
                    the_suite.split,
                    entry,
                    merged,
                    run,
                    len(tasks),
                    single_thread=runner.parallel,
                )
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
        episode = functools.partial(
            _run_episode_elsewhere, driver_code=code_fingerprint(), driver_policy_ids=policy_ids
        )
    bar = _progress_bar(len(tasks), len(results), f"{label} on {the_suite.name}", progress)
    finished = runner.run(episode, [task for task, _ in todo], describe=_describe_task)
    try:
        for task, data in finished:  # as they finish: this process writes the cache and moves the bar
            _finish(results, task, paths[task.index], EpisodeRecord.from_dict(data), bar)
    except KeyboardInterrupt:
        raise EvaluationInterrupted(len(results), len(tasks), cached=cache_root is not None) from None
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


def _finish(
    results: dict[int, EpisodeRecord], task: EpisodeTask, path: Path | None, record: EpisodeRecord, bar: Any
) -> None:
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
