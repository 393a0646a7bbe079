"""The envs: steps/s for every id with random actions, the split of a step (physics = Bullet + belt
model, observation, the rest: reward, termination, bookkeeping), the step's cost over the bare
physics substeps it runs, and two processes stepping at once against one."""

from __future__ import annotations

import functools
import multiprocessing as mp
import time
from typing import Any

from crawler_gym.bench.timing import Row, progress


def _timed(method: Any, bucket: list[float]) -> Any:
    """Wrap a bound method so that its wall time accumulates in ``bucket[0]``."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return method(*args, **kwargs)
        finally:
            bucket[0] += time.perf_counter() - start

    return wrapper


@functools.cache
def env_step_timing(env_id: str, seconds: float, seed: int = 0) -> dict[str, float]:
    """Step ``env_id`` with random actions for ``seconds``; the rate and the step's split.

    The one place an env step is timed; cached, so that a bench run whose sections all ask for the
    same env (the envs section, the controller's share of a step) steps it once.
    """
    import gymnasium as gym

    import crawler_gym  # noqa: F401  (registers the ids)

    env = gym.make(env_id)
    env.action_space.seed(seed)
    base = env.unwrapped
    env.reset(seed=seed)
    observe_s = [0.0]
    base._observe = _timed(base._observe, observe_s)  # instrument: the observation's share of a step
    timers = base.sim.timers
    steps = resets = substeps = 0
    step_s = bullet_s = belt_s = 0.0
    cpu0 = time.process_time()
    while step_s < seconds:
        action = env.action_space.sample()
        before = (timers.substeps, timers.bullet_s, timers.belt_s)
        start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        step_s += time.perf_counter() - start
        # only the steps' substeps: a reset's settling runs substeps too
        substeps += timers.substeps - before[0]
        bullet_s += timers.bullet_s - before[1]
        belt_s += timers.belt_s - before[2]
        steps += 1
        if terminated or truncated:
            observe_before = observe_s[0]
            env.reset()
            observe_s[0] = observe_before  # reset's own observation is not a step's
            resets += 1
    cpu_s = time.process_time() - cpu0
    env.close()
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
        "substeps_per_step": substeps / steps,
    }


def section(seconds: float) -> list[Row]:
    """One row per registered id."""
    from crawler_gym import ENV_IDS

    rows = []
    for env_id in ENV_IDS:
        with progress("envs", env_id):
            details = dict(env_step_timing(env_id, seconds))
        rate = details.pop("steps_per_s")
        rows.append(Row(section="envs", case=env_id, rate=rate, unit="env steps/s", details=details))
    return rows


def _steps_per_s(args: tuple[str, float, int]) -> float:
    env_id, seconds, seed = args
    return env_step_timing(env_id, seconds, seed)["steps_per_s"]


def scaling_section(seconds: float, env_id: str = "CrawlerStep-v0") -> list[Row]:
    """Total env steps/s of two processes stepping at once, over one process alone."""
    case = f"{env_id} x2 processes"
    with progress("scaling", case):
        ctx = mp.get_context("spawn")
        with ctx.Pool(1) as pool:
            one = pool.map(_steps_per_s, [(env_id, seconds, 0)])[0]
        with ctx.Pool(2) as pool:
            two = sum(pool.map(_steps_per_s, [(env_id, seconds, 0), (env_id, seconds, 1)]))
    return [
        Row(
            section="scaling",
            case=case,
            rate=two,
            unit="env steps/s",
            details={"one_process": one, "speedup": two / one},
        )
    ]
