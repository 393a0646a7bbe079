"""``slope``: a plane ramp rising from the ground, entered across its foot line (the paper's task c).

The foot line is met at ``approach_deg`` between the heading and the slope's fall line; once on
it the robot climbs with pitch atan(tan(i) cos a) and roll atan(tan(i) sin a). 90 deg (driving along
the foot line, never entering) is excluded: the leading and trailing corners cross the foot line
W tan(a) apart, which already at 80 deg makes the level about 7 m long.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from crawler_gym.robot.spec import RobotSpec
from crawler_gym.terrain.common import SIDE, START_DISTANCE, Layout, edge_crossing, map_extent, straight_course
from crawler_gym.terrain.families.base import Family
from crawler_gym.terrain.geometry import box_row
from crawler_gym.terrain.params import Param

BURY_M = 0.1  # the ramp's top face starts this far below ground so its lower end stays hidden
PARAMS = (
    Param("incline_deg", "deg", "inclination of the ramp", low=0.0, high=35.0, easy=0.0, hard=35.0),
    Param(
        "approach_deg",
        "deg",
        "angle between the heading and the ramp's fall line, 0 = straight up it",
        low=0.0,
        high=80.0,
        easy=0.0,
        hard=80.0,
    ),
    SIDE,
    START_DISTANCE,
)


def ramp_box(
    foot_xy: tuple[float, float], normal_rad: float, incline_rad: float, cover: tuple[float, float, float, float]
) -> np.ndarray:
    """A tilted box whose top face is the plane through the foot line rising along the normal.

    Thick enough that its underside stays below ground over ``cover``, and wide enough to span it.
    """
    n = np.array([math.cos(normal_rad), math.sin(normal_rad)])
    t = np.array([-n[1], n[0]])
    xmin, xmax, ymin, ymax = cover
    corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]]) - np.asarray(foot_xy)
    depth = max(float(np.max(corners @ n)), 0.1)
    along = corners @ t
    ci, si = math.cos(incline_rad), math.sin(incline_rad)
    length = BURY_M + depth / ci + 0.01
    thickness = depth * si + 0.2
    up = np.array([ci * n[0], ci * n[1], si])
    normal = np.array([-si * n[0], -si * n[1], ci])
    mid_t = (along.min() + along.max()) / 2
    foot = np.array([foot_xy[0] + mid_t * t[0], foot_xy[1] + mid_t * t[1], 0.0])
    # Top-face point at s = -length/2 + BURY_M along ``up`` is the foot.
    centre = foot - (-length / 2 + BURY_M) * up - thickness / 2 * normal
    half = (length / 2, (along.max() - along.min()) / 2 + 0.01, thickness / 2)
    return box_row(centre, half, yaw_rad=normal_rad, pitch_rad=-incline_rad)


def _build(params: dict[str, Any], rng: np.random.Generator, spec: RobotSpec) -> Layout:
    edge = edge_crossing(spec, params["approach_deg"], params["side"], params["start_distance_m"])
    course, bounds = straight_course(spec, edge.clear_x_m)
    incline = math.radians(params["incline_deg"])
    boxes = []
    if incline > 1e-6:
        boxes.append(ramp_box((edge.edge_x_m, 0.0), edge.normal_rad, incline, map_extent(bounds)))
    return Layout(boxes=boxes, is_wall=[False] * len(boxes), course_xy_m=course, bounds_xy_m=bounds)


FAMILY = Family("slope", __doc__.strip().splitlines()[0], PARAMS, _build)
