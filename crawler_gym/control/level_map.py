"""The level map: what the geometric controller reads besides the observation, and from whom.

The paper's controller plans on a grid map of the terrain around the robot, with the robot localised
in it. In crawler_gym that map is the level's :class:`~crawler_gym.terrain.elevation.ElevationMap`
and the robot's pose, which an env hands out as a :class:`LevelMap` (``env.unwrapped.level_map()``);
the controller derives its two layers (h_F, h_R) from the elevation map once per level and looks
them up at the pose every step. Learned agents get no level map: they see the observation only.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from crawler_gym.terrain.elevation import ElevationMap


@runtime_checkable
class LevelMap(Protocol):
    """A level's map and the robot's pose in it, read at the env's current step.

    ``map_view()`` returns ``(elevation, position_m, yaw_rad)``: the level's elevation map (world
    axes, heights in m; the same object for the whole level, so that layers computed from it can be
    cached), the robot's body centre (x, y, z) in the world frame (m) and its heading (rad). The view
    is live: each call gives the pose of the step the env is at, so a policy calls it from
    ``predict`` with the observation of that step.
    """

    def map_view(self) -> tuple[ElevationMap, tuple[float, float, float], float]: ...
