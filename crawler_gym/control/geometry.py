"""The geometric controller's geometry: bilinear look-ups on a grid, eq. (4)'s next pose, the
body rotation, and the skeleton's points and their clearance above h_F (the hot path of a predict).

Split from :mod:`crawler_gym.control.geometric`, which holds the method and its readings of the
paper; the conventions (frames, signs, grid units) are the ones stated there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from crawler_gym.contract import PATCH_GRID, PatchGrid
from crawler_gym.robot.spec import RobotSpec
from crawler_gym.robot.urdf import FLIPPER_SIDES, flipper_collision_y_m

SKELETON_PLANES = ("collision", "joint")


@dataclass(frozen=True, eq=False)
class LevelLayers:
    """A level's h_F (1, NX, NY) and h_R (MX, MY) on world axes (x, y), each with the sampler of its grid,
    and the distance to the nearest wall (NX, NY) on h_F's grid (None: the level has no wall;
    :mod:`crawler_gym.control.walls`)."""

    h_f: np.ndarray
    f_sampler: GridSampler
    h_r: np.ndarray
    r_sampler: GridSampler
    wall_distance_m: np.ndarray | None = None


class GridSampler:
    """Bilinear look-ups on a :class:`PatchGrid` (cell centres at integer grid units): the observation's
    patch, or a level's layers on world axes."""

    def __init__(self, grid: PatchGrid = PATCH_GRID) -> None:
        self.grid = grid
        self.inv_res = 1.0 / grid.resolution_m
        self.u_offset = grid.x_min_m * self.inv_res + 0.5  # u = x / res - u_offset
        self.v_offset = grid.y_min_m * self.inv_res + 0.5
        self._u_max = grid.shape[0] - 1.0 - 1e-9  # keeps the lower corner index <= H - 2
        self._v_max = grid.shape[1] - 1.0 - 1e-9

    def value(self, layer: np.ndarray, x_m: float, y_m: float) -> float:
        """One (H, W) layer's value at one base-frame point (edge-clamped); plain Python, for scalars."""
        u = min(max(x_m * self.inv_res - self.u_offset, 0.0), self._u_max)
        v = min(max(y_m * self.inv_res - self.v_offset, 0.0), self._v_max)
        i, j = int(u), int(v)
        fu, fv = u - i, v - j
        top = layer[i, j] + fv * (layer[i, j + 1] - layer[i, j])
        bottom = layer[i + 1, j] + fv * (layer[i + 1, j + 1] - layer[i + 1, j])
        return float(top + fu * (bottom - top))


def next_pose(v_mps: float, omega_radps: float, dt_s: float) -> tuple[float, float, float]:
    """Eq. (4): (x, y, heading change) after ``dt_s`` at base-frame speed v and yaw rate omega; exact at omega = 0."""
    half = 0.5 * omega_radps * dt_s
    # sin(phi)/phi = sinc(phi/2) cos(phi/2) and (1 - cos(phi))/phi = sinc(phi/2) sin(phi/2), sinc(0) = 1
    scaled = v_mps * dt_s * (math.sin(half) / half if half != 0.0 else 1.0)
    return scaled * math.cos(half), scaled * math.sin(half), 2.0 * half


def roll_pitch_from_gradient(g_forward: float, g_left: float) -> tuple[float, float]:
    """PyBullet (roll, pitch) that put the body's z axis on the normal of a plane with this gradient."""
    return math.atan(g_left / math.sqrt(1.0 + g_forward * g_forward)), -math.atan(g_forward)


def rotation_matrix(yaw_rad: float, pitch_rad: float, roll_rad: float) -> tuple[tuple[float, float, float], ...]:
    """R = Rz(yaw) Ry(pitch) Rx(roll), PyBullet's Euler convention, as row tuples."""
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    return (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )


def skeleton_joints_xy_m(spec: RobotSpec, plane: str = "collision") -> tuple[tuple[float, float], ...]:
    """(x, y) in the body frame where each flipper's skeleton starts (FL FR RL RR), for ``plane``."""
    joints = tuple((float(x), float(y)) for x, y in spec.flipper_joint_xy_m())
    if plane == "joint":
        return joints
    if plane != "collision":
        raise ValueError(f"plane={plane!r} is not one of {SKELETON_PLANES}")
    return tuple((x, y + flipper_collision_y_m(spec, side)) for (x, y), side in zip(joints, FLIPPER_SIDES))


def candidate_angles_rad(spec: RobotSpec, step_rad: float) -> np.ndarray:
    """Ascending candidates: multiples of ``step_rad`` inside the joint range (0 included) plus its ends."""
    lo, hi = spec.flipper_min_rad, spec.flipper_max_rad
    k = np.arange(math.ceil(lo / step_rad - 1e-9), math.floor(hi / step_rad + 1e-9) + 1)
    return np.unique(np.concatenate([[lo], k * step_rad, [hi]]).clip(lo, hi))


def skeleton_distances_m(spec: RobotSpec, step_m: float) -> np.ndarray:
    """Distances from the joint, r to L_F, of the checked skeleton points (eq. (5)'s range of contact)."""
    r, length = spec.pulley_radius_m, spec.flipper_length_m
    count = max(2, math.ceil((length - r) / step_m - 1e-9) + 1)
    return np.linspace(r, length, count)
