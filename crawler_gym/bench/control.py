"""The geometric controller: its geometry (everything after the grid-map layers, whose cost the
terrain section measures) and its whole ``predict``, as a share of an env step: on the level's grid
map (what ``make_policy`` builds and the env's residual reference uses: the layers computed once per
level) and on each observation's patch (``GeometricController()`` alone: the layers every call), one
observation and a batch of 8."""

from __future__ import annotations

from crawler_gym.bench.envs import env_step_timing
from crawler_gym.bench.timing import Row, progress, seconds_per_call

ENV_ID = "CrawlerStep-v0"
BATCH = 8


def predict_us(env_id: str, seconds: float, steps: int = 40) -> float:
    """Microseconds a ``predict`` of the reference controller (on the level map) takes, best of
    :func:`seconds_per_call`'s rounds over ``steps`` steps of it driving ``env_id`` (level seed 0)."""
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

    def predict_each() -> None:  # at the last pose: a look-up costs the same anywhere on the level
        for o in observations:
            policy.predict(o)

    us = seconds_per_call(predict_each, seconds) / len(observations) * 1e6
    env.close()
    return us


def section(seconds: float) -> list[Row]:
    import gymnasium as gym
    import numpy as np

    import crawler_gym  # noqa: F401  (registers the ids)
    from crawler_gym.contract import PROPRIO
    from crawler_gym.control import GeometricController, make_policy
    from crawler_gym.control.base import as_batch

    # Observations of the controller climbing a step: the terrain it is built for.
    env = gym.make(ENV_ID)
    policy = make_policy("geometric", env)
    obs, _ = env.reset(seed=0, options={"terrain": {"height_m": 0.3, "approach_deg": 30.0}})
    observations = []
    for _ in range(40):
        action, _ = policy.predict(obs)
        obs, *_ = env.step(action)
        observations.append(obs)
    with progress("control", f"{ENV_ID} env step, the unit of the shares"):
        step_us = env_step_timing(ENV_ID, seconds)["us_per_step"]
    batch = {k: np.stack([o[k] for o in observations[:BATCH]]) for k in observations[0]}

    on_patch = GeometricController()
    proprio, heightmap, _ = as_batch(observations[0])
    h_f, h_r = on_patch.layers(heightmap)
    command, roll, pitch = (
        proprio[:, PROPRIO["command"]],
        proprio[:, PROPRIO["roll"]][:, 0],
        proprio[:, PROPRIO["pitch"]][:, 0],
    )

    def each(controller):
        def predict_each() -> None:  # the level map's look-ups at the env's last pose: they cost the same anywhere
            for o in observations:
                controller.predict(o)

        return predict_each

    cases = (
        ("geometric: predict on the level map, 1 obs", "calls/s", each(policy), len(observations)),
        (
            "geometric: geometry after the layers, 1 obs",
            "calls/s",
            lambda: on_patch.plan_from_layers(h_f, h_r, command, roll, pitch),
            1,
        ),
        ("geometric: predict on the patch, 1 obs", "calls/s", each(on_patch), len(observations)),
        (f"geometric: predict on the patch, batch of {BATCH}", "obs/s", lambda: on_patch.predict(batch), BATCH),
    )
    rows = []
    for case, unit, function, per_call in cases:
        with progress("control", case):
            us_per_obs = seconds_per_call(function, seconds) / per_call * 1e6
        rows.append(
            Row(
                section="control",
                case=case,
                rate=1e6 / us_per_obs,
                unit=unit,
                details={"us_per_obs": us_per_obs, "fraction_of_env_step": us_per_obs / step_us},
            )
        )
    env.close()
    return rows
