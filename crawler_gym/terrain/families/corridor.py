"""``corridor``: a walled corridor with 0-3 turns, optionally with a step inside (the paper's task b).

The robot starts inside the first straight, a cap wall 0.3 m behind it. Turns of ``turn_deg``
go left or right at random, keeping the heading within 90 deg of the start so the corridor never
folds back on itself. Walls are ``wall_height_m`` above the floor beside them (at least 0.5 m).
With turns the width is at least ``limits.corner_min_width_m(turn) + 0.01``: what the robot with
its flippers raised (0.614 x 0.59 m) needs to round the corner; that peaks at 0.665 m near 55 deg
(0.634 m at 90 deg). With the flippers level (1.19 m long) narrow corners need the flippers up.
A step (``step_height_m`` >= 0.03 m) raises the floor of the last straight, wall to wall.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec
from crawler_gym.terrain.common import START_DISTANCE, Layout
from crawler_gym.terrain.families.base import Family
from crawler_gym.terrain.geometry import box_row
from crawler_gym.terrain.limits import corner_min_width_m, footprint_m
from crawler_gym.terrain.params import Param

WALL_THICKNESS_M = 0.10
CAP_GAP_M = 0.3  # free space between the robot's rear and the cap wall behind it
MIN_STEP_M = 0.03  # smaller steps are left out
MIN_INNER_WALL_M = 0.5  # shortest inner wall between two corners (sets the segment length floor)
WIDTH_MARGIN_M = 0.05
MAX_WIDTH_M = 2.0
CORNER_MARGIN_M = 0.01  # beyond the exact corner width of the raised footprint


def min_width_m(spec: RobotSpec) -> float:
    return spec.full_width_m + WIDTH_MARGIN_M


_DEFAULT_MIN_W = min_width_m(DEFAULT_SPEC)
PARAMS = (
    Param(
        "width_m",
        "m",
        f"free width between the walls, from spec.full_width_m + {WIDTH_MARGIN_M} "
        f"({_DEFAULT_MIN_W:.3f} m for the default robot) to {MAX_WIDTH_M}",
        low=round(_DEFAULT_MIN_W, 6),
        high=MAX_WIDTH_M,
        easy=MAX_WIDTH_M,
        hard=round(_DEFAULT_MIN_W, 6),
    ),
    Param("num_turns", "-", "number of turns", kind="int", low=0, high=3, easy=0, hard=3),
    Param(
        "turn_deg", "deg", "heading change at each turn (direction random)", low=30.0, high=90.0, easy=30.0, hard=90.0
    ),
    Param(
        "segment_length_m",
        "m",
        "centre-line length of each straight after a turn (lengthened when the corners need it)",
        low=1.2,
        high=3.0,
        sample_range=(1.5, 2.0),
    ),
    Param(
        "step_height_m",
        "m",
        "height of a step up inside the last straight (< 0.03 = none)",
        low=0.0,
        high=0.20,
        easy=0.0,
        hard=0.20,
    ),
    Param("wall_height_m", "m", "wall height above the floor beside it", low=0.5, high=1.5, sample_range=(0.6, 0.6)),
    START_DISTANCE,
)


def _finalize(
    values: dict[str, Any], overrides: Mapping[str, Any], rng: np.random.Generator, spec: RobotSpec
) -> dict[str, Any]:
    lo = min_width_m(spec)
    if "width_m" not in overrides:
        # The table's range is for the default robot: map the sampled value onto this robot's range.
        u = (values["width_m"] - _DEFAULT_MIN_W) / (MAX_WIDTH_M - _DEFAULT_MIN_W)
        values["width_m"] = float(lo + u * (MAX_WIDTH_M - lo))
    if "step_height_m" not in overrides and values["step_height_m"] < MIN_STEP_M:
        values["step_height_m"] = 0.0
    if values["num_turns"] > 0:
        values = _fit_corners(values, overrides, spec)
    if values["width_m"] < lo - 1e-9:
        raise ValueError(
            f"corridor.width_m={values['width_m']!r} is narrower than this robot allows: "
            f"[{lo:.3f}, {MAX_WIDTH_M}] m (spec.full_width_m + {WIDTH_MARGIN_M})"
        )
    return values


def _fit_corners(values: dict[str, Any], overrides: Mapping[str, Any], spec: RobotSpec) -> dict[str, Any]:
    """Make the width and turn angle passable (``corner_min_width_m`` + CORNER_MARGIN_M).

    A sampled width is widened; a given width with a sampled turn moves the turn to the nearest
    passable angle; both given and impassable is an error.
    """
    need = corner_min_width_m(spec, values["turn_deg"]) + CORNER_MARGIN_M
    if values["width_m"] >= need:
        return values
    if "width_m" not in overrides:
        values["width_m"] = float(min(MAX_WIDTH_M, need))
        return values
    if "turn_deg" not in overrides:
        angles = np.linspace(30.0, 90.0, 601)
        ok = np.array([corner_min_width_m(spec, a) + CORNER_MARGIN_M <= values["width_m"] for a in angles])
        if ok.any():
            values["turn_deg"] = float(angles[ok][np.argmin(np.abs(angles[ok] - values["turn_deg"]))])
            return values
    raise ValueError(
        f"corridor.width_m={values['width_m']!r} is too narrow for turns of {values['turn_deg']!r} deg: "
        f"the robot with raised flippers needs >= {need:.3f} m there (limits.corner_min_width_m + {CORNER_MARGIN_M})"
    )


def turn_signs(rng: np.random.Generator, num_turns: int, turn_rad: float) -> list[int]:
    """Random turn directions keeping the cumulative heading within +-90 deg."""
    signs, heading = [], 0.0
    for _ in range(num_turns):
        s = 1 if rng.uniform() < 0.5 else -1
        if abs(heading + s * turn_rad) > math.pi / 2 + 1e-9:
            s = -s
        signs.append(s)
        heading += s * turn_rad
    return signs


def _offset_polyline(points: np.ndarray, offset: float) -> np.ndarray:
    """Polyline shifted ``offset`` to the left of its direction, with mitred corners."""
    d = np.diff(points, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    n = np.stack([-d[:, 1], d[:, 0]], axis=1)
    out = [points[0] + offset * n[0]]
    for k in range(1, len(points) - 1):
        bis = n[k - 1] + n[k]
        out.append(points[k] + offset * bis / (1.0 + float(n[k - 1] @ n[k])))
    out.append(points[-1] + offset * n[-1])
    return np.array(out)


def _wall_boxes(face: np.ndarray, outward: float, turns: list[int], left: bool, height: float) -> list[np.ndarray]:
    """Boxes whose inner face follows ``face``; walls at outer corners are extended to close the gap."""
    boxes = []
    t = WALL_THICKNESS_M
    for k in range(len(face) - 1):
        p, q = face[k], face[k + 1]
        d = (q - p) / np.linalg.norm(q - p)
        n = np.array([-d[1], d[0]]) * outward  # away from the corridor
        ext0 = t if k > 0 and _is_outer(turns[k - 1], left) else 0.0
        ext1 = t if k < len(turns) and _is_outer(turns[k], left) else 0.0
        a, b = p - ext0 * d, q + ext1 * d
        centre = (a + b) / 2 + n * t / 2
        half_len = float(np.linalg.norm(b - a)) / 2
        boxes.append(
            box_row((centre[0], centre[1], height / 2), (half_len, t / 2, height / 2), yaw_rad=math.atan2(d[1], d[0]))
        )
    return boxes


def _is_outer(sign: int, left: bool) -> bool:
    return (sign > 0 and not left) or (sign < 0 and left)


def _build(params: dict[str, Any], rng: np.random.Generator, spec: RobotSpec) -> Layout:
    length, _ = footprint_m(spec)
    w = params["width_m"]
    n_turns = int(params["num_turns"])
    turn = math.radians(params["turn_deg"])
    signs = turn_signs(rng, n_turns, turn)
    retreat = w / 2 * math.tan(turn / 2)  # how far an inner corner eats into a straight
    seg = max(params["segment_length_m"], 2 * retreat + MIN_INNER_WALL_M)
    step_h = params["step_height_m"] if params["step_height_m"] >= MIN_STEP_M else 0.0
    first = length / 2 + params["start_distance_m"] + (w / 2 if n_turns else 0.0)
    # Along the last straight: where the step starts (if any) and where the goal lies.
    step_s = (retreat + 0.3) if n_turns else first
    last = max(seg, retreat + length / 2 + 1.0)
    if step_h:
        last = max(last, step_s + length / 2 + 1.5)
    if not n_turns:
        lengths = [first + (last - first if step_h else seg)]
    else:
        lengths = [first] + [seg] * (n_turns - 1) + [last]
    heading, pts = 0.0, [np.zeros(2)]
    headings = []
    for k, seg_len in enumerate(lengths):
        headings.append(heading)
        pts.append(pts[-1] + seg_len * np.array([math.cos(heading), math.sin(heading)]))
        if k < n_turns:
            heading += signs[k] * turn
    course = np.array(pts)
    d_last = np.array([math.cos(headings[-1]), math.sin(headings[-1])])
    cap_x = -length / 2 - CAP_GAP_M
    wall_line = course.copy()
    wall_line[0] = [cap_x, 0.0]
    wall_line[-1] = course[-1] + 1.0 * d_last
    wall_h = params["wall_height_m"] + step_h
    boxes = _wall_boxes(_offset_polyline(wall_line, w / 2), +1.0, signs, True, wall_h)
    boxes += _wall_boxes(_offset_polyline(wall_line, -w / 2), -1.0, signs, False, wall_h)
    t = WALL_THICKNESS_M
    boxes.append(box_row((cap_x - t / 2, 0.0, wall_h / 2), (t / 2, w / 2 + t, wall_h / 2)))
    is_wall = [True] * len(boxes)
    if step_h:
        s_end = float(np.linalg.norm(wall_line[-1] - course[-2]))
        mid = course[-2] + d_last * (step_s + s_end) / 2
        boxes.append(
            box_row(
                (mid[0], mid[1], step_h / 2), ((s_end - step_s) / 2, w / 2 + t / 2, step_h / 2), yaw_rad=headings[-1]
            )
        )
        is_wall.append(False)
    corners = np.concatenate([_offset_polyline(wall_line, s * (w / 2 + t)) for s in (1, -1)])
    lo, hi = corners.min(axis=0) - 0.2, corners.max(axis=0) + 0.2
    bounds = (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))
    return Layout(boxes=boxes, is_wall=is_wall, course_xy_m=course, bounds_xy_m=bounds)


FAMILY = Family("corridor", __doc__.strip().splitlines()[0], PARAMS, _build, _finalize)
