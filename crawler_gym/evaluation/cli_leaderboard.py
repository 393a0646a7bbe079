"""Rank the rows of results files against a reference: ``crawler-gym leaderboard FILE_OR_FOLDER...``.

Each argument is a results file written by ``crawler-gym eval`` (``<name>__<suite>.json``) or a
folder of them. Per suite: the main table (success, the normalised score against ``--reference``,
progress, tip-overs, provenance), the headline (success with each family weighted once, paired
with the reference over the same levels) and what the success cost; partial files are listed, not
ranked. Printed, and written to ``--out`` when given.

Examples:
  crawler-gym leaderboard runs/eval/results
  crawler-gym leaderboard mine__standard.json geometric__standard.json --out board.md
  crawler-gym leaderboard runs/eval/results --reference residual-random
"""

from __future__ import annotations

import argparse
from pathlib import Path

from crawler_gym.usage import output_file


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``crawler-gym leaderboard`` options."""
    parser.add_argument("results", nargs="+", metavar="RESULTS", help="results JSON files, or folders of them")
    parser.add_argument("--reference", default="geometric", help="the row the others are scored and paired against")
    parser.add_argument("--out", default=None, help="also write the Markdown to this file")


def run(args: argparse.Namespace) -> int:
    """Print (and write) the comparison; bad or missing files raise a one-line error."""
    from crawler_gym.evaluation.leaderboard import render_comparison
    from crawler_gym.evaluation.results import load_results_dir, read_results

    by_file = {}  # a file given twice (itself and in its folder) counts once
    for given in args.results:
        path = Path(given)
        if path.is_dir():
            found = load_results_dir(path)
            if not found:
                raise FileNotFoundError(f"no results files in the folder {given!r}")
            by_file.update({Path(r.path).resolve(): r for r in found})
        elif path.is_file():
            by_file[path.resolve()] = read_results(path)
        else:
            raise FileNotFoundError(f"no results file or folder {given!r}")
    seen: dict[tuple[str, str], Path] = {}
    for path, result in by_file.items():  # one row a (policy, suite): a second file would replace the first unseen
        first = seen.setdefault((result.policy, result.suite), path)
        if first != path:
            raise ValueError(
                f"{path} and {first} both hold policy {result.policy!r} on suite {result.suite!r}; give one"
            )
    results = list(by_file.values())
    policies = sorted({r.policy for r in results})
    if args.reference not in policies:
        raise ValueError(
            f"--reference {args.reference!r} is no row of the results given; their rows: {', '.join(policies)}"
        )
    text = render_comparison(results, args.reference)
    if args.out is not None:
        output_file(args.out, "--out").write_text(text)
    print(text, end="")
    if args.out is not None:
        print(f"wrote {args.out}")
    return 0
