"""List the evaluation suites, or regenerate the factorial ones: ``crawler-gym suites [--write]``.

``--write`` rewrites ``standard.yaml``, ``validation.yaml`` and ``robustness.yaml`` in the package's
suite folder (or ``--out``) from :mod:`crawler_gym.evaluation.suite_design`.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--write", action="store_true", help="regenerate the factorial suites' YAML files")
    parser.add_argument("--out", default=None, help="folder for --write (default: the package's suites)")


def run(args: argparse.Namespace) -> int:
    from crawler_gym.evaluation.suite_design import write_suites
    from crawler_gym.evaluation.suites import load_suite, suites_dir

    if args.write:
        for path in write_suites(args.out):
            print(f"wrote {path}")
        return 0
    for path in sorted(suites_dir().glob("*.yaml")):
        suite = load_suite(path)
        cells = Counter(e.family for e in {(e.family, e.cell): e for e in suite.entries}.values())
        print(json.dumps({"suite": suite.name, "split": suite.split, "episodes": len(suite), "cells_by_family": dict(cells)}))
    return 0
