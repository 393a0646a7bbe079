"""Print the path of a built-in training config (package data, also in an installed wheel), or write
a copy of it to edit.

Examples:
  crawler-gym config ppo                     # the installed ppo.yml, e.g. for rl-zoo's --conf-file
  crawler-gym config sac --copy configs/     # writes configs/sac.yml, then: crawler-gym train --config configs/sac.yml
  python -m rl_zoo3.train --algo ppo --env CrawlerStep-v0 --gym-packages crawler_gym --conf-file "$(crawler-gym config ppo)"
"""

from __future__ import annotations

import argparse

from crawler_gym.training.config import ALGORITHMS, DEFAULT_CONFIG_DIR
from crawler_gym.usage import UsageError, writable_dir


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("algo", choices=ALGORITHMS, help="the algorithm whose hyperparameter file to show")
    parser.add_argument(
        "--copy",
        metavar="DIR",
        default=None,
        help="write a copy to DIR/<algo>.yml (never over an existing file) and print its path "
        "(default: print the built-in file's path)",
    )


def run(args: argparse.Namespace) -> int:
    source = DEFAULT_CONFIG_DIR / f"{args.algo}.yml"
    if args.copy is None:
        print(source)
        return 0
    target = writable_dir(args.copy, "--copy") / source.name
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        with open(target, "xb") as out:  # "x": an edited copy is never replaced
            out.write(source.read_bytes())
    except FileExistsError:
        raise UsageError(
            f"--copy {args.copy!r}: {target} exists; edit it, delete it, or choose another folder"
        ) from None
    print(target)
    return 0
