"""The env's side of the observation: its space and the proprio's bounds (``CrawlerEnv._observe``
fills it: the patch from :meth:`ElevationMap.sample_patch`, the velocities rotated into the base
frame in plain floats).

The layout itself (proprio fields, the heightmap patch grid) is in :mod:`crawler_gym.contract`.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from crawler_gym.contract import HEIGHTMAP_CLIP_M, PROPRIO_FIELDS, PatchGrid

# Physical bounds of each proprio field; values are clipped to them (an exploded state ends the
# episode as a physics error long before it reaches them).
_PROPRIO_BOUNDS = {
    "roll": np.pi,
    "pitch": np.pi,
    "angular_velocity_base": 50.0,
    "linear_velocity_base": 20.0,
    "flipper_angles": np.pi,
    "flipper_speeds": 50.0,
    "command": 10.0,
}
PROPRIO_HIGH = np.concatenate([np.full(n, _PROPRIO_BOUNDS[name]) for name, n, _ in PROPRIO_FIELDS]).astype(np.float32)


def observation_space(grid: PatchGrid) -> spaces.Dict:
    return spaces.Dict(
        {
            "proprio": spaces.Box(-PROPRIO_HIGH, PROPRIO_HIGH, dtype=np.float32),
            "heightmap": spaces.Box(-HEIGHTMAP_CLIP_M, HEIGHTMAP_CLIP_M, shape=grid.shape, dtype=np.float32),
        }
    )
