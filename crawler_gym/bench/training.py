"""Training throughput: how close PPO trains to the rate at which its env workers can step.

In one run, for each training layout of :data:`LAYOUTS` (``ppo.yml``: the raw map into the MLP, 2
workers; ``pooled``: ``data/bench/ppo-pooled.yml``, the baselines' pooled experiment, the map pooled by ``HeightmapPool``
and left unnormalised, 4 workers of half the rollout each) on CrawlerMixed-v0:

* the env's own rate with that layout's number of workers (spawned SubprocVecEnv, as ``crawler-gym
  train`` makes them) stepping random actions, ``absolute`` and ``residual`` action modes;
* PPO's training rate with the same workers, each mode: the layout's model, VecNormalize and
  TensorBoard-free callbacks of ``train`` (the crawler metrics; no validation or checkpoints, which
  run every 10k / 50k steps), a ``learn`` of one rollout as warm-up, then ``ROLLOUTS`` rollouts timed
  with their updates;
* the ratios: ``over_env``, PPO over the env's rate in the same mode and number of workers (what
  training costs on top of stepping), and ``over_absolute_env``, residual PPO over the ``absolute``
  env (what the reference controller costs too); ``*_cpu`` the same from the CPU seconds of this
  process and the workers a step, which other jobs do not inflate (but which add up the workers'
  parallel time);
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


def env_rate(env_id: str, n_envs: int, action_mode: str, seconds: float, seed: int = 0) -> dict[str, float]:
    """Env steps/s of ``n_envs`` worker processes stepping uniform random actions for ``seconds``,
    and the CPU milliseconds of all processes a step."""
    import numpy as np

    from crawler_gym.training.run import make_vec_env

    env = make_vec_env(env_id, n_envs, seed, {"action_mode": action_mode})
    try:
        rng = np.random.default_rng(seed)
        shape = (n_envs, *env.action_space.shape)
        env.reset()
        for _ in range(20):  # warm-up: first resets, caches
            env.step(rng.uniform(-1.0, 1.0, shape).astype(np.float32))
        steps, start, cpu = 0, time.perf_counter(), _cpu_s(env)
        while (elapsed := time.perf_counter() - start) < seconds:
            env.step(rng.uniform(-1.0, 1.0, shape).astype(np.float32))
            steps += n_envs
        return {"steps_per_s": steps / elapsed, "cpu_ms_per_step": (_cpu_s(env) - cpu) / steps * 1e3}
    finally:
        env.close()


def ppo_rate(
    env_id: str, n_envs: int, action_mode: str, seed: int = 0, config: str | Path | None = None, **hyperparams: Any
) -> dict[str, float]:
    """PPO's env steps/s over ``ROLLOUTS`` rollouts and their updates, after a warm-up rollout, with
    the model, normalisation and env kwargs of ``config`` (default ``ppo.yml``); ``hyperparams``
    replace the config's (a test's short rollouts)."""
    from stable_baselines3.common.vec_env import VecNormalize

    from crawler_gym.training.callbacks import CrawlerMetricsCallback
    from crawler_gym.training.config import load_config
    from crawler_gym.training.run import configure_torch, make_vec_env, new_model

    cfg = load_config("ppo", env_id, config)
    cfg.hyperparams.update(hyperparams)
    configure_torch()
    env = make_vec_env(env_id, n_envs, seed, {**cfg.env_kwargs, "action_mode": action_mode})
    try:
        if cfg.normalize is not None:
            env = VecNormalize(env, **cfg.normalize)
        model = new_model(cfg, env, seed)
        rollout = model.n_steps * n_envs
        model.learn(rollout, callback=CrawlerMetricsCallback())
        start, cpu = time.perf_counter(), _cpu_s(env)
        model.learn(ROLLOUTS * rollout, callback=CrawlerMetricsCallback(), reset_num_timesteps=False)
        wall_s, steps = time.perf_counter() - start, ROLLOUTS * rollout
        return {
            "steps_per_s": steps / wall_s,
            "cpu_ms_per_step": (_cpu_s(env) - cpu) / steps * 1e3,
            "timed_steps": float(steps),
            "wall_s": wall_s,
        }
    finally:
        env.close()


def sac_rate(env_id: str, n_envs: int, seed: int = 0, steps: int = SAC_STEPS, **hyperparams: Any) -> dict[str, float]:
    """SAC's env steps/s over ``steps`` env steps with their updates, after warming up past
    ``learning_starts`` (so that every timed step learns); ``hyperparams`` replace the config's."""
    from stable_baselines3.common.vec_env import VecNormalize

    from crawler_gym.training.config import load_config
    from crawler_gym.training.run import configure_torch, make_vec_env, new_model

    cfg = load_config("sac", env_id)
    cfg.hyperparams.update(hyperparams)
    configure_torch()
    env = make_vec_env(env_id, n_envs, seed, {**cfg.env_kwargs, "action_mode": "absolute"})
    try:
        if cfg.normalize is not None:
            env = VecNormalize(env, **cfg.normalize)
        model = new_model(cfg, env, seed)
        model.learn(int(cfg.hyperparams.get("learning_starts", 100)) + 256)
        start, cpu = time.perf_counter(), _cpu_s(env)
        model.learn(steps, reset_num_timesteps=False)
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


def section(
    seconds: float,
    env_id: str | None = None,
    n_envs: int | None = None,
    sac: dict[str, Any] | None = None,
    **hyperparams: Any,
) -> list[Row]:
    """The rows; ``env_id``, ``n_envs`` (every layout's), PPO ``hyperparams`` and ``sac`` (SAC's, and
    ``steps``) default to each config's."""
    from crawler_gym.training.config import load_config

    import_training_extra()
    env_id = env_id or "CrawlerMixed-v0"
    rows: list[Row] = []
    env_rates: dict[tuple[int, str], dict[str, float]] = {}  # (workers, mode): measured once per number of workers

    def env_alone(workers: int, mode: str) -> dict[str, float]:
        if (workers, mode) not in env_rates:
            case = f"{env_id} x{workers} workers, {mode}: env alone"
            with progress("training", case):
                env_rates[workers, mode] = env_rate(env_id, workers, mode, seconds)
            rows.append(
                Row(
                    "training",
                    case,
                    env_rates[workers, mode]["steps_per_s"],
                    "env steps/s",
                    {"n_envs": float(workers), "cpu_ms_per_step": env_rates[workers, mode]["cpu_ms_per_step"]},
                )
            )
        return env_rates[workers, mode]

    for label, relative in LAYOUTS:
        config = DATA_DIR / relative if relative else None
        workers = n_envs or load_config("ppo", env_id, config).n_envs
        for mode in MODES:
            alone = env_alone(workers, mode)
            case = f"{env_id} x{workers} workers, {mode}: PPO learn ({label})"
            with progress("training", case):
                measured = ppo_rate(env_id, workers, mode, config=config, **hyperparams)
            rate = measured.pop("steps_per_s")
            details = {
                "n_envs": float(workers),
                **measured,
                "over_env": rate / alone["steps_per_s"],
                "over_env_cpu": alone["cpu_ms_per_step"] / measured["cpu_ms_per_step"],
            }
            if mode != "absolute":
                absolute = env_alone(workers, "absolute")
                details["over_absolute_env"] = rate / absolute["steps_per_s"]
                details["over_absolute_env_cpu"] = absolute["cpu_ms_per_step"] / measured["cpu_ms_per_step"]
            rows.append(Row("training", case, rate, "env steps/s", details))
    sac_workers = n_envs or load_config("sac", env_id).n_envs
    absolute = env_alone(sac_workers, "absolute")
    case = f"{env_id} x{sac_workers} workers, absolute: SAC learn"
    with progress("training", case):
        measured = sac_rate(env_id, sac_workers, **(sac or {}))
    rate = measured.pop("steps_per_s")
    rows.append(
        Row(
            "training",
            case,
            rate,
            "env steps/s",
            {
                "n_envs": float(sac_workers),
                **measured,
                "over_env": rate / absolute["steps_per_s"],
                "over_env_cpu": absolute["cpu_ms_per_step"] / measured["cpu_ms_per_step"],
            },
        )
    )
    case = f"{env_id}: reference predict, share of an env step"
    with progress("training", case):
        share = predict_share(env_id, seconds)
    rows.append(Row("training", case, 1e6 / share["us_per_predict"], "calls/s", share))
    return rows


def import_training_extra() -> None:
    """A one-line error when the training extra (SB3, torch) is missing."""
    from crawler_gym.usage import import_extra

    import_extra("stable_baselines3", "the bench's training section")
