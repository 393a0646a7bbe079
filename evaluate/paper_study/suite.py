"""The paper suite: its tasks and cases, the seed rule, and the generated ``paper.yaml``."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

SEED_BASE = 2**31 + 900_000  # test split; level_seed = SEED_BASE + 1000 * task_index + 100 * seed + case
STEP_HEIGHT_M = 0.30
STEP_ANGLES_DEG: tuple[float, ...] = tuple(float(a) for a in range(0, 65, 5))
# Task (b)'s cells: width (m; the robot is 0.59 m wide) x number of turns x turn angle, no step.
CORRIDOR_WIDTHS_M: tuple[float, ...] = (0.7, 0.8, 1.0, 1.2)
CORRIDOR_TURNS: tuple[tuple[int, float], ...] = ((1, 45.0), (2, 45.0), (1, 90.0), (2, 90.0))
CORRIDORS: tuple[tuple[float, int, float], ...] = tuple((w, n, t) for w in CORRIDOR_WIDTHS_M for n, t in CORRIDOR_TURNS)
SLOPE_INCLINES_DEG: tuple[float, ...] = (10.0, 15.0, 20.0, 25.0, 30.0, 35.0)
SLOPE_SIDE_APPROACH_DEG = 80.0  # the slope family's maximum approach_deg
IRREGULAR_HEIGHTS_M: tuple[float, ...] = (0.10, 0.15, 0.20, 0.25, 0.30)
IRREGULAR_APPROACH_DEG = 45.0  # the random_steps family's maximum (block grid rotation)
SUITE_DIFFICULTY = 0.5  # parameters the paper does not fix are drawn at this difficulty
TASKS: tuple[str, ...] = ("step_approach", "corridor_wall", "slope_side", "irregular_side_steps")
# Levels per case: the built-in suite (crawler-gym eval --suite paper) and the reproduction's.
SUITE_SEEDS: Mapping[str, int] = {"step_approach": 1, "corridor_wall": 2, "slope_side": 1, "irregular_side_steps": 2}
REPRODUCTION_SEEDS: Mapping[str, int] = {
    "step_approach": 5,
    "corridor_wall": 3,
    "slope_side": 3,
    "irregular_side_steps": 3,
}
MAX_SEEDS_PER_CASE = 50

# What the paper reports (section 3), quoted for the table.
PAPER_CLAIMS: Mapping[str, str] = {
    "step_approach": "0.30 m step climbed at 45 deg; at 50 deg the roll grew before the left front flipper "
    "touched the step and the robot fell",
    "corridor_wall": "turning close to the wall, the flippers did not touch it",
    "slope_side": "a 30 deg slope climbed from the side",
    "irregular_side_steps": "irregular steps crossed from the side, posture following the terrain",
}


def cases() -> dict[str, list[tuple[str, str, dict[str, Any]]]]:
    """Per task, its cases: (id stem, env id, terrain overrides), in table order."""
    return {
        "step_approach": [
            (
                f"step_h{STEP_HEIGHT_M:.2f}_a{a:02.0f}",
                "CrawlerStep-v0",
                {"height_m": STEP_HEIGHT_M, "approach_deg": a, "side": "right"},
            )
            for a in STEP_ANGLES_DEG
        ],
        "corridor_wall": [
            (
                f"corridor_w{w:.2f}_t{n}x{t:.0f}",
                "CrawlerCorridor-v0",
                {"width_m": w, "num_turns": n, "turn_deg": t, "step_height_m": 0.0},
            )
            for w, n, t in CORRIDORS
        ],
        "slope_side": [
            (
                f"slope_i{i:.0f}_a{SLOPE_SIDE_APPROACH_DEG:.0f}",
                "CrawlerSlope-v0",
                {"incline_deg": i, "approach_deg": SLOPE_SIDE_APPROACH_DEG},
            )
            for i in SLOPE_INCLINES_DEG
        ],
        "irregular_side_steps": [
            (
                f"irregular_h{h:.2f}",
                "CrawlerRandomSteps-v0",
                {"max_height_m": h, "approach_deg": IRREGULAR_APPROACH_DEG},
            )
            for h in IRREGULAR_HEIGHTS_M
        ],
    }


# The reproduction keeps the episode end it was first run with (a stall of 8 s ends an episode, the
# registered time limit), not the leaderboard's level budgets: its numbers stay comparable across runs.
PAPER_EPISODE_END: dict[str, Any] = {"stuck_time_s": 8.0, "time_budget_factor": None}


def level_seed(task: str, case_index: int, seed_index: int) -> int:
    """Test-split level seed of a task's case and seed: SEED_BASE + 1000 task + 100 seed + case."""
    return SEED_BASE + 1000 * TASKS.index(task) + 100 * seed_index + case_index


def paper_suite_data(seeds: Mapping[str, int] | None = None) -> dict[str, Any]:
    """The paper suite as YAML data: ``seeds[task]`` levels per case (default :data:`SUITE_SEEDS`).

    Seed s of a case is the same level whatever the count, so a suite with more seeds extends one
    with fewer (the reproduction's extends the built-in ``paper`` suite).
    """
    counts = {**SUITE_SEEDS, **dict(seeds or {})}
    for task, n in counts.items():
        if task not in TASKS:
            raise ValueError(f"unknown task {task!r} in seeds; allowed: {list(TASKS)}")
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_SEEDS_PER_CASE:
            raise ValueError(f"seeds[{task!r}]={n!r} must be an integer in [1, {MAX_SEEDS_PER_CASE}]")
    entries = [
        {
            "id": f"{stem}_s{s}",
            "env_id": env_id,
            "difficulty": SUITE_DIFFICULTY,
            "level_seed": level_seed(task, c, s),
            "terrain": dict(terrain),
            "tags": [task],
        }
        for task, task_cases in cases().items()
        for c, (stem, env_id, terrain) in enumerate(task_cases)
        for s in range(counts[task])
    ]
    return {
        "name": "paper",
        "description": "The paper's tasks: 0.30 m step at 0-60 deg, turning beside walls, side slopes 10-35 deg, "
        "irregular steps from the side.",
        "split": "test",
        "bucket_edges": [0.0, 1.0],
        "defaults": {"env_kwargs": dict(PAPER_EPISODE_END)},
        "entries": entries,
    }


_SUITE_HEADER = """\
# The paper's scenarios (section 3 of Kanazawa, Sato, Morita, "Obstacle-aware Autonomous Flipper
# Control Method Based on Terrain Geometry"). GENERATED by `python -m evaluate.paper_study --write-suite`
# (evaluate/paper_study/suite.py); a test checks it is current. Every entry fixes the parameters the
# paper varies and leaves the rest (speed 0.2-0.4 m/s, run-up, block layout, corridor segment
# lengths) to its level seed at difficulty 0.5.
#   step_approach        (a) a 0.30 m step up at approach 0-60 deg in 5 deg steps, its right side met
#                        first as in the paper's Fig. 5; the paper climbed at 45 deg and fell at 50 deg.
#   corridor_wall        (b) turning close to a wall in a narrow corridor (no step inside); the paper saw
#                        no flipper-wall contact (counted: flipper_collisions).
#   slope_side           (c) slopes of 10-35 deg approached from the side: approach_deg 80, the slope
#                        family's maximum (at 90 the robot would drive along the ramp's foot line and never
#                        enter it; at 80 its roll on the ramp is atan(tan(i) sin 80 deg), 98 % of the incline).
#   irregular_side_steps (d) fields of irregular blocks (random_steps) of growing height, the block grid
#                        turned 45 deg (the family's maximum) against the heading.
# Seed rule (test split): level_seed = 2**31 + 900_000 + 1_000 * task_index + 100 * seed_index + case_index.
# The reproduction (python -m evaluate.paper_study) runs more seeds per case; its seed 0 (and 1) levels are these.
# Episodes end as the reproduction was first run: stuck after 8 s without progress, the registered
# time limit (the defaults below override the leaderboard's level budgets).
"""


def paper_suite_yaml(seeds: Mapping[str, int] | None = None) -> str:
    """The text of the built-in ``paper.yaml`` (header comment, then one flow-style line per entry)."""
    data = paper_suite_data(seeds)
    lines = [
        _SUITE_HEADER.rstrip("\n"),
        f"name: {data['name']}",
        f"description: {json.dumps(data['description'])}",
        f"split: {data['split']}",
        f"bucket_edges: {json.dumps(data['bucket_edges'])}",
        f"defaults: {{env_kwargs: {json.dumps(data['defaults']['env_kwargs'])}}}",
        "entries:",
    ]
    for e in data["entries"]:
        terrain = ", ".join(f"{k}: {_yaml_scalar(v)}" for k, v in e["terrain"].items())
        lines.append(
            f"  - {{id: {e['id']}, env_id: {e['env_id']}, difficulty: {e['difficulty']}, level_seed: {e['level_seed']}, "
            f"terrain: {{{terrain}}}, tags: [{', '.join(e['tags'])}]}}"
        )
    return "\n".join(lines) + "\n"


def _yaml_scalar(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def write_paper_suite(path: str | Path | None = None, seeds: Mapping[str, int] | None = None) -> Path:
    """Write the paper suite YAML (default ``paper.yaml`` in :func:`~crawler_gym.evaluation.suites.suites_dir`)
    and return its path."""
    from crawler_gym.evaluation.suites import suites_dir

    out = Path(path) if path is not None else suites_dir() / "paper.yaml"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(paper_suite_yaml(seeds))
    return out


def task_of(entry_tags: Sequence[str]) -> str:
    """The paper task an entry belongs to (its first tag among :data:`TASKS`)."""
    for tag in entry_tags:
        if tag in TASKS:
            return tag
    raise ValueError(f"entry tags {list(entry_tags)} name none of the paper's tasks {list(TASKS)}")
