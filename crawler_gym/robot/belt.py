"""Belt traction: how the crawler's tracks push on the ground.

PyBullet cannot move a contact surface (see ``notes/physics.md``), so the belts are smooth
collision links (stadiums, see ``urdf.py``) and the traction along each belt is computed here and
applied as an external force before every physics substep.

Model
-----
Every contact point i of a belt link (a main track or a flipper) with anything gets

* the belt direction t_i = y_body x n_i, with n_i the outward surface normal of the link at the
  contact (PyBullet's contact normal, reversed). On the straight runs this is the link's x axis
  (backwards on the bottom run, forwards on the top run); on a pulley it is the circle's tangent in
  the link's x-z plane. Contacts on a belt's side face (|t_i| < ``side_contact_cutoff``) get none.
* the slip u_i = (v_i + s) with v_i = the link's velocity at the contact point projected on t_i,
  and s the belt's commanded surface speed relative to the link (positive drives forwards);
* the force F_i = -mu N_i tanh(u_i / v0) t_i: Coulomb friction along the belt, regularised over
  the slip speed v0, with N_i the contact's normal force from the previous substep.

The forces of a link are summed and applied with one ``applyExternalForce`` at the link's
normal-force-weighted contact centroid. A side's motor (the main track and both flippers of that
side, whose belts run at the main belt's surface speed) delivers at most ``max_force_n``: when the
sum of |F_i| of a side exceeds it, all of that side's forces are scaled down (the motor stalls).

Bullet's own friction stays on for everything across the belt (lateral grip, static, exact), but is
made anisotropic on belt links: ``along_belt_friction_factor`` times mu along the belt (x and z in
the link frame), full mu across (y). Cone friction must be off (``enableConeFriction=0``) so that
sliding along the belt does not eat the lateral friction budget; a factor of exactly 0 loses lateral
grip in Bullet, hence a small non-zero default.

Brake: a belt whose commanded speed is (near) zero is braked, as real non-backdrivable track drives
are: its links' friction is switched back to isotropic so that Bullet's static friction holds the
robot exactly (no tanh creep), and no belt force is applied. ``changeDynamics`` is called only when
a side's brake state changes.

Limits (what this model does not do)
------------------------------------
* No belt dynamics: the belt speed is the command (up to the force limit), no motor inertia.
* The force uses the previous substep's normal forces (one substep lag); it is explicit, so it is
  stable only while mu g dt / v0 stays well below 1 (0.65 with dt = 1/120 s and v0 = 0.1 m/s).
* A moving belt needs slip to push: on a slope needing a fraction f of the friction the belt slips
  by v0 atanh(f) (about 0.9 v0 on 30 degrees with mu = 0.8).
* No grousers, no belt sag, no sinkage; terrain is rigid. The flippers' belts are driven at the
  main belt's surface speed with no extra motor.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from crawler_gym.robot.spec import RobotSpec


@dataclass(frozen=True)
class BeltParams:
    """User-changeable parameters of the belt traction model (None: take the RobotSpec's value)."""

    friction: float | None = None  # mu along the belt; None -> spec.belt_friction
    lateral_friction: float | None = None  # mu across the belt (Bullet); None -> spec.lateral_friction
    max_force_n: float | None = None  # motor force limit per side; None -> spec.belt_max_force_n
    slip_velocity_mps: float = 0.1  # v0 of the tanh regularisation
    along_belt_friction_factor: float = 0.02  # Bullet's residual friction along a running belt
    brake_when_stopped: bool = True
    brake_speed_threshold_mps: float = 1e-3  # |command| below this brakes the belt
    side_contact_cutoff: float = 0.5  # |y x n| below this: a side-face contact, no belt force

    def __post_init__(self) -> None:
        for name in ("friction", "lateral_friction", "max_force_n"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0):
                raise ValueError(f"BeltParams.{name} must be None or a finite number >= 0, got {value!r}")
        if not (math.isfinite(self.slip_velocity_mps) and self.slip_velocity_mps > 0):
            raise ValueError(f"BeltParams.slip_velocity_mps must be > 0, got {self.slip_velocity_mps!r}")
        if not 0 < self.along_belt_friction_factor <= 1:
            raise ValueError(
                f"BeltParams.along_belt_friction_factor must be in (0, 1], got {self.along_belt_friction_factor!r}"
            )
        if not self.brake_speed_threshold_mps >= 0:
            raise ValueError(f"BeltParams.brake_speed_threshold_mps must be >= 0, got {self.brake_speed_threshold_mps!r}")
        if not 0 <= self.side_contact_cutoff < 1:
            raise ValueError(f"BeltParams.side_contact_cutoff must be in [0, 1), got {self.side_contact_cutoff!r}")

    def resolved(self, spec: RobotSpec) -> "ResolvedBelt":
        return ResolvedBelt(
            friction=spec.belt_friction if self.friction is None else self.friction,
            lateral_friction=spec.lateral_friction if self.lateral_friction is None else self.lateral_friction,
            max_force_n=spec.belt_max_force_n if self.max_force_n is None else self.max_force_n,
            slip_velocity_mps=self.slip_velocity_mps,
            along_belt_friction_factor=self.along_belt_friction_factor,
            brake_when_stopped=self.brake_when_stopped,
            brake_speed_threshold_mps=self.brake_speed_threshold_mps,
            side_contact_cutoff=self.side_contact_cutoff,
        )


@dataclass(frozen=True)
class ResolvedBelt:
    """BeltParams with the spec's defaults filled in."""

    friction: float
    lateral_friction: float
    max_force_n: float
    slip_velocity_mps: float
    along_belt_friction_factor: float
    brake_when_stopped: bool
    brake_speed_threshold_mps: float
    side_contact_cutoff: float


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


class BeltModel:
    """Applies the belt forces of one robot in one PyBullet client (see the module docstring)."""

    def __init__(
        self,
        client: object,
        robot_id: int,
        belt_links: Sequence[int],
        link_sides: Sequence[int],
        spec: RobotSpec,
        params: BeltParams,
    ) -> None:
        self._p = client
        self._robot = robot_id
        self._params = params.resolved(spec)
        self._belt_links = tuple(belt_links)
        # side of every link index (-1 hull: no belt)
        self._side_of: dict[int, int] = dict(zip(belt_links, link_sides))
        self._links_of_side: tuple[tuple[int, ...], tuple[int, ...]] = (
            tuple(l for l, s in self._side_of.items() if s == 0),
            tuple(l for l, s in self._side_of.items() if s == 1),
        )
        self._speeds = [0.0, 0.0]
        self._braked: list[bool | None] = [None, None]  # unknown until the first set_speeds
        # Hot-path calls take the client id positionally: PyBullet's keyword parsing costs about
        # 1 us a call, as much as the call itself (measured).
        import pybullet

        cid = int(getattr(client, "_client"))
        self._cid = cid
        self._pb_contacts = pybullet.getContactPoints
        self._pb_link_states = pybullet.getLinkStates
        self._pb_force = pybullet.applyExternalForce
        self._world_frame = pybullet.WORLD_FRAME
        # side by link index + 1 (index 0 is the hull, link -1): -1 means no belt
        n_links = max(self._belt_links) + 2
        self._side_table = tuple(self._side_of.get(i - 1, -1) for i in range(n_links))
        for link in self._belt_links:
            client.changeDynamics(robot_id, link, lateralFriction=self._params.lateral_friction)
        self.set_speeds(0.0, 0.0)

    @property
    def speeds_mps(self) -> tuple[float, float]:
        return (self._speeds[0], self._speeds[1])

    @property
    def braked(self) -> tuple[bool, bool]:
        return (bool(self._braked[0]), bool(self._braked[1]))

    def set_speeds(self, left_mps: float, right_mps: float) -> None:
        """Command the belts' surface speeds; switches each side's brake when its state changes."""
        for side, speed in enumerate((left_mps, right_mps)):
            if not math.isfinite(speed):
                raise ValueError(f"belt speed must be finite, got {speed!r}")
            self._speeds[side] = float(speed)
            brake = self._params.brake_when_stopped and abs(speed) < self._params.brake_speed_threshold_mps
            if brake != self._braked[side]:
                self._braked[side] = brake
                k = 1.0 if brake else self._params.along_belt_friction_factor
                for link in self._links_of_side[side]:
                    # x and z of the link frame span the belt's direction on runs and pulleys alike.
                    self._p.changeDynamics(self._robot, link, anisotropicFriction=[k, 1.0, k])

    def apply(self) -> int:
        """Compute and apply this substep's belt forces; returns the number of links pushed."""
        braked = self._braked
        if braked[0] and braked[1]:
            return 0
        robot = self._robot
        cid = self._cid
        contacts = self._pb_contacts(robot, -1, -2, -2, cid)
        if not contacts:
            return 0
        table = self._side_table
        n_table = len(table)
        run0 = not braked[0]
        run1 = not braked[1]
        active = []
        for c in contacts:
            link = c[3] + 1
            if link < n_table and c[9] > 0.0:
                side = table[link]
                if (side == 0 and run0) or (side == 1 and run1):
                    active.append(c)
        if not active:
            return 0
        links = sorted({c[3] for c in active})
        states = self._pb_link_states(robot, links, 1, 0, cid)
        state_of = dict(zip(links, states))
        params = self._params
        mu = params.friction
        inv_v0 = 1.0 / params.slip_velocity_mps
        cutoff2 = params.side_contact_cutoff * params.side_contact_cutoff
        speeds = self._speeds
        tanh = math.tanh
        sqrt = math.sqrt
        # Every link's y axis is the body's (the flipper joints turn about y).
        qx, qy, qz, qw = states[0][5]
        yx = 2.0 * (qx * qy - qw * qz)
        yy = 1.0 - 2.0 * (qx * qx + qz * qz)
        yz = 2.0 * (qy * qz + qw * qx)
        acc: dict[int, list[float]] = {}
        side_abs = [0.0, 0.0]
        for c in active:
            link = c[3]
            # t = y x (outward normal) = -(y x n), n = normal on the terrain pointing to the robot
            nx, ny, nz = c[7]
            tx = yz * ny - yy * nz
            ty = yx * nz - yz * nx
            tz = yy * nx - yx * ny
            t2 = tx * tx + ty * ty + tz * tz
            if t2 < cutoff2:
                continue
            state = state_of[link]
            px, py, pz = c[5]
            cx, cy, cz = state[0]
            rx = px - cx
            ry = py - cy
            rz = pz - cz
            vx, vy, vz = state[6]
            wx, wy, wz = state[7]
            side = table[link + 1]
            # slip of the belt surface over the ground along t (point velocity + belt speed)
            slip = (
                (vx + wy * rz - wz * ry) * tx + (vy + wz * rx - wx * rz) * ty + (vz + wx * ry - wy * rx) * tz
            ) / sqrt(t2) + speeds[side]
            normal = c[9]
            f = -mu * normal * tanh(slip * inv_v0)
            side_abs[side] += f if f > 0.0 else -f
            f /= sqrt(t2)
            a = acc.get(link)
            if a is None:
                acc[link] = [f * tx, f * ty, f * tz, normal * px, normal * py, normal * pz, normal]
            else:
                a[0] += f * tx
                a[1] += f * ty
                a[2] += f * tz
                a[3] += normal * px
                a[4] += normal * py
                a[5] += normal * pz
                a[6] += normal
        limit = params.max_force_n
        k0 = 1.0 if side_abs[0] <= limit else limit / side_abs[0]
        k1 = 1.0 if side_abs[1] <= limit else limit / side_abs[1]
        force = self._pb_force
        frame = self._world_frame
        for link, a in acc.items():
            k = k0 if table[link + 1] == 0 else k1
            inv_n = 1.0 / a[6]
            force(robot, link, (a[0] * k, a[1] * k, a[2] * k), (a[3] * inv_n, a[4] * inv_n, a[5] * inv_n), frame, cid)
        return len(acc)
