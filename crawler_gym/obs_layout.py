"""The observation layout, shared by the envs that build observations and the policies that read them.

It lives above both so that the controller needs only an observation (and RobotSpec), never the env.

* ``obs["proprio"]``: float32 vector, fields in :data:`PROPRIO_FIELDS` order (slices in :data:`PROPRIO`).
* ``obs["heightmap"]``: float32 (64, 48) patch in the paper's base frame (eq. (1): origin below the
  robot's centre, x along the heading, y left, rotated by yaw only), values = terrain height minus
  the body centre's height (m). Row i is x, column j is y; see :class:`PatchGrid`.

The patch is as large as the reference controller needs to compute both grid-map layers from the
observation alone: the robot with its flippers level spans x in [-0.60, 0.60] m, the next-pose
look-ahead adds up to 0.2 m in front, and the smoothed layer's filter chain needs about 1.1 m of
margin in x and 0.9 m in y around the points where it is evaluated. Hence x in [-1.20, 1.36) m and
y in [-0.96, 0.96) m at the paper's resolution of 0.04 m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PROPRIO_FIELDS: tuple[tuple[str, int, str], ...] = (
    ("roll", 1, "rad"),
    ("pitch", 1, "rad"),
    ("angular_velocity_base", 3, "rad/s, base frame (x forward, y left, z up)"),
    ("linear_velocity_base", 3, "m/s, base frame"),
    ("flipper_angles", 4, "rad, FL FR RL RR, 0 level, + tip up"),
    ("flipper_speeds", 4, "rad/s"),
    ("command", 2, "commanded forward speed (m/s) and yaw rate (rad/s)"),
)


def _slices() -> dict[str, slice]:
    out, start = {}, 0
    for name, size, _ in PROPRIO_FIELDS:
        out[name] = slice(start, start + size)
        start += size
    return out


PROPRIO: dict[str, slice] = _slices()
PROPRIO_SIZE = sum(n for _, n, _ in PROPRIO_FIELDS)
HEIGHTMAP_CLIP_M = 3.0


@dataclass(frozen=True)
class PatchGrid:
    """Cell centres of the elevation patch in the base frame; row i = x, column j = y."""

    resolution_m: float = 0.04
    x_min_m: float = -1.20
    y_min_m: float = -0.96
    shape: tuple[int, int] = (64, 48)

    def cell_centres_base(self) -> np.ndarray:
        """(H, W, 2) base-frame x, y of every cell centre."""
        xs = self.x_min_m + (np.arange(self.shape[0]) + 0.5) * self.resolution_m
        ys = self.y_min_m + (np.arange(self.shape[1]) + 0.5) * self.resolution_m
        return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)


PATCH_GRID = PatchGrid()
