"""The geometric controller's wall clearance: walls on a height grid, their distance, the fold angle.

Not in the paper's pipeline, whose flippers rise only once their skeleton meets h_F (at a wall, on
contact, and the joint lags): the rule that lets the reference turn beside walls without touching
them where the corridor leaves room. :class:`~crawler_gym.control.GeometricController` states it
(``wall_clearance_m``, "Walls" in its module docstring) and the controller guide gives the figures.

* **A wall** is a cell more than the climbable step height 2 r + L_F
  (:func:`crawler_gym.terrain.limits.climbable_step_height_m`, 0.454 m) above the lowest cell within
  r of it: terrain no flipper climbs, so no flipper has business touching it. No generated step,
  block, stair rise or slope comes near that height; corridor walls (>= 0.5 m) exceed it.
* **The swept radius** R_i(theta): a robot turning about its body centre sweeps flipper i at angle
  theta through a circle of radius r + hypot(|x_i| + L_F cos(theta), |y_i|), (x_i, y_i) the flipper
  capsule's joint (its axis, :func:`crawler_gym.control.geometry.skeleton_joints_xy_m`) in the body
  frame, r its radius. The default robot: R(0) = 0.639 m level, R(90 deg) = 0.392 m raised.
* **The corridor's half-width across the robot** h: the largest distance to a wall on the body's
  lateral line through its centre (w / 2 on a straight leg of width w wherever the robot is across
  it, more where the line cuts a corner).
* **The fold angle** for the nearest wall at distance d from the body centre and a clearance c: the
  lowest theta that keeps the swept circle c inside the wall, R_i(theta) = d - c, i.e.

      cos(theta) = (sqrt((d - c - r)^2 - y_i^2) - |x_i|) / L_F,

  none where d - c >= R_i(0) (no wall within reach of a level flipper's circle), fully raised
  (theta_max) where even that circle leaves less than c (d < R_i(theta_max) + c); and none at all
  where the corridor is too narrow for the raised robot to turn on its centre line with c to spare,
  h < R_i(theta_max) + c (w < 2 (R(90 deg) + c) = 0.884 m on a straight leg of the default robot):
  there no posture keeps the flippers off the walls, and the paper's rule alone (rise along the wall
  on contact) reaches the goal more often than raised flippers pressed against a wall. (The
  controller applies the fold on level floor only: see its docstring.)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.ndimage import distance_transform_edt, minimum_filter

from crawler_gym.control.geometry import GridSampler, skeleton_joints_xy_m
from crawler_gym.robot.spec import RobotSpec
from crawler_gym.terrain.limits import climbable_step_height_m

NO_WALL_M = math.inf  # the distance reported where a grid holds no wall
LATERAL_STEP_M = 0.02  # spacing of the look-ups along the lateral line (the level grid's cell)


def wall_mask(heights: np.ndarray, resolution_m: float, spec: RobotSpec) -> np.ndarray:
    """The wall cells of a height grid (over its last two axes): more than the climbable step above
    the lowest cell within r (a square of half-width ceil(r / resolution) cells)."""
    h = np.asarray(heights, dtype=np.float64)
    k = max(1, math.ceil(spec.pulley_radius_m / resolution_m - 1e-9))
    size = (1,) * (h.ndim - 2) + (2 * k + 1, 2 * k + 1)
    return h - minimum_filter(h, size=size, mode="nearest") > climbable_step_height_m(spec)


def wall_distance_layer(heights: np.ndarray, resolution_m: float, spec: RobotSpec) -> np.ndarray | None:
    """Distance (m) from each cell centre of an (H, W) height grid to the nearest wall's face, or None
    when the grid holds no wall. The face is taken half a cell beyond the wall cell's centre (a
    rasterised box marks the cells whose centres it covers)."""
    walls = wall_mask(heights, resolution_m, spec)
    if not walls.any():
        return None
    return np.maximum(distance_transform_edt(~walls) * resolution_m - 0.5 * resolution_m, 0.0)


def patch_walls_m(
    heightmap: np.ndarray, sampler: GridSampler, spec: RobotSpec, reach_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """(d, h), each (n,), of (n, H, W) observation patches on ``sampler``'s grid (base frame, the body
    centre at the origin, heading along x): the distance from the body centre to the nearest wall
    face and the corridor's half-width across the robot (:func:`corridor_half_width_m` out to
    ``reach_m``); :data:`NO_WALL_M` both where a patch shows no wall."""
    h = np.asarray(heightmap, dtype=np.float64)
    d_out, h_out = np.full(h.shape[0], NO_WALL_M), np.full(h.shape[0], NO_WALL_M)
    # A patch whose whole height range is within the climbable step holds no wall: skip the filters.
    for i in np.flatnonzero(np.ptp(h, axis=(1, 2)) > climbable_step_height_m(spec)).tolist():
        layer = wall_distance_layer(h[i], sampler.grid.resolution_m, spec)
        if layer is not None:
            d_out[i] = sampler.value(layer, 0.0, 0.0)
            h_out[i] = corridor_half_width_m(layer, sampler, 0.0, 0.0, 0.0, reach_m)
    return d_out, h_out


def swept_radius_m(spec: RobotSpec, joint_xy_m: tuple[float, float], angle_rad: float) -> float:
    """R_i(theta): the radius of the circle about the body centre that a flipper with capsule joint
    ``joint_xy_m`` (body frame) at ``angle_rad`` sweeps when the robot turns."""
    x, y = abs(joint_xy_m[0]), abs(joint_xy_m[1])
    return spec.pulley_radius_m + math.hypot(x + spec.flipper_length_m * math.cos(angle_rad), y)


def fold_angle_rad(
    spec: RobotSpec,
    joint_xy_m: tuple[float, float],
    wall_distance_m: float,
    clearance_m: float,
    half_width_m: float = math.inf,
) -> float:
    """The lowest angle the wall clearance rule lets the flipper take with the nearest wall
    ``wall_distance_m`` from the body centre in a corridor of half-width ``half_width_m`` across the
    robot (module docstring); -inf where it sets none."""
    d, c = float(wall_distance_m), float(clearance_m)
    highest = spec.flipper_max_rad
    raised = swept_radius_m(spec, joint_xy_m, highest)
    if not math.isfinite(d) or d - c >= swept_radius_m(spec, joint_xy_m, 0.0) or half_width_m < raised + c:
        return -math.inf
    if d < raised + c:  # even the raised circle leaves less than c: as compact as the robot gets
        return highest
    x, y = abs(joint_xy_m[0]), abs(joint_xy_m[1])
    reach = math.sqrt((d - c - spec.pulley_radius_m) ** 2 - y * y) - x  # the allowed L_F cos(theta)
    return min(math.acos(min(max(reach / spec.flipper_length_m, 0.0), 1.0)), highest)


def corridor_half_width_m(
    distance_layer: np.ndarray, sampler: GridSampler, x_m: float, y_m: float, yaw_rad: float, reach_m: float
) -> float:
    """h: the largest of ``distance_layer`` (a wall distance layer on ``sampler``'s grid, world axes)
    on the body's lateral line through (x, y), out to ``reach_m`` either side; bilinear, edge-clamped."""
    s = np.linspace(-reach_m, reach_m, 2 * math.ceil(reach_m / LATERAL_STEP_M) + 1)
    u = (x_m - math.sin(yaw_rad) * s) * sampler.inv_res - sampler.u_offset
    v = (y_m + math.cos(yaw_rad) * s) * sampler.inv_res - sampler.v_offset
    u = np.clip(u, 0.0, distance_layer.shape[0] - 1.0 - 1e-9)
    v = np.clip(v, 0.0, distance_layer.shape[1] - 1.0 - 1e-9)
    i, j = u.astype(np.intp), v.astype(np.intp)
    fu, fv = u - i, v - j
    near = distance_layer[i, j] + fv * (distance_layer[i, j + 1] - distance_layer[i, j])
    far = distance_layer[i + 1, j] + fv * (distance_layer[i + 1, j + 1] - distance_layer[i + 1, j])
    return float((near + fu * (far - near)).max())


def corridor_leaves_room(
    distance_layer: np.ndarray,
    sampler: GridSampler,
    x_m: float,
    y_m: float,
    yaw_rad: float,
    need_m: float,
    reach_m: float,
) -> bool:
    """Whether the corridor's half-width across the robot (:func:`corridor_half_width_m`) is at
    least ``need_m``: the same lateral line searched from the body centre outwards, each side in
    steps of at least :data:`LATERAL_STEP_M` and otherwise of (need - distance) / sqrt(2), a span
    on which the distance cannot reach ``need_m`` (a distance field changes by at most 1 m a metre,
    its bilinear look-up by at most sqrt(2)). A handful of scalar look-ups (the sampler's
    arithmetic, inlined) instead of one array of them: the controller asks this every step in a corridor."""
    layer, k = distance_layer, sampler.inv_res
    u0, v0 = x_m * k - sampler.u_offset, y_m * k - sampler.v_offset
    du, dv = -math.sin(yaw_rad) * k, math.cos(yaw_rad) * k
    u_max, v_max = layer.shape[0] - 1.0 - 1e-9, layer.shape[1] - 1.0 - 1e-9

    def distance(s_m: float) -> float:
        u = min(max(u0 + s_m * du, 0.0), u_max)
        v = min(max(v0 + s_m * dv, 0.0), v_max)
        i, j = int(u), int(v)
        fu, fv = u - i, v - j
        top = layer[i, j] + fv * (layer[i, j + 1] - layer[i, j])
        bottom = layer[i + 1, j] + fv * (layer[i + 1, j + 1] - layer[i + 1, j])
        return float(top + fu * (bottom - top))

    centre = distance(0.0)
    if centre >= need_m:
        return True
    root2 = math.sqrt(2.0)
    for side in (1.0, -1.0):
        s = max(LATERAL_STEP_M, (need_m - centre) / root2)
        while s <= reach_m + 1e-9:
            d = distance(side * s)
            if d >= need_m:
                return True
            s += max(LATERAL_STEP_M, (need_m - d) / root2)
    return False


def checked_clearance_m(value: Any) -> float | None:
    """``wall_clearance_m`` as a float (None: the rule off), or a ValueError naming the bad value."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value >= 0):
        raise ValueError(f"wall_clearance_m={value!r} must be a finite number >= 0 (m), or None")
    return float(value)


class WallFold:
    """:func:`fold_angle_rad` for the four flippers of ``spec`` at once, with the rule's constants
    (each flipper's level and raised swept radius) worked out once: the controller's per-step part."""

    def __init__(self, spec: RobotSpec, joints_xy_m: tuple[tuple[float, float], ...], clearance_m: float) -> None:
        self.spec, self.clearance_m = spec, float(clearance_m)
        self._geometry = [(abs(x), abs(y)) for x, y in joints_xy_m]
        level = [swept_radius_m(spec, j, 0.0) for j in joints_xy_m]
        raised = [swept_radius_m(spec, j, spec.flipper_max_rad) for j in joints_xy_m]
        self._radii = list(zip(level, raised))
        self.reach_m = max(level) + self.clearance_m  # walls farther away fold no flipper
        self.room_m = max(raised) + self.clearance_m  # the corridor half-width the rule needs

    def angles_rad(self, wall_distance_m: float, room: bool) -> list[float]:
        """Each flipper's fold angle (-inf: none) for the nearest wall ``wall_distance_m`` away, in a
        corridor that leaves the raised robot room to turn (``room``) or not."""
        d, c, spec = float(wall_distance_m), self.clearance_m, self.spec
        out, done = [], {}
        for (x, y), (level, raised) in zip(self._geometry, self._radii):
            key = (x, y)
            if key not in done:
                if not (room and math.isfinite(d)) or d - c >= level:
                    done[key] = -math.inf
                elif d < raised + c:
                    done[key] = spec.flipper_max_rad
                else:
                    reach = math.sqrt((d - c - spec.pulley_radius_m) ** 2 - y * y) - x
                    fold = math.acos(min(max(reach / spec.flipper_length_m, 0.0), 1.0))
                    done[key] = min(fold, spec.flipper_max_rad)
            out.append(done[key])
        return out

    def raise_on_level(self, angles_rad: np.ndarray, level: Any, x: float, y: float, yaw: float) -> None:
        """Raise the (4,) angles (in place) to the fold angles for the walls of ``level`` (the
        controller's LevelLayers) at the body pose (x, y, yaw)."""
        d = level.f_sampler.value(level.wall_distance_m, x, y)
        if not d < self.reach_m:
            return
        folds = self.angles_rad(d, room=True)
        raise_ = [f for f in range(4) if folds[f] > angles_rad[f]]
        # The corridor's width matters only where a fold would change an angle: look it up then only.
        if raise_ and corridor_leaves_room(
            level.wall_distance_m, level.f_sampler, x, y, yaw, self.room_m, self.reach_m
        ):
            for f in raise_:
                angles_rad[f] = folds[f]

    def raise_for_wall(self, angles_rad: np.ndarray, wall_distance_m: float, room: bool) -> None:
        """Raise each of the (4,) angles (in place) to its fold angle for the nearest wall
        ``wall_distance_m`` away, in a corridor that leaves the raised robot room to turn or not."""
        if not (room and wall_distance_m < NO_WALL_M):
            return
        for f, fold in enumerate(self.angles_rad(wall_distance_m, room)):
            if fold > angles_rad[f]:
                angles_rad[f] = fold


def raised_footprint_clearance_m(spec: RobotSpec, terrain, x_m: float, y_m: float, yaw_rad: float) -> float:
    """The room criterion at one body pose: how far the raised robot stays from the level's walls.

    The raised robot seen from above is its four flippers' discs of radius r about their capsule
    joints (the main tracks lie inside them); the result is the smallest distance from those discs
    to a wall box of ``terrain`` (a :class:`~crawler_gym.terrain.terrain.Terrain`), negative where
    one overlaps a wall, ``inf`` on a level without walls. The corridor leaves room for the rule
    where it is at least 2 (R(raised) + c) wide and this stays >= c (``wall_clearance_m``) at the
    poses the drive takes.
    """
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    joints = [(x_m + c * jx - s * jy, y_m + s * jx + c * jy) for jx, jy in skeleton_joints_xy_m(spec, "collision")]
    best = math.inf
    for row in np.asarray(terrain.boxes)[np.asarray(terrain.is_wall, dtype=bool)]:
        bx, by, hx, hy = (float(v) for v in (row[0], row[1], row[3], row[4]))
        box_yaw = 2.0 * math.atan2(float(row[8]), float(row[9]))  # walls turn about z only (quaternion x y z w)
        cb, sb = math.cos(box_yaw), math.sin(box_yaw)
        for px, py in joints:
            u, v = (px - bx) * cb + (py - by) * sb, (py - by) * cb - (px - bx) * sb
            outside = math.hypot(max(abs(u) - hx, 0.0), max(abs(v) - hy, 0.0))
            best = min(best, outside if outside > 0.0 else -min(hx - abs(u), hy - abs(v)))
    return best - spec.pulley_radius_m
