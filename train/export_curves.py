"""Write each committed baseline seed's ``curves.csv`` from its TensorBoard log, and check it:
``python -m train.export_curves baselines``.

The card draws its curves from ``curves.csv`` (:mod:`train.cards`); this exports the
seeds whose ``tb/`` was committed before the CSV existed, and proves the CSV reads back exactly the
steps and values of the log's curve tags. New exports write the CSV themselves.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from train.cards import CURVE_TAGS, CURVES_FILE, read_curves, read_scalars, write_curves


def export(seed_dir: Path) -> int:
    """Write and check one seed's CSV; the number of points."""
    logged = read_scalars(seed_dir)
    written = read_curves(write_curves(logged, seed_dir / CURVES_FILE))
    for tag, _ in CURVE_TAGS:
        steps, values = logged.get(tag, ([], []))
        got_steps, got_values = written.get(tag, ([], []))
        assert list(got_steps) == list(steps) and list(got_values) == list(values), f"{seed_dir}: {tag} differs"
    return sum(len(steps) for steps, _ in written.values())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("root", type=Path, help="folder of baselines (<name>/seed*/tb/)")
    args = parser.parse_args(argv)
    seeds = sorted(p for p in args.root.glob("*/seed*") if (p / "tb").is_dir())
    for seed_dir in seeds:
        print(f"{seed_dir / CURVES_FILE}: {export(seed_dir)} points, identical to the TensorBoard log's")
    return 0


if __name__ == "__main__":
    sys.exit(main())
