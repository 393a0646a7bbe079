"""Simple baselines with the same ``predict`` as the geometric controller (and an SB3 model).

* :class:`FixedPolicy`: all four flippers held at one angle.
* :class:`SyncedPolicy`: the kind of rule the paper improves on: the front pair and the rear pair each
  driven together (left = right) from the terrain on the body's centre line only (the paper's
  pipeline on a laterally uniform copy of the centre line, looking straight ahead).
* :class:`ResidualRandomPolicy`: the reference plus a uniform random residual (``residual-random``).
* :class:`RandomPolicy`: uniform actions over the whole action space (the floor a learned policy
  should clear; on this suite it beats the reference controller, see the leaderboard); with
  ``control="full"`` that includes the drive unless ``random_drive=False``.

All take the env's ``action_mode`` and ``control``; in ``residual`` mode the fixed and synced policies
express their angles as a residual on the reference controller, given as ``reference`` (clipped to
what a residual of +-1 can reach: +-``residual_scale`` x half the joint range).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from crawler_gym.contract import CONTROL_DT_S, DEFAULT_RESIDUAL_SCALE, PATCH_GRID, PROPRIO
from crawler_gym.control.base import AngleActionPolicy, Obs, as_batch
from crawler_gym.control.geometric import GeometricController, GeometricPlan
from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec


class FixedPolicy(AngleActionPolicy):
    """All flippers held at ``angle_deg`` (0 = level, + = tips up)."""

    def __init__(
        self,
        angle_deg: float = 0.0,
        spec: RobotSpec = DEFAULT_SPEC,
        action_mode: str = "absolute",
        control: str = "flippers",
        control_dt_s: float = CONTROL_DT_S,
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


class SyncedPolicy(GeometricController):
    """Front pair and rear pair synchronised, from the terrain on the body's centre line only.

    What the paper improves on ("many studies only consider obstacles in the forward direction and
    often drive the left and right flippers in sync"): the paper's own pipeline run on a laterally
    uniform copy of the terrain, every column replaced by the centre line (the mean of the two
    columns nearest y = 0), and with the look-ahead straight ahead (yaw rate 0). So the target pitch
    and height follow the centre line, the target roll is always 0, and each pair takes the contact
    angle of the centre line's expanded profile: left = right exactly. On head-on terrain it equals
    the geometric controller; on oblique steps and side slopes it cannot tell the sides apart.
    """

    uses_reference = True  # unlike the controller it derives from, its angles differ from the reference

    def __init__(
        self,
        spec: RobotSpec = DEFAULT_SPEC,
        action_mode: str = "absolute",
        control: str = "flippers",
        control_dt_s: float = CONTROL_DT_S,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
        reference: Callable[[Obs], np.ndarray] | None = None,
        **geometric_kwargs: Any,
    ) -> None:
        super().__init__(
            spec=spec,
            action_mode=action_mode,
            control=control,
            control_dt_s=control_dt_s,
            residual_scale=residual_scale,
            reference=reference,
            **geometric_kwargs,
        )
        ys = PATCH_GRID.y_min_m + (np.arange(PATCH_GRID.shape[1]) + 0.5) * PATCH_GRID.resolution_m
        self._centre_columns = np.sort(np.argsort(np.abs(ys))[:2])

    def _plan(self, proprio: np.ndarray, heightmap: np.ndarray) -> GeometricPlan:
        centre = heightmap[:, :, self._centre_columns].mean(axis=2, keepdims=True)  # (n, H, 1)
        # The layers of a laterally uniform map are uniform too (every filter is edge-clamped), so
        # computing them on the one column and repeating it gives the same layers ~10x cheaper.
        h_f, h_r = self.layers(centre)
        command = proprio[:, PROPRIO["command"]].copy()
        command[:, 1] = 0.0  # yaw rate: look straight ahead
        return self.plan_from_layers(
            np.broadcast_to(h_f, heightmap.shape),
            np.broadcast_to(h_r, heightmap.shape),
            command,
            proprio[:, PROPRIO["roll"]][:, 0],
            proprio[:, PROPRIO["pitch"]][:, 0],
        )

    def _flipper_actions(self, proprio: np.ndarray, heightmap: np.ndarray, obs: Obs) -> np.ndarray:
        # not the env's reference: in residual mode, express the angles as a residual on it
        return AngleActionPolicy._flipper_actions(self, proprio, heightmap, obs)


class RandomPolicy(AngleActionPolicy):
    """Uniform random actions in [-1, 1] from its own ``np.random.Generator`` (seeded)."""

    uses_reference = False  # its actions are random in every mode

    def __init__(
        self,
        seed: int | None = None,
        spec: RobotSpec = DEFAULT_SPEC,
        action_mode: str = "absolute",
        control: str = "flippers",
        control_dt_s: float = CONTROL_DT_S,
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


class ResidualRandomPolicy(GeometricController):
    """The reference controller plus a uniform random residual: what a residual agent's output
    looks like before it has learned anything (the floor residual RL should clear).

    Each step every flipper gets the reference's angle plus ``u * residual_scale`` x half the joint
    range, ``u`` uniform in [-1, 1] from its own seeded generator, clipped to the joint range; in the
    env's ``residual`` mode that is exactly a uniform random action.
    """

    uses_reference = False  # in residual mode its action is the random residual alone

    def __init__(
        self,
        seed: int | None = None,
        spec: RobotSpec = DEFAULT_SPEC,
        action_mode: str = "absolute",
        control: str = "flippers",
        control_dt_s: float = CONTROL_DT_S,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
        **geometric_kwargs: Any,
    ) -> None:
        super().__init__(
            spec=spec,
            action_mode=action_mode,
            control=control,
            control_dt_s=control_dt_s,
            residual_scale=residual_scale,
            **geometric_kwargs,
        )
        self.rng = np.random.default_rng(seed)

    def _residual(self, n: int) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, (n, 4))

    def _angles_rad(self, proprio: np.ndarray, heightmap: np.ndarray) -> np.ndarray:
        reference = super()._angles_rad(proprio, heightmap)
        offsets = self._residual(proprio.shape[0]) * self.residual_scale * self._half_range_rad
        return np.clip(reference + offsets, self.spec.flipper_min_rad, self.spec.flipper_max_rad)

    def _flipper_actions(self, proprio: np.ndarray, heightmap: np.ndarray, obs: Obs) -> np.ndarray:
        if self.action_mode == "residual":  # the env adds the reference itself
            return self._residual(proprio.shape[0])
        return AngleActionPolicy._flipper_actions(self, proprio, heightmap, obs)
