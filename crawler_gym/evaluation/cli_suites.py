"""List the built-in evaluation suites: ``crawler-gym suites``, one JSON line each (name, split,
episodes, cells by family). Pass any of them, or a suite YAML of your own, to ``crawler-gym eval --suite``.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No options: the command lists every built-in suite."""


def run(args: argparse.Namespace) -> int:
    from crawler_gym.evaluation.suites import load_suite, suites_dir

    for path in sorted(suites_dir().glob("*.yaml")):
        suite = load_suite(path)
        cells = Counter(e.family for e in {(e.family, e.cell): e for e in suite.entries}.values())
        print(
            json.dumps(
                {"suite": suite.name, "split": suite.split, "episodes": len(suite), "cells_by_family": dict(cells)}
            )
        )
    return 0
