"""``mixed``: draws one family by ``proportions``, then generates it (per-family overrides allowed).

``overrides={"proportions": {"step": 2, "slope": 1}, "step": {"height_m": 0.3}}`` draws step two
times in three and fixes its height. The returned Terrain carries the drawn family's name and
parameters; ``meta`` records ``requested_family="mixed"`` and the proportions.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from crawler_gym.robot.spec import RobotSpec
from crawler_gym.terrain.common import Layout
from crawler_gym.terrain.families.base import Family
from crawler_gym.terrain.params import Param

MIXABLE = ("step", "random_steps", "slope", "stairs", "corridor")
DEFAULT_PROPORTIONS = {name: 1.0 for name in MIXABLE}
PARAMS = (
    Param(
        "proportions",
        "-",
        f"relative weight of each family among {list(MIXABLE)} (missing = 0)",
        kind="dict",
        default=DEFAULT_PROPORTIONS,
    ),
) + tuple(Param(name, "-", f"overrides for {name} when it is drawn", kind="dict", default={}) for name in MIXABLE)


def check_proportions(proportions: Mapping[str, Any]) -> dict[str, float]:
    unknown = sorted(set(proportions) - set(MIXABLE))
    if unknown:
        raise ValueError(f"mixed.proportions: unknown family {unknown}; allowed: {list(MIXABLE)}")
    out: dict[str, float] = {}
    for name, weight in proportions.items():
        if (
            isinstance(weight, bool)
            or not isinstance(weight, (int, float, np.integer, np.floating))
            or not math.isfinite(float(weight))
            or float(weight) < 0
        ):
            raise ValueError(f"mixed.proportions[{name!r}]={weight!r} must be a finite number >= 0")
        out[name] = float(weight)
    if sum(out.values()) <= 0:
        raise ValueError(f"mixed.proportions must have a positive weight, got {dict(proportions)}")
    return out


def draw_family(proportions: Mapping[str, float], rng: np.random.Generator) -> str:
    names = [n for n in MIXABLE if proportions.get(n, 0.0) > 0]
    weights = np.array([proportions[n] for n in names])
    return names[int(rng.choice(len(names), p=weights / weights.sum()))]


def _finalize(
    values: dict[str, Any], overrides: Mapping[str, Any], rng: np.random.Generator, spec: RobotSpec
) -> dict[str, Any]:
    values["proportions"] = check_proportions(values["proportions"])
    for name, family in _families().items():
        table = {p.name: p for p in family.params}
        unknown = sorted(set(values[name]) - set(table))
        if unknown:
            raise ValueError(f"mixed.{name}: unknown {name} parameter(s) {unknown}; allowed:\n{family.table()}")
        for key, value in values[name].items():
            table[key].validate(value, name)
    return values


def _families() -> dict[str, Family]:
    from crawler_gym.terrain.families import corridor, random_steps, slope, stairs, step

    return {f.name: f for f in (step.FAMILY, random_steps.FAMILY, slope.FAMILY, stairs.FAMILY, corridor.FAMILY)}


def _build(params: dict[str, Any], rng: np.random.Generator, spec: RobotSpec) -> Layout:
    raise RuntimeError("mixed levels are built by generate_terrain through the drawn family")


FAMILY = Family("mixed", __doc__.strip().splitlines()[0], PARAMS, _build, _finalize)
