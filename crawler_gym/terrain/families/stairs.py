"""``stairs``: a straight flight of ``num_steps`` steps up or down, met head-on or at an angle.

Up: each tread is a box from the ground; the top landing reaches to the end of the level.
Down: the robot starts on a landing ``num_steps * rise_m`` high. Sampled flights are no steeper
than MAX_PITCH_DEG (the run is lengthened when needed); explicit overrides are taken as given.
``approach_deg`` turns the flight's edges against the heading (``run_m`` is measured along the
flight's fall line); sampled flights are met head-on, an oblique one is asked for by override (the
standard suite's stairs cells). The two approach parameters come last in the table so that a level
seed draws the same flight it drew before they existed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from crawler_gym.robot.spec import RobotSpec
from crawler_gym.terrain.common import SIDE, START_DISTANCE, Layout, edge_crossing, map_extent, straight_course
from crawler_gym.terrain.families.base import Family
from crawler_gym.terrain.limits import footprint_m, max_incline_deg
from crawler_gym.terrain.params import Param

MAX_PITCH_DEG = 35.0  # the slope family's top incline, below the friction angle atan(mu)
PARAMS = (
    Param("rise_m", "m", "height of each step", low=0.10, high=0.22, easy=0.10, hard=0.22),
    Param(
        "run_m",
        "m",
        "depth of each tread (sampled runs are lengthened to keep the pitch <= 35 deg)",
        low=0.25,
        high=0.50,
        easy=0.50,
        hard=0.25,
    ),
    Param("num_steps", "-", "number of steps", kind="int", low=2, high=8, easy=2, hard=8),
    Param("direction", "-", "up or down the flight", kind="choice", choices=("up", "down")),
    START_DISTANCE,
    Param(
        "approach_deg",
        "deg",
        "angle between the heading and the flight's fall line, 0 = head-on",
        low=0.0,
        high=45.0,
        sample_range=(0.0, 0.0),
    ),
    SIDE,
)


def _finalize(
    values: dict[str, Any], overrides: Mapping[str, Any], rng: np.random.Generator, spec: RobotSpec
) -> dict[str, Any]:
    if "run_m" not in overrides:
        limit = math.tan(math.radians(min(MAX_PITCH_DEG, max_incline_deg(spec))))
        values["run_m"] = float(min(0.50, max(values["run_m"], values["rise_m"] / limit)))
    return values


def _build(params: dict[str, Any], rng: np.random.Generator, spec: RobotSpec) -> Layout:
    if params["approach_deg"] > 0.0:
        return _build_oblique(params, spec)
    length, _ = footprint_m(spec)
    rise, run, n = params["rise_m"], params["run_m"], int(params["num_steps"])
    x_e = length / 2 + params["start_distance_m"]
    last_edge = x_e + (n - 1) * run
    course, bounds = straight_course(spec, last_edge)
    xmin, xmax, ymin, ymax = map_extent(bounds)
    ylo, yhi = ymin - 0.01, ymax + 0.01
    boxes = []
    if params["direction"] == "up":
        for k in range(n):
            x1 = x_e + (k + 1) * run if k < n - 1 else xmax + 0.01
            boxes.append(_box(x_e + k * run, x1, ylo, yhi, (k + 1) * rise))
        start_z = 0.0
    else:
        boxes.append(_box(xmin - 0.01, x_e, ylo, yhi, n * rise))
        for k in range(n - 1):
            boxes.append(_box(x_e + k * run, x_e + (k + 1) * run, ylo, yhi, (n - 1 - k) * rise))
        start_z = n * rise
    return Layout(boxes=boxes, is_wall=[False] * n, course_xy_m=course, bounds_xy_m=bounds, start_ground_z_m=start_z)


def _build_oblique(params: dict[str, Any], spec: RobotSpec) -> Layout:
    """The flight with its edges turned by approach_deg: nested half-plane boxes, one per riser."""
    from crawler_gym.terrain.geometry import half_plane_box

    rise, run, n = params["rise_m"], params["run_m"], int(params["num_steps"])
    first = edge_crossing(spec, params["approach_deg"], params["side"], params["start_distance_m"])
    normal = first.normal
    # Riser k crosses the course centre line run / cos(a) further on: the treads are run_m deep along n.
    along_x = run / max(float(normal[0]), 1e-9)
    edges = [np.array([first.edge_x_m + k * along_x, 0.0]) for k in range(n)]
    course, bounds = straight_course(spec, first.clear_x_m + (n - 1) * along_x)
    cover = map_extent(bounds)
    if params["direction"] == "up":  # riser k: the half-plane beyond it at (k + 1) rises
        boxes = [half_plane_box(edges[k], first.normal_rad, 0.0, (k + 1) * rise, cover) for k in range(n)]
        start_z = 0.0
    else:  # the landing behind riser 0, then tread k behind riser k + 1, each one rise lower
        boxes = [half_plane_box(edges[0], first.normal_rad + np.pi, 0.0, n * rise, cover)]
        boxes += [
            half_plane_box(edges[k + 1], first.normal_rad + np.pi, 0.0, (n - 1 - k) * rise, cover) for k in range(n - 1)
        ]
        start_z = n * rise
    return Layout(
        boxes=boxes, is_wall=[False] * len(boxes), course_xy_m=course, bounds_xy_m=bounds, start_ground_z_m=start_z
    )


def _box(x0: float, x1: float, y0: float, y1: float, top: float) -> np.ndarray:
    from crawler_gym.terrain.geometry import rect_box

    return rect_box(x0, x1, y0, y1, 0.0, top)


FAMILY = Family("stairs", __doc__.strip().splitlines()[0], PARAMS, _build, _finalize)
