"""``random_steps``: a field of flat-topped blocks of random heights and sizes (the paper's task a).

The field is a rectangle cut into rows and columns of random widths (``block_size_m`` times
0.6-1.4); each cell holds a block with probability ``fill_fraction`` whose height is uniform in
[0, max_height_m] (blocks under 1 cm are left out). The field is turned by ``approach_deg`` and
placed so the first block the robot's swept band meets lies ``start_distance_m`` ahead.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from crawler_gym.robot.spec import RobotSpec
from crawler_gym.terrain.common import SIDE, START_DISTANCE, Layout, straight_course
from crawler_gym.terrain.families.base import Family
from crawler_gym.terrain.geometry import box_footprint_corners, rect_box
from crawler_gym.terrain.limits import footprint_m
from crawler_gym.terrain.params import Param

MIN_BLOCK_HEIGHT_M = 0.01
SIZE_SPREAD = 0.4  # row / column widths are block_size_m * U(1 - spread, 1 + spread)
PARAMS = (
    Param(
        "max_height_m",
        "m",
        "tallest block; heights are uniform in [0, max_height_m]",
        low=0.0,
        high=0.30,
        easy=0.03,
        hard=0.30,
    ),
    Param("block_size_m", "m", "mean side of a block", low=0.2, high=1.0, sample_range=(0.3, 0.6)),
    Param(
        "fill_fraction",
        "-",
        "probability that a cell of the field holds a block",
        low=0.0,
        high=1.0,
        sample_range=(0.5, 0.9),
    ),
    Param("field_length_m", "m", "extent of the field along the course", low=1.0, high=4.0, sample_range=(2.0, 3.0)),
    Param("field_width_m", "m", "extent of the field across the course", low=1.0, high=4.0, sample_range=(2.5, 3.5)),
    Param(
        "approach_deg",
        "deg",
        "rotation of the block grid against the heading",
        low=0.0,
        high=45.0,
        sample_range=(0.0, 45.0),
    ),
    SIDE,
    START_DISTANCE,
)


def _cuts(rng: np.random.Generator, extent_m: float, mean_m: float) -> np.ndarray:
    """Cut positions from 0 to extent with gaps of mean_m * U(1 -+ spread); the last gap absorbs the rest."""
    n_max = int(math.ceil(extent_m / (mean_m * (1 - SIZE_SPREAD)))) + 1
    gaps = mean_m * rng.uniform(1 - SIZE_SPREAD, 1 + SIZE_SPREAD, size=n_max)
    cuts = np.concatenate([[0.0], np.cumsum(gaps)])
    cuts = cuts[cuts < extent_m - 0.5 * mean_m * (1 - SIZE_SPREAD)]
    return np.append(cuts, extent_m)


def band_extent_x(boxes: np.ndarray, half_width_m: float) -> tuple[float, float]:
    """Smallest and largest x of the boxes' footprints inside the band |y| <= half_width_m."""
    lo, hi = math.inf, -math.inf
    for poly in box_footprint_corners(boxes)[:, ::2, :]:  # the 4 distinct xy corners (z = -e, then +e)
        pts = _clip_band(_convex_order(poly), half_width_m)
        if len(pts):
            lo = min(lo, float(pts[:, 0].min()))
            hi = max(hi, float(pts[:, 0].max()))
    return lo, hi


def _convex_order(pts: np.ndarray) -> np.ndarray:
    c = pts.mean(axis=0)
    return pts[np.argsort(np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0]))]


def _clip_band(poly: np.ndarray, half: float) -> np.ndarray:
    """Sutherland-Hodgman clip of a convex polygon to -half <= y <= half."""
    for sign in (1.0, -1.0):
        out = []
        n = len(poly)
        for k in range(n):
            p, q = poly[k], poly[(k + 1) % n]
            pin, qin = sign * p[1] <= half, sign * q[1] <= half
            if pin:
                out.append(p)
            if pin != qin:
                t = (half * sign - p[1]) / (q[1] - p[1])
                out.append(p + t * (q - p))
        poly = np.array(out).reshape(-1, 2)
        if not len(poly):
            break
    return poly


def _build(params: dict[str, Any], rng: np.random.Generator, spec: RobotSpec) -> Layout:
    length, width = footprint_m(spec)
    fl, fw = params["field_length_m"], params["field_width_m"]
    xs = _cuts(rng, fl, params["block_size_m"])
    ys = _cuts(rng, fw, params["block_size_m"]) - fw / 2
    nx, ny = len(xs) - 1, len(ys) - 1
    heights = rng.uniform(0.0, params["max_height_m"], size=(ny, nx))
    filled = rng.uniform(size=(ny, nx)) < params["fill_fraction"]
    yaw = math.radians(params["approach_deg"]) * (1.0 if params["side"] == "left" else -1.0)
    rows = []
    for i in range(ny):
        for j in range(nx):
            h = heights[i, j]
            if filled[i, j] and h >= MIN_BLOCK_HEIGHT_M:
                rows.append(rect_box(xs[j], xs[j + 1], ys[i], ys[i + 1], 0.0, h, yaw))
    boxes = np.array(rows).reshape(-1, 10)
    lo, hi = band_extent_x(boxes, width / 2) if len(boxes) else (math.inf, -math.inf)
    if not math.isfinite(lo):
        lo, hi = 0.0, fl  # nothing in the robot's path: treat the field's extent as the feature
    shift = length / 2 + params["start_distance_m"] - lo
    boxes[:, 0] += shift
    course, bounds = straight_course(spec, hi + shift)
    return Layout(boxes=list(boxes), is_wall=[False] * len(boxes), course_xy_m=course, bounds_xy_m=bounds)


FAMILY = Family("random_steps", __doc__.strip().splitlines()[0], PARAMS, _build)
