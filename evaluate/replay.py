"""Replay committed results: re-run their episodes with today's code and compare record by record.

A refactor that must change no episode (a move, a rename, a reformat) changes the code fingerprint,
so the episode cache cannot tell whether the committed rows still hold; this re-runs them, without
the cache, and reports every record that differs. Run from the repository root::

    python -m evaluate.replay evaluate/results/geometric__standard.json --per-cell 1
    python -m evaluate.replay evaluate/results/*__standard.json --per-cell 1 --workers 2

``--per-cell K`` replays the first K entries (in suite order) of every cell and every run, ``--all``
every episode. Exit status 0 when every replayed record equals the committed one, 1 otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from crawler_gym.evaluation.protocol import evaluate
from crawler_gym.evaluation.results import read_results
from crawler_gym.evaluation.suites import load_suite


def sampled_entry_ids(records: Sequence[Any], per_cell: int | None) -> set[str]:
    """The entry ids to replay: the first ``per_cell`` of each cell in record order, or all (None)."""
    chosen: dict[str, list[str]] = {}
    for record in records:
        ids = chosen.setdefault(record.cell or record.entry_id, [])
        if record.entry_id not in ids and (per_cell is None or len(ids) < per_cell):
            ids.append(record.entry_id)
    return {entry_id for ids in chosen.values() for entry_id in ids}


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def differences(committed: dict[str, Any], replayed: dict[str, Any]) -> list[str]:
    """Field names whose values differ between two record dicts."""
    keys = sorted(set(committed) | set(replayed))
    return [key for key in keys if not _same(committed.get(key), replayed.get(key))]


def _suite_of(meta: dict[str, Any]) -> Any:
    """The suite a results file ran: the built-in one of its name, else the file it was read from."""
    try:
        return load_suite(meta["suite"])
    except (ValueError, FileNotFoundError):
        return load_suite(Path(str(meta.get("suite_source", ""))))


def replay_file(path: Path, per_cell: int | None, workers: int) -> tuple[int, list[str]]:
    """Replay one results file; returns (episodes compared, one line per differing record)."""
    results = read_results(path)
    meta = results.metadata
    wanted = sampled_entry_ids(results.records, per_cell)
    suite = _suite_of(meta)
    replayed = evaluate(
        list(meta["policy_specs"]),
        suite,
        runs=list(meta["seeds"]),
        name=meta["policy"],
        entries=lambda entry: entry.entry_id in wanted,
        cache_dir=None,
        n_workers=workers,
        progress=False,
    )
    committed = {(r.entry_id, r.run): r.to_dict() for r in results.records if r.entry_id in wanted}
    problems = []
    for record in replayed:
        key = (record.entry_id, record.run)
        if key not in committed:
            problems.append(f"{path.name}: {key} replayed but not committed")
            continue
        fields = differences(committed.pop(key), record.to_dict())
        if fields:
            problems.append(f"{path.name}: {key} differs in {', '.join(fields)}")
    problems += [f"{path.name}: {key} committed but not replayed" for key in committed]
    return len(replayed), problems


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m evaluate.replay", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("results", nargs="+", type=Path, help="results files to replay")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--per-cell", type=int, default=1, help="entries replayed per cell and run (default 1)")
    group.add_argument("--all", action="store_true", help="replay every episode")
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: the cores)")
    args = parser.parse_args(argv)
    total, failures = 0, []
    for path in args.results:
        start = time.perf_counter()
        count, problems = replay_file(path, None if args.all else args.per_cell, args.workers)
        total += count
        failures += problems
        status = "identical" if not problems else f"{len(problems)} differ"
        print(f"{path}: {count} episodes replayed, {status} ({time.perf_counter() - start:.0f} s)", flush=True)
    for line in failures:
        print(line)
    print(f"{total} episodes replayed, {len(failures)} differences")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
