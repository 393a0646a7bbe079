"""From a policy's action in [-1, 1] to flipper targets and a drive command.

The action layout is fixed by the public contract: four flipper values in the paper's order
(front-left, front-right, rear-left, rear-right), then, with ``control="full"``, forward speed and
yaw rate. Zero means flippers level (``absolute``), flippers held (``delta``), the reference
controller's angles (``residual``) and, with ``control="full"``, standing still.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from crawler_gym.contract import ACTION_MODES, CONTROL_MODES, DEFAULT_RESIDUAL_SCALE
from crawler_gym.floats import clip
from crawler_gym.robot.spec import RobotSpec


@dataclass(frozen=True)
class ActionMapper:
    """Maps clipped actions to flipper targets (rad) and a (v, omega) command.

    ``residual_scale`` is the fraction of the half joint range (90 deg for the paper's robot) that a
    residual of 1 adds to the reference controller's angle.
    """

    spec: RobotSpec
    action_mode: str
    control: str
    control_dt_s: float
    residual_scale: float = DEFAULT_RESIDUAL_SCALE

    def __post_init__(self) -> None:
        if self.action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode={self.action_mode!r} is not one of {ACTION_MODES}")
        if self.control not in CONTROL_MODES:
            raise ValueError(f"control={self.control!r} is not one of {CONTROL_MODES}")
        if not (0.0 < self.residual_scale <= 2.0):
            raise ValueError(f"residual_scale={self.residual_scale!r} must be in (0, 2]")

    @property
    def size(self) -> int:
        return 4 if self.control == "flippers" else 6

    @functools.cached_property
    def half_range_rad(self) -> float:
        return 0.5 * (self.spec.flipper_max_rad - self.spec.flipper_min_rad)

    @functools.cached_property
    def max_delta_rad(self) -> float:
        """The most a flipper can move in one control period at its speed limit."""
        return self.spec.flipper_max_speed_radps * self.control_dt_s

    @functools.cached_property
    def _joint_range(self) -> tuple[float, float, float]:
        """(lowest, centre, highest) flipper angle (rad)."""
        low, high = self.spec.flipper_min_rad, self.spec.flipper_max_rad
        return low, 0.5 * (high + low), high

    def validate(self, action: np.ndarray) -> np.ndarray:
        """Shape-check, reject NaN/inf (naming the index), clip to [-1, 1]; returns float64."""
        return np.array(self.clipped(action))

    def clipped(self, action: np.ndarray) -> list[float]:
        """:meth:`validate`'s values as a list of floats (what the env's step computes with)."""
        if type(action) is np.ndarray and action.dtype.char in "fd" and action.shape == (self.size,):
            values = action.tolist()  # exact: a float32 becomes the float64 of the same value
        else:
            a = np.asarray(action, dtype=np.float64)
            if a.shape != (self.size,):
                raise ValueError(f"action must have shape ({self.size},), got {a.shape}")
            values = a.tolist()
        if not all(map(math.isfinite, values)):
            a = np.asarray(values, dtype=np.float64)
            bad = np.flatnonzero(~np.isfinite(a))
            raise ValueError(
                f"action has non-finite value {a[bad[0]]!r} at index {int(bad[0])}; "
                "actions must be finite floats in [-1, 1] (values outside are clipped)"
            )
        return [clip(v, -1.0, 1.0) for v in values]

    def flipper_targets(
        self, action: np.ndarray, previous_targets_rad: np.ndarray, reference_rad: np.ndarray | None
    ) -> np.ndarray:
        """Flipper joint targets (rad) for a validated action."""
        reference = None if reference_rad is None else np.asarray(reference_rad, dtype=np.float64).tolist()
        previous = np.asarray(previous_targets_rad, dtype=np.float64).tolist()
        return np.array(self.flipper_target_values(np.asarray(action).tolist(), previous, reference))

    def flipper_target_values(
        self, action: Sequence[float], previous_targets_rad: Sequence[float], reference_rad: Sequence[float] | None
    ) -> list[float]:
        """:meth:`flipper_targets` on floats: a validated action's first four values, the previous
        targets and the reference's angles (rad) as sequences of floats; returns a list."""
        low, centre, high = self._joint_range
        if self.action_mode == "absolute":
            half = self.half_range_rad
            targets = [centre + f * half for f in action[:4]]
        elif self.action_mode == "delta":
            step = self.max_delta_rad
            targets = [p + f * step for p, f in zip(previous_targets_rad, action[:4])]
        else:
            if reference_rad is None:
                raise RuntimeError("residual action mode needs the reference controller's angles")
            scale = self.residual_scale * self.half_range_rad
            targets = [r + scale * f for r, f in zip(reference_rad, action[:4])]
        return [clip(t, low, high) for t in targets]

    def drive(self, action: np.ndarray, task_command: tuple[float, float]) -> tuple[float, float]:
        """(v_mps, omega_radps): the task's command, or the policy's with ``control="full"``."""
        if self.control == "flippers":
            return task_command
        return (
            float(action[4]) * self.spec.belt_max_speed_mps,
            float(action[5]) * self.spec.max_yaw_rate_radps,
        )
