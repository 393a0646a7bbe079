"""The task's drive command: the forward speed held for the episode and a path-following yaw rate.

As in the paper the robot is driven and the policy controls the flippers. On straight courses the
yaw rate only corrects drift off the course line (a straight course runs along the robot's start
heading, so an oblique approach stays oblique); on corridors it follows the centre line's
waypoints around each corner, cutting it by a few centimetres (tests/envs/test_drive_course.py bounds it). The yaw rate asked for here is what the body
should turn at: the drive's inner loop (:mod:`crawler_gym.robot.drive`) makes the slipping belts
deliver it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PathFollower:
    """Pure pursuit: steer toward the course point ``lookahead_m`` beyond the robot's projection.

    omega = 2 v sin(alpha) / lookahead, alpha the bearing of that point from the heading: the arc
    through the robot and that point. Clipped to ``max_yaw_rate_radps``, the yaw rate the belts can
    still give at the task's top speed of 0.4 m/s (a belt at 0.6 m/s, the other at 0.2 m/s: 1.1 rad/s
    without slip, 0.9-1.0 turning on that radius). A longer look-ahead cuts corners more (fewer
    contacts in 1.0 m corridors, 17 cm off the centre line at 0.8 m), a shorter one follows the line
    closer and meets the outer wall (the controller guide has the figures).
    """

    lookahead_m: float = 0.5
    max_yaw_rate_radps: float = 0.8

    def yaw_rate(self, terrain, arc_length_m: float, x_m: float, y_m: float, yaw_rad: float, v_mps: float) -> float:
        tx, ty = terrain.point_at(arc_length_m + self.lookahead_m)
        alpha = _wrap(math.atan2(ty - y_m, tx - x_m) - yaw_rad)
        omega = 2.0 * abs(v_mps) * math.sin(alpha) / self.lookahead_m
        return max(-self.max_yaw_rate_radps, min(self.max_yaw_rate_radps, omega))


def _wrap(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi
