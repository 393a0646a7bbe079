"""Hash short episodes (observations, rewards, infos) to show that a refactor changes no episode.

    PYTHONPATH=<tree> python tools/episode_hashes.py OUT.json            # record
    PYTHONPATH=<tree> python tools/episode_hashes.py OUT.json BEFORE.json  # record and compare

Runs CrawlerStep-v0 and CrawlerMixed-v0, level seeds 0-2, 150 steps each, under: the geometric
controller from ``make_policy("geometric", env)`` (absolute actions), seeded random actions, the
residual action mode with a zero residual (the env's own reference alone), with
``residual-random``, ``geometric`` and ``synced`` (whose residual is on make_policy's reference), and the geometric controller on a noisy heightmap (the observed map). Each case
stores one SHA-256 over every step's observation bytes, reward, termination flags and info (its repr,
keys sorted). Exit status 1 when a compared case differs.
"""

from __future__ import annotations

import hashlib
import json
import sys

import gymnasium as gym
import numpy as np

import crawler_gym  # noqa: F401  (registers the ids)
from crawler_gym.control import make_policy

ENV_IDS = ("CrawlerStep-v0", "CrawlerMixed-v0")
SEEDS = (0, 1, 2)
STEPS = 150
CASES = {
    "geometric": ({}, "geometric"),
    "random": ({}, "random-actions"),
    "residual-zero": ({"action_mode": "residual"}, "zero"),
    "residual-random": ({"action_mode": "residual"}, "residual-random"),
    "residual-geometric": ({"action_mode": "residual"}, "geometric"),
    "residual-synced": ({"action_mode": "residual"}, "synced"),
    "geometric-noisy-map": ({"heightmap_noise_m": 0.02}, "geometric"),
}


def canonical(value) -> str:
    """A deterministic text of an info value (dicts with sorted keys, arrays by their bytes)."""
    if isinstance(value, dict):
        return "{" + ",".join(f"{k!r}:{canonical(value[k])}" for k in sorted(value, key=str)) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(canonical(v) for v in value) + "]"
    if isinstance(value, np.ndarray):
        return f"array{value.dtype}{value.shape}{value.tobytes().hex()}"
    if isinstance(value, (float, np.floating)):
        return float(value).hex()
    return repr(value)


def episode_hash(env_id: str, seed: int, env_kwargs: dict, policy_name: str) -> str:
    env = gym.make(env_id, **env_kwargs)
    digest = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    if policy_name == "random-actions":
        env.action_space.seed(seed)
        policy = None
    elif policy_name == "zero":
        policy = None
    else:
        kwargs = {"seed": seed} if policy_name == "residual-random" else {}
        policy = make_policy(policy_name, env, **kwargs)
    digest.update(canonical(info).encode())
    for _ in range(STEPS):
        for key in sorted(obs):
            digest.update(np.ascontiguousarray(obs[key]).tobytes())
        if policy_name == "random-actions":
            action = env.action_space.sample()
        elif policy_name == "zero":
            action = np.zeros(env.action_space.shape, np.float32)
        else:
            action, _ = policy.predict(obs)
        digest.update(np.asarray(action).tobytes())
        obs, reward, terminated, truncated, info = env.step(action)
        digest.update(f"{float(reward).hex()}|{terminated}|{truncated}|{canonical(info)}".encode())
        if terminated or truncated:
            break
    env.close()
    return digest.hexdigest()


def main(out: str, before: str | None = None) -> int:
    hashes = {
        f"{env_id}/{seed}/{case}": episode_hash(env_id, seed, kwargs, policy)
        for case, (kwargs, policy) in CASES.items()
        for env_id in ENV_IDS
        for seed in SEEDS
    }
    with open(out, "w") as f:
        json.dump(hashes, f, indent=1, sort_keys=True)
    if before is None:
        print(f"{len(hashes)} episodes hashed -> {out}")
        return 0
    with open(before) as f:
        reference = json.load(f)
    differ = sorted(k for k in reference if hashes.get(k) != reference[k])
    same = len(reference) - len(differ)
    print(f"{same} of {len(reference)} episodes identical" + (f"; differ: {differ}" if differ else ""))
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
