"""Layout shared by the families: start pose, course, bounds and map extent around a feature."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from crawler_gym.robot.spec import RobotSpec
from crawler_gym.terrain.limits import footprint_m
from crawler_gym.terrain.params import Param

GOAL_BEYOND_M = 1.5  # the robot's centre must travel this far past the point where it fully left the feature
BOUNDS_BEHIND_M = 1.0  # free ground behind the robot's rear at the start
BOUNDS_AHEAD_M = 1.0  # free ground past the goal line
BOUNDS_HALF_WIDTH_M = 2.0  # lateral half-width of straight levels
# The map covers the bounds plus this margin: the observation patch reaches at most
# hypot(1.36, 0.96) = 1.67 m from the robot centre.
MAP_MARGIN_M = 1.8

START_DISTANCE = Param(
    "start_distance_m",
    "m",
    "free flat ground between the robot's front (flippers level) and the first contact with the feature",
    low=0.3,
    high=2.0,
    sample_range=(0.8, 1.2),
)
SIDE = Param(
    "side",
    "-",
    "which side of the robot meets the feature first (sign of the approach angle)",
    kind="choice",
    choices=("left", "right"),
)


@dataclass
class Layout:
    """What a family's builder returns (before rasterisation)."""

    boxes: list[np.ndarray]
    is_wall: list[bool]
    course_xy_m: np.ndarray
    bounds_xy_m: tuple[float, float, float, float]
    start_xy_m: np.ndarray = field(default_factory=lambda: np.zeros(2))
    start_yaw_rad: float = 0.0
    start_ground_z_m: float = 0.0


def map_extent(bounds: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    xmin, xmax, ymin, ymax = bounds
    return (xmin - MAP_MARGIN_M, xmax + MAP_MARGIN_M, ymin - MAP_MARGIN_M, ymax + MAP_MARGIN_M)


@dataclass(frozen=True)
class EdgeCrossing:
    """A straight course over a straight edge line met at ``approach_rad`` (robot at origin, heading +x)."""

    edge_x_m: float  # where the edge line crosses the course centre line
    normal_rad: float  # direction of the edge's normal (into the feature)
    clear_x_m: float  # x at which the robot's last corner crosses the edge line

    @property
    def normal(self) -> np.ndarray:
        return np.array([math.cos(self.normal_rad), math.sin(self.normal_rad)])


def edge_crossing(spec: RobotSpec, approach_deg: float, side: str, start_distance_m: float) -> EdgeCrossing:
    """Place an edge so that the robot's first corner is ``start_distance_m`` before it.

    The edge line through (edge_x, 0) with normal n = (cos a, +-sin a): the leading front corner
    meets it (W / 2) tan a before edge_x, the trailing rear corner leaves it (W / 2) tan a after.
    """
    length, width = footprint_m(spec)
    a = math.radians(approach_deg)
    spread = width / 2 * math.tan(a)
    edge_x = length / 2 + start_distance_m + spread
    normal = a if side == "left" else -a
    return EdgeCrossing(edge_x_m=edge_x, normal_rad=normal, clear_x_m=edge_x + spread)


def straight_course(spec: RobotSpec, clear_x_m: float) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """Course from the origin to GOAL_BEYOND_M past full clearance, and the level's bounds."""
    length, _ = footprint_m(spec)
    goal_x = clear_x_m + length / 2 + GOAL_BEYOND_M
    course = np.array([[0.0, 0.0], [goal_x, 0.0]])
    bounds = (-length / 2 - BOUNDS_BEHIND_M, goal_x + BOUNDS_AHEAD_M, -BOUNDS_HALF_WIDTH_M, BOUNDS_HALF_WIDTH_M)
    return course, bounds
