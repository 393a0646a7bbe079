"""The task's speed command: a forward speed held for the episode and a path-following yaw rate.

As in the paper the robot is driven and the policy controls the flippers. On straight courses the
yaw rate only corrects drift off the course line (so an oblique approach stays oblique); on
corridors it follows the waypoints, whose corners the terrain generator places so that the robot
turns close to the walls (the paper's task b).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PathFollower:
    """Pure pursuit: steer toward the course point ``lookahead_m`` beyond the robot's projection.

    omega = 2 v sin(alpha) / lookahead, alpha the bearing of that point from the heading; clipped
    to the robot's top yaw rate.
    """

    lookahead_m: float = 0.5
    max_yaw_rate_radps: float = 1.0

    def yaw_rate(self, terrain, arc_length_m: float, x_m: float, y_m: float, yaw_rad: float, v_mps: float) -> float:
        tx, ty = terrain.point_at(arc_length_m + self.lookahead_m)
        alpha = _wrap(math.atan2(ty - y_m, tx - x_m) - yaw_rad)
        omega = 2.0 * abs(v_mps) * math.sin(alpha) / self.lookahead_m
        return max(-self.max_yaw_rate_radps, min(self.max_yaw_rate_radps, omega))


def _wrap(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi
