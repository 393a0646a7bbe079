"""What the robot can pass, derived from RobotSpec (used by the generators and the invariant tests)."""

from __future__ import annotations

import math

from crawler_gym.robot.spec import RobotSpec


def climbable_step_height_m(spec: RobotSpec) -> float:
    """Tallest edge the robot can hook: the top of a tip pulley with the flippers vertical, body level.

    2 r + L_F (0.454 m for the paper's robot). An edge above it cannot even be touched by the
    belt from flat ground, so no generated step (step family, block-to-block differences,
    stair rises, corridor steps) exceeds it. Whether the controller manages a given height is a
    separate, measured question (the paper climbs 0.30 m; the step family goes to 0.40 m).
    """
    return 2 * spec.pulley_radius_m + spec.flipper_length_m


def max_incline_deg(spec: RobotSpec) -> float:
    """Friction angle atan(mu): beyond it the belts cannot hold the robot on a plane (38.7 deg)."""
    return math.degrees(math.atan(min(spec.belt_friction, spec.lateral_friction)))


def footprint_m(spec: RobotSpec) -> tuple[float, float]:
    """(length, width) of the robot seen from above with the flippers level."""
    return spec.full_length_m, spec.full_width_m


def raised_footprint_m(spec: RobotSpec) -> tuple[float, float]:
    """(length, width) from above with the flippers raised vertical: main track length, full width."""
    # Vertical flippers put the tip pulleys over the joints, inside the main track's length.
    return spec.track_length_m, spec.full_width_m


def corner_min_width_m(spec: RobotSpec, turn_deg: float, flippers: str = "raised") -> float:
    """Narrowest corridor (equal widths) around a corner of ``turn_deg`` for the footprint with the
    flippers ``"raised"`` (vertical, the generators' bound) or ``"level"`` (the full length).

    A rectangle L x W passes a corner between two strips of width w when, in the symmetric pose
    (heading half-way through the turn t, inner long side touching the inner corner), its outer
    long side fits inside the outer walls. The outer walls meet at w / cos(t/2) from the inner
    corner, on the normal to that heading, which gives L / 2 <= (w / cos(t/2) - W) / tan(t/2)
    (for a right angle the classical L / 2 <= sqrt(2) w - W).
    """
    if flippers not in ("raised", "level"):
        raise ValueError(f"flippers={flippers!r} must be 'raised' or 'level'")
    length, width = raised_footprint_m(spec) if flippers == "raised" else footprint_m(spec)
    half = math.radians(turn_deg) / 2
    if half <= 1e-9:
        return width
    # Solve L/2 <= (w / cos(half) - W) / tan(half) for w.
    return max(width, (length / 2 * math.tan(half) + width) * math.cos(half))


def turn_in_place_width_m(spec: RobotSpec, flippers: str = "raised") -> float:
    """Narrowest corridor the footprint turns in place in: the diameter its corners sweep."""
    if flippers not in ("raised", "level"):
        raise ValueError(f"flippers={flippers!r} must be 'raised' or 'level'")
    length, width = raised_footprint_m(spec) if flippers == "raised" else footprint_m(spec)
    return math.hypot(length, width)
