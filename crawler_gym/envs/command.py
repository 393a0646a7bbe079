"""The task's speed command: a forward speed held for the episode and a path-following yaw rate.

As in the paper the robot is driven and the policy controls the flippers. On straight courses the
yaw rate only corrects drift off the course line (so an oblique approach stays oblique); on
corridors it follows the waypoints, whose corners the terrain generator places close to the inner
wall, so the robot turns close to walls (the paper's task b).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PathFollower:
    """Pure pursuit on a polyline: omega = 2 v sin(alpha) / lookahead, clipped."""

    lookahead_m: float = 0.5
    max_yaw_rate_radps: float = 1.0

    def yaw_rate(self, course_xy_m: np.ndarray, xy_m: np.ndarray, yaw_rad: float, v_mps: float) -> float:
        target = _lookahead_point(course_xy_m, xy_m, self.lookahead_m)
        bearing = math.atan2(target[1] - xy_m[1], target[0] - xy_m[0])
        alpha = _wrap(bearing - yaw_rad)
        omega = 2.0 * abs(v_mps) * math.sin(alpha) / self.lookahead_m
        return float(np.clip(omega, -self.max_yaw_rate_radps, self.max_yaw_rate_radps))


def _wrap(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi


def _lookahead_point(course_xy_m: np.ndarray, xy_m: np.ndarray, lookahead_m: float) -> np.ndarray:
    """The point ``lookahead_m`` further along the course than the projection of ``xy_m``.

    Past the goal the last segment is extended, so the command keeps pointing through the goal line.
    """
    starts, ends = course_xy_m[:-1], course_xy_m[1:]
    seg = ends - starts
    seg_len = np.linalg.norm(seg, axis=1)
    t = np.clip(np.einsum("ij,ij->i", xy_m - starts, seg) / np.maximum(seg_len**2, 1e-12), 0.0, 1.0)
    dist = np.linalg.norm(starts + t[:, None] * seg - xy_m, axis=1)
    i = int(np.argmin(dist))
    remaining = lookahead_m + t[i] * seg_len[i]
    while i < len(seg) - 1 and remaining > seg_len[i]:
        remaining -= seg_len[i]
        i += 1
    return starts[i] + seg[i] / max(seg_len[i], 1e-12) * remaining
