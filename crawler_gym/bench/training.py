"""Training throughput: the env alone in one process, its training workers, and PPO against them.

In one run, on CrawlerMixed-v0 (random actions for the env cases):

* **one process alone**: ``ppo.yml``'s ``n_envs`` envs stepping in turn in this process, with the
  workers' seeds, so on the same levels (one env alone would time the few levels its windows reach,
  and a step's cost differs by a quarter between families), resets included as in training, the
  ``absolute`` and ``residual`` action modes;
* **the workers**: ``ppo.yml``'s ``n_envs`` envs in ``crawler-gym train``'s layout (a
  :class:`~crawler_gym.training.vec_env.SharedMemoryVecEnv`, one worker process a usable core, several
  envs each), each mode; ``over_one_process``, their rate over one process alone in the same mode;
* **PPO** with each layout of :data:`LAYOUTS` (``ppo.yml``; ``pooled``: ``data/bench/ppo-pooled.yml``,
  the baselines' pooled experiment) and each mode: the layout's model, VecNormalize and callbacks of
  ``train`` (the config's ``callback`` and the crawler metrics; no validation or checkpoints, which run
  every 10k / 50k steps), a ``learn`` of one rollout as warm-up, then ``ROLLOUTS`` rollouts timed with
  their updates. ``over_env``: PPO over its workers' rate in the same mode (what training costs on
  top of stepping); ``over_absolute_env``: residual PPO over the ``absolute`` workers (the reference
  controller's cost too); ``update_share``: the wall time in the gradient updates, when the workers
  wait; ``hours_per_10M_steps``; ``*_cpu``, the same ratios from the CPU seconds of this process and
  the workers a step, which other jobs do not inflate (but which add up the workers' parallel time);
* **scaling**: the ``absolute`` workers' rate with 1 to 4 worker processes (:data:`SCALING_WORKERS`)
  sharing ``ppo.yml``'s envs, over one process alone;
* SAC's training rate (``sac.yml``, absolute actions, its workers): a ``learn`` past
  ``learning_starts`` as warm-up, then ``SAC_STEPS`` env steps timed with their updates;
* the reference controller's ``predict`` as a share of an env step, in this one process.

On a shared machine only ratios of one run mean much; the rows carry them. docs/training.md has runs.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

from crawler_gym.bench.timing import Row, progress

ROLLOUTS = 4  # timed rollouts (n_steps x n_envs env steps each) after a one-rollout warm-up; 2 left +-15 % between runs
# (label, PPO config relative to the package's data folder; None: ppo.yml)
LAYOUTS: tuple[tuple[str, str | None], ...] = (("ppo.yml", None), ("pooled", "bench/ppo-pooled.yml"))
DATA_DIR = Path(__file__).resolve().parents[1] / "data"
MODES = ("absolute", "residual")
SAC_STEPS = 2048  # timed SAC env steps (512 updates at sac.yml's 4 every 8 steps of 2 envs)
SCALING_WORKERS = (1, 2, 3, 4)
WINDOWS = 3  # alternating windows a comparison of two layouts
TEN_MILLION = 10_000_000


def _cpu_s(vec_env: Any) -> float:
    """CPU seconds used so far by this process and the vec env's worker processes (NaN where
    /proc is missing): a busy machine slows the wall clock, not these."""
    total = time.process_time()
    for process in getattr(getattr(vec_env, "unwrapped", vec_env), "processes", []):
        try:
            fields = Path(f"/proc/{process.pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            return math.nan
        total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime + stime
    return total


def _workers_of(vec_env: Any) -> int:
    """Worker processes of a vec env (0: it steps in this process)."""
    return len(getattr(getattr(vec_env, "unwrapped", vec_env), "processes", []))


Mark = tuple[int, float, float]  # a stepper's totals at some moment: env steps, wall seconds, CPU seconds


class Stepper:
    """``n_envs`` envs stepping uniform random actions in ``crawler-gym train``'s layout (``workers``
    processes, default one a usable core; one env steps in this process) or, ``kind="dummy"``, all in
    this process; in windows that :func:`alternate` interleaves with another layout's: on a shared
    machine the load drifts, and side-by-side windows see the same drift."""

    def __init__(
        self,
        env_id: str,
        n_envs: int,
        action_mode: str,
        seed: int = 0,
        workers: int | None = None,
        kind: str = "shared",
    ) -> None:
        import numpy as np

        from crawler_gym.training.run import make_vec_env

        self.env = make_vec_env(env_id, n_envs, seed, {"action_mode": action_mode}, kind, workers=workers)
        self.n_envs, self.workers = n_envs, _workers_of(self.env)
        self.rng = np.random.default_rng(seed)
        self.shape = (n_envs, *self.env.action_space.shape)
        self.steps, self.wall_s, self.cpu_s = 0, 0.0, 0.0
        self.env.reset()
        for _ in range(max(20 // n_envs, 3)):  # warm-up: first resets, caches
            self._step()

    def _step(self) -> None:
        import numpy as np

        self.env.step(self.rng.uniform(-1.0, 1.0, self.shape).astype(np.float32))

    def run(self, seconds: float) -> None:
        """Step for ``seconds`` more (at least one step), adding to the totals."""
        steps, start, cpu = 0, time.perf_counter(), _cpu_s(self.env)
        while (elapsed := time.perf_counter() - start) < seconds or steps == 0:
            self._step()
            steps += self.n_envs
        self.steps += steps
        self.wall_s += elapsed
        self.cpu_s += _cpu_s(self.env) - cpu

    def mark(self) -> Mark:
        return self.steps, self.wall_s, self.cpu_s

    def rate(self, since: Mark = (0, 0.0, 0.0)) -> dict[str, float]:
        """Env steps/s over the windows run since ``since``, the CPU milliseconds of all processes a step."""
        steps, wall_s, cpu_s = (now - then for now, then in zip(self.mark(), since))
        return {
            "steps_per_s": steps / wall_s,
            "cpu_ms_per_step": cpu_s / steps * 1e3,
            "n_envs": float(self.n_envs),
            "workers": float(self.workers),
        }

    def close(self) -> None:
        self.env.close()


def alternate(steppers: list[Stepper], seconds: float, rounds: int = WINDOWS) -> list[dict[str, float]]:
    """Each stepper's rate over ``rounds`` windows of ``seconds / rounds``, taking turns."""
    marks = [stepper.mark() for stepper in steppers]
    for _ in range(rounds):
        for stepper in steppers:
            stepper.run(seconds / rounds)
    return [stepper.rate(mark) for stepper, mark in zip(steppers, marks)]


def env_rate(
    env_id: str, n_envs: int, action_mode: str, seconds: float, seed: int = 0, workers: int | None = None
) -> dict[str, float]:
    """Env steps/s of ``n_envs`` envs in ``crawler-gym train``'s layout stepping uniform random
    actions for ``seconds``, and the CPU milliseconds of all processes a step."""
    stepper = Stepper(env_id, n_envs, action_mode, seed, workers)
    try:
        stepper.run(seconds)
        return stepper.rate()
    finally:
        stepper.close()


def ppo_rate(
    env_id: str, n_envs: int, action_mode: str, seed: int = 0, config: str | Path | None = None, **hyperparams: Any
) -> dict[str, float]:
    """PPO's env steps/s over ``ROLLOUTS`` rollouts and their updates, after a warm-up rollout, with
    the model, normalisation, callbacks and env kwargs of ``config`` (default ``ppo.yml``) and
    ``train``'s worker layout; ``hyperparams`` replace the config's (a test's short rollouts)."""
    from stable_baselines3.common.vec_env import VecNormalize

    from crawler_gym.training.callbacks import CrawlerMetricsCallback
    from crawler_gym.training.config import load_config
    from crawler_gym.training.run import config_callbacks, configure_torch, make_vec_env, new_model

    cfg = load_config("ppo", env_id, config)
    cfg.hyperparams.update(hyperparams)
    configure_torch()
    env = make_vec_env(env_id, n_envs, seed, {**cfg.env_kwargs, "action_mode": action_mode})
    try:
        workers = _workers_of(env)
        if cfg.normalize is not None:
            env = VecNormalize(env, **cfg.normalize)
        model = new_model(cfg, env, seed)
        update_s = [0.0]
        update = model.train

        def timed_update() -> None:
            start = time.perf_counter()
            update()
            update_s[0] += time.perf_counter() - start

        model.train = timed_update  # type: ignore[method-assign]
        rollout = model.n_steps * n_envs
        model.learn(rollout, callback=[CrawlerMetricsCallback(), *config_callbacks(cfg)])
        update_s[0] = 0.0
        start, cpu = time.perf_counter(), _cpu_s(env)
        model.learn(
            ROLLOUTS * rollout,
            callback=[CrawlerMetricsCallback(), *config_callbacks(cfg)],
            reset_num_timesteps=False,
        )
        wall_s, steps = time.perf_counter() - start, ROLLOUTS * rollout
        return {
            "steps_per_s": steps / wall_s,
            "cpu_ms_per_step": (_cpu_s(env) - cpu) / steps * 1e3,
            "timed_steps": float(steps),
            "wall_s": wall_s,
            "update_share": update_s[0] / wall_s,
            "workers": float(workers),
        }
    finally:
        env.close()


def sac_rate(env_id: str, n_envs: int, seed: int = 0, steps: int = SAC_STEPS, **hyperparams: Any) -> dict[str, float]:
    """SAC's env steps/s over ``steps`` env steps with their updates, after warming up past
    ``learning_starts`` (so that every timed step learns); ``hyperparams`` replace the config's."""
    from stable_baselines3.common.vec_env import VecNormalize

    from crawler_gym.training.config import load_config
    from crawler_gym.training.run import config_callbacks, configure_torch, make_vec_env, new_model

    cfg = load_config("sac", env_id)
    cfg.hyperparams.update(hyperparams)
    configure_torch()
    env = make_vec_env(env_id, n_envs, seed, {**cfg.env_kwargs, "action_mode": "absolute"})
    try:
        if cfg.normalize is not None:
            env = VecNormalize(env, **cfg.normalize)
        model = new_model(cfg, env, seed)
        model.learn(int(cfg.hyperparams.get("learning_starts", 100)) + 256, callback=config_callbacks(cfg))
        start, cpu = time.perf_counter(), _cpu_s(env)
        model.learn(steps, callback=config_callbacks(cfg), reset_num_timesteps=False)
        wall_s = time.perf_counter() - start
        return {
            "steps_per_s": steps / wall_s,
            "cpu_ms_per_step": (_cpu_s(env) - cpu) / steps * 1e3,
            "timed_steps": float(steps),
            "wall_s": wall_s,
        }
    finally:
        env.close()


def predict_share(env_id: str, seconds: float) -> dict[str, float]:
    """The reference controller's ``predict`` (one observation) over an ``absolute`` env step, here."""
    from crawler_gym.bench.control import predict_us
    from crawler_gym.bench.envs import env_step_timing

    step_us = env_step_timing(env_id, seconds)["us_per_step"]
    us = predict_us(env_id, seconds)
    return {"us_per_predict": us, "us_per_env_step": step_us, "fraction_of_env_step": us / step_us}


def _default_workers(n_envs: int) -> int:
    """``crawler-gym train``'s worker processes for ``n_envs`` envs (0: one env, stepped in this process)."""
    from crawler_gym.training.vec_env import usable_cores

    return min(usable_cores(), n_envs) if n_envs > 1 else 0


def _layout(n_envs: int, workers: int) -> str:
    if workers == 0:
        return "one process"
    processes = f"{workers} worker{'s' if workers > 1 else ''}"
    return f"{processes} x {n_envs // workers} envs" if n_envs % workers == 0 else f"{processes}, {n_envs} envs"


def section(
    seconds: float,
    env_id: str | None = None,
    n_envs: int | None = None,
    sac: dict[str, Any] | None = None,
    scaling: tuple[int, ...] = SCALING_WORKERS,
    **hyperparams: Any,
) -> list[Row]:
    """The rows; ``env_id``, ``n_envs`` (every layout's), PPO ``hyperparams`` and ``sac`` (SAC's, and
    ``steps``) default to each config's; ``scaling``, the worker counts of the scaling rows.

    Each layout's env rate comes from windows alternating with one process alone (``over_one_process``
    compares side-by-side windows), and PPO's workers alone are timed just before and after it.
    """
    from crawler_gym.training.config import load_config

    import_training_extra()
    env_id = env_id or "CrawlerMixed-v0"
    rows: list[Row] = []
    default_envs = n_envs or load_config("ppo", env_id).n_envs
    alone: dict[str, Stepper] = {}
    layouts: dict[tuple[int, int, str], Stepper] = {}  # (n_envs, workers, mode)

    def workers_alone(envs: int, mode: str, workers: int = 0) -> Stepper:
        """The stepper of ``envs`` envs over ``workers`` (0: train's default), its row the first time."""
        workers = workers or _default_workers(envs)
        if (envs, workers, mode) not in layouts:
            case = f"{env_id} {_layout(envs, workers)}, {mode}: env alone"
            with progress("training", case):
                stepper = layouts[envs, workers, mode] = Stepper(env_id, envs, mode, workers=workers or None)
                one, rate = alternate([alone[mode], stepper], seconds)
            details = {
                **_env_details(rate),
                "one_process": one["steps_per_s"],
                "over_one_process": rate["steps_per_s"] / one["steps_per_s"],
                "over_one_process_cpu": one["cpu_ms_per_step"] / rate["cpu_ms_per_step"],
            }
            rows.append(Row("training", case, rate["steps_per_s"], "env steps/s", details))
        return layouts[envs, workers, mode]

    try:
        for mode in MODES:
            alone[mode] = Stepper(env_id, default_envs, mode, kind="dummy")
            workers_alone(default_envs, mode)
        for label, relative in LAYOUTS:
            config = DATA_DIR / relative if relative else None
            envs = n_envs or load_config("ppo", env_id, config).n_envs
            for mode in MODES:
                rows.append(_ppo_row(env_id, envs, mode, label, config, workers_alone, seconds, hyperparams))
            for key in [k for k in layouts if k[0] != default_envs]:  # done with this layout's workers
                layouts.pop(key).close()
        for workers in (w for w in scaling if w <= default_envs):
            workers_alone(default_envs, "absolute", workers)
            if workers != _default_workers(default_envs):
                layouts.pop((default_envs, workers, "absolute")).close()
        # one process alone, over all its windows (each layout's row has the windows beside it)
        rows[:0] = [
            Row(
                "training",
                f"{env_id} one process, {mode}: env alone",
                stepper.rate()["steps_per_s"],
                "env steps/s",
                _env_details(stepper.rate()),
            )
            for mode, stepper in alone.items()
        ]
    finally:
        for stepper in [*alone.values(), *layouts.values()]:
            stepper.close()
    rows.append(_sac_row(env_id, n_envs or load_config("sac", env_id).n_envs, seconds, sac or {}))
    case = f"{env_id}: reference predict, share of an env step"
    with progress("training", case):
        share = predict_share(env_id, seconds)
    rows.append(Row("training", case, 1e6 / share["us_per_predict"], "calls/s", share))
    return rows


def _ppo_row(
    env_id: str,
    envs: int,
    mode: str,
    label: str,
    config: Path | None,
    workers_alone: Any,
    seconds: float,
    hyperparams: dict[str, Any],
) -> Row:
    """PPO's row: its rate against its workers alone, timed in windows just before and after it."""
    env = workers_alone(envs, mode)
    case = f"{env_id} {_layout(envs, _default_workers(envs))}, {mode}: PPO learn ({label})"
    with progress("training", case):
        before = env.mark()
        env.run(seconds / 2)
        ppo = ppo_rate(env_id, envs, mode, config=config, **hyperparams)
        env.run(seconds / 2)
    beside = env.rate(before)
    rate = ppo.pop("steps_per_s")
    details = {
        "n_envs": float(envs),
        **ppo,
        "env_alone": beside["steps_per_s"],
        "over_env": rate / beside["steps_per_s"],
        "over_env_cpu": beside["cpu_ms_per_step"] / ppo["cpu_ms_per_step"],
        "hours_per_10M_steps": TEN_MILLION / rate / 3600,
    }
    if mode != "absolute":  # against the absolute workers' rate so far (their windows beside one process and PPO)
        absolute = workers_alone(envs, "absolute").rate()
        details["over_absolute_env"] = rate / absolute["steps_per_s"]
        details["over_absolute_env_cpu"] = absolute["cpu_ms_per_step"] / ppo["cpu_ms_per_step"]
    return Row("training", case, rate, "env steps/s", details)


def _sac_row(env_id: str, envs: int, seconds: float, sac: dict[str, Any]) -> Row:
    absolute = env_rate(env_id, envs, "absolute", seconds)
    case = f"{env_id} {_layout(envs, _default_workers(envs))}, absolute: SAC learn"
    with progress("training", case):
        measured = sac_rate(env_id, envs, **sac)
    rate = measured.pop("steps_per_s")
    details = {
        "n_envs": float(envs),
        **measured,
        "env_alone": absolute["steps_per_s"],
        "over_env": rate / absolute["steps_per_s"],
        "over_env_cpu": absolute["cpu_ms_per_step"] / measured["cpu_ms_per_step"],
    }
    return Row("training", case, rate, "env steps/s", details)


def _env_details(rate: dict[str, float]) -> dict[str, float]:
    return {"n_envs": rate["n_envs"], "workers": rate["workers"], "cpu_ms_per_step": rate["cpu_ms_per_step"]}


def import_training_extra() -> None:
    """A one-line error when the training extra (SB3, torch) is missing."""
    from crawler_gym.usage import import_extra

    import_extra("stable_baselines3", "the bench's training section")
