"""Procedural terrain for crawler_gym: families, Terrain, ElevationMap, level seeds, GridMap.

Pure NumPy / SciPy; nothing here imports PyBullet. ``generate_terrain(family, rng, difficulty,
overrides)`` returns a :class:`Terrain` whose ``boxes`` the simulator loads
(``Simulation.load_terrain(terrain.boxes, terrain.is_wall)``) and whose ``elevation`` is the
ground truth for observations.
"""

from crawler_gym.terrain.elevation import DEFAULT_RESOLUTION_M, ElevationMap, rasterise_boxes
from crawler_gym.terrain.families import ALL as _ALL_FAMILIES
from crawler_gym.terrain.limits import climbable_step_height_m, corner_min_width_m, max_incline_deg
from crawler_gym.terrain.params import Param
from crawler_gym.terrain.registry import (
    family_names,
    generate_terrain,
    get_family,
    parameter_table,
    parameter_tables_markdown,
    parameter_tables_text,
    register_family,
)
from crawler_gym.terrain.seeds import level_seed_for, sample_level_seed, split_of
from crawler_gym.terrain.terrain import CourseProjection, Terrain

for _family in _ALL_FAMILIES:
    register_family(_family)

FAMILIES: tuple[str, ...] = family_names()
PARAMETER_TABLES: dict[str, tuple[Param, ...]] = {name: parameter_table(name) for name in FAMILIES}

__all__ = [
    "DEFAULT_RESOLUTION_M",
    "FAMILIES",
    "PARAMETER_TABLES",
    "CourseProjection",
    "ElevationMap",
    "Param",
    "Terrain",
    "climbable_step_height_m",
    "corner_min_width_m",
    "family_names",
    "generate_terrain",
    "get_family",
    "level_seed_for",
    "max_incline_deg",
    "parameter_table",
    "parameter_tables_markdown",
    "parameter_tables_text",
    "rasterise_boxes",
    "register_family",
    "sample_level_seed",
    "split_of",
]
