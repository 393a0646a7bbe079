"""Reproduce the paper's experiments (section 3) with the reference controller and write the report.

Examples:
  python -m crawler_gym.evaluation.cli_paper                 # everything -> evaluate/paper/ (~10 min on 2 cores)
  python -m crawler_gym.evaluation.cli_paper --quick         # one level per case, no diagnostics (~2 min)
  python -m crawler_gym.evaluation.cli_paper --write-suite   # regenerate evaluate/suites/paper.yaml only

Writes RESULTS.md (ours beside the paper, the failure boundary, diagnoses), results.json and the
figures (fig5_step45.png, fig_step_sweep.png, fig_step_failure*.png). Finished episodes are cached in
--cache-dir, keyed by a hash of the crawler_gym sources (a changed physics or controller runs them again).
"""

from __future__ import annotations

import argparse
import shlex
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``crawler-gym paper`` options."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    from crawler_gym.evaluation.cli_eval import add_episode_run_arguments

    parser.add_argument("--out", default="evaluate/paper", help="output folder (default evaluate/paper)")
    add_episode_run_arguments(parser)
    parser.add_argument("--quick", action="store_true", help="one level per case and no diagnostics (a smoke run)")
    parser.add_argument("--no-diagnostics", action="store_true", help="only the reference controller and the synced baseline")
    parser.add_argument("--write-suite", action="store_true", help="write evaluate/suites/paper.yaml and exit")


def run(args: argparse.Namespace) -> int:
    from crawler_gym.evaluation import paper

    if args.write_suite:
        print(paper.write_paper_suite())
        return 0
    if args.workers is not None and args.workers < 1:
        raise SystemExit(f"--workers must be >= 1, got {args.workers}")
    command = ["python", "-m", "crawler_gym.evaluation.cli_paper"]
    for flag in ("quick", "no_diagnostics", "no_cache"):
        if getattr(args, flag):
            command.append("--" + flag.replace("_", "-"))
    if args.out != "evaluate/paper":
        command += ["--out", args.out]
    results = paper.reproduce(
        out_dir=args.out, n_workers=args.workers, cache_dir=None if args.no_cache else args.cache_dir, quick=args.quick,
        diagnostics=not args.no_diagnostics, progress=not args.no_progress, command=shlex.join(command),
    )  # fmt: skip
    boundary = results["boundary"].get("geometric") or {}
    print(f"failure boundary (geometric): {paper.boundary_text(boundary)}; the paper: climbed at 45 deg, fell at 50 deg")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="crawler-gym paper", description=__doc__.splitlines()[0], epilog=__doc__)
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
