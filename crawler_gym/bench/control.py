"""The geometric controller: its geometry (everything after the grid-map layers, whose cost the
terrain section measures) and its whole ``predict``, one observation and a batch of 8, as a share of
an env step."""

from __future__ import annotations

from crawler_gym.bench.envs import env_step_timing
from crawler_gym.bench.timing import Row, progress, seconds_per_call

ENV_ID = "CrawlerStep-v0"
BATCH = 8


def predict_us(env_id: str, seconds: float, steps: int = 40) -> float:
    """Microseconds a ``predict`` of the reference controller on one observation, best of
    :func:`seconds_per_call`'s rounds over ``steps`` observations of it driving ``env_id`` (level seed 0)."""
    import gymnasium as gym

    import crawler_gym  # noqa: F401  (registers the ids)
    from crawler_gym.control import make_policy

    env = gym.make(env_id)
    policy = make_policy("geometric", env)
    obs, _ = env.reset(seed=0)
    observations = []
    for _ in range(steps):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
        observations.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()

    def predict_each() -> None:
        for o in observations:
            policy.predict(o)

    return seconds_per_call(predict_each, seconds) / len(observations) * 1e6


def section(seconds: float) -> list[Row]:
    import gymnasium as gym
    import numpy as np

    import crawler_gym  # noqa: F401  (registers the ids)
    from crawler_gym.control import make_policy
    from crawler_gym.control.base import as_batch
    from crawler_gym.contract import PROPRIO

    # Observations of the controller climbing a step: the terrain it is built for.
    env = gym.make(ENV_ID)
    policy = make_policy("geometric", env)
    obs, _ = env.reset(seed=0, options={"terrain": {"height_m": 0.3, "approach_deg": 30.0}})
    observations = []
    for _ in range(40):
        action, _ = policy.predict(obs)
        obs, *_ = env.step(action)
        observations.append(obs)
    env.close()
    with progress("control", f"{ENV_ID} env step, the unit of the shares"):
        step_us = env_step_timing(ENV_ID, seconds)["us_per_step"]
    batch = {k: np.stack([o[k] for o in observations[:BATCH]]) for k in observations[0]}

    proprio, heightmap, _ = as_batch(observations[0])
    h_f, h_r = policy.layers(heightmap)
    command, roll, pitch = proprio[:, PROPRIO["command"]], proprio[:, PROPRIO["roll"]][:, 0], proprio[:, PROPRIO["pitch"]][:, 0]

    def predict_each() -> None:
        for o in observations:
            policy.predict(o)

    cases = (
        ("geometric: geometry after the layers, 1 obs", "calls/s", lambda: policy.plan_from_layers(h_f, h_r, command, roll, pitch), 1),
        ("geometric: predict, 1 obs", "calls/s", predict_each, len(observations)),
        (f"geometric: predict, batch of {BATCH}", "obs/s", lambda: policy.predict(batch), BATCH),
    )
    rows = []
    for case, unit, function, per_call in cases:
        with progress("control", case):
            us_per_obs = seconds_per_call(function, seconds) / per_call * 1e6
        rows.append(Row(section="control", case=case, rate=1e6 / us_per_obs, unit=unit,
                        details={"us_per_obs": us_per_obs, "fraction_of_env_step": us_per_obs / step_us}))  # fmt: skip
    return rows
