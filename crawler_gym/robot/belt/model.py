"""Belt traction: how the crawler's tracks push on the ground and hold on it.

PyBullet cannot move a contact surface (see the project's traction guide), so the belts are smooth
collision links (capsules, see ``urdf.py``) with no Bullet friction at all: every friction force of
a belt link, running or braked, is computed here and applied with ``applyExternalForce`` before
every physics substep. The traction guide gives the reasoning, the values and their sources.

Model
-----
For every contact i of a belt link (a main track or a flipper; the flippers' belts run at their
side's main-belt speed s, s = 0 for a braked side) with the terrain:

* the belt direction t_i = y_body x n_i, with n_i the outward surface normal at the contact: the
  link's x axis on the straight runs (backwards on the bottom run), the circle's tangent on a
  pulley. Its length |t_i| is the sine of the angle between n_i and the belt's axle; contacts on a
  belt's flank (|t_i| < ``side_contact_cutoff``) see the belt speed faded out linearly to zero;
* the slip u_i = v_i,tangential + s t_i / max(|t_i|, cutoff): the velocity of the belt's surface
  over the (static) terrain, in the contact plane, with v_i the link's velocity at the contact;
* stick / slip (an elasto-plastic friction element, as in the bristle models of Dahl and LuGre):
  each contact carries a tangential deflection z_i, the slip integrated while it sticks. The trial
  force F_i = k_i (z_i + u_i dt) + c_i u_i, with a stiffness k_i = mu_s N_i / ``stick_deflection_m``
  and a damping c_i that gives the robot's tangential mode ``stick_damping_ratio`` (both scale with
  the contact's normal force N_i, from the previous substep). While |F_i| <= mu_s N_i the contact
  sticks and -F_i is applied (static friction: no creep). Beyond, it slides: -mu_k N_i F_i / |F_i|
  is applied (Coulomb's kinetic friction, mu_k blended between ``friction`` along the belt and
  ``lateral_friction`` across it by the force's direction) and the deflection is reset to the
  kinetic level, so that it sticks again when the slip reverses or stops;
* a contact keeps its deflection from one substep to the next while Bullet reports it at the same
  place on the same link and terrain piece (within ``contact_match_m``; a link moves less than
  8 mm a substep at the belts' top speed, contacts on one link lie 0.1 m or more apart);
  PyBullet gives contacts no identity, so this is how a persistent contact is recognised. A new
  contact of a link on a terrain piece it already touched takes the deflection of the nearest old
  one: Bullet reports a capsule on a face at one pulley end or the other, hopping between them,
  while the real belt run's patch deflects as a whole;
* edge grip (grousers): on a contact within ``RobotSpec.edge_engagement_m`` of two faces of a
  terrain box (an edge; a face lying on the ground is no edge's side) the along-belt friction
  angle grows by ``RobotSpec.edge_grip_angle_rad``, for sticking and sliding alike, as an edge
  between two tread lugs bears on a lug's flank; flat faces see the rubber's friction only;
* motor limit: a side's motor drives its main belt and both flipper belts; when the sum over the
  running side of |F_i . t_i| exceeds ``max_force_n``, the along-belt parts of that side's forces
  (and deflections) are scaled down to it (the motor stalls); the lateral parts are friction only
  and stay. A braked side (command below ``brake_speed_threshold_mps``) holds its belt: s = 0 and
  no motor limit, as real non-backdrivable track drives do.

Each force is applied at its contact point (one ``applyExternalForce`` per contact), so the
couples that resist skid steering are kept. Bullet's friction is not used on belt links because
Bullet computes a multibody's friction along world-fixed directions, which made anisotropic
friction skew with the robot's heading (lateral grip between mu and 1.4 mu), and because
Bullet keeps a contact's friction in its cached manifold points after ``changeDynamics``: a brake
built from Bullet friction kept grip after its release (a slow command never moved the robot).

Limits
------
* Explicit forces: the stick element is a spring and damper integrated explicitly; stable while
  c dt / m + (omega dt)^2 / 2 stays below 1.5 (semi-implicit Euler's bound is 2); ``Simulation``
  refuses parameters beyond it.
* A new contact (or one that Bullet moved by more than ``contact_match_m``) starts undeflected;
  on edges, where contact points hop, the grip builds again within a few substeps.
* Load along the run: Bullet puts a capsule's contact points at the ends of its straight run (the
  pulleys). A contact on a straight run (normal within 2-5 deg of square to the run's axis, not on
  a terrain edge) is evaluated and pushed at a point moved towards the run's centre, to
  ``RobotSpec.run_pressure_gyration_ratio`` of its distance (the radius of gyration of the ground
  pressure; 1 leaves the load at the pulleys, 1 / sqrt(3) is uniform). Moving a point along the
  run changes only the yaw moment of lateral forces and the lateral slip there, which is what sets
  skid steering; the value 0.62 is calibrated to turning in place at 1 / 1.5 of the no-slip yaw
  rate (the traction guide, "Turning"). Two points a run stand for the pressure: its second moment is right,
  higher moments are not; edges and pulley arcs keep Bullet's points.
* The normal forces lag one substep (the very first substep of a contact has no belt force). No
  belt or motor dynamics: the belt runs at its command up to the force limit. Grousers act only
  on box edges (no lug geometry, no digging into soft ground), no sag or sinkage; terrain is
  rigid and static (a moving body touched by a belt is treated as static).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from crawler_gym.robot.belt.edges import edge_tables, on_edge
from crawler_gym.robot.belt.params import BeltParams
from crawler_gym.robot.bullet_fields import (
    CONTACT_BODY_B,
    CONTACT_LINK_A,
    CONTACT_LINK_B,
    CONTACT_NORMAL_FORCE,
    CONTACT_NORMAL_ON_B,
    CONTACT_PAIR,
    CONTACT_POSITION_ON_A,
    CONTACT_POSITION_ON_B,
    JOINT_INFO_PARENT_INDEX,
    JOINT_INFO_TYPE,
    LINK_WORLD_ANGULAR_VELOCITY,
    LINK_WORLD_LINEAR_VELOCITY,
    LINK_WORLD_ORIENTATION,
    LINK_WORLD_POSITION,
    SHAPE_GEOMETRY_TYPE,
    SHAPE_LOCAL_FRAME_ORIENTATION,
    SHAPE_LOCAL_FRAME_POSITION,
)
from crawler_gym.robot.spec import RobotSpec

# |n . run axis| (the sine of a contact normal's tilt to the run): a straight-run contact below the
# start, a pulley-arc contact beyond the end, faded between
_RUN_TILT_START = math.sin(math.radians(2.0))
_RUN_TILT_END = math.sin(math.radians(5.0))
# A side whose contacts' most friction, times this, stays within the motor limit cannot reach it:
# each force is within its mu N up to a few roundings (1e-16 each), far inside this margin.
_GRIP_MARGIN = 1.0 + 1e-9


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
        dt_s: float,
    ) -> None:
        self._p = client
        self._robot = robot_id
        self._params = params.resolved(spec)
        self._dt = float(dt_s)
        self._belt_links = tuple(belt_links)
        self._speeds = [0.0, 0.0]
        self._braked = [True, True]
        # Hot-path calls take the client id positionally: PyBullet's keyword parsing costs as much
        # as the call itself.
        import pybullet

        cid = int(client._client)
        self._cid = cid
        self._pb_contacts = pybullet.getContactPoints
        self._pb_link_states = pybullet.getLinkStates
        self._pb_force = pybullet.applyExternalForce
        self._world_frame = pybullet.WORLD_FRAME
        # side by link index + 1 (index 0 is the hull, link -1), for every link of the robot, so
        # that the per-contact lookup needs no bounds check: -1 means no belt
        side_of = dict(zip(belt_links, link_sides))
        n_links = max(max(self._belt_links) + 1, pybullet.getNumJoints(robot_id, physicsClientId=cid)) + 1
        self._side_table = tuple(side_of.get(i - 1, -1) for i in range(n_links))
        # The links in contact as a bit mask (a bit per belt link, by link index + 1), and per mask
        # the sorted links whose states are fetched: no set or sort per substep.
        bit_of = {link: 1 << i for i, link in enumerate(self._belt_links)}
        self._link_bits = tuple(bit_of.get(i - 1, 0) for i in range(n_links))
        # Belt links rigid with the hull (fixed joints to the base, the main tracks) share one
        # velocity field and run axis: of those in contact only the first is fetched, the others'
        # kinematics are derived from it (only float rounding differs from Bullet's own).
        self._run_offsets = offsets = self._run_centre_offsets(pybullet, robot_id, cid)
        rigid = self._rigid_shifts(pybullet, robot_id, cid)
        fetch_of, derived_of = [], []
        for mask in range(1 << len(bit_of)):
            touching = sorted(link for link, bit in bit_of.items() if mask & bit)
            ref = next((link for link in touching if link in rigid), None)
            derived = tuple(
                (link, ref, side_of[link], rigid[link] - rigid[ref] + offsets[link] - offsets[ref])
                for link in touching
                if link in rigid and link != ref
            )
            fetch_of.append(tuple(link for link in touching if link not in {d[0] for d in derived}))
            derived_of.append(derived)
        self._links_of_mask = tuple(fetch_of)
        self._derived_of_mask = tuple(derived_of)
        # per link index: this substep's velocity field and run axis (reused, see apply)
        self._kin: list[tuple[float, ...] | None] = [None] * n_links
        # Deflection state of last substep's contacts: (body, link, terrain link) -> anchors.
        self._anchors: dict[tuple[int, int, int], list[list[float]]] = {}
        # Edge grip (grousers, see RobotSpec.edge_grip_angle_rad): along-belt mu on a terrain edge.
        grip = spec.edge_grip_angle_rad
        self._edge_mu_static = math.tan(min(math.atan(self._params.static_friction) + grip, 1.5))
        self._edge_mu_kinetic = math.tan(min(math.atan(self._params.friction) + grip, 1.5))
        self._edge_engagement = spec.edge_engagement_m
        self._terrain_body = -2
        self._edges: tuple[tuple[float, ...], ...] = ()
        # The substep's constants, resolved once (attribute and method lookups cost per substep).
        p = self._params
        self._stick_k_per_n = p.stick_stiffness_per_n()
        self._stick_c_per_n = p.stick_damping_per_n()
        self._match2 = p.contact_match_m * p.contact_match_m
        # Load along the run (see the module docstring): a contact on a straight run is moved
        # towards the run's centre by this share of its distance from it.
        self._run_pull_in = 1.0 - spec.run_pressure_gyration_ratio
        for link in self._belt_links:
            # All belt friction is computed here (see the module docstring).
            pybullet.changeDynamics(robot_id, link, lateralFriction=0.0, physicsClientId=cid)
        self._hot: tuple = ()
        self.set_speeds(0.0, 0.0)

    def _rigid_shifts(self, pybullet: object, robot_id: int, cid: int) -> dict[int, float]:
        """The belt links fixed to the base whose centre-of-mass frames are parallel to the first
        such link's: per link, its frame origin's coordinate along the common x axis, relative to
        the first one's (constant: the links are one rigid body)."""
        fixed = [
            link
            for link in self._belt_links
            if pybullet.getJointInfo(robot_id, link, physicsClientId=cid)[JOINT_INFO_TYPE] == pybullet.JOINT_FIXED
            and pybullet.getJointInfo(robot_id, link, physicsClientId=cid)[JOINT_INFO_PARENT_INDEX] == -1
        ]
        if len(fixed) < 2:
            return {}
        states = pybullet.getLinkStates(robot_id, fixed, computeForwardKinematics=1, physicsClientId=cid)
        (cx, cy, cz), q0 = states[0][LINK_WORLD_POSITION], states[0][LINK_WORLD_ORIENTATION]
        qx, qy, qz, qw = q0
        rx, ry, rz = 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy + qw * qz), 2.0 * (qx * qz - qw * qy)
        shifts = {fixed[0]: 0.0}
        for link, st in zip(fixed[1:], states[1:]):
            if abs(sum(a * b for a, b in zip(st[LINK_WORLD_ORIENTATION], q0))) > 1.0 - 1e-12:  # parallel frames
                px, py, pz = st[LINK_WORLD_POSITION]
                shifts[link] = (px - cx) * rx + (py - cy) * ry + (pz - cz) * rz
        return shifts if len(shifts) > 1 else {}

    def _run_centre_offsets(self, pybullet: object, robot_id: int, cid: int) -> dict[int, float]:
        """Per belt link: the centre of its collision capsule's straight run, as an offset along
        the link's centre-of-mass frame x axis (the capsule's axis), from the capsule data."""
        offsets = {}
        for link in self._belt_links:
            shapes = pybullet.getCollisionShapeData(robot_id, link, physicsClientId=cid)
            if len(shapes) != 1 or shapes[0][SHAPE_GEOMETRY_TYPE] != pybullet.GEOM_CAPSULE:
                raise ValueError(f"belt link {link} must collide as one capsule, got shapes {shapes!r}")
            lx = shapes[0][SHAPE_LOCAL_FRAME_POSITION][0]
            qx, qy, qz, qw = shapes[0][SHAPE_LOCAL_FRAME_ORIENTATION]
            axis_x = 2.0 * (qx * qz + qw * qy)  # x of the capsule's axis (its local z) in the frame
            if abs(axis_x) < 0.999:
                raise ValueError(f"belt link {link}: its capsule must lie along the link's x axis, got {shapes[0]!r}")
            offsets[link] = lx
        return offsets

    @property
    def speeds_mps(self) -> tuple[float, float]:
        return (self._speeds[0], self._speeds[1])

    @property
    def braked(self) -> tuple[bool, bool]:
        return (self._braked[0], self._braked[1])

    def set_speeds(self, left_mps: float, right_mps: float) -> None:
        """Command the belts' surface speeds; a side below the brake threshold is braked."""
        for side, speed in enumerate((left_mps, right_mps)):
            if not math.isfinite(speed):
                raise ValueError(f"belt speed must be finite, got {speed!r}")
            brake = self._params.brake_when_stopped and abs(speed) < self._params.brake_speed_threshold_mps
            self._braked[side] = brake
            self._speeds[side] = 0.0 if brake else float(speed)
        self._resolve_hot()

    def set_terrain(self, body_id: int | None, boxes: Sequence[Sequence[float]]) -> None:
        """The terrain body (a link per box, rows: centre xyz, half-extents xyz, quaternion xyzw),
        whose box edges the grousers grip. A face resting on the ground (z = 0) is no edge's side."""
        self._terrain_body = -2 if body_id is None else int(body_id)
        self._edges = edge_tables(boxes, self._edge_engagement)
        self._resolve_hot()

    def _resolve_hot(self) -> None:
        """Everything ``apply`` reads that stays fixed between commands, as one tuple: a substep
        then unpacks it in one go instead of some 30 attribute lookups (set_speeds and set_terrain
        call this; the control step's substeps share it)."""
        p = self._params
        self._hot = (
            self._robot,
            self._cid,
            self._side_table,
            self._link_bits,
            self._links_of_mask,
            self._derived_of_mask,
            self._kin,
            self._run_offsets,
            self._pb_contacts,
            self._pb_link_states,
            self._pb_force,
            self._world_frame,
            p.lateral_friction,
            p.friction - p.lateral_friction,
            p.static_friction,
            self._edge_mu_static,
            self._edge_mu_kinetic,
            self._terrain_body,
            self._edges,
            self._stick_k_per_n,
            self._stick_c_per_n,
            self._dt,
            self._match2,
            p.side_contact_cutoff,
            self._speeds[0],
            self._speeds[1],
            self._braked[0],
            self._braked[1],
            self._run_pull_in,
            p.max_force_n,
        )

    def forget_contacts(self) -> None:
        """Drop every contact's deflection (the robot was placed anew)."""
        self._anchors = {}

    def apply(self) -> None:
        """Compute and apply this substep's belt forces.

        The hot path of the simulation (every substep, every belt contact): plain floats in local
        variables, one pass over the contacts. NumPy does not pay at 4-12 contacts a substep: one
        array operation costs about as much as the whole scalar update of a contact (the traction
        guide, "Cost").
        """
        (
            robot,
            cid,
            side_table,
            link_bits,
            links_of_mask,
            derived_of_mask,
            kin,
            offsets,
            contacts,
            link_states,
            force,
            frame,
            mu_l,
            mu_d,
            mu_s,
            edge_static,
            edge_kinetic,
            terrain,
            edges,
            k_per_n,
            c_per_n,
            dt,
            match2,
            cutoff,
            speed0,
            speed1,
            braked0,
            braked1,
            pull_in,
            limit,
        ) = self._hot
        # One pass over Bullet's contacts: the belt links' ones, whether each lies on a terrain edge,
        # the links touching (as a bit mask) and per side the most along-belt friction its contacts
        # can give (mu_s N, the edge's mu_s on an edge), for the motor-limit test below.
        active = []
        on_edges = []
        mask = 0
        grip0 = grip1 = 0.0
        for c in contacts(robot, -1, -2, -2, cid):
            link1 = c[CONTACT_LINK_A] + 1
            side = side_table[link1]
            if side < 0:
                continue
            edge = c[CONTACT_BODY_B] == terrain and on_edge(edges[c[CONTACT_LINK_B]], c[CONTACT_POSITION_ON_B])
            active.append(c)
            on_edges.append(edge)
            mask |= link_bits[link1]
            if side:
                grip1 += (edge_static if edge else mu_s) * c[CONTACT_NORMAL_FORCE]
            else:
                grip0 += (edge_static if edge else mu_s) * c[CONTACT_NORMAL_FORCE]
        previous = self._anchors
        anchors: dict[tuple[int, int, int], list[list[float]]] = {}
        self._anchors = anchors
        if not active:
            return
        links = links_of_mask[mask]
        states = link_states(robot, links, 1, 0, cid)
        # per link: its side, the velocity field v(p) = a + w x p with a = v_com - w x com
        # and the run's axis r (the link's x axis) with the run centre's coordinate along it
        for link, st in zip(links, states):
            cx, cy, cz = st[LINK_WORLD_POSITION]
            vx, vy, vz = st[LINK_WORLD_LINEAR_VELOCITY]
            wx, wy, wz = st[LINK_WORLD_ANGULAR_VELOCITY]
            qx, qy, qz, qw = st[LINK_WORLD_ORIENTATION]
            rx = 1.0 - 2.0 * (qy * qy + qz * qz)
            ry = 2.0 * (qx * qy + qw * qz)
            rz = 2.0 * (qx * qz - qw * qy)
            kin[link] = (
                side_table[link + 1],
                vx - wy * cz + wz * cy,
                vy - wz * cx + wx * cz,
                vz - wx * cy + wy * cx,
                wx,
                wy,
                wz,
                rx,
                ry,
                rz,
                cx * rx + cy * ry + cz * rz + offsets[link],
            )
        for link, ref, side, shift in derived_of_mask[mask]:
            # rigid with `ref`: the same velocity field a + w x p and run axis, its run centre shifted
            _, ax, ay, az, wx, wy, wz, rx, ry, rz, centre = kin[ref]
            kin[link] = (side, ax, ay, az, wx, wy, wz, rx, ry, rz, centre + shift)
        sqrt = math.sqrt
        inf = math.inf
        tilt_start, tilt_end, tilt_span = _RUN_TILT_START, _RUN_TILT_END, _RUN_TILT_END - _RUN_TILT_START
        # Every link's y axis is the body's (the flipper joints turn about y).
        qx, qy, qz, qw = states[0][LINK_WORLD_ORIENTATION]
        yx = 2.0 * (qx * qy - qw * qz)
        yy = 1.0 - 2.0 * (qx * qx + qz * qz)
        yz = 2.0 * (qy * qz + qw * qx)
        # When the friction available to a running side cannot reach its motor limit, forces go
        # straight out; otherwise they wait for the side's total (the motor-stall scaling). Either
        # way a side's forces are the same while it is below its limit: the test only picks the
        # path (the margin covers the rounding of the forces' own sums).
        direct0 = braked0 or grip0 * _GRIP_MARGIN <= limit
        direct1 = braked1 or grip1 * _GRIP_MARGIN <= limit
        pending = []
        side_abs = [0.0, 0.0]
        last_link = -2
        for c, edge in zip(active, on_edges):
            link = c[CONTACT_LINK_A]
            if link != last_link:  # a link's contacts mostly come in a row (a manifold per pair)
                side, ax, ay, az, wx, wy, wz, rx, ry, rz, centre = kin[link]
                last_link = link
            px, py, pz = point = c[CONTACT_POSITION_ON_A]
            nx, ny, nz = c[CONTACT_NORMAL_ON_B]  # normal on the terrain, pointing into the robot
            key = c[CONTACT_PAIR]  # (other body, link, its link): one slice, no tuple built
            zx = zy = zz = 0.0
            stuck = True
            candidates = previous.get(key)
            if candidates:
                # The same contact if one is close enough and not taken (a link moves less than
                # 8 mm a substep); else Bullet moved the link's contact (capsule contacts hop
                # between its pulley ends): the nearest one's deflection carries over, as the patch
                # of a rigid belt run deflects as a whole.
                # One pass finds the nearest; when it is close enough and not taken it is also the
                # closest free one (the common case); only when it is taken is there a second pass.
                best = None
                best_d2 = inf
                for anchor in candidates:
                    ex = anchor[0] - px
                    ey = anchor[1] - py
                    ez = anchor[2] - pz
                    d2 = ex * ex + ey * ey + ez * ez
                    if d2 < best_d2:
                        best = anchor
                        best_d2 = d2
                if best_d2 < match2:
                    if best[7]:
                        best_d2 = match2
                        for anchor in candidates:
                            ex = anchor[0] - px
                            ey = anchor[1] - py
                            ez = anchor[2] - pz
                            d2 = ex * ex + ey * ey + ez * ez
                            if d2 < best_d2 and not anchor[7]:
                                best = anchor
                                best_d2 = d2
                    best[7] = True  # one contact inherits an anchor, not two
                zx, zy, zz, stuck = best[3], best[4], best[5], best[6]
                zn = zx * nx + zy * ny + zz * nz  # keep it in this substep's contact plane
                zx, zy, zz = zx - zn * nx, zy - zn * ny, zz - zn * nz
            normal = c[CONTACT_NORMAL_FORCE]
            anchor = [px, py, pz, zx, zy, zz, stuck, False]  # last slot: inherited this substep
            listed = anchors.get(key)
            if listed is None:
                anchors[key] = [anchor]
            else:
                listed.append(anchor)
            if normal <= 0.0:
                continue
            if pull_in and not edge:
                # A contact on a straight run (normal across the run's axis) stands for the run's
                # pressure: moved towards the run's centre, to the radius of gyration of the load
                # (faded out over 2-5 deg of tilt, where the contact is on a pulley's arc).
                tilt = nx * rx + ny * ry + nz * rz
                if -tilt_end < tilt < tilt_end:
                    share = pull_in * (px * rx + py * ry + pz * rz - centre)
                    if tilt > tilt_start or tilt < -tilt_start:
                        share *= (tilt_end - abs(tilt)) / tilt_span
                    px -= share * rx
                    py -= share * ry
                    pz -= share * rz
                    point = (px, py, pz)
            vx = ax + wy * pz - wz * py
            vy = ay + wz * px - wx * pz
            vz = az + wx * py - wy * px
            vn = vx * nx + vy * ny + vz * nz
            # belt direction t = y x (outward normal) = n x y; |t| = sin(angle to the axle)
            tx = ny * yz - nz * yy
            ty = nz * yx - nx * yz
            tz = nx * yy - ny * yx
            t_len = sqrt(tx * tx + ty * ty + tz * tz)
            k = (speed1 if side else speed0) / (t_len if t_len > cutoff else cutoff)
            ux = vx - vn * nx + k * tx
            uy = vy - vn * ny + k * ty
            uz = vz - vn * nz + k * tz
            zx += ux * dt
            zy += uy * dt
            zz += uz * dt
            stiffness = k_per_n * normal
            damping = c_per_n * normal
            fx = stiffness * zx + damping * ux
            fy = stiffness * zy + damping * uy
            fz = stiffness * zz + damping * uz
            f2 = fx * fx + fy * fy + fz * fz
            if f2 < 1e-18:
                continue
            static = mu_s
            along2 = 0.0
            if edge and t_len > 1e-6:
                along2 = (fx * tx + fy * ty + fz * tz) ** 2 / (t_len * t_len * f2)  # cos^2 to the belt
                static += (edge_static - mu_s) * along2
            if stuck and f2 <= (static * normal) ** 2:
                anchor[3] = zx
                anchor[4] = zy
                anchor[5] = zz
                fx, fy, fz = -fx, -fy, -fz
            else:
                # sliding: Coulomb's kinetic friction, mu_k by the force's direction to the belt
                f = sqrt(f2)
                mu_k = mu_l
                if edge:
                    mu_k += (edge_kinetic - mu_l) * along2
                elif mu_d != 0.0 and t_len > 1e-6:
                    ft = (fx * tx + fy * ty + fz * tz) / t_len
                    mu_k += mu_d * ft * ft / f2
                kinetic = mu_k * normal
                if f <= kinetic:  # the slip stopped or reversed: it sticks again
                    anchor[3], anchor[4], anchor[5], anchor[6] = zx, zy, zz, True
                    fx, fy, fz = -fx, -fy, -fz
                else:
                    scale = kinetic / f
                    fx, fy, fz = -scale * fx, -scale * fy, -scale * fz
                    rest = -1.0 / stiffness  # the deflection that carries the kinetic force
                    anchor[3], anchor[4], anchor[5], anchor[6] = rest * fx, rest * fy, rest * fz, False
            if direct1 if side else direct0:
                force(robot, link, (fx, fy, fz), point, frame, cid)
                continue
            ft = 0.0
            if t_len > 1e-6:
                ft = (fx * tx + fy * ty + fz * tz) / t_len  # signed along-belt force
                side_abs[side] += ft if ft > 0.0 else -ft
                ft /= t_len
            pending.append((link, side, fx, fy, fz, ft * tx, ft * ty, ft * tz, point, anchor, stiffness))
        if not pending:
            return
        cut0 = 0.0 if side_abs[0] <= limit else 1.0 - limit / side_abs[0]
        cut1 = 0.0 if side_abs[1] <= limit else 1.0 - limit / side_abs[1]
        for link, side, fx, fy, fz, bx, by, bz, point, anchor, stiffness in pending:
            cut = cut1 if side else cut0
            if cut > 0.0:
                # the motor stalls: the belt's part of the deflection follows the force it can give
                back = cut / stiffness
                anchor[3] += back * bx
                anchor[4] += back * by
                anchor[5] += back * bz
                force(robot, link, (fx - cut * bx, fy - cut * by, fz - cut * bz), point, frame, cid)
            else:
                force(robot, link, (fx, fy, fz), point, frame, cid)
