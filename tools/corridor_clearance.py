"""Flipper-wall contacts of the reference in corridors with turns, with and without its wall rule.

    PYTHONPATH=<tree> python tools/corridor_clearance.py [WIDTHS] [SEEDS] [TURNS] [TURN_DEG] [STEP_M]
    PYTHONPATH=<tree> python tools/corridor_clearance.py 0.8,0.9,1.0,1.1,1.2 0,1,2,3,4,5 2 90 0

For each width and level seed of CrawlerCorridor-v0 (a step of STEP_M after the last turn, none by
default), one episode with the geometric controller as make_policy gives it (the wall clearance
rule on) and one with ``wall_clearance_m=None`` (the paper's rule alone): the end of the episode,
the flipper-wall contacts (``info["flipper_collisions"]``), the seconds of wall contact and the
room, the least clearance of the raised footprint along the path
(:func:`crawler_gym.control.walls.raised_footprint_clearance_m`; the corridor leaves room where it
is at least the rule's clearance c). docs/controller.md quotes it.
"""

from __future__ import annotations

import math
import sys

import gymnasium as gym

import crawler_gym  # noqa: F401  (registers the ids)
from crawler_gym.control import make_policy
from crawler_gym.control.walls import raised_footprint_clearance_m


def episode(width_m: float, seed: int, turns: int, turn_deg: float, step_m: float, **policy_kwargs) -> dict:
    terrain = {"width_m": width_m, "num_turns": turns, "turn_deg": turn_deg, "step_height_m": step_m}
    env = gym.make("CrawlerCorridor-v0", terrain=terrain)
    policy = make_policy("geometric", env, **policy_kwargs)
    obs, info = env.reset(seed=seed)
    level, spec, room, done = env.unwrapped.terrain, policy.spec, math.inf, False
    speed = float(env.unwrapped.task_command[0])
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs, deterministic=True)[0])
        done = terminated or truncated
        x, y, _ = info["base_position_m"]
        room = min(room, raised_footprint_clearance_m(spec, level, float(x), float(y), float(info["yaw_rad"])))
    env.close()
    return {
        "end": info["termination_reason"],
        "contacts": int(info["flipper_collisions"]),
        "wall_s": float(info["flipper_wall_contact_s"]),
        "room_m": room,
        "speed": speed,
    }


def main(
    widths: str = "0.8,0.9,1.0,1.1,1.2",
    seeds: str = "0,1,2,3,4,5",
    turns: str = "2",
    turn_deg: str = "90",
    step_m: str = "0",
) -> None:
    print("width  seed  speed   rule: end contacts wall_s room   | paper's rule alone: end contacts wall_s room")
    for w in (float(v) for v in widths.split(",")):
        for seed in (int(v) for v in seeds.split(",")):
            cells = []
            for kwargs in ({}, {"wall_clearance_m": None}):
                r = episode(w, seed, int(turns), float(turn_deg), float(step_m), **kwargs)
                cells.append(f"{r['end']:>9} {r['contacts']:2d} {r['wall_s']:5.2f} s {100 * r['room_m']:+5.1f} cm")
            print(f"{w:5.2f} {seed:5d} {r['speed']:5.2f}   " + "   | ".join(cells), flush=True)


if __name__ == "__main__":
    main(*sys.argv[1:])
