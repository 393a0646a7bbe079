"""Draw a terrain level: ``crawler-gym terrain --family step --seed 3 --out step.png``."""

from __future__ import annotations

import argparse
import json
import time

from crawler_gym.terrain.registry import family_names, generate_terrain, parameter_tables_text
from crawler_gym.usage import import_extra, json_object, output_file


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--family", default="step", choices=list(family_names()), help="terrain family")
    parser.add_argument("--seed", type=int, default=0, help="level seed (train [0, 2^30), test [2^31, 2^32))")
    parser.add_argument("--difficulty", type=float, default=None, help="difficulty in [0, 1] (default: sample)")
    parser.add_argument(
        "--terrain",
        type=json_object,
        default=None,
        metavar="JSON",
        help='parameter overrides, e.g. \'{"height_m": 0.3, "approach_deg": 45}\'',
    )
    parser.add_argument("--out", default=None, help="PNG path (default: runs/terrain/<family>.png)")
    parser.add_argument("--list-params", action="store_true", help="print every family's parameters and exit")


def run(args: argparse.Namespace) -> int:
    if args.list_params:
        print(parameter_tables_text())
        return 0
    out = output_file(args.out or f"runs/terrain/{args.family}.png", "--out")
    import_extra("matplotlib", "drawing a level")
    from crawler_gym.terrain.plot import draw_terrain  # matplotlib only when drawing

    t0 = time.perf_counter()
    terrain = generate_terrain(args.family, level_seed=args.seed, difficulty=args.difficulty, overrides=args.terrain)
    build_ms = (time.perf_counter() - t0) * 1e3
    out = draw_terrain(terrain, out)
    print(json.dumps({"out": str(out), "build_ms": round(build_ms, 2), **terrain.to_dict()}, indent=None))
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(prog="crawler-gym terrain", description=__doc__)
    add_arguments(parser)
    return run(parser.parse_args())


if __name__ == "__main__":
    raise SystemExit(main())
