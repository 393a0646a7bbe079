"""The family registry and :func:`generate_terrain`."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec
from crawler_gym.terrain.common import map_extent
from crawler_gym.terrain.elevation import DEFAULT_RESOLUTION_M, rasterise_boxes
from crawler_gym.terrain.families.base import Family
from crawler_gym.terrain.families.mixed import MIXABLE, check_proportions, draw_family
from crawler_gym.terrain.params import Param, check_difficulty, resolve_params, validate_overrides
from crawler_gym.terrain.seeds import sample_level_seed, split_of
from crawler_gym.terrain.terrain import Terrain

_REGISTRY: dict[str, Family] = {}


def register_family(family: Family) -> None:
    if family.name in _REGISTRY:
        raise ValueError(f"terrain family {family.name!r} is already registered")
    _REGISTRY[family.name] = family


def get_family(name: str) -> Family:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown terrain family {name!r}; allowed: {list(_REGISTRY)}") from None


def family_names() -> tuple[str, ...]:
    """The registered families' names, in registration order."""
    return tuple(_REGISTRY)


def parameter_table(name: str) -> tuple[Param, ...]:
    """The parameters of a family (names, ranges, units, docs)."""
    return get_family(name).params


def parameter_tables_text() -> str:
    """All families' parameter tables as text (for docstrings and error messages)."""
    return "\n".join(f.table() for f in _REGISTRY.values())


def parameter_tables_markdown() -> str:
    """All families' parameter tables as Markdown (the terrain guide embeds this)."""
    out = []
    for fam in _REGISTRY.values():
        out.append(f"### `{fam.name}`\n\n{fam.doc}\n")
        out.append("| parameter | unit | allowed | sampled | meaning |\n|---|---|---|---|---|")
        for p in fam.params:
            row = p.table_row()
            cells = [f"`{p.name}`", p.unit, row["range"], row["difficulty"], p.doc]
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        out.append("")
    return "\n".join(out)


def generate_terrain(
    family: str,
    rng: np.random.Generator | None = None,
    difficulty: float | None = None,
    overrides: Mapping[str, Any] | None = None,
    spec: RobotSpec = DEFAULT_SPEC,
    level_seed: int | None = None,
    resolution_m: float = DEFAULT_RESOLUTION_M,
) -> Terrain:
    """Generate one level of ``family``.

    The level is a pure function of (family, level_seed, difficulty, overrides, spec): everything
    is drawn from ``np.random.default_rng(level_seed)``. Without ``level_seed`` one is drawn from
    ``rng`` in the train range; with it, ``rng`` is not used. ``difficulty`` in [0, 1] scales the
    parameters (None: each drawn uniformly over its range); ``overrides`` replace sampled values
    and are validated against the family's table (unknown names or out-of-range values raise
    ValueError listing what is allowed).
    """
    fam = get_family(family)
    difficulty = check_difficulty(difficulty)
    if level_seed is None:
        if rng is None:
            raise ValueError("generate_terrain needs rng or level_seed")
        level_seed = sample_level_seed("train", rng)
    split_of(level_seed)  # validates the range
    level_rng = np.random.default_rng(int(level_seed))
    overrides = dict(overrides or {})
    values = _resolve(fam, level_rng, difficulty, overrides, spec)
    meta: dict[str, Any] = {}
    if fam.name == "mixed":
        drawn = get_family(draw_family(values["proportions"], level_rng))
        meta = {"requested_family": "mixed", "proportions": dict(values["proportions"])}
        fam, values = drawn, _resolve(drawn, level_rng, difficulty, values[drawn.name], spec)
    return build_terrain(fam, values, level_rng, spec, int(level_seed), difficulty, resolution_m, meta)


def check_overrides(family: str, overrides: Mapping[str, Any]) -> dict[str, Any]:
    """``overrides`` validated against ``family``'s parameter table without generating a level.

    Unknown names and values outside a parameter's range raise ValueError in one line naming the
    parameter, the value and what is allowed (for ``mixed``, its proportions and per-family
    overrides too). What depends on the sampled values (a family's ``finalize``) is left to
    :func:`generate_terrain`; this check is cheap enough for every entry of a suite at load.
    """
    fam = get_family(family)
    checked = validate_overrides(fam.name, fam.params, overrides, one_line=True)
    if fam.name == "mixed":
        if "proportions" in checked:
            check_proportions(checked["proportions"])
        for name in MIXABLE:
            if name in checked:
                check_overrides(name, checked[name])
    return checked


def _resolve(
    fam: Family, rng: np.random.Generator, difficulty: float | None, overrides: Mapping[str, Any], spec: RobotSpec
) -> dict[str, Any]:
    values = resolve_params(fam.name, fam.params, rng, difficulty, overrides)
    if fam.finalize is not None:
        values = fam.finalize(values, overrides, rng, spec)
    return values


def build_terrain(
    fam: Family,
    values: dict[str, Any],
    level_rng: np.random.Generator,
    spec: RobotSpec,
    level_seed: int,
    difficulty: float | None,
    resolution_m: float = DEFAULT_RESOLUTION_M,
    meta: dict[str, Any] | None = None,
) -> Terrain:
    layout = fam.build(values, level_rng, spec)
    boxes = np.array(layout.boxes, dtype=np.float64).reshape(-1, 10)
    elevation = rasterise_boxes(boxes, map_extent(layout.bounds_xy_m), resolution_m)
    for a in (boxes, elevation.heights_m):
        a.setflags(write=False)
    return Terrain(
        family=fam.name,
        params=_jsonable(values),
        boxes=boxes,
        is_wall=np.array(layout.is_wall, dtype=bool).reshape(len(boxes)),
        elevation=elevation,
        start_xy_m=np.asarray(layout.start_xy_m, dtype=np.float64),
        start_yaw_rad=float(layout.start_yaw_rad),
        start_ground_z_m=float(layout.start_ground_z_m),
        course_xy_m=np.asarray(layout.course_xy_m, dtype=np.float64),
        bounds_xy_m=tuple(float(v) for v in layout.bounds_xy_m),  # type: ignore[arg-type]
        level_seed=level_seed,
        difficulty=difficulty,
        meta=dict(meta or {}),
    )


def _jsonable(values: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in values.items():
        if isinstance(v, Mapping):
            out[k] = _jsonable(v)
        elif isinstance(v, (bool, np.bool_)):
            out[k] = bool(v)
        elif isinstance(v, (int, np.integer)):
            out[k] = int(v)
        elif isinstance(v, (float, np.floating)):
            out[k] = float(v)
        else:
            out[k] = v
    return out
