"""Record one episode of a policy as an animation: ``crawler-gym demo --env ID --policy P --out x.gif``.

``--policy`` takes ``geometric``, ``fixed``, ``synced``, ``random``, an SB3 model ``.zip`` or
``package.module:factory`` (an SB3 zip runs pickled code: only load files you trust). The GIF plays
at the control rate: each frame is shown for ``--every`` control periods.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from crawler_gym.contract import SPLITS
from crawler_gym.usage import UsageError, import_extra, json_object, output_dir, output_file


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", dest="env_id", default="CrawlerStep-v0", help="a registered crawler env id")
    parser.add_argument("--policy", default="geometric", help="policy spec (see above)")
    parser.add_argument("--seed", type=int, default=0, help="reset seed (picks the level)")
    parser.add_argument("--difficulty", type=float, default=None, help="in [0, 1] (default: the env's sampling)")
    parser.add_argument(
        "--terrain", type=json_object, default=None, help="JSON terrain overrides, e.g. '{\"height_m\": 0.3}'"
    )
    parser.add_argument("--action-mode", default=None, help="default: the policy's own (SB3 zip) or absolute")
    parser.add_argument("--split", default="test", choices=SPLITS)
    parser.add_argument("--max-steps", type=int, default=600, help="time limit in control steps")
    parser.add_argument("--every", type=int, default=2, help="keep one frame in EVERY control steps")
    parser.add_argument("--size", type=_frame_size, default="400x300", help="frame WIDTHxHEIGHT")
    parser.add_argument("--out", default="runs/demo.gif", help="the GIF to write")
    parser.add_argument(
        "--gallery",
        default=None,
        metavar="DIR",
        help="instead: write one picture per env id (the README's table) into DIR",
    )


def _frame_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` in pixels (an argparse ``type``)."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.isdigit() and int(p) > 0 for p in parts):
        raise argparse.ArgumentTypeError(f"not WIDTHxHEIGHT in pixels, e.g. 400x300: {text!r}")
    return int(parts[0]), int(parts[1])


def record_episode(args: argparse.Namespace) -> tuple[list, dict, float]:
    """Run one episode with rgb_array rendering; returns the frames, the last info and the seconds
    of simulated time each frame stands for (``--every`` control periods)."""
    import gymnasium as gym

    import crawler_gym
    from crawler_gym.evaluation.protocol import load_policy, policy_env_kwargs

    if args.env_id not in crawler_gym.ENV_IDS:
        raise UsageError(f"--env {args.env_id!r} is not one of {list(crawler_gym.ENV_IDS)}")
    for name in ("every", "max_steps"):
        if getattr(args, name) < 1:
            raise UsageError(f"--{name.replace('_', '-')} must be at least 1, got {getattr(args, name)}")
    width, height = args.size
    kwargs = {**policy_env_kwargs(args.policy)}
    if args.action_mode:
        kwargs["action_mode"] = args.action_mode
    env = gym.make(
        args.env_id,
        render_mode="rgb_array",
        render_size=(width, height),
        split=args.split,
        difficulty=args.difficulty,
        max_episode_steps=args.max_steps,
        **kwargs,
    )
    try:
        policy = load_policy(args.policy, env, seed=args.seed)
        options = {"terrain": args.terrain} if args.terrain else None
        obs, info = env.reset(seed=args.seed, options=options)
        frames, state, start = [env.render()], None, True
        for step in range(1, args.max_steps + 1):
            action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
            start = False
            obs, _, terminated, truncated, info = env.step(action)
            if step % args.every == 0 or terminated or truncated:
                frames.append(env.render())
            if terminated or truncated:
                break
        return frames, info, args.every / env.metadata["render_fps"]
    finally:
        env.close()


# The README's pictures: env id -> (seed, terrain overrides, fraction of the episode to show).
GALLERY: dict[str, tuple[int, dict | None, float]] = {
    "CrawlerStep-v0": (0, {"height_m": 0.3, "approach_deg": 45.0}, 0.45),
    "CrawlerRandomSteps-v0": (3, {"max_height_m": 0.2}, 0.5),
    "CrawlerSlope-v0": (0, {"incline_deg": 25.0, "approach_deg": 60.0}, 0.6),
    "CrawlerStairs-v0": (1, {"rise_m": 0.16, "run_m": 0.30, "num_steps": 4, "direction": "up"}, 0.55),
    "CrawlerCorridor-v0": (2, {"width_m": 0.9, "num_turns": 2, "turn_deg": 90.0}, 0.5),
    "CrawlerMixed-v0": (5, None, 0.5),
}


def write_gallery(args: argparse.Namespace) -> list[Path]:
    imageio = import_extra("imageio.v3", "writing pictures")
    out_dir = output_dir(args.gallery, "--gallery")
    written = []
    for env_id, (seed, terrain, fraction) in GALLERY.items():
        episode_args = argparse.Namespace(
            **{**vars(args), "env_id": env_id, "seed": seed, "every": 1, "terrain": terrain}
        )
        frames, _, _ = record_episode(episode_args)
        path = out_dir / f"{env_id}.png"
        imageio.imwrite(path, frames[int(fraction * (len(frames) - 1))])
        written.append(path)
    pictures = [imageio.imread(p) for p in written]
    rows = [np.concatenate(pictures[i : i + 3], axis=1) for i in range(0, len(pictures), 3)]
    montage = out_dir / "gallery.png"
    imageio.imwrite(montage, np.concatenate(rows, axis=0))
    return [*written, montage]


def run(args: argparse.Namespace) -> int:
    if args.gallery:
        for path in write_gallery(args):
            print(path)
        return 0
    imageio = import_extra("imageio.v3", "writing the GIF")
    out = output_file(args.out, "--out")
    frames, info, frame_s = record_episode(args)
    # imageio's v3 GIF writer takes milliseconds per frame (GIF stores centiseconds).
    imageio.imwrite(out, frames, extension=".gif", duration=round(1000 * frame_s), loop=0)
    print(f"{out}: {len(frames)} frames; {info['termination_reason'] or 'time limit'}, progress {info['progress']:.2f}")
    return 0
