"""Bench sections for the envs: env steps/s for every id with random actions, the split of a step
(physics = Bullet + belt model, observation, the rest: reward, termination, bookkeeping), the step's
cost over the bare physics substeps it runs, two processes against one, and the controller's cost.

Registered into ``crawler-gym bench`` by :mod:`crawler_gym.bench`.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from typing import Any

import numpy as np


def _timed(method: Any, bucket: list[float]) -> Any:
    """Wrap a bound method so that its wall time accumulates in ``bucket[0]``."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return method(*args, **kwargs)
        finally:
            bucket[0] += time.perf_counter() - start

    return wrapper


def _run_env(env_id: str, seconds: float, seed: int = 0) -> dict[str, float]:
    """Step ``env_id`` with random actions for ``seconds``; returns rates and the step split."""
    import gymnasium as gym

    import crawler_gym  # noqa: F401

    env = gym.make(env_id)
    env.action_space.seed(seed)
    base = env.unwrapped
    env.reset(seed=seed)
    observe_s = [0.0]
    base._observe = _timed(base._observe, observe_s)
    sim = base._sim
    sim.timers.reset()
    steps, step_s, resets = 0, 0.0, 0
    cpu0 = time.process_time()
    while step_s < seconds:
        action = env.action_space.sample()
        start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        step_s += time.perf_counter() - start
        steps += 1
        if terminated or truncated:
            observe_before = observe_s[0]
            env.reset()
            observe_s[0] = observe_before  # reset's own observation is not a step's
            resets += 1
    cpu_s = time.process_time() - cpu0
    timers = sim.timers
    env.close()
    # Reset substeps (the settling) are in the timers too; count only the steps' share.
    substeps_per_step = base._substeps
    step_substeps = steps * substeps_per_step
    share = step_substeps / max(timers.substeps, 1)
    bullet_s, belt_s = timers.bullet_s * share, timers.belt_s * share
    physics_s = bullet_s + belt_s
    return {
        "steps_per_s": steps / step_s,
        "steps": float(steps),
        "resets": float(resets),
        "cpu_steps_per_s": steps / cpu_s if cpu_s > 0 else float("nan"),
        "us_per_step": step_s / steps * 1e6,
        "bullet_us": bullet_s / steps * 1e6,
        "belt_us": belt_s / steps * 1e6,
        "observation_us": observe_s[0] / steps * 1e6,
        "other_us": (step_s - physics_s - observe_s[0]) / steps * 1e6,
        "step_over_physics": step_s / physics_s if physics_s > 0 else float("nan"),
        "substeps_per_step": float(substeps_per_step),
    }


def env_section(seconds: float) -> list:
    """One row per registered id."""
    from crawler_gym import ENV_IDS
    from crawler_gym.bench import Row

    rows = []
    for env_id in ENV_IDS:
        result = _run_env(env_id, seconds)
        rate = result.pop("steps_per_s")
        rows.append(Row(section="env", case=env_id, rate=rate, unit="env steps/s", details=result))
    return rows


def _worker(args: tuple[str, float, int]) -> float:
    env_id, seconds, seed = args
    return _run_env(env_id, seconds, seed)["steps_per_s"]


def scaling_section(seconds: float, env_id: str = "CrawlerStep-v0") -> list:
    """Total env steps/s of two processes stepping at once, over one process alone."""
    from crawler_gym.bench import Row

    ctx = mp.get_context("spawn")
    with ctx.Pool(1) as pool:
        one = pool.map(_worker, [(env_id, seconds, 0)])[0]
    with ctx.Pool(2) as pool:
        two = sum(pool.map(_worker, [(env_id, seconds, 0), (env_id, seconds, 1)]))
    return [
        Row(section="scaling", case=f"{env_id} x2 processes", rate=two, unit="env steps/s",
            details={"one_process": one, "speedup": two / one})
    ]  # fmt: skip


def controller_section(seconds: float) -> list:
    """The geometric controller's predict per observation, single and batched (8), over an env step."""
    import gymnasium as gym

    import crawler_gym  # noqa: F401
    from crawler_gym.bench import Row
    from crawler_gym.control import make_policy

    env = gym.make("CrawlerStep-v0")
    policy = make_policy("geometric", env)
    obs, _ = env.reset(seed=0, options={"terrain": {"height_m": 0.3, "approach_deg": 30.0}})
    observations = []
    for _ in range(40):
        action, _ = policy.predict(obs)
        obs, *_ = env.step(action)
        observations.append(obs)
    env.close()
    step_us = _run_env("CrawlerStep-v0", min(seconds, 2.0))["us_per_step"]
    batch = {k: np.stack([o[k] for o in observations[:8]]) for k in observations[0]}

    def per_call_us(fn: Any, budget_s: float) -> float:
        calls, start = 0, time.perf_counter()
        while time.perf_counter() - start < budget_s:
            fn()
            calls += 1
        return (time.perf_counter() - start) / calls * 1e6

    single_us = per_call_us(lambda: [policy.predict(o) for o in observations], seconds / 2) / len(observations)
    batch_us = per_call_us(lambda: policy.predict(batch), seconds / 2) / 8
    return [
        Row(section="controller", case="geometric predict, 1 obs", rate=1e6 / single_us, unit="calls/s",
            details={"us_per_obs": single_us, "fraction_of_env_step": single_us / step_us}),
        Row(section="controller", case="geometric predict, batch of 8", rate=1e6 / batch_us, unit="obs/s",
            details={"us_per_obs": batch_us, "fraction_of_env_step": batch_us / step_us}),
    ]  # fmt: skip


SECTIONS = {"env": env_section, "scaling": scaling_section, "controller": controller_section}
