"""Reproduce the paper's experiments (section 3) with the reference controller and write the report.

Examples:
  python -m evaluate.paper_study                 # everything -> evaluate/paper/ (~10 min on 2 cores)
  python -m evaluate.paper_study --quick         # one level per case, no diagnostics (~2 min)
  python -m evaluate.paper_study --write-suite   # regenerate the built-in suite paper.yaml only

Writes RESULTS.md (ours beside the paper, the failure boundary, diagnoses), results.json and the
figures (fig5_step45.png, fig_step_sweep.png, fig_step_failure*.png). Finished episodes are cached in
--cache-dir, keyed by a hash of the code that runs an episode (a changed physics or controller runs
them again; a reworded report does not).
"""

from __future__ import annotations

import argparse
import shlex
import sys

from evaluate.paper_study.reproduce import DEFAULT_COMMAND, DEFAULT_OUT_DIR


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``python -m evaluate.paper_study`` options."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    from crawler_gym.evaluation.cli_eval import add_episode_run_arguments

    parser.add_argument("--out", default=DEFAULT_OUT_DIR, help=f"output folder (default {DEFAULT_OUT_DIR})")
    add_episode_run_arguments(parser)
    parser.add_argument("--quick", action="store_true", help="one level per case and no diagnostics (a smoke run)")
    parser.add_argument(
        "--no-diagnostics", action="store_true", help="only the reference controller and the synced baseline"
    )
    parser.add_argument("--write-suite", action="store_true", help="write the built-in suite paper.yaml and exit")


def run(args: argparse.Namespace) -> int:
    from evaluate.paper_study.reproduce import reproduce
    from evaluate.paper_study.suite import write_paper_suite
    from evaluate.paper_study.summary import boundary_text

    if args.write_suite:
        print(write_paper_suite())
        return 0
    command = shlex.split(DEFAULT_COMMAND)
    for flag in ("quick", "no_diagnostics", "no_cache"):
        if getattr(args, flag):
            command.append("--" + flag.replace("_", "-"))
    if args.out != DEFAULT_OUT_DIR:
        command += ["--out", args.out]
    results = reproduce(
        out_dir=args.out,
        n_workers=args.workers,
        cache_dir=None if args.no_cache else args.cache_dir,
        quick=args.quick,
        diagnostics=not args.no_diagnostics,
        progress=not args.no_progress,
        command=shlex.join(command),
    )
    boundary = results["boundary"].get("geometric") or {}
    print(f"failure boundary (geometric): {boundary_text(boundary)}; the paper: climbed at 45 deg, fell at 50 deg")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m evaluate.paper_study", description=__doc__.splitlines()[0], epilog=__doc__
    )
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
