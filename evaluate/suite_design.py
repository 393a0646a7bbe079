"""The factorial design of the built-in ``standard``, ``validation`` and ``robustness`` suites.

Each family is a grid of *cells* over the terrain parameters that make it hard, crossed rather
than moved together along one difficulty diagonal (which left no tall head-on step, no low oblique
one, no steep head-on slope, no oblique stairs):

==============  ==============================================================  =====  =====
family          axes (terrain parameters)                                       cells  seeds
==============  ==============================================================  =====  =====
step            height_m (down -0.40..-0.10, up 0.10..0.40) x approach_deg       32      8
stairs          direction (up, down) x rise_m x approach_deg                     18      8
slope           incline_deg x approach_deg                                       16      8
random_steps    max_height_m x fill_fraction (density)                            9      8
corridor_turns  width_m x turns (1-2) x turn_deg, no step                        16      8
==============  ==============================================================  =====  =====

Every other parameter (run-up, side, block layout, stair count and run, corridor segment lengths,
the commanded speed) is drawn from the level seed at difficulty 0.5. 91 cells x 8 seeds = 728
episodes. With 5 seeds a cell (455 episodes) the reference took 3 min 8 s on 2 cores with
``--workers 2``; 8 seeds keep the slowest policy well inside the benchmark's bound of 20 minutes
a policy while narrowing a cell's success to steps of 1/8.

Every cell but one axis lies inside what the training envs draw (``difficulty=None`` draws each
scaled parameter on its own), so that held-out levels differ from training ones by their seeds, not
their kind; the blocks' fill fraction, for one, is drawn in [0.5, 0.9], so the grid's is too. The
exception is the stairs' approach (20 and 40 deg): ``CrawlerStairs-v0`` samples head-on flights, and
sampling oblique ones changes that env's levels and, measured, takes the reference from above
``fixed`` to level with it on the mixed env's 200 acceptance levels (148 each; synced 168), because
the reference crabs along the risers of oblique flights going up (tests/terrain/test_stairs_oblique.py).
Oblique stairs are therefore a held-out kind for now, to be sampled by a versioned env.

Seed rule (fixed here, written into each file): ``level_seed = split_base + 100_000 * family_index
+ 100 * cell_index + k`` with ``k`` the seed index; ``split_base`` is 2**31 for ``standard`` (the
test split) and 2**30 for ``validation`` (the same cells on other levels, for development).

The ``robustness`` suite re-runs seed 0 of every second cell (46 levels of the test split) under
five perturbations beside the nominal condition: sensor noise, belt friction 0.6 and 1.0 (mu_k),
and the commanded speed fixed at the two ends of its range.

``python -m evaluate.suite_design`` regenerates the YAML files from this module; a test checks that the
committed files are current, so the design and the files never drift apart.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from crawler_gym.contract import SPLIT_RANGES

DESIGN_DIFFICULTY = 0.5  # the difficulty the parameters outside the grid are drawn at
SEEDS_PER_CELL = 8
FAMILY_STRIDE = 100_000
CELL_STRIDE = 100


@dataclass(frozen=True)
class Axis:
    """One factor of a family's grid: a terrain parameter and its levels."""

    param: str
    values: tuple[Any, ...]
    label: str  # short prefix of the value in cell names

    def name_of(self, value: Any) -> str:
        if isinstance(value, str):
            return value
        if self.param == "height_m":  # the sign is the direction: a name without '+' or '-'
            return f"{'up' if value > 0 else 'dn'}{abs(value):.2f}"
        return f"{self.label}{value:g}"


@dataclass(frozen=True)
class FamilyGrid:
    """A family's factorial grid: its env, its axes and the terrain every cell shares."""

    family: str
    env_id: str
    axes: tuple[Axis, ...]
    fixed: tuple[tuple[str, Any], ...] = ()

    def cells(self) -> list[tuple[str, dict[str, Any]]]:
        """(cell name, terrain overrides) of every cell, the last axis varying fastest."""
        out = []
        for values in itertools.product(*(axis.values for axis in self.axes)):
            name = "-".join([self.family, *(axis.name_of(v) for axis, v in zip(self.axes, values))])
            terrain = {**dict(self.fixed), **{axis.param: v for axis, v in zip(self.axes, values)}}
            out.append((name, terrain))
        return out


APPROACH_STEP = Axis("approach_deg", (0.0, 25.0, 50.0, 75.0), "a")
GRIDS: tuple[FamilyGrid, ...] = (
    FamilyGrid(
        "step", "CrawlerStep-v0", (Axis("height_m", (-0.4, -0.3, -0.2, -0.1, 0.1, 0.2, 0.3, 0.4), "h"), APPROACH_STEP)
    ),
    FamilyGrid(
        "stairs",
        "CrawlerStairs-v0",
        (
            Axis("direction", ("up", "down"), ""),
            Axis("rise_m", (0.10, 0.16, 0.22), "r"),
            Axis("approach_deg", (0.0, 20.0, 40.0), "a"),
        ),
    ),
    FamilyGrid(
        "slope",
        "CrawlerSlope-v0",
        (Axis("incline_deg", (10.0, 20.0, 28.0, 35.0), "i"), Axis("approach_deg", (0.0, 30.0, 60.0, 80.0), "a")),
    ),
    FamilyGrid(
        "random_steps",
        "CrawlerRandomSteps-v0",
        (Axis("max_height_m", (0.1, 0.2, 0.3), "h"), Axis("fill_fraction", (0.5, 0.7, 0.9), "f")),
    ),
    FamilyGrid(
        "corridor_turns",
        "CrawlerCorridor-v0",
        (
            Axis("width_m", (0.7, 0.8, 1.0, 1.2), "w"),
            Axis("num_turns", (1, 2), "n"),
            Axis("turn_deg", (45.0, 90.0), "t"),
        ),
        fixed=(("step_height_m", 0.0),),
    ),
)

# The robustness suite's conditions: env kwargs beside the nominal robot and sensors.
ROBUSTNESS_CONDITIONS: tuple[tuple[str, dict[str, Any], str], ...] = (
    ("nominal", {}, "the standard suite's settings"),
    (
        "sensor_noise",
        {"heightmap_noise_m": 0.02, "proprio_noise_std": 0.02},
        "Gaussian noise on every observation: 2 cm on the height map (half a cell), 0.02 on proprioception",
    ),
    (
        "friction_0.6",
        {"domain_randomization": {"friction_scale": [0.75, 0.75]}},
        "belt mu_k 0.6 (nominal 0.8): a dusty floor",
    ),
    (
        "friction_1.0",
        {"domain_randomization": {"friction_scale": [1.25, 1.25]}},
        "belt mu_k 1.0: rubber on dry rough concrete",
    ),
    ("speed_0.2", {"speed_range_mps": [0.2, 0.2]}, "the commanded speed at the slow end of its range"),
    ("speed_0.4", {"speed_range_mps": [0.4, 0.4]}, "the commanded speed at the fast end of its range"),
)


def level_seed(split: str, family_index: int, cell_index: int, k: int) -> int:
    """The seed rule of the module docstring."""
    return SPLIT_RANGES[split][0] + FAMILY_STRIDE * family_index + CELL_STRIDE * cell_index + k


def factorial_groups(split: str, seeds_per_cell: int = SEEDS_PER_CELL) -> list[dict[str, Any]]:
    """Suite groups (the YAML's ``groups``): one per cell, its seeds by the seed rule."""
    groups = []
    for f, grid in enumerate(GRIDS):
        for c, (cell, terrain) in enumerate(grid.cells()):
            seeds = [level_seed(split, f, c, k) for k in range(seeds_per_cell)]
            groups.append(
                {
                    "env_id": grid.env_id,
                    "family": grid.family,
                    "cell": cell,
                    "terrain": terrain,
                    "levels": [{"difficulty": DESIGN_DIFFICULTY, "level_seeds": seeds}],
                }
            )
    return groups


def robustness_groups() -> list[dict[str, Any]]:
    """Seed 0 of every second standard cell, once per condition (family ``<family>@<condition>``
    would mix families: the family stays, the condition is the cell's suffix and a tag)."""
    groups = []
    for condition, env_kwargs, _ in ROBUSTNESS_CONDITIONS:
        for f, grid in enumerate(GRIDS):
            for c, (cell, terrain) in enumerate(grid.cells()):
                if c % 2:
                    continue
                group = {
                    "env_id": grid.env_id,
                    "family": grid.family,
                    "cell": f"{cell}.{condition}",
                    "terrain": terrain,
                    "tags": [f"condition:{condition}"],
                    "levels": [{"difficulty": DESIGN_DIFFICULTY, "level_seeds": [level_seed("test", f, c, 0)]}],
                }
                if env_kwargs:
                    group["env_kwargs"] = env_kwargs
                groups.append(group)
    return groups


def condition_of(tags: Sequence[str]) -> str | None:
    """The robustness condition named in an entry's (or record's) tags, None outside that suite."""
    for tag in tags:
        if tag.startswith("condition:"):
            return tag.split(":", 1)[1]
    return None


def _axes_text() -> str:
    lines = []
    for f, grid in enumerate(GRIDS):
        axes = " x ".join(f"{a.param} {list(a.values)}" for a in grid.axes)
        fixed = f", {dict(grid.fixed)}" if grid.fixed else ""
        lines.append(f"#   {f} {grid.family} ({grid.env_id}): {axes}{fixed}; {len(grid.cells())} cells")
    return "\n".join(lines)


HEADERS = {
    "standard": """\
# The standard held-out suite (benchmark v1): factorial grids over the test split (level seeds in
# [2**31, 2**32)), {seeds} seeds a cell. GENERATED by `python -m evaluate.suite_design` from
# evaluate/suite_design.py (the design and its reasons are there); a test checks it is current.
# Cells, family index first:
{axes}
# Seed rule: level_seed = 2**31 + 100_000 * family_index + 100 * cell_index + k, k = 0..{last}.
# Parameters outside the grid are drawn from default_rng(level_seed) at difficulty 0.5.
""",
    "validation": """\
# The validation suite: the standard suite's cells on the validation split (level seeds in
# [2**30, 2**31)), for developing and tuning policies without looking at the test levels. Never report
# it as a result; the leaderboard uses `standard`. GENERATED by `python -m evaluate.suite_design` from
# evaluate/suite_design.py; a test checks it is current. Cells, family index first:
{axes}
# Seed rule: level_seed = 2**30 + 100_000 * family_index + 100 * cell_index + k, k = 0..{last}.
""",
    "robustness": """\
# The robustness suite: seed 0 of every second cell of the standard suite (the same test levels),
# under each condition below (entry tag `condition:<name>`, cell suffix `.<name>`). GENERATED by
# `python -m evaluate.suite_design` from evaluate/suite_design.py; a test checks it is current.
{conditions}
""",
}
DESCRIPTIONS = {
    "standard": "Test split, benchmark v1: factorial cells of step, stairs, slope, random blocks and corridor turns, {n} episodes.",
    "validation": "Validation split, the standard suite's cells: {n} episodes; for development, not for reporting.",
    "robustness": "Test split: {levels} standard levels under {k} conditions (nominal, sensor noise, friction, speed), {n} episodes.",
}


def suite_data(name: str) -> dict[str, Any]:
    """The suite ``name`` (standard | validation | robustness) as YAML data."""
    if name == "robustness":
        groups, split = robustness_groups(), "test"
    elif name in ("standard", "validation"):
        groups, split = (
            factorial_groups("test" if name == "standard" else "validation"),
            "test" if name == "standard" else "validation",
        )
    else:
        raise ValueError(f"no generated suite {name!r}; the generated ones: {sorted(HEADERS)}")
    n = sum(len(level["level_seeds"]) for g in groups for level in g["levels"])
    description = DESCRIPTIONS[name].format(n=n, levels=n // len(ROBUSTNESS_CONDITIONS), k=len(ROBUSTNESS_CONDITIONS))
    return {"name": name, "description": description, "split": split, "bucket_edges": [0.0, 1.0], "groups": groups}


def suite_yaml(name: str) -> str:
    """The text of the built-in suite file: its header comment, then one flow-style line per cell."""
    data = suite_data(name)
    conditions = "\n".join(f"#   {c}: {json.dumps(kw) if kw else '-'}: {why}" for c, kw, why in ROBUSTNESS_CONDITIONS)
    header = HEADERS[name].format(
        axes=_axes_text(), seeds=SEEDS_PER_CELL, last=SEEDS_PER_CELL - 1, conditions=conditions
    )
    lines = [
        header.rstrip("\n"),
        f"name: {data['name']}",
        f"description: {json.dumps(data['description'])}",
        f"split: {data['split']}",
        f"bucket_edges: {json.dumps(data['bucket_edges'])}",
        "groups:",
    ]
    for g in data["groups"]:
        lines.append(f"  - {json.dumps(g, separators=(', ', ': '))}")
    return "\n".join(lines) + "\n"


GENERATED_SUITES: tuple[str, ...] = ("standard", "validation", "robustness")


def write_suites(folder: str | Path | None = None) -> list[Path]:
    """Write the generated suites into ``folder`` (default: the package's built-in suites)."""
    from crawler_gym.evaluation.suites import suites_dir

    out = Path(folder) if folder is not None else suites_dir()
    paths = []
    for name in GENERATED_SUITES:
        path = out / f"{name}.yaml"
        path.write_text(suite_yaml(name))
        paths.append(path)
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m evaluate.suite_design [--out FOLDER]``: rewrite the generated suites' YAML files."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m evaluate.suite_design", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", default=None, help="folder for the YAML files (default: the package's built-in suites)"
    )
    args = parser.parse_args(argv)
    for path in write_suites(args.out):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
