"""Side by side with panda-gym: CrawlerStep-v0 and PandaPush-v3 stepped in one process, in turn.

panda-gym's PandaPush-v3 is a PyBullet env too (a Franka arm pushing a cube, 20 physics substeps a
control step), so the two rates on one machine say what a crawler step costs against a familiar
one. Both are made with ``gym.make`` (their registered wrappers included) and stepped with uniform
random actions from their seeded action spaces, in alternating windows: :data:`ROUNDS` rounds, each
a window of the crawler then one of the arm, a window ending after :data:`WINDOW_STEPS` steps or
``seconds / ROUNDS`` of stepping. Only ``step`` is timed (an episode's reset is not a step, as in
the ``envs`` section), in wall time and in this thread's CPU time.

The row: CrawlerStep-v0's steps/s (its rate), PandaPush-v3's, their ``ratio`` over all windows and
the lowest and highest ratio of one round; ``cpu_ratio`` is the same ratio from CPU time, which
other processes on the machine do not inflate. Needs the ``bench`` extra (panda-gym); without it
the section prints why on stderr and gives no row.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time
from collections.abc import Iterator
from typing import Any

from crawler_gym.bench.timing import Row, progress
from crawler_gym.usage import MissingExtraError, import_extra

CRAWLER_ID = "CrawlerStep-v0"
PANDA_ID = "PandaPush-v3"
ROUNDS = 3
WINDOW_STEPS = 3000
WARM_UP_STEPS = 20  # before the first window: compiled kernels, caches
CASE = f"{CRAWLER_ID} / {PANDA_ID}"


class _Stepper:
    """One env stepped with seeded random actions; reset when its episode ends, outside the timing."""

    def __init__(self, env: Any, seed: int) -> None:
        self.env = env
        env.action_space.seed(seed)
        env.reset(seed=seed)
        self.steps = 0
        self.wall_s = self.cpu_s = 0.0

    def window(self, max_steps: int, max_wall_s: float) -> tuple[int, float, float]:
        """Step for one window; returns its steps, wall seconds and CPU seconds (also added to the totals)."""
        env, sample = self.env, self.env.action_space.sample
        steps, wall_s, cpu_s = 0, 0.0, 0.0
        while steps < max_steps and (wall_s < max_wall_s or steps == 0):
            action = sample()
            wall0, cpu0 = time.perf_counter(), time.thread_time()
            _, _, terminated, truncated, _ = env.step(action)
            cpu_s += time.thread_time() - cpu0
            wall_s += time.perf_counter() - wall0
            steps += 1
            if terminated or truncated:
                env.reset()
        self.steps += steps
        self.wall_s += wall_s
        self.cpu_s += cpu_s
        return steps, wall_s, cpu_s


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Hide what C code prints on stdout (pybullet prints its connect options for panda-gym's GUI
    colours): the table goes to stdout."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def side_by_side(
    seconds: float, rounds: int = ROUNDS, window_steps: int = WINDOW_STEPS, seed: int = 0
) -> dict[str, float]:
    """Both envs in alternating windows (see the module docstring); their rates and ratios."""
    import gymnasium as gym

    import crawler_gym  # noqa: F401  (registers the ids)

    import_extra("panda_gym", "the panda section of crawler-gym bench")  # registers PandaPush-v3
    crawler = _Stepper(gym.make(CRAWLER_ID), seed)
    with _quiet_stdout():
        panda = _Stepper(gym.make(PANDA_ID), seed)
    try:
        for stepper in (crawler, panda):
            stepper.window(WARM_UP_STEPS, math.inf)
            stepper.steps, stepper.wall_s, stepper.cpu_s = 0, 0.0, 0.0
        ratios = []
        for _ in range(rounds):
            crawler_steps, crawler_s, _ = crawler.window(window_steps, seconds / rounds)
            panda_steps, panda_s, _ = panda.window(window_steps, seconds / rounds)
            ratios.append((crawler_steps / crawler_s) / (panda_steps / panda_s))
    finally:
        crawler.env.close()
        panda.env.close()
    crawler_rate, panda_rate = crawler.steps / crawler.wall_s, panda.steps / panda.wall_s
    return {
        "crawler_steps_per_s": crawler_rate,
        "panda_steps_per_s": panda_rate,
        "ratio": crawler_rate / panda_rate,
        "ratio_min": min(ratios),
        "ratio_max": max(ratios),
        "cpu_ratio": (crawler.steps / crawler.cpu_s) / (panda.steps / panda.cpu_s),
        "crawler_steps": float(crawler.steps),
        "panda_steps": float(panda.steps),
        "rounds": float(rounds),
    }


def section(seconds: float) -> list[Row]:
    """One row: the crawler's rate beside PandaPush-v3's, with the ratios; none without panda-gym."""
    try:
        import_extra("panda_gym", "the panda section of crawler-gym bench")
    except MissingExtraError as error:
        print(f"bench: panda skipped: {error}", file=sys.stderr, flush=True)
        return []
    with progress("panda", CASE):
        details = side_by_side(seconds)
    rate = details.pop("crawler_steps_per_s")
    return [Row(section="panda", case=CASE, rate=rate, unit="env steps/s", details=details)]
