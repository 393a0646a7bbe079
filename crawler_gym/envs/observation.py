"""The env's side of the observation: its space, and the frame changes that fill it.

The layout itself (proprio fields, the heightmap patch grid) is in :mod:`crawler_gym.obs_layout`.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from crawler_gym.obs_layout import HEIGHTMAP_CLIP_M, PROPRIO_SIZE, PatchGrid


def observation_space(grid: PatchGrid) -> spaces.Dict:
    return spaces.Dict(
        {
            "proprio": spaces.Box(-np.inf, np.inf, shape=(PROPRIO_SIZE,), dtype=np.float32),
            "heightmap": spaces.Box(-HEIGHTMAP_CLIP_M, HEIGHTMAP_CLIP_M, shape=grid.shape, dtype=np.float32),
        }
    )


def base_frame_velocity(world_vector: np.ndarray, yaw_rad: float) -> np.ndarray:
    """Rotate a world vector into the yaw-only base frame."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    x, y, z = world_vector
    return np.array([c * x + s * y, -s * x + c * y, z])


def patch_world_points(cells_base: np.ndarray, xy_m: np.ndarray, yaw_rad: float) -> np.ndarray:
    """World x, y of the patch cells for a robot at ``xy_m`` with heading ``yaw_rad``."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    rotation_t = np.array([[c, s], [-s, c]])  # row-vector form of R(yaw)
    return cells_base @ rotation_t + xy_m
