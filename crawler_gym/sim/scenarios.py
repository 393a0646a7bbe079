"""Box terrains and scripted drives used by the physics tests and the bench.

The terrain generators of ``crawler_gym.terrain`` build the envs' worlds; these are the few fixed
test pieces (an incline, a step) and a scripted flipper schedule that climbs a step head-on.
"""

from __future__ import annotations

import math

import numpy as np

# The scripted drives' users (physics tests, bench) step them at the envs' control period.
from crawler_gym.contract import CONTROL_DT_S  # noqa: F401
from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec


def incline_boxes(
    incline_rad: float, start_x_m: float = 1.0, length_m: float = 6.0, width_m: float = 6.0, thickness_m: float = 0.5
) -> np.ndarray:
    """One slab (1, 10) rising along +x from the ground line x = start_x_m at ``incline_rad``."""
    c, s = math.cos(incline_rad), math.sin(incline_rad)
    top_centre = np.array([start_x_m + length_m / 2 * c, 0.0, length_m / 2 * s])
    normal = np.array([-s, 0.0, c])
    centre = top_centre - normal * thickness_m / 2
    # rotation about y by -incline: x -> (cos, 0, sin)
    quat = [0.0, math.sin(-incline_rad / 2), 0.0, math.cos(-incline_rad / 2)]
    return np.array([[*centre, length_m / 2, width_m / 2, thickness_m / 2, *quat]])


def step_boxes(height_m: float, start_x_m: float = 1.0, depth_m: float = 10.0, width_m: float = 6.0) -> np.ndarray:
    """One block (1, 10) whose vertical face at x = start_x_m is ``height_m`` high."""
    return np.array(
        [[start_x_m + depth_m / 2, 0.0, height_m / 2, depth_m / 2, width_m / 2, height_m / 2, 0.0, 0.0, 0.0, 1.0]]
    )


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def pose_on_incline(
    incline_rad: float,
    distance_m: float,
    heading_rad: float,
    start_x_m: float = 1.0,
    spec: RobotSpec = DEFAULT_SPEC,
) -> tuple[np.ndarray, np.ndarray]:
    """(body centre, quaternion) of the robot resting on ``incline_boxes``' slab, ``distance_m``
    up the slope, heading ``heading_rad`` in the slope's plane (0 uphill, pi/2 across, left up)."""
    c, s = math.cos(incline_rad), math.sin(incline_rad)
    surface = np.array([start_x_m + distance_m * c, 0.0, distance_m * s])
    normal = np.array([-s, 0.0, c])
    slope_q = np.array([0.0, math.sin(-incline_rad / 2), 0.0, math.cos(-incline_rad / 2)])
    yaw_q = np.array([0.0, 0.0, math.sin(heading_rad / 2), math.cos(heading_rad / 2)])
    return surface + normal * spec.pulley_radius_m, _quat_mul(slope_q, yaw_q)


class StepClimbSchedule:
    """A scripted flipper schedule that climbs a step head-on (robot heading +x).

    Phases, chosen from the robot's pose relative to the step face at ``step_x_m``:
    approach with the front flippers raised so their belts meet the edge; once the front pulleys
    reach the edge, press the front flippers down to lift the nose; once the body centre is over
    the edge, push with the rear flippers to lift the rear; once the rear pulleys are on top, level.
    """

    def __init__(
        self,
        step_x_m: float,
        height_m: float,
        spec: RobotSpec = DEFAULT_SPEC,
        approach_rad: float = 0.9,
        front_press_rad: float = -0.3,
        rear_push_rad: float = -0.8,
    ) -> None:
        self.step_x_m = step_x_m
        self.height_m = height_m
        self.spec = spec
        self.approach_rad = approach_rad
        self.front_press_rad = front_press_rad
        self.rear_push_rad = rear_push_rad

    def initial(self) -> tuple[float, float, float, float]:
        return (self.approach_rad, self.approach_rad, 0.0, 0.0)

    def __call__(self, position_m: np.ndarray, pitch_rad: float) -> tuple[float, float, float, float]:
        x = float(position_m[0]) - self.step_x_m
        nose_up = -pitch_rad
        half = self.spec.body_length_m / 2 * math.cos(nose_up)
        if x - half > 0.05 and position_m[2] > self.height_m:
            return (0.0, 0.0, 0.0, 0.0)
        if x > -0.05:
            return (0.0, 0.0, self.rear_push_rad, self.rear_push_rad)
        if x + half > -0.05:
            return (self.front_press_rad, self.front_press_rad, 0.0, 0.0)
        return self.initial()


def stairs_boxes(
    rise_m: float, run_m: float, steps: int, start_x_m: float = 1.0, landing_m: float = 3.0, width_m: float = 6.0
) -> np.ndarray:
    """A straight flight (steps, 10) up along +x: riser k (k = 0, 1, ...) at start_x_m + k run_m, its
    tread at (k + 1) rise_m; the last tread is a landing ``landing_m`` deep. Each step is one box from
    its riser to the landing's far end, so no box edge lies where a tread meets the next riser."""
    if not (rise_m > 0 and run_m > 0 and steps >= 1):
        raise ValueError(f"stairs need rise_m > 0, run_m > 0, steps >= 1, got {rise_m!r}, {run_m!r}, {steps!r}")
    end = start_x_m + (steps - 1) * run_m + landing_m
    rows = []
    for k in range(steps):
        x0, height = start_x_m + k * run_m, (k + 1) * rise_m
        rows.append([(x0 + end) / 2, 0.0, height / 2, (end - x0) / 2, width_m / 2, height / 2, 0.0, 0.0, 0.0, 1.0])
    return np.array(rows)


class StairClimbSchedule:
    """A scripted flipper schedule that climbs a straight flight head-on (robot heading +x).

    Approach with the front flippers raised so their belts meet the first nosing; on the flight keep
    all four flippers level, so that the tracks and flippers (1.19 m) span three or more nosings;
    once the body centre is past the top nosing, push with the rear flippers to lift the rear onto
    the landing; once on the landing, level.
    """

    def __init__(
        self,
        start_x_m: float,
        rise_m: float,
        run_m: float,
        steps: int,
        spec: RobotSpec = DEFAULT_SPEC,
        approach_rad: float = 0.9,
        rear_push_rad: float = -0.6,
    ) -> None:
        self.start_x_m = start_x_m
        self.top_x_m = start_x_m + (steps - 1) * run_m
        self.top_z_m = steps * rise_m
        self.spec = spec
        self.approach_rad = approach_rad
        self.rear_push_rad = rear_push_rad

    def initial(self) -> tuple[float, float, float, float]:
        return (self.approach_rad, self.approach_rad, 0.0, 0.0)

    def __call__(self, position_m: np.ndarray, pitch_rad: float) -> tuple[float, float, float, float]:
        x = float(position_m[0])
        reach = self.spec.body_length_m / 2 + self.spec.pulley_radius_m
        if x > self.top_x_m + reach and position_m[2] > self.top_z_m:
            return (0.0, 0.0, 0.0, 0.0)
        if x > self.top_x_m:
            return (0.0, 0.0, self.rear_push_rad, self.rear_push_rad)
        if x + reach > self.start_x_m - 0.05 and -pitch_rad > math.radians(10.0):
            return (0.0, 0.0, 0.0, 0.0)
        return self.initial()
