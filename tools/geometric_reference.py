"""Write tests/data/geometric_reference.npz: observations and the geometric controller's plans of them.

    PYTHONPATH=<tree> python tools/geometric_reference.py [OUT]

Run with the tree whose controller is the reference (8fa299f for the file in tests/): the test
``tests/control/test_reference_outputs.py`` then checks that a faster implementation plans the same.
Records observations from the six envs (the controller plus a small seeded random residual, one
observation every 25 steps of three episodes an env), keeps the 20 with the widest spread of angles
and those of every 20th of the rest, adds 4 synthetic patches, and stores each variant's plans made
one observation at a time (checked equal to the batched plans) and the layers of the first recorded
patch and of the noise patch.
"""

import sys

import gymnasium as gym
import numpy as np

import crawler_gym  # noqa: F401  (registers the ids)
from crawler_gym.contract import ENV_IDS, PROPRIO, PROPRIO_SIZE
from crawler_gym.control import make_policy
from crawler_gym.control.geometric import GeometricController

VARIANTS = {
    "default": {},
    "margin1": {"expansion_margin_cells": 1.0},
    "joint": {"skeleton_plane": "joint"},
    "nointerp": {"interpolate": False},
    "levelroll": {"level_roll": True},
}
FIELDS = (
    "next_xy_m",
    "next_yaw_rad",
    "target_z_m",
    "target_roll_rad",
    "target_pitch_rad",
    "flipper_angles_rad",
    "contact_found",
)


def record() -> list[dict]:
    rng = np.random.default_rng(1)
    out = []
    for env_id in ENV_IDS:
        env = gym.make(env_id)
        policy = make_policy("geometric", env)
        for episode in range(3):
            obs, _ = env.reset(seed=100 + episode, options={"difficulty": 1.0} if episode else None)
            for t in range(500):
                action, _ = policy.predict(obs)
                action = np.clip(action + rng.normal(0, 0.1, action.shape).astype(np.float32), -1, 1)
                obs, _, terminated, truncated, _ = env.step(action)
                if t % 25 == 0:
                    out.append({k: v.copy() for k, v in obs.items()})
                if terminated or truncated:
                    break
        env.close()
    return out


def synthetic(heights, v, omega, roll=0.0, pitch=0.0) -> dict:
    proprio = np.zeros(PROPRIO_SIZE, np.float32)
    proprio[PROPRIO["command"]] = (v, omega)
    proprio[PROPRIO["roll"]], proprio[PROPRIO["pitch"]] = roll, pitch
    return {"heightmap": np.asarray(heights, np.float32), "proprio": proprio}


def main(path: str = "tests/data/geometric_reference.npz") -> None:
    observations = record()
    angles = np.stack([GeometricController().flipper_angles_rad(o) for o in observations])
    widest = list(np.argsort(-np.ptp(angles, axis=1) - np.abs(angles).max(axis=1))[:20])
    spaced = [i for i in range(0, len(observations), len(observations) // 20) if i not in widest][:20]
    picked = [observations[i] for i in widest + spaced]
    rng = np.random.default_rng(7)
    rows = np.arange(64)[:, None] * np.ones((1, 48))
    picked += [
        synthetic(rng.uniform(-0.4, 0.2, (64, 48)), 0.3, 0.2, 0.05, -0.1),  # noise
        synthetic(np.full((64, 48), -1.5), 0.2, 0.0),  # ground far below
        synthetic(np.where(rows > 40, 0.5, -0.08), 0.4, -0.5),  # a wall ahead
        synthetic(
            rng.uniform(-0.1, 0.0, (64, 48)).cumsum(axis=1) * 0.1, -0.3, 0.7, -0.2, 0.15
        ),  # side slope, reversing
    ]
    noise = len(picked) - 4
    heightmap = np.stack([o["heightmap"] for o in picked])
    proprio = np.stack([o["proprio"] for o in picked])
    out = {"heightmap": heightmap, "proprio": proprio}
    for name, kwargs in VARIANTS.items():
        controller = GeometricController(**kwargs)
        single = [controller.plan({"heightmap": h, "proprio": p}) for h, p in zip(heightmap, proprio)]
        batch = controller.plan({"heightmap": heightmap, "proprio": proprio})
        for field in FIELDS:
            out[f"{name}/{field}"] = np.stack([getattr(p, field) for p in single])
            assert np.array_equal(out[f"{name}/{field}"], getattr(batch, field)), (name, field)
    out["layers/h_f"], out["layers/h_r"] = GeometricController().layers(heightmap[[0, noise]])
    np.savez_compressed(path, **out)
    print(f"wrote {path}: {len(picked)} observations")


if __name__ == "__main__":
    main(*sys.argv[1:])
