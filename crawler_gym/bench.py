"""Measure simulation speed: physics substeps/s (flat ground, a 0.30 m step) and their split
between Bullet's stepSimulation and the belt model. Prints a table and writes JSON.

Sections are functions ``(seconds) -> list[Row]`` registered in ``SECTIONS``; later issues add
theirs (e.g. env steps/s) with :func:`register_section`, and the table and JSON carry them all.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass
class Row:
    """One measured case: ``rate`` events per second of ``unit`` plus free-form details."""

    section: str
    case: str
    rate: float
    unit: str
    details: dict[str, float] = field(default_factory=dict)


Section = Callable[[float], list[Row]]
SECTIONS: dict[str, Section] = {}


def register_section(name: str, function: Section) -> None:
    """Add a section (a later registration of the same name replaces the earlier)."""
    SECTIONS[name] = function


def _physics_rows(case: str, sim: Any, run_episode: Callable[[], tuple[float, float]], seconds: float) -> Row:
    """Run episodes until ``seconds`` of wall time inside ``Simulation.step``; one row.

    ``rate`` is substeps per wall second; ``rate_cpu`` per second of this thread's CPU time, which
    other processes on a shared machine do not inflate. The Bullet / belt split comes from the
    Simulation's wall-clock timers (their ratio), scaled to the CPU time per substep.
    """
    sim.timers.reset()
    wall_s = 0.0
    cpu_s = 0.0
    episodes = 0
    while wall_s < seconds:
        wall, cpu = run_episode()
        wall_s += wall
        cpu_s += cpu
        episodes += 1
    timers = sim.timers
    n = max(timers.substeps, 1)
    timed = timers.bullet_s + timers.belt_s
    cpu_us = cpu_s / n * 1e6
    bullet_us = cpu_us * timers.bullet_s / timed if timed > 0 else math.nan
    belt_us = cpu_us * timers.belt_s / timed if timed > 0 else math.nan
    return Row(
        section="physics",
        case=case,
        rate=timers.substeps / wall_s,
        unit="substeps/s",
        details={
            "rate_cpu": timers.substeps / cpu_s if cpu_s > 0 else math.nan,
            "cpu_us_per_substep": cpu_us,
            "bullet_us": bullet_us,
            "belt_us": belt_us,
            "belt_over_bullet": timers.belt_s / timers.bullet_s if timers.bullet_s > 0 else math.nan,
            "substeps": float(timers.substeps),
            "episodes": float(episodes),
            "physics_dt_s": sim.physics_dt_s,
        },
    )


def physics_section(seconds: float, **sim_kwargs: Any) -> list[Row]:
    """Substeps/s with the belt model: driving on flat ground (flippers level, a gentle turn), and
    climbing a 0.30 m step with the scripted schedule. ``sim_kwargs`` go to ``Simulation``."""
    import numpy as np

    from crawler_gym.robot import DEFAULT_SPEC
    from crawler_gym.sim import Simulation
    from crawler_gym.sim.scenarios import CONTROL_DT_S, StepClimbSchedule, step_boxes

    rows = []
    with Simulation(**sim_kwargs) as sim:
        n = max(1, round(CONTROL_DT_S / sim.physics_dt_s))
        clock = time.perf_counter
        cpu_clock = time.thread_time

        def flat_episode() -> tuple[float, float]:
            # flippers level: all six belt links on the ground, the most contacts on flat ground
            sim.load_terrain(np.zeros((0, 10)))
            sim.reset_robot((0.0, 0.0, None), 0.0, (0.0, 0.0, 0.0, 0.0))
            sim.set_drive(0.3, 0.2)
            spent = cpu = 0.0
            for _ in range(round(10.0 / CONTROL_DT_S)):
                t0, c0 = clock(), cpu_clock()
                sim.step(n)
                spent += clock() - t0
                cpu += cpu_clock() - c0
            return spent, cpu

        height = 0.30
        step_x = 1.0

        def step_episode() -> tuple[float, float]:
            sim.load_terrain(step_boxes(height, start_x_m=step_x))
            schedule = StepClimbSchedule(step_x, height, spec=DEFAULT_SPEC)
            sim.reset_robot((0.0, 0.0, None), 0.0, schedule.initial())
            sim.set_drive(0.3, 0.0)
            spent = cpu = 0.0
            for _ in range(round(10.0 / CONTROL_DT_S)):
                state = sim.robot_state()
                sim.set_flipper_targets(schedule(state.position_m, state.pitch_rad))
                t0, c0 = clock(), cpu_clock()
                sim.step(n)
                spent += clock() - t0
                cpu += cpu_clock() - c0
            return spent, cpu

        flat_episode()  # warm-up (URDF cache, allocations)
        rows.append(_physics_rows("flat", sim, flat_episode, seconds))
        rows.append(_physics_rows(f"step_{height:.2f}m", sim, step_episode, seconds))
    return rows


register_section("physics", physics_section)


def terrain_section(seconds: float, levels: int = 7) -> list[Row]:
    """Milliseconds to generate a level and load it into the simulator, median over levels of the
    hardest difficulty (the most boxes), one row a family."""
    import numpy as np

    from crawler_gym.sim import Simulation
    from crawler_gym.terrain import FAMILIES, generate_terrain

    rows = []
    with Simulation() as sim:
        for family in FAMILIES:
            build_ms, load_ms = [], []
            for i in range(levels):
                t0 = time.perf_counter()
                terrain = generate_terrain(family, level_seed=500 + i, difficulty=1.0)
                t1 = time.perf_counter()
                sim.load_terrain(terrain.boxes, terrain.is_wall)
                t2 = time.perf_counter()
                build_ms.append((t1 - t0) * 1e3)
                load_ms.append((t2 - t1) * 1e3)
            total = float(np.median(np.add(build_ms, load_ms)))
            rows.append(Row(section="terrain", case=family, rate=1e3 / total, unit="levels/s",
                            details={"build_ms": float(np.median(build_ms)), "load_ms": float(np.median(load_ms)),
                                     "build_and_load_ms": total, "boxes": float(len(terrain.boxes))}))  # fmt: skip
    return rows


register_section("terrain", terrain_section)


def _register_env_sections() -> None:
    """The envs' sections (env steps/s per id, two-process scaling, controller cost)."""
    from crawler_gym.envs.bench import SECTIONS as ENV_SECTIONS

    for name, function in ENV_SECTIONS.items():
        register_section(name, function)


_register_env_sections()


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
    }
    try:
        import pybullet

        info["pybullet_api"] = pybullet.getAPIVersion()
    except Exception:  # pragma: no cover - reported, not fatal
        info["pybullet_api"] = None
    try:
        import os

        info["load_average"] = os.getloadavg()
        info["cpu_count"] = os.cpu_count()
    except (AttributeError, OSError):
        pass
    return info


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seconds", type=float, default=3.0, help="measured time per case (default 3)")
    parser.add_argument("--out", default="bench.json", help="JSON output path (default bench.json; '-' for none)")
    parser.add_argument(
        "--sections",
        default=None,
        help=f"comma-separated sections to run (default all: {', '.join(SECTIONS)})",
    )


def run(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.seconds) and args.seconds > 0):
        print(f"--seconds must be > 0, got {args.seconds}", file=sys.stderr)
        return 2
    names = list(SECTIONS) if not args.sections else [s.strip() for s in args.sections.split(",") if s.strip()]
    unknown = [n for n in names if n not in SECTIONS]
    if unknown:
        print(f"unknown section(s) {unknown}; available: {list(SECTIONS)}", file=sys.stderr)
        return 2
    rows: list[Row] = []
    for name in names:
        rows.extend(SECTIONS[name](args.seconds))
    print(_format_table(rows))
    if args.out and args.out != "-":
        payload = {
            "machine": _machine(),
            "seconds_per_case": args.seconds,
            "rows": [asdict(r) for r in rows],
        }
        with open(args.out, "w", encoding="utf-8") as handle:
            json.dump(payload, handle, indent=2)
        print(f"wrote {args.out}")
    return 0
