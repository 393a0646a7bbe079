"""Rewrite results files of the first format (one JSON file) in the current one (a JSON header and
its episodes as xz JSON lines), and prove that nothing changed: ``python tools/convert_results.py
evaluate/results evaluate/validation``.

For every file it compares, before and after, the metadata and the records exactly as stored (their
JSON text, key order included) and the records as read (``EpisodeRecord`` equality), then rewrites
the file once more and checks that the bytes are the same. Files already in the current format are
checked and left as they are.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from crawler_gym.evaluation.results import (
    PLAIN_RESULTS_FORMAT,
    episodes_path,
    read_results,
    read_stored,
    rewrite_results,
)


def _stored(path: Path) -> tuple[str, str]:
    data, raw_records = read_stored(path)
    return json.dumps(data["metadata"]), json.dumps(raw_records)


def convert(path: Path) -> int:
    """Convert one file, raising AssertionError if anything differs; the number of records."""
    if json.loads(path.read_text()).get("format") != PLAIN_RESULTS_FORMAT:
        return -len(read_results(path).records)
    before, read_before = _stored(path), read_results(path).records
    rewrite_results(path)
    after, read_after = _stored(path), read_results(path).records
    assert before == after, f"{path}: the stored metadata or records changed"
    assert read_before == read_after, f"{path}: the records as read changed"
    header, episodes = path.read_bytes(), episodes_path(path).read_bytes()
    rewrite_results(path)
    assert (path.read_bytes(), episodes_path(path).read_bytes()) == (header, episodes), (
        f"{path}: a second write gave other bytes"
    )
    return len(read_after)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", type=Path, help="folders of <policy>__<suite>.json results files")
    args = parser.parse_args(argv)
    converted = kept = records = 0
    for folder in args.folders:
        for path in sorted(folder.glob("*.json")):
            count = convert(path)
            converted, kept, records = converted + (count >= 0), kept + (count < 0), records + abs(count)
            print(f"{path}: {abs(count)} records, {'converted, identical' if count >= 0 else 'already current'}")
    print(
        f"{converted} files converted, metadata and records identical; {kept} already current and read; {records} records"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
