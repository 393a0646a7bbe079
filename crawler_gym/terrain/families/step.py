"""``step``: one straight step, up or down, met at an approach angle (the paper's tasks a and d).

Up: a box of height ``height_m`` fills the half-plane beyond the edge. Down: the robot starts on
a platform of height ``-height_m`` that ends at the edge; beyond it is the ground plane.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from crawler_gym.robot.spec import RobotSpec
from crawler_gym.terrain.common import SIDE, START_DISTANCE, Layout, edge_crossing, map_extent, straight_course
from crawler_gym.terrain.families.base import Family
from crawler_gym.terrain.geometry import half_plane_box
from crawler_gym.terrain.params import Param

MIN_HEIGHT_M = 0.05
PARAMS = (
    Param(
        "height_m",
        "m",
        "step height, positive up, negative down; |height| in [0.05, 0.40] "
        "(difficulty sets |height|; the sign is down with probability down_fraction)",
        low=-0.40,
        high=0.40,
        easy=0.05,
        hard=0.40,
    ),
    Param(
        "approach_deg",
        "deg",
        "angle between the robot's heading and the step's normal, 0 = head-on",
        low=0.0,
        high=75.0,
        easy=0.0,
        hard=75.0,
    ),
    SIDE,
    Param(
        "down_fraction",
        "-",
        "probability that a sampled step goes down (ignored when height_m is given)",
        low=0.0,
        high=1.0,
        sample_range=(0.5, 0.5),
    ),
    START_DISTANCE,
)


def _finalize(
    values: dict[str, Any], overrides: Mapping[str, Any], rng: np.random.Generator, spec: RobotSpec
) -> dict[str, Any]:
    coin = float(rng.uniform())  # always drawn: overriding height_m must not shift later draws
    if "height_m" not in overrides and coin < values["down_fraction"]:
        values["height_m"] = -values["height_m"]
    if abs(values["height_m"]) < MIN_HEIGHT_M - 1e-12:
        raise ValueError(
            f"step.height_m={values['height_m']!r}: |height_m| must be in [{MIN_HEIGHT_M}, 0.40] m "
            "(negative = step down)"
        )
    return values


def _build(params: dict[str, Any], rng: np.random.Generator, spec: RobotSpec) -> Layout:
    h = float(params["height_m"])
    edge = edge_crossing(spec, params["approach_deg"], params["side"], params["start_distance_m"])
    course, bounds = straight_course(spec, edge.clear_x_m)
    cover = map_extent(bounds)
    edge_xy = (edge.edge_x_m, 0.0)
    if h > 0:
        box = half_plane_box(edge_xy, edge.normal_rad, 0.0, h, cover)
        start_z = 0.0
    else:
        box = half_plane_box(edge_xy, edge.normal_rad + np.pi, 0.0, -h, cover)
        start_z = -h
    return Layout(boxes=[box], is_wall=[False], course_xy_m=course, bounds_xy_m=bounds, start_ground_z_m=start_z)


FAMILY = Family("step", __doc__.strip().splitlines()[0], PARAMS, _build, _finalize)
