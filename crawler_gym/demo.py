"""Record one episode of a policy as an animation: ``crawler-gym demo --env ID --policy P --out x.gif``.

``--policy`` takes ``geometric``, ``fixed``, ``synced``, ``random``, an SB3 model ``.zip`` or
``package.module:factory`` (an SB3 zip runs pickled code: only load files you trust).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", dest="env_id", default="CrawlerStep-v0")
    parser.add_argument("--policy", default="geometric")
    parser.add_argument("--seed", type=int, default=0, help="reset seed (picks the level)")
    parser.add_argument("--difficulty", type=float, default=None)
    parser.add_argument("--terrain", default=None, help='JSON terrain overrides, e.g. \'{"height_m": 0.3}\'')
    parser.add_argument("--action-mode", default=None, help="default: the policy's own (SB3 zip) or absolute")
    parser.add_argument("--split", default="test", choices=["train", "validation", "test"])
    parser.add_argument("--max-steps", type=int, default=600)
    parser.add_argument("--every", type=int, default=2, help="keep one frame in EVERY control steps")
    parser.add_argument("--size", default="400x300", help="frame WIDTHxHEIGHT")
    parser.add_argument("--out", default="demo.gif")


def record_episode(args: argparse.Namespace) -> tuple[list, dict]:
    """Run one episode with rgb_array rendering; returns the frames and the last info."""
    import gymnasium as gym

    import crawler_gym  # noqa: F401  (registers the ids)
    from crawler_gym.evaluation.protocol import load_policy, policy_env_kwargs

    width, height = (int(v) for v in args.size.lower().split("x"))
    kwargs = {**policy_env_kwargs(args.policy)}
    if args.action_mode:
        kwargs["action_mode"] = args.action_mode
    env = gym.make(
        args.env_id, render_mode="rgb_array", render_size=(width, height), split=args.split,
        difficulty=args.difficulty, max_episode_steps=args.max_steps, **kwargs,
    )  # fmt: skip
    try:
        policy = load_policy(args.policy, env, seed=args.seed)
        options = {"terrain": json.loads(args.terrain)} if args.terrain else None
        obs, info = env.reset(seed=args.seed, options=options)
        frames, state, start = [env.render()], None, True
        for step in range(args.max_steps):
            action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
            start = False
            obs, _, terminated, truncated, info = env.step(action)
            if step % args.every == 0:
                frames.append(env.render())
            if terminated or truncated:
                break
        frames.append(env.render())
        return frames, info
    finally:
        env.close()


def run(args: argparse.Namespace) -> int:
    import imageio.v2 as imageio

    frames, info = record_episode(args)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fps = 20 / max(args.every, 1)
    imageio.mimsave(out, frames, duration=1.0 / fps, loop=0)
    print(f"{out}: {len(frames)} frames; {info['termination_reason'] or 'time limit'}, progress {info['progress']:.2f}")
    return 0
