"""What every policy in :mod:`crawler_gym.control` shares: reading observations and writing actions.

A policy here computes four flipper angles (rad) from an observation; :class:`AngleActionPolicy`
turns them into the env's action for its ``action_mode`` and ``control``, with the SB3 call
``predict(obs, state, episode_start, deterministic) -> (action, state)``.

Angles to actions (the inverse of :class:`crawler_gym.envs.actions.ActionMapper`):

* ``absolute``: a = (angle - centre) / half range (centre 0 and half range 90 deg for the paper's robot).
* ``delta``: a = clip((angle - measured angle) / (max flipper speed * control period), -1, 1), the
  measured angle being ``proprio["flipper_angles"]``.
* ``residual``: a = (angle - reference angle) / (residual_scale * half range), clipped; for the
  geometric controller itself this is exactly zero (it *is* the reference). The reference is the
  ``reference`` argument, ``reference_controller(spec, level_map=env.unwrapped.level_map())
  .flipper_angles_rad`` for the env's own (:func:`crawler_gym.control.make_policy` passes it; the env
  computes its applied angles with the same function, on its level's true map).
* ``control="full"``: two more values, the task's command from ``proprio["command"]`` normalised by
  the belt speed limit and the no-slip yaw-rate limit, so the robot drives as the task asks.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from crawler_gym.contract import (
    ACTION_MODES,
    CONTROL_DT_S,
    CONTROL_MODES,
    DEFAULT_RESIDUAL_SCALE,
    PATCH_GRID,
    PROPRIO,
    PROPRIO_SIZE,
)
from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec

Obs = Mapping[str, Any]


def as_batch(obs: Obs) -> tuple[np.ndarray, np.ndarray, bool]:
    """(proprio (n, P), heightmap (n, H, W), was_single) from one obs dict or a batched one."""
    if not isinstance(obs, Mapping) or "proprio" not in obs or "heightmap" not in obs:
        raise ValueError("obs must be a dict with keys 'proprio' and 'heightmap' (see crawler_gym.contract)")
    proprio = np.asarray(obs["proprio"], dtype=np.float64)
    heightmap = np.asarray(obs["heightmap"], dtype=np.float64)
    single = heightmap.ndim == 2
    if single:
        proprio, heightmap = proprio[None], heightmap[None]
    if heightmap.ndim != 3 or heightmap.shape[1:] != PATCH_GRID.shape:
        raise ValueError(
            f"obs['heightmap'] must have shape {PATCH_GRID.shape} or (n, *{PATCH_GRID.shape}), "
            f"got {np.shape(obs['heightmap'])}"
        )
    if proprio.shape != (heightmap.shape[0], PROPRIO_SIZE):
        raise ValueError(
            f"obs['proprio'] must have shape ({PROPRIO_SIZE},) or (n, {PROPRIO_SIZE}) matching the heightmap's "
            f"batch, got {np.shape(obs['proprio'])} with heightmap {np.shape(obs['heightmap'])}"
        )
    return proprio, heightmap, single


def check_modes(action_mode: str, control: str) -> None:
    if action_mode not in ACTION_MODES:
        raise ValueError(f"action_mode={action_mode!r} is not one of {ACTION_MODES}")
    if control not in CONTROL_MODES:
        raise ValueError(f"control={control!r} is not one of {CONTROL_MODES}")


class AngleActionPolicy:
    """Base of the policies that decide flipper angles; subclasses implement ``_angles_rad``.

    In ``residual`` mode a policy whose ``uses_reference`` is true needs ``reference``: a function
    obs -> (4,) or (n, 4) reference angles (rad) that its angles are expressed as a residual on.
    """

    uses_reference = True  # False where the residual action does not depend on the reference

    def __init__(
        self,
        spec: RobotSpec = DEFAULT_SPEC,
        action_mode: str = "absolute",
        control: str = "flippers",
        control_dt_s: float = CONTROL_DT_S,  # the envs' values; make_policy passes the env's own
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
        reference: Callable[[Obs], np.ndarray] | None = None,
    ) -> None:
        check_modes(action_mode, control)
        if not (np.isfinite(control_dt_s) and control_dt_s > 0):
            raise ValueError(f"control_dt_s={control_dt_s!r} must be a finite number > 0")
        if not (0.0 < residual_scale <= 2.0):
            raise ValueError(f"residual_scale={residual_scale!r} must be in (0, 2]")
        self.spec = spec
        self.action_mode = action_mode
        self.control = control
        self.control_dt_s = float(control_dt_s)
        self.residual_scale = float(residual_scale)
        if action_mode == "residual" and self.uses_reference and reference is None:
            raise ValueError(
                f"{type(self).__name__} in residual mode needs the env's reference angles: build it with "
                "crawler_gym.control.make_policy(name, env), or pass "
                "reference=crawler_gym.control.reference_controller(spec).flipper_angles_rad"
            )
        self._reference = reference

    # To be provided by subclasses -----------------------------------------------------------------
    def _angles_rad(self, proprio: np.ndarray, heightmap: np.ndarray) -> np.ndarray:
        """(n, 4) flipper angles (rad) for a batch."""
        raise NotImplementedError

    # Public ----------------------------------------------------------------------------------------
    @property
    def action_size(self) -> int:
        return 4 if self.control == "flippers" else 6

    def flipper_angles_rad(self, obs: Obs) -> np.ndarray:
        """Flipper angles (rad, FL FR RL RR) for one obs -> (4,), or a batched obs -> (n, 4)."""
        proprio, heightmap, single = as_batch(obs)
        angles = self._angles_rad(proprio, heightmap)
        return angles[0] if single else angles

    def predict(
        self,
        obs: Obs,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3-style: (action float32 (A,) or (n, A), state unchanged)."""
        proprio, heightmap, single = as_batch(obs)
        actions = self._actions(proprio, heightmap, obs)
        return (actions[0] if single else actions), state

    # Internals -------------------------------------------------------------------------------------
    @property
    def _half_range_rad(self) -> float:
        return 0.5 * (self.spec.flipper_max_rad - self.spec.flipper_min_rad)

    @property
    def _centre_rad(self) -> float:
        return 0.5 * (self.spec.flipper_max_rad + self.spec.flipper_min_rad)

    def _actions(self, proprio: np.ndarray, heightmap: np.ndarray, obs: Obs) -> np.ndarray:
        flippers = self._flipper_actions(proprio, heightmap, obs)
        if self.control == "full":
            flippers = np.concatenate([flippers, self.drive_actions(proprio)], axis=1)
        return flippers.astype(np.float32)

    def _flipper_actions(self, proprio: np.ndarray, heightmap: np.ndarray, obs: Obs) -> np.ndarray:
        angles = np.clip(self._angles_rad(proprio, heightmap), self.spec.flipper_min_rad, self.spec.flipper_max_rad)
        return self.angles_to_flipper_actions(angles, proprio, obs)

    def angles_to_flipper_actions(self, angles_rad: np.ndarray, proprio: np.ndarray, obs: Obs) -> np.ndarray:
        """(n, 4) flipper actions in [-1, 1] that make the env aim at ``angles_rad`` (n, 4)."""
        if self.action_mode == "absolute":
            a = (angles_rad - self._centre_rad) / self._half_range_rad
        elif self.action_mode == "delta":
            measured = proprio[:, PROPRIO["flipper_angles"]]
            a = (angles_rad - measured) / (self.spec.flipper_max_speed_radps * self.control_dt_s)
        else:
            reference = np.asarray(self._reference(obs), dtype=np.float64).reshape(angles_rad.shape)
            a = (angles_rad - reference) / (self.residual_scale * self._half_range_rad)
        return np.clip(a, -1.0, 1.0)

    def drive_actions(self, proprio: np.ndarray) -> np.ndarray:
        """(n, 2) the task's command (v, omega) from proprio, normalised to the robot's limits."""
        command = proprio[:, PROPRIO["command"]]
        scale = np.array([self.spec.belt_max_speed_mps, self.spec.max_yaw_rate_radps])
        return np.clip(command / scale, -1.0, 1.0)
