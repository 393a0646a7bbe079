"""Measure speed: ``crawler-gym bench [--sections NAME ...] [--seconds S] [--out PATH]``.

Sections (each case measured for ``--seconds``):

* ``physics``: physics substeps/s (flat ground, a 0.30 m step) and their split between Bullet's
  stepSimulation and the belt model;
* ``terrain``: generating and loading a level per family; the expansion and smoothed grid-map layers;
* ``envs``: env steps/s for every id and the split of a step (physics, observation, the rest);
* ``scaling``: two processes stepping an env at once against one;
* ``control``: the geometric controller's geometry and ``predict`` (one observation, a batch of 8)
  as a share of an env step;
* ``panda`` (needs the bench extra, panda-gym; skipped with a line on stderr without it):
  CrawlerStep-v0 and panda-gym's PandaPush-v3 stepped in one process in alternating windows, each
  rate and their ratio (:mod:`crawler_gym.bench.panda`);
* ``training`` (needs the training extra; about four minutes, so only when named): CrawlerMixed-v0's
  envs in one process, in ``crawler-gym train``'s worker processes (and with 1 to 4 of them), PPO's
  and residual PPO's training rate with the same workers, their ratios and the hours for 10M steps,
  SAC's rate, and the reference ``predict`` as a share of an env step.

A line on stderr as each case starts and ends; the table on stdout; the rows and the machine in JSON.
A section is a function ``(seconds) -> list[Row]`` in :data:`SECTIONS`; :func:`register_section`
adds one, and the table and JSON carry it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
from dataclasses import asdict
from typing import Any

from crawler_gym.bench import control, envs, panda, physics, terrain, training
from crawler_gym.bench.timing import Row, Section
from crawler_gym.usage import UsageError, output_file

SECTIONS: dict[str, Section] = {
    "physics": physics.section,
    "terrain": terrain.section,
    "envs": envs.section,
    "scaling": envs.scaling_section,
    "control": control.section,
    "panda": panda.section,
    "training": training.section,
}

# Run when --sections is not given: all but the long ones that need an extra.
OPT_IN = ("training",)

__all__ = ["OPT_IN", "SECTIONS", "Row", "Section", "add_arguments", "register_section", "run"]


def register_section(name: str, function: Section) -> None:
    """Add a section (a later registration of the same name replaces the earlier)."""
    SECTIONS[name] = function


def _format_table(rows: list[Row]) -> str:
    header = ("section", "case", "rate", "unit", "details")
    lines = []
    for r in rows:
        details = " ".join(f"{k}={v:.4g}" for k, v in r.details.items())
        lines.append((r.section, r.case, f"{r.rate:,.0f}", r.unit, details))
    widths = [max(len(h), *(len(line[i]) for line in lines)) if lines else len(h) for i, h in enumerate(header)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths[:-1]) + "  {}"
    out = [fmt.format(*header), fmt.format(*("-" * w for w in widths[:-1]), "-" * 7)]
    out += [fmt.format(*line) for line in lines]
    return "\n".join(out)


def _machine() -> dict[str, Any]:
    info: dict[str, Any] = {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
    }
    try:
        import pybullet

        info["pybullet_api"] = pybullet.getAPIVersion()
    except Exception:  # pragma: no cover - reported, not fatal
        info["pybullet_api"] = None
    try:
        info["load_average"] = os.getloadavg()
    except (AttributeError, OSError):  # not on every platform
        pass
    return info


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--sections",
        nargs="+",
        default=None,
        metavar="NAME",
        help=f"sections to run, space- or comma-separated (default: {' '.join(n for n in SECTIONS if n not in OPT_IN)}; "
        f"also: {' '.join(OPT_IN)})",
    )
    parser.add_argument("--seconds", type=float, default=3.0, help="measured time per case (default: 3)")
    parser.add_argument("--out", default="bench.json", help="JSON output path, '-' for none (default: bench.json)")


def run(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.seconds) and args.seconds > 0):
        raise UsageError(f"--seconds must be a finite number > 0, got {args.seconds}")
    default = [name for name in SECTIONS if name not in OPT_IN]
    names = [name for item in args.sections or default for name in item.split(",") if name]
    unknown = [n for n in names if n not in SECTIONS]
    if unknown:
        raise UsageError(f"unknown section(s) {unknown}; available: {list(SECTIONS)}")
    if args.out != "-":
        output_file(args.out, "--out")  # before measuring, not after
    rows: list[Row] = []
    for name in names:
        rows.extend(SECTIONS[name](args.seconds))
    print(_format_table(rows))
    if args.out != "-":
        payload = {
            "machine": _machine(),
            "seconds_per_case": args.seconds,
            "rows": [asdict(r) for r in rows],
        }
        with open(args.out, "w", encoding="utf-8") as handle:
            json.dump(payload, handle, indent=2)
        print(f"wrote {args.out}")
    return 0
