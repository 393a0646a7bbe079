"""Simple baselines with the same ``predict`` as the geometric controller (and an SB3 model).

* :class:`FixedPolicy`: all four flippers held at one angle.
* :class:`SyncedPolicy`: the kind of rule the paper improves on: the front pair and the rear pair each
  driven together (left = right) from the terrain on the body's centre line only; each pair points at
  the highest pulley-centre height within a flipper's reach ahead of (behind) its joints.
* :class:`RandomPolicy`: uniform actions over the whole action space (the "random = 0" reference of
  normalised scores); with ``control="full"`` that includes the drive unless ``random_drive=False``.

All take the env's ``action_mode`` and ``control``; in ``residual`` mode the fixed and synced policies
express their angles as a residual on the reference controller (clipped to what a residual of +-1
can reach: +-``residual_scale`` x half the joint range).
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from crawler_gym.control.base import (
    DEFAULT_CONTROL_DT_S,
    DEFAULT_RESIDUAL_SCALE,
    AngleActionPolicy,
    Obs,
    as_batch,
)
from crawler_gym.obs_layout import PATCH_GRID, PROPRIO
from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec


class FixedPolicy(AngleActionPolicy):
    """All flippers held at ``angle_deg`` (0 = level, + = tips up)."""

    def __init__(
        self,
        angle_deg: float = 0.0,
        spec: RobotSpec = DEFAULT_SPEC,
        action_mode: str = "absolute",
        control: str = "flippers",
        control_dt_s: float = DEFAULT_CONTROL_DT_S,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
        reference: Callable[[Obs], np.ndarray] | None = None,
    ) -> None:
        super().__init__(spec, action_mode, control, control_dt_s, residual_scale, reference)
        if not (math.isfinite(angle_deg) and spec.flipper_min_deg <= angle_deg <= spec.flipper_max_deg):
            raise ValueError(
                f"angle_deg={angle_deg!r} must be inside the joint range "
                f"[{spec.flipper_min_deg}, {spec.flipper_max_deg}] deg"
            )
        self.angle_rad = math.radians(angle_deg)

    def _angles_rad(self, proprio: np.ndarray, heightmap: np.ndarray) -> np.ndarray:
        return np.full((proprio.shape[0], 4), self.angle_rad)


class SyncedPolicy(AngleActionPolicy):
    """Front pair and rear pair synchronised, each from the centre line of the heightmap.

    The centre line is the mean of the patch's two columns nearest y = 0. Its points are raised by the
    pulley radius (the height a pulley centre resting there would have) and put into the body's x-z
    plane with the measured pitch; a pair's angle is the largest elevation angle, seen from its
    joints, of those points that lie ahead of (front) or behind (rear) the joints within one flipper
    length horizontally. Flat ground gives 0 (level); a step ahead raises the front pair towards its top.
    """

    def __init__(
        self,
        spec: RobotSpec = DEFAULT_SPEC,
        action_mode: str = "absolute",
        control: str = "flippers",
        control_dt_s: float = DEFAULT_CONTROL_DT_S,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
        reference: Callable[[Obs], np.ndarray] | None = None,
    ) -> None:
        super().__init__(spec, action_mode, control, control_dt_s, residual_scale, reference)
        ys = PATCH_GRID.y_min_m + (np.arange(PATCH_GRID.shape[1]) + 0.5) * PATCH_GRID.resolution_m
        self._centre_columns = np.argsort(np.abs(ys))[:2]
        self._xs = PATCH_GRID.x_min_m + (np.arange(PATCH_GRID.shape[0]) + 0.5) * PATCH_GRID.resolution_m
        self._joint_x_m = spec.body_length_m / 2

    def _angles_rad(self, proprio: np.ndarray, heightmap: np.ndarray) -> np.ndarray:
        profile = heightmap[:, :, self._centre_columns].mean(axis=2) + self.spec.pulley_radius_m  # (n, H)
        pitch = proprio[:, PROPRIO["pitch"]]  # (n, 1), + nose down
        c, s = np.cos(pitch), np.sin(pitch)
        # base -> body (Ry(pitch) transposed): x_b = c x - s z, z_b = s x + c z
        x_b = c * self._xs - s * profile
        z_b = s * self._xs + c * profile
        front = self._pair_angle(x_b - self._joint_x_m, z_b)
        rear = self._pair_angle(-x_b - self._joint_x_m, z_b)
        return np.stack([front, front, rear, rear], axis=1)

    def _pair_angle(self, dx: np.ndarray, dz: np.ndarray) -> np.ndarray:
        reach = (dx > 0) & (dx <= self.spec.flipper_length_m)
        elevation = np.where(reach, np.arctan2(dz, np.where(reach, dx, 1.0)), -np.inf)
        best = elevation.max(axis=1)
        best = np.where(np.isfinite(best), best, 0.0)  # nothing within reach: keep level
        return np.clip(best, self.spec.flipper_min_rad, self.spec.flipper_max_rad)


class RandomPolicy(AngleActionPolicy):
    """Uniform random actions in [-1, 1] from its own ``np.random.Generator`` (seeded)."""

    def __init__(
        self,
        seed: int | None = None,
        spec: RobotSpec = DEFAULT_SPEC,
        action_mode: str = "absolute",
        control: str = "flippers",
        control_dt_s: float = DEFAULT_CONTROL_DT_S,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
        random_drive: bool = True,
    ) -> None:
        super().__init__(spec, action_mode, control, control_dt_s, residual_scale)
        self.rng = np.random.default_rng(seed)
        self.random_drive = bool(random_drive)

    def _angles_rad(self, proprio: np.ndarray, heightmap: np.ndarray) -> np.ndarray:
        return self.rng.uniform(self.spec.flipper_min_rad, self.spec.flipper_max_rad, (proprio.shape[0], 4))

    def predict(
        self,
        obs: Obs,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        proprio, _, single = as_batch(obs)
        n = proprio.shape[0]
        actions = self.rng.uniform(-1.0, 1.0, (n, self.action_size))
        if self.control == "full" and not self.random_drive:
            actions[:, 4:] = self.drive_actions(proprio)
        actions = actions.astype(np.float32)
        return (actions[0] if single else actions), state
