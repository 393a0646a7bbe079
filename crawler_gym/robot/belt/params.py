"""The belt model's parameters (``BeltParams``, resolved against a ``RobotSpec``) and skid-steer
mixing. The model itself is ``model.py``; the project's traction guide gives the values and their sources."""

from __future__ import annotations

import math
from dataclasses import dataclass

from crawler_gym.robot.spec import RobotSpec

GRAVITY_MPS2 = 9.81
# The most c dt / m + (omega dt)^2 / 2 a stick element's mode may have: semi-implicit Euler is
# stable below 2; a margin for contacts that carry more than their share of the weight.
STICK_STABILITY_LIMIT = 1.5


@dataclass(frozen=True)
class BeltParams:
    """User-changeable parameters of the belt traction model (None: take the RobotSpec's value)."""

    friction: float | None = None  # mu_k along the belt; None -> spec.belt_friction
    lateral_friction: float | None = None  # mu_k across the belt; None -> spec.lateral_friction
    static_friction: float | None = None  # mu_s; None -> spec.belt_static_friction
    max_force_n: float | None = None  # motor force limit per side; None -> spec.belt_max_force_n
    stick_deflection_m: float = 0.002  # tangential deflection of a sticking contact at mu_s N
    stick_damping_ratio: float = 0.7  # of the robot's tangential mode on its sticking contacts
    contact_match_m: float = 0.015  # a contact this close to last substep's is the same
    brake_when_stopped: bool = True
    brake_speed_threshold_mps: float = 1e-3  # |command| below this brakes the belt
    side_contact_cutoff: float = 0.5  # |y x n| below this: a flank contact, belt speed faded out

    def __post_init__(self) -> None:
        for name in ("friction", "lateral_friction", "static_friction", "max_force_n"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0):
                raise ValueError(f"BeltParams.{name} must be None or a finite number >= 0, got {value!r}")
        for name in ("stick_deflection_m", "stick_damping_ratio", "contact_match_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"BeltParams.{name} must be a finite number > 0, got {value!r}")
        if not self.brake_speed_threshold_mps >= 0:
            raise ValueError(
                f"BeltParams.brake_speed_threshold_mps must be >= 0, got {self.brake_speed_threshold_mps!r}"
            )
        if not 0 < self.side_contact_cutoff <= 1:
            raise ValueError(f"BeltParams.side_contact_cutoff must be in (0, 1], got {self.side_contact_cutoff!r}")

    def resolved(self, spec: RobotSpec) -> ResolvedBelt:
        friction = spec.belt_friction if self.friction is None else self.friction
        lateral = spec.lateral_friction if self.lateral_friction is None else self.lateral_friction
        static = spec.belt_static_friction if self.static_friction is None else self.static_friction
        if static < max(friction, lateral):
            raise ValueError(
                f"static friction {static!r} must be >= the kinetic frictions (along {friction!r}, "
                f"across {lateral!r}): a contact that slides cannot hold more than one that sticks"
            )
        return ResolvedBelt(
            friction=friction,
            lateral_friction=lateral,
            static_friction=static,
            max_force_n=spec.belt_max_force_n if self.max_force_n is None else self.max_force_n,
            stick_deflection_m=self.stick_deflection_m,
            stick_damping_ratio=self.stick_damping_ratio,
            contact_match_m=self.contact_match_m,
            brake_when_stopped=self.brake_when_stopped,
            brake_speed_threshold_mps=self.brake_speed_threshold_mps,
            side_contact_cutoff=self.side_contact_cutoff,
        )


@dataclass(frozen=True)
class ResolvedBelt:
    """BeltParams with the spec's defaults filled in."""

    friction: float
    lateral_friction: float
    static_friction: float
    max_force_n: float
    stick_deflection_m: float
    stick_damping_ratio: float
    contact_match_m: float
    brake_when_stopped: bool
    brake_speed_threshold_mps: float
    side_contact_cutoff: float

    def stick_stiffness_per_n(self) -> float:
        """k / N of a sticking contact (1/m)."""
        return self.static_friction / self.stick_deflection_m

    def stick_damping_per_n(self) -> float:
        """c / N of a sticking contact (s/m): 2 zeta omega m / N with m = N / g on level ground."""
        omega = math.sqrt(GRAVITY_MPS2 * self.stick_stiffness_per_n())
        return 2.0 * self.stick_damping_ratio * omega / GRAVITY_MPS2

    def stability_number(self, dt_s: float) -> float:
        """c dt / m + (omega dt)^2 / 2 of the stick element: explicit integration needs < 2."""
        omega_dt = math.sqrt(GRAVITY_MPS2 * self.stick_stiffness_per_n()) * dt_s
        return 2.0 * self.stick_damping_ratio * omega_dt + omega_dt * omega_dt / 2.0


def skid_steer(v_mps: float, omega_radps: float, spec: RobotSpec) -> tuple[float, float]:
    """(left, right) belt speeds for a forward speed and a yaw rate (positive turns left).

    When a belt would exceed ``spec.belt_max_speed_mps`` both are scaled by the same factor, which
    keeps the turn radius (clipping each side alone would change the curvature).
    """
    if not (math.isfinite(v_mps) and math.isfinite(omega_radps)):
        raise ValueError(f"drive command must be finite, got v={v_mps!r}, omega={omega_radps!r}")
    half_gauge = spec.skid_track_gauge_m / 2
    left = v_mps - omega_radps * half_gauge
    right = v_mps + omega_radps * half_gauge
    peak = max(abs(left), abs(right))
    if peak > spec.belt_max_speed_mps:
        scale = spec.belt_max_speed_mps / peak
        left, right = left * scale, right * scale
    return left, right
