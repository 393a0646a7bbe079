"""RobotSpec: the one source of the crawler's numbers.

Every other module (URDF writer, belt traction, terrain limits, grid map, controller, envs) reads
the robot's geometry and limits from a :class:`RobotSpec`; nothing else hard-codes them.

Geometry follows the robot of K. Kanazawa, N. Sato and Y. Morita, "Obstacle-aware Autonomous
Flipper Control Method Based on Terrain Geometry" (Nagoya Institute of Technology): body length
L_B = 0.45 m, body width W_B = 0.46 m, flipper length L_F = 0.29 m, pulley radius r = 0.082 m,
flipper joints -90..90 deg.

Frames and conventions
----------------------
* Body frame: x forward, y left, z up, origin at the body's geometric centre, which lies on the
  line of the main-track pulley axes.
* L_B is read as the distance between the front and rear pulley axes of the main tracks; the
  flipper joints are coaxial with them (eq. (5) of the paper places the joints at x_i = +-L_B / 2).
  The main track therefore measures L_B + 2 r = 0.614 m from end to end.
* W_B is the outer width of the body with its two main tracks. The flippers are mounted outside
  it, so the robot's full width is W_B + 2 (flipper_gap + flipper_width).
* L_F is the distance from a flipper joint to the axis of its tip pulley; both flipper pulleys
  have the paper's radius r ("the diameter of the flipper pulley must be unique for the crawler
  and flipper").
* Flipper angle: 0 is level (pointing away from the body along +-x), positive raises the tip,
  as in eq. (5) (z = L_F sin(theta)). Order everywhere: front-left, front-right, rear-left,
  rear-right.

* The hull between the two main tracks is a prism from the pulley-axis line's top (z = +r) down to
  hull_clearance_m above the tracks' lowest point, its lower front and rear edges chamfered at
  45 deg over hull_nose_chamfer_m (see the traction guide, "The hull"):

  - belly clearance 8 cm: the belly lies at the main tracks' pulley axes (2 mm below them), as on
    crawlers whose side plates carry the track axles (Quince, Kenaf, PackBot 510: the chassis sits
    between the tracks, its floor near axle height). The first hull (3 cm) pushed and high-centred
    on blocks of 5-7 cm between the tracks, which such robots straddle;
  - chamfered nose (and tail, the robot drives both ways): a block a little taller than the
    clearance meets a 45 deg face and lifts the hull over it instead of stopping at a vertical face;
  - track coverage unchanged: two 0.10 m tracks of the 0.46 m width (43 %), the track gauge the
    belt model's turning is calibrated on.

Mass choices (why)
------------------
Rescue crawlers of this footprint weigh 20-35 kg: Quince (0.67 x 0.48 m, 26.4 kg), Kenaf
(0.58 x 0.41 m, about 20 kg), PackBot 510 (0.71 x 0.41 x 0.20 m, 19 kg), CTU's MARV (larger,
47.8 kg). We take 28 kg in all: a 22 kg body and 1.5 kg per flipper (arm, two pulleys, belt,
without motor: the flipper motors sit in the body). The body is 12 kg of hull (aluminium chassis,
the six motors, electronics), two 2 kg battery packs 0.12 m ahead of and behind the centre at axle
height (Li-ion at about 2.5 kg/L: 0.8 L each) and 3 kg per main track (rubber belt 0.10 m x 1.3 m x 10 mm at
1.2 kg/L, two pulleys, sprocket). The body's centre of mass lies 2 cm above the pulley-axis line
and on the body's centre (batteries low, electronics and sensor mast above); the hull's own
centre of mass is placed so that the body's is there. The packs are part of the hull's link (the
URDF's base: 16 kg, its inertia that of hull and packs together); they are no links of their own,
which would cost Bullet 3-4 us a physics substep. ``com_offset_m`` (default 0) moves the body's
centre of mass from there (a payload or a battery placed off centre; domain randomisation draws
it): the URDF moves the base link's inertial origin so that the body's 22 kg have their centre
of mass there (``crawler_gym.robot.urdf``).

Limits (why)
------------
* Flipper joints: 1.0 rad/s (57 deg/s) and 60 N m. Standing raised on four flippers at 45 deg
  needs about 14 N m a joint and lifting the body's front on two level flippers about 40 N m, so
  60 N m carries the robot with margin but cannot fling it; 57 deg/s is typical of geared flipper
  drives (Quince, Kenaf: 45-90 deg/s).
* Belts: 0.6 m/s top speed (the tasks command 0.2-0.4 m/s), 180 N tractive force a side
  (motor torque / sprocket radius). Two sides together (360 N) exceed the weight's downhill
  component even at 90 deg, so on slopes the limit is friction, not the motor.
* Friction: rubber track on dry concrete or wood, kinetic mu_k = 0.8 along and across the belt,
  static mu_s = 1.0 (Serway and Beichner's table: rubber on concrete 1.0 / 0.8; kinetic 0.6-0.85
  dry in engineering tables; see the traction guide). A sliding robot loses grip beyond
  atan(0.8) = 38.7 deg; one that sticks holds to atan(1.0) = 45 deg: it holds and climbs 30 deg
  and cannot climb 45.
* Grousers: rubber tread lugs 6 mm high every 60 mm (a low tread, as on the rubber tracks of
  Quince-class crawlers, that still runs on floors). Where the belt wraps a terrain edge an edge
  sits between lugs: the along-belt friction angle there grows by atan(2 h / p) = 11.3 deg
  (mu 0.8 -> 1.19 sliding, 1.0 -> 1.5 sticking); see ``edge_grip_angle_rad`` and the traction
  guide. Flat faces see the rubber's friction only.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

_SIGNED_FIELDS = frozenset({"flipper_min_deg", "flipper_max_deg", "com_height_offset_m"})
_MAY_BE_ZERO = frozenset({"flipper_gap_m", "grouser_height_m", "hull_nose_chamfer_m", "battery_x_m"})

FLIPPER_NAMES: tuple[str, str, str, str] = ("front_left", "front_right", "rear_left", "rear_right")


@dataclass(frozen=True)
class RobotSpec:
    """Dimensions, masses, limits and friction of the four-flipper crawler (SI units)."""

    # Geometry (paper)
    body_length_m: float = 0.45
    body_width_m: float = 0.46
    flipper_length_m: float = 0.29
    pulley_radius_m: float = 0.082
    flipper_min_deg: float = -90.0
    flipper_max_deg: float = 90.0
    # Geometry (our choices)
    track_width_m: float = 0.10
    flipper_width_m: float = 0.06
    flipper_gap_m: float = 0.005
    com_height_offset_m: float = 0.02
    hull_clearance_m: float = 0.08
    hull_nose_chamfer_m: float = 0.04
    # Masses
    body_mass_kg: float = 22.0
    flipper_mass_kg: float = 1.5
    track_mass_kg: float = 3.0  # each main track, part of body_mass_kg
    battery_mass_kg: float = 4.0  # two packs together, part of body_mass_kg
    battery_x_m: float = 0.12  # the packs' centres lie this far ahead of and behind the body centre
    # The body's centre of mass moved from (0, 0, com_height_offset_m), body frame (m); the URDF
    # moves the base link's inertial origin (the hull, tracks and flippers keep their places).
    com_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # Flipper drives
    flipper_max_speed_radps: float = 1.0
    flipper_max_torque_nm: float = 60.0
    # Belt drives
    belt_max_speed_mps: float = 0.6
    belt_max_force_n: float = 180.0
    # Contact
    belt_friction: float = 0.8
    lateral_friction: float = 0.8
    belt_static_friction: float = 1.0
    # Grousers (tread lugs across the belt): they hook terrain edges (see edge_grip_angle_rad)
    grouser_height_m: float = 0.006
    grouser_pitch_m: float = 0.06
    # Belt load along the run (turning): radius of gyration of the ground pressure about the run's
    # centre over half the run's length; 1 is all load at the pulleys (Bullet's contact points),
    # 1 / sqrt(3) uniform pressure. Calibrated to measured skid-steer turning (the traction guide, "Turning").
    run_pressure_gyration_ratio: float = 0.62

    def __post_init__(self) -> None:
        try:
            offset = tuple(float(v) for v in self.com_offset_m)
        except (TypeError, ValueError):
            offset = ()
        if len(offset) != 3 or not all(math.isfinite(v) for v in offset):
            raise ValueError(f"RobotSpec.com_offset_m must be 3 finite numbers (m), got {self.com_offset_m!r}")
        object.__setattr__(self, "com_offset_m", offset)  # a list (from JSON) becomes a tuple
        for f in fields(self):
            if f.name == "com_offset_m":
                continue
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"RobotSpec.{f.name} must be a finite number, got {value!r}")
            if f.name in _SIGNED_FIELDS:
                continue
            if value < 0 or (value == 0 and f.name not in _MAY_BE_ZERO):
                raise ValueError(f"RobotSpec.{f.name} must be > 0, got {value!r}")
        if not -180.0 <= self.flipper_min_deg < self.flipper_max_deg <= 180.0:
            raise ValueError(
                f"flipper range must satisfy -180 <= min < max <= 180 deg, "
                f"got [{self.flipper_min_deg}, {self.flipper_max_deg}]"
            )
        if self.run_pressure_gyration_ratio > 1.0:
            raise ValueError(
                f"RobotSpec.run_pressure_gyration_ratio must be in (0, 1], got {self.run_pressure_gyration_ratio!r}: "
                "1 puts the load at the run's ends, a pressure cannot lie beyond them"
            )
        hull_height = 2 * self.pulley_radius_m - self.hull_clearance_m
        if hull_height <= 0:
            raise ValueError(
                f"hull_clearance_m {self.hull_clearance_m!r} must be < 2 * pulley_radius_m "
                f"({2 * self.pulley_radius_m!r}): the hull spans from the belly up to the tracks' top"
            )
        if self.hull_nose_chamfer_m >= min(hull_height, self.body_length_m / 2):
            raise ValueError(
                f"hull_nose_chamfer_m {self.hull_nose_chamfer_m!r} must be < the hull's height "
                f"{hull_height!r} and half its length {self.body_length_m / 2!r}"
            )
        if self.hull_mass_kg <= 0:
            raise ValueError(
                f"body_mass_kg {self.body_mass_kg!r} must exceed 2 * track_mass_kg + battery_mass_kg "
                f"({2 * self.track_mass_kg + self.battery_mass_kg!r}): the hull needs a mass of its own"
            )
        if self.battery_x_m > self.body_length_m / 2:
            raise ValueError(f"battery_x_m {self.battery_x_m!r} must lie in the hull: <= {self.body_length_m / 2!r}")
        if self.grouser_height_m > self.grouser_pitch_m / 2:
            raise ValueError(
                f"grouser_height_m {self.grouser_height_m!r} must be <= grouser_pitch_m / 2 "
                f"({self.grouser_pitch_m / 2!r}): taller lugs than half their spacing are not a belt tread"
            )

    # Derived numbers -------------------------------------------------------------------------
    @property
    def total_mass_kg(self) -> float:
        return self.body_mass_kg + 4 * self.flipper_mass_kg

    @property
    def hull_mass_kg(self) -> float:
        """The body's mass less its main tracks and battery."""
        return self.body_mass_kg - 2 * self.track_mass_kg - self.battery_mass_kg

    @property
    def base_mass_kg(self) -> float:
        """The URDF base link's mass: the hull with its battery packs (the body less its main tracks)."""
        return self.body_mass_kg - 2 * self.track_mass_kg

    def base_com_m(self) -> tuple[float, float, float]:
        """The base link's centre of mass in the body frame: where it puts the body's (tracks
        included, their centres on the pulley-axis line) at (0, 0, com_height_offset_m) + com_offset_m."""
        k = self.body_mass_kg / self.base_mass_kg
        ox, oy, oz = self.com_offset_m
        return (k * ox, k * oy, k * (self.com_height_offset_m + oz))

    @property
    def flipper_min_rad(self) -> float:
        return math.radians(self.flipper_min_deg)

    @property
    def flipper_max_rad(self) -> float:
        return math.radians(self.flipper_max_deg)

    @property
    def track_length_m(self) -> float:
        """End-to-end length of a main track (axis distance plus both pulleys)."""
        return self.body_length_m + 2 * self.pulley_radius_m

    @property
    def full_width_m(self) -> float:
        """Width over the flippers: what must fit through a corridor."""
        return self.body_width_m + 2 * (self.flipper_gap_m + self.flipper_width_m)

    @property
    def full_length_m(self) -> float:
        """Length with both flipper pairs level, pulley to pulley."""
        return self.body_length_m + 2 * self.flipper_length_m + 2 * self.pulley_radius_m

    @property
    def track_centre_y_m(self) -> float:
        """|y| of the centre line of each main track."""
        return self.body_width_m / 2 - self.track_width_m / 2

    @property
    def skid_track_gauge_m(self) -> float:
        """Distance between the centre lines of the two main tracks (used for (v, omega) mixing)."""
        return 2 * self.track_centre_y_m

    @property
    def max_yaw_rate_radps(self) -> float:
        """No-slip yaw rate with the belts at opposite full speed."""
        return 2 * self.belt_max_speed_mps / self.skid_track_gauge_m

    @property
    def edge_grip_angle_rad(self) -> float:
        """Extra friction angle of the belt along its direction where it wraps a terrain edge.

        An edge that sits between two grousers bears on a lug's flank, not on a flat belt; over a
        pitch the belt's profile rises and falls by the grouser height, a mean flank slope of
        2 h / p. Sliding the belt over the edge then means climbing that slope against the
        normal force: the along-belt friction angle grows from atan(mu) to atan(mu) + atan(2 h / p).
        """
        return math.atan(2 * self.grouser_height_m / self.grouser_pitch_m)

    @property
    def edge_engagement_m(self) -> float:
        """A contact this close to two faces of a terrain box lies on its edge: two grouser
        heights, about the length over which a belt wrapping a sharp edge meets a lug."""
        return 2 * self.grouser_height_m

    def flipper_joint_xy_m(self) -> tuple[tuple[float, float], ...]:
        """(x, y) of the four flipper joints in the body frame, in FLIPPER_NAMES order."""
        x = self.body_length_m / 2
        y = self.body_width_m / 2 + self.flipper_gap_m + self.flipper_width_m / 2
        return ((x, y), (x, -y), (-x, y), (-x, -y))

    def flipper_direction(self) -> tuple[int, int, int, int]:
        """+1 for front flippers (point along +x when level), -1 for rear: eq. (5)'s sign."""
        return (1, 1, -1, -1)

    # Serialisation ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> RobotSpec:
        allowed = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - allowed)
        if unknown:
            raise ValueError(f"unknown RobotSpec field(s) {unknown}; allowed: {sorted(allowed)}")
        return cls(**values)

    def with_changes(self, **changes: Any) -> RobotSpec:
        """A copy with some numbers changed (validated like the constructor)."""
        return replace(self.from_dict({**self.to_dict(), **changes}))


DEFAULT_SPEC = RobotSpec()
# The robot before issue 12's hull: a box 3 cm above the tracks' bottom with vertical end faces, the
# body's mass spread over hull and tracks by volume (no batteries of their own: 50 g at the centre
# keeps the links). Recorded stalls of the first hull are reproduced on it.
FIRST_HULL_SPEC = DEFAULT_SPEC.with_changes(
    hull_clearance_m=0.03, hull_nose_chamfer_m=0.0, track_mass_kg=6.0247, battery_mass_kg=0.05, battery_x_m=0.0
)
