"""Domain randomisation: per-episode physical parameters of the robot (issue 12, item 6).

``CrawlerEnv(domain_randomization=...)`` takes None (off: the nominal robot, numbers unchanged),
``"default"`` (:data:`DEFAULT_RANGES`) or a dict ``{name: (low, high)}`` over :data:`PARAMETERS`.
At every reset each named parameter is drawn uniformly from its range with the env's ``np_random``
(in :data:`PARAMETERS` order, so a seed gives the same draw whatever the dict's order), applied
through ``Simulation.set_robot_dynamics`` (``crawler_gym.robot.dynamics``) and recorded in
``info["robot_dynamics"]``. Parameters left out keep their nominal value.

The centre-of-mass offsets are quantised to :data:`COM_OFFSET_QUANTUM_M` (1 mm): the drawn value
is rounded to the nearest multiple of 1 mm inside its range (a range's end values, when whole
millimetres, come half as often as the inner ones), and that is what is simulated and recorded. Each distinct offset is a URDF of its own (the base link's inertial origin moves), written
once to the per-user cache (``crawler_gym.robot.urdf.cached_urdf``: one file of about 6 kB beside
the nominal URDF's meshes); 1 mm keeps that cache bounded (the ``"default"`` ranges: 31 x 21 x 7 =
4557 offsets at most) and is well below what a payload's placement is known to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from crawler_gym.robot.dynamics import RobotDynamics
from crawler_gym.robot.spec import RobotSpec


@dataclass(frozen=True)
class Parameter:
    """A randomisable parameter: its nominal value, the bounds any range must keep, its meaning."""

    nominal: float
    lowest: float
    highest: float
    meaning: str


PARAMETERS: dict[str, Parameter] = {
    "friction_scale": Parameter(
        1.0,
        0.25,
        1.5,
        "belt mu_k (along, across) and mu_s scaled together; nominal "
        "0.8 / 1.0. 0.25: wet or dusty floors; above 1.5 the explicit stick element nears "
        "its stability bound",
    ),
    "body_mass_scale": Parameter(1.0, 0.5, 2.0, "body mass (hull with battery packs, tracks; nominal 22 kg) scaled"),
    "flipper_mass_scale": Parameter(1.0, 0.5, 2.0, "each flipper's mass (nominal 1.5 kg) scaled"),
    "com_offset_x_m": Parameter(
        0.0,
        -0.03,
        0.03,
        "body centre of mass moved forward (m; the URDF's base inertial "
        "origin moves, the flippers' 6 kg stay), drawn to 1 mm",
    ),
    "com_offset_y_m": Parameter(0.0, -0.03, 0.03, "body centre of mass moved left (m)"),
    "com_offset_z_m": Parameter(0.0, -0.02, 0.02, "body centre of mass moved up (m)"),
    "flipper_torque_scale": Parameter(1.0, 0.25, 2.0, "flipper joint torque limit (nominal 60 N m) scaled"),
    "flipper_speed_scale": Parameter(1.0, 0.25, 2.0, "flipper joint speed limit (nominal 1 rad/s) scaled"),
    "belt_force_scale": Parameter(1.0, 0.25, 2.0, "belt motor force limit a side (nominal 180 N) scaled"),
    "belt_speed_scale": Parameter(
        1.0, 0.25, 2.0, "belt top speed (nominal 0.6 m/s) scaled; binds only on commands above it"
    ),
}

# Why these ranges: rubber on dry concrete has mu_k 0.6-0.85 (friction_scale 0.75-1.1 gives mu_k
# 0.60-0.88, mu_s 0.75-1.1); payloads add up to 15 % and a lighter build weighs 10 % less; a payload
# or battery placed off centre moves the centre of mass by up to 1.5 cm fore-aft, 1 cm sideways and
# 0.3 cm in height (the ranges the first, mass-moving implementation could reach with the spec's
# 4 kg of batteries and 6 kg of tracks; kept so that draws mean what they meant); worn gears and a
# sagging battery give 80-100 % of the rated flipper and belt drives (never more).
DEFAULT_RANGES: dict[str, tuple[float, float]] = {
    "friction_scale": (0.75, 1.1),
    "body_mass_scale": (0.9, 1.15),
    "flipper_mass_scale": (0.9, 1.1),
    "com_offset_x_m": (-0.015, 0.015),
    "com_offset_y_m": (-0.01, 0.01),
    "com_offset_z_m": (-0.003, 0.003),
    "flipper_torque_scale": (0.8, 1.0),
    "flipper_speed_scale": (0.8, 1.0),
    "belt_force_scale": (0.8, 1.0),
    "belt_speed_scale": (0.9, 1.0),
}
NAMED_RANGES: dict[str, dict[str, tuple[float, float]]] = {"default": DEFAULT_RANGES}
_COM_NAMES = ("com_offset_x_m", "com_offset_y_m", "com_offset_z_m")
# Centre-of-mass draws are multiples of this (m): one cached URDF per distinct offset.
COM_OFFSET_QUANTUM_M = 0.001


def _quantum_steps(low: float, high: float) -> tuple[int, int]:
    # The multiples of the quantum inside [low, high], as integers (a little slack for float bounds).
    return math.ceil(low / COM_OFFSET_QUANTUM_M - 1e-9), math.floor(high / COM_OFFSET_QUANTUM_M + 1e-9)


class DomainRandomization:
    """Validated ranges and the per-episode draw (see the module docstring)."""

    def __init__(self, ranges: dict[str, tuple[float, float]], spec: RobotSpec) -> None:
        self.ranges = dict(ranges)
        for name in _COM_NAMES:
            if name in self.ranges:
                lo, hi = _quantum_steps(*self.ranges[name])
                if lo > hi:
                    raise ValueError(
                        f"domain_randomization[{name!r}] = {self.ranges[name]!r} holds no multiple of "
                        f"{COM_OFFSET_QUANTUM_M} m: centre-of-mass offsets are drawn to 1 mm"
                    )
        # ``spec``: the robot the ranges apply to; no range depends on it since offsets move the URDF's
        # inertial origin (any offset in PARAMETERS' bounds is exact), kept for the callers.
        del spec

    @classmethod
    def from_config(cls, config: Any, spec: RobotSpec) -> DomainRandomization | None:
        """None, a name of NAMED_RANGES or a dict {name: (low, high)}; raises ValueError on anything else."""
        if config is None:
            return None
        if isinstance(config, str):
            if config not in NAMED_RANGES:
                raise ValueError(
                    f"domain_randomization={config!r} is no named range set; allowed: {sorted(NAMED_RANGES)}, "
                    "a dict {name: (low, high)} or None"
                )
            return cls(NAMED_RANGES[config], spec)
        if not isinstance(config, dict):
            raise ValueError(
                f"domain_randomization must be None, a name in {sorted(NAMED_RANGES)} or a dict "
                f"{{name: (low, high)}}, got {config!r}"
            )
        unknown = sorted(set(config) - set(PARAMETERS))
        if unknown:
            raise ValueError(f"unknown domain_randomization parameter(s) {unknown}; allowed: {list(PARAMETERS)}")
        ranges = {}
        for name, pair in config.items():
            p = PARAMETERS[name]
            try:
                low, high = (float(v) for v in pair)
            except (TypeError, ValueError):
                raise ValueError(f"domain_randomization[{name!r}] must be a pair (low, high), got {pair!r}") from None
            if not (math.isfinite(low) and math.isfinite(high) and p.lowest <= low <= high <= p.highest):
                raise ValueError(
                    f"domain_randomization[{name!r}] = {pair!r} must satisfy {p.lowest} <= low <= high <= {p.highest} "
                    f"(finite): {p.meaning}"
                )
            ranges[name] = (low, high)
        return cls(ranges, spec)

    def sample(self, rng: np.random.Generator) -> tuple[RobotDynamics, dict[str, float]]:
        """One episode's draw: the dynamics and its record (every parameter, nominal where not drawn)."""
        values = {}
        for name, p in PARAMETERS.items():
            low_high = self.ranges.get(name)
            values[name] = p.nominal if low_high is None else float(rng.uniform(*low_high))
            if low_high is not None and name in _COM_NAMES:
                lo, hi = _quantum_steps(*low_high)
                values[name] = round(
                    min(max(round(values[name] / COM_OFFSET_QUANTUM_M), lo), hi) * COM_OFFSET_QUANTUM_M, 9
                )
        scales = {k: v for k, v in values.items() if k not in _COM_NAMES}
        dynamics = RobotDynamics(com_offset_m=tuple(values[n] for n in _COM_NAMES), **scales)
        return dynamics, values


def parameter_table() -> list[tuple[str, str, str, str]]:
    """(name, allowed bounds, "default" range, meaning) rows for the env's docs."""
    return [
        (f"`{name}`", f"[{p.lowest:g}, {p.highest:g}]", "[{:g}, {:g}]".format(*DEFAULT_RANGES[name]), p.meaning)
        for name, p in PARAMETERS.items()
    ]
