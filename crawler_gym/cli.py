"""The ``crawler-gym`` command: eval, train, config, bench, demo, leaderboard, suites, terrain."""

from __future__ import annotations

import argparse
import copy
import sys
from collections.abc import Callable, Sequence

from crawler_gym.usage import UsageError

# Each subcommand module exposes ``add_arguments(parser)`` and ``run(args) -> int``; they are
# imported lazily so that ``crawler-gym --help`` does not import PyBullet or torch.
_SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "eval": ("crawler_gym.evaluation.cli_eval", "score a policy on a suite of held-out levels"),
    "train": (
        "crawler_gym.training.cli",
        "train a PPO or SAC agent (hyperparameters: crawler-gym config <algo>)",
    ),
    "config": ("crawler_gym.training.cli_config", "print a built-in training config's path, or write a copy to edit"),
    "bench": ("crawler_gym.bench", "measure the speed of the physics, terrain, envs and controller"),
    "demo": ("crawler_gym.demo", "record an episode of a policy as a GIF"),
    "leaderboard": ("crawler_gym.evaluation.cli_leaderboard", "rank the rows of results files against a reference"),
    "suites": ("crawler_gym.evaluation.cli_suites", "list the built-in evaluation suites"),
    "terrain": ("crawler_gym.terrain.cli", "draw a level with its grid-map layers"),
}
# What a subcommand raises for a user's mistake (a bad value, a missing or unwritable file, a
# missing extra): reported in one line with exit code 2. Any other exception is a bug and keeps
# its traceback.
USER_ERRORS: tuple[type[Exception], ...] = (
    UsageError,
    ValueError,
    FileNotFoundError,
    FileExistsError,
    NotADirectoryError,
    IsADirectoryError,
    PermissionError,
)


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Each option's default after its help, and the module docstrings' examples kept as written.

    Unlike ``ArgumentDefaultsHelpFormatter`` it leaves out flags, ``None`` (an option unset unless
    given) and a help text that already says what the default is.
    """

    def _format_action(self, action: argparse.Action) -> str:
        if not action.help and self._shows_default(action):  # argparse skips the help of an option without one
            action = copy.copy(action)
            action.help = "(default: %(default)s)"
        return super()._format_action(action)

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if not self._shows_default(action) or "default" in (action.help or ""):
            return action.help
        return f"{action.help} (default: %(default)s)"

    @staticmethod
    def _shows_default(action: argparse.Action) -> bool:
        """Not for a flag (it takes no value) nor an option that is unset unless given."""
        return action.nargs != 0 and action.default is not None and action.default != argparse.SUPPRESS


class _ArgumentError(Exception):
    """argparse's own complaint (an unknown option, an invalid choice), raised instead of exiting."""


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose errors reach ``main``, which reports them in one line like the rest."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise _ArgumentError(f"{self.prog}: error: {message}")


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="crawler-gym", description=__doc__)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module_name, help_text) in _SUBCOMMANDS.items():
        module = __import__(module_name, fromlist=["add_arguments"])
        sub_parser = sub.add_parser(name, help=help_text, description=module.__doc__)
        module.add_arguments(sub_parser)
        sub_parser.formatter_class = _HelpFormatter  # after add_arguments, which may set its own
        sub_parser.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = _build_parser()
    try:
        args, unknown = parser.parse_known_args(argv)
        if unknown:  # named after the subcommand, not the top-level parser that collects them
            prog = " ".join(["crawler-gym", *([args.command] if args.command else [])])
            raise _ArgumentError(f"{prog}: error: unrecognized arguments: {' '.join(unknown)}")
    except _ArgumentError as error:
        print(f"{error} (see --help)", file=sys.stderr)
        return 2
    run: Callable[[argparse.Namespace], int] | None = getattr(args, "_run", None)
    if run is None:
        parser.print_help()
        return 0
    try:
        return int(run(args) or 0)
    except USER_ERRORS as error:
        message = " ".join(str(error).split()) or type(error).__name__  # one line, however the message was built
        print(f"crawler-gym {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
