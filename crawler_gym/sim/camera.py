"""Pictures of the robot: a camera aimed at it, placed relative to its heading (Tiny renderer)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

FAR_PLANE_M = 50.0
NEAR_PLANE_M = 0.05


@dataclass(frozen=True)
class Camera:
    """Where a picture of the robot is taken from, relative to the robot's heading.

    ``yaw_offset_deg``: the camera's place around the robot, 0 straight behind it, negative towards
    its left (the default, -15, is 15 deg to its left; -90 looks at its left side); ``pitch_deg`` < 0
    looks down; ``distance_m`` from ``target_m`` (default: the robot's body centre); ``fov_deg``:
    the vertical field of view.
    """

    distance_m: float = 2.0
    yaw_offset_deg: float = -15.0
    pitch_deg: float = -28.0
    target_m: tuple[float, float, float] | None = None
    fov_deg: float = 60.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.distance_m) and self.distance_m > 0):
            raise ValueError(f"distance_m must be a finite number > 0, got {self.distance_m!r}")
        if not 0 < self.fov_deg < 180:
            raise ValueError(f"fov_deg must be in (0, 180), got {self.fov_deg!r}")
        if self.target_m is not None and len(self.target_m) != 3:
            raise ValueError(f"target_m must have 3 values (x, y, z in m), got {self.target_m!r}")


DEFAULT_CAMERA = Camera()


def render_robot(
    client: Any,
    robot_position_m: np.ndarray,
    robot_yaw_rad: float,
    width: int = 320,
    height: int = 240,
    camera: Camera = DEFAULT_CAMERA,
) -> np.ndarray:
    """An RGB image (H, W, 3) uint8 from ``client``'s world, taken by ``camera``."""
    import pybullet

    if width < 1 or height < 1:
        raise ValueError(f"width and height must be >= 1, got {width}x{height}")
    target = [float(v) for v in (robot_position_m if camera.target_m is None else camera.target_m)]
    view = client.computeViewMatrixFromYawPitchRoll(
        cameraTargetPosition=target,
        distance=camera.distance_m,
        yaw=math.degrees(robot_yaw_rad) - (90.0 - camera.yaw_offset_deg),  # Bullet's camera yaw 0 looks along +y
        pitch=camera.pitch_deg,
        roll=0.0,
        upAxisIndex=2,
    )
    proj = client.computeProjectionMatrixFOV(
        fov=camera.fov_deg, aspect=width / height, nearVal=NEAR_PLANE_M, farVal=FAR_PLANE_M
    )
    _, _, rgba, _, _ = client.getCameraImage(
        width, height, viewMatrix=view, projectionMatrix=proj, renderer=pybullet.ER_TINY_RENDERER
    )
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()
