"""Train a PPO or SAC agent on a crawler env (hyperparameters: ``crawler_gym/data/train/<algo>.yml``; TensorBoard logs).

Example: crawler-gym train --algo ppo --env CrawlerMixed-v0 --action-mode residual --seed 0
"""

from __future__ import annotations

import argparse

from crawler_gym.contract import ACTION_MODES
from crawler_gym.usage import UsageError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--algo", required=True, choices=["ppo", "sac"])
    parser.add_argument("--env", required=True, dest="env_id", help="a registered id, e.g. CrawlerMixed-v0")
    parser.add_argument("--action-mode", default="absolute", choices=ACTION_MODES)
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    parser.add_argument("--timesteps", type=int, default=None, help="default: n_timesteps of the config")
    parser.add_argument("--n-envs", type=int, default=None, help="default: n_envs of the config")
    parser.add_argument(
        "--config",
        dest="config_path",
        default=None,
        help="hyperparameter YAML (default: the built-in <algo>.yml; `crawler-gym config <algo>` prints its path, "
        "with --copy DIR writes a copy to edit)",
    )
    parser.add_argument("--run-dir", default=None, help="default: runs/<algo>-<mode>-<env>-s<seed>")
    parser.add_argument("--resume", default=None, help="a model or checkpoint .zip to continue from")
    parser.add_argument("--eval-freq", type=int, default=10_000, help="env steps between validation runs")
    parser.add_argument("--eval-episodes", type=int, default=10, help="episodes per validation run")
    parser.add_argument(
        "--eval-envs",
        type=int,
        default=1,
        help="validation envs run at once, in worker processes when > 1 (default 1: in this process)",
    )
    parser.add_argument("--checkpoint-freq", type=int, default=50_000, help="env steps between checkpoints")
    parser.add_argument(
        "--curriculum",
        action="store_true",
        help="each training env's difficulty rises on success and falls on an early failure (legged_gym style)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes stepping the training envs, several envs each (default: the cores this "
        "process may use, at most --n-envs)",
    )
    parser.add_argument(
        "--update-threads",
        type=int,
        default=None,
        help="torch threads for the gradient updates, while the env workers wait (default: the config's "
        "UpdateThreadsCallback, else 1). Trainings side by side: pass 1, or they oversubscribe the cores",
    )
    parser.add_argument("--no-progress-bar", dest="progress_bar", action="store_false", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    import crawler_gym
    from crawler_gym.training.run import TrainArgs, train

    if args.env_id not in crawler_gym.ENV_IDS:
        raise UsageError(f"--env {args.env_id!r} is not one of {list(crawler_gym.ENV_IDS)}")
    for name in (
        "timesteps",
        "n_envs",
        "workers",
        "eval_freq",
        "eval_episodes",
        "eval_envs",
        "checkpoint_freq",
        "update_threads",
    ):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise UsageError(f"--{name.replace('_', '-')} must be at least 1, got {value}")
    if args.resume is not None:
        _check_resume(args.resume, args.algo)
    fields = {k: v for k, v in vars(args).items() if k in TrainArgs.__dataclass_fields__}
    run_dir = train(TrainArgs(algo=args.algo, **{k: v for k, v in fields.items() if k != "algo"}))
    print(f"run folder: {run_dir}")
    return 0


def _check_resume(path: str, algo: str) -> None:
    """A --resume model that exists, is an SB3 zip, and was saved by ``algo``."""
    from crawler_gym.evaluation.protocol import sb3_algorithm

    _, class_name = sb3_algorithm(path)  # a missing or corrupt file raises PolicyError (a ValueError)
    if class_name.lower() != algo:
        raise UsageError(f"--resume {path!r} was saved by {class_name}, not {algo.upper()}")
