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
* yaw mode of a braked robot: k_i and c_i are sized for the translation (a contact moves N_i / g of
  the mass); turning the robot about its load centre they act on their levers against its yaw
  inertia I_z, a mode whose stability number (see Limits) is the translation's times (r_N / rho)^2,
  r_N the load's radius of gyration about its centre, rho = sqrt(I_z / m) = 0.27 m. On the flipper
  tips (braked astride a slope's foot, or standing on lowered flippers) it is 3.7-4.4, beyond the
  bound 2: the yaw rate flips every substep, every contact slides, and the robot crept 3-10 cm in
  5 s down 25-30 deg, where a braked rubber track sticks (tan 30 deg = 0.58 < mu_s). So while both
  sides are braked and the last substep's contacts put that number (at the robot's weight, r_N at
  the force points) above ``STICK_STABILITY_LIMIT`` (1.5), k and c are scaled by the limit over it;
  a deflection is kept as the force it carries (k_per_n N z), so a new scale changes the stiffness,
  not the force (the traction guide, "A braked robot's yaw mode");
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

A substep's work (the two queries, this arithmetic for every contact of both belts, the force
calls) is one compiled pass, ``kernel.py``, whose comments follow this text step by step; this
class builds its tables and holds its state (the traction guide, "Cost", gives the measurements).

Limits
------
* Explicit forces: the stick element is a spring and damper integrated explicitly; stable while
  c dt / m + (omega dt)^2 / 2 stays below 1.5 (semi-implicit Euler's bound is 2); ``Simulation``
  refuses parameters beyond it. Running belts keep their elements unscaled in yaw, though the same
  mode chatters there when the load sits far out (the traction guide, "Limits").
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

import numpy as np

from crawler_gym.robot.belt.edges import edge_rows
from crawler_gym.robot.belt.inertia import weight_and_yaw_inertia
from crawler_gym.robot.belt.params import STICK_STABILITY_LIMIT, BeltParams
from crawler_gym.robot.bullet_fields import (
    JOINT_INFO_PARENT_INDEX,
    JOINT_INFO_TYPE,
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
# Rows of the per-contact arrays to start with (a substep has 4-12 belt contacts on boxes; the
# arrays grow when a query returns more).
_START_CAPACITY = 64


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
        # numba loads with the first model, not with the package (its import costs about 0.4 s)
        from crawler_gym.robot.belt import kernel
        from crawler_gym.robot.belt.workspace import Workspace

        self._kernel = kernel
        self._params = params.resolved(spec)
        self._dt = float(dt_s)
        self._belt_links = tuple(belt_links)
        if len(self._belt_links) > kernel.SHIFT_WIDTH:
            raise ValueError(f"at most {kernel.SHIFT_WIDTH} belt links, got {self._belt_links}")
        self._speeds = [0.0, 0.0]
        self._braked = [True, True]
        import pybullet

        self._pb = pybullet
        cid = int(client._client)
        self._robot, self._cid = int(robot_id), cid
        side_of = dict(zip(belt_links, link_sides))
        n_links = max(max(self._belt_links) + 1, pybullet.getNumJoints(robot_id, physicsClientId=cid))
        # The links in contact as a bit mask (a bit per belt link); per mask the sorted links whose
        # states are fetched. Belt links rigid with the hull (fixed joints to the base, the main
        # tracks) share one velocity field and run axis: of those in contact only the first is
        # fetched, the others' kinematics are derived from it (only float rounding differs from
        # Bullet's own).
        bit_of = {link: 1 << i for i, link in enumerate(self._belt_links)}
        offsets = self._run_centre_offsets(pybullet, robot_id, cid)
        rigid = self._rigid_shifts(pybullet, robot_id, cid)
        n_masks = 1 << len(bit_of)
        fetched = np.zeros((n_masks, kernel.FETCHED_WIDTH), dtype=np.int64)
        derived = np.zeros((n_masks, kernel.DERIVED_WIDTH), dtype=np.int64)
        shifts = np.zeros((n_masks, kernel.SHIFT_WIDTH))
        self._state_args = []  # per mask: getLinkStates' arguments, a tuple the kernel passes as it is
        for mask in range(n_masks):
            touching = sorted(link for link, bit in bit_of.items() if mask & bit)
            ref = next((link for link in touching if link in rigid), None)
            rigid_with_ref = [link for link in touching if link in rigid and link != ref]
            fetch = tuple(link for link in touching if link not in rigid_with_ref)
            fetched[mask, : 1 + len(fetch)] = (len(fetch), *fetch)
            derived[mask, 0] = len(rigid_with_ref)
            for d, link in enumerate(rigid_with_ref):
                derived[mask, 1 + 2 * d : 3 + 2 * d] = (link, ref)
                shifts[mask, d] = rigid[link] - rigid[ref] + offsets[link] - offsets[ref]
            self._state_args.append((self._robot, fetch, 1, 0, cid))
        # Edge grip (grousers, see RobotSpec.edge_grip_angle_rad): along-belt mu on a terrain edge.
        grip = spec.edge_grip_angle_rad
        self._edge_mu_static = math.tan(min(math.atan(self._params.static_friction) + grip, 1.5))
        self._edge_mu_kinetic = math.tan(min(math.atan(self._params.friction) + grip, 1.5))
        self._edge_engagement = spec.edge_engagement_m
        # Load along the run (see the module docstring): a contact on a straight run is moved
        # towards the run's centre by this share of its distance from it.
        self._run_pull_in = 1.0 - spec.run_pressure_gyration_ratio
        # The yaw mode of the stick elements (see the module docstring): its stability number at the
        # robot's weight per m^2 of the load's squared radius of gyration about its centre.
        c_per_n, k_per_n = self._params.stick_damping_per_n(), self._params.stick_stiffness_per_n()
        per_n = c_per_n * self._dt + k_per_n * self._dt * self._dt / 2.0
        weight, yaw_inertia = weight_and_yaw_inertia(pybullet, robot_id, cid)
        self._yaw_number_per_m2 = per_n * weight / yaw_inertia
        for link in self._belt_links:
            # All belt friction is computed here (see the module docstring).
            pybullet.changeDynamics(robot_id, link, lateralFriction=0.0, physicsClientId=cid)
        # What the kernel calls, by address (see kernel.py): kept alive here.
        self._contacts_args = (self._robot, -1, -2, -2, cid)
        self._call_objects = (
            pybullet.getContactPoints,
            self._contacts_args,
            pybullet.getLinkStates,
            pybullet.applyExternalForce,
            self._robot,
            pybullet.WORLD_FRAME,
            cid,
            self._state_args,
        )
        blocks = {
            kernel.I_SCALARS: np.zeros(kernel.N_SCALARS, dtype=np.int64),
            kernel.I_SIDE_OF: np.array([side_of.get(i - 1, -1) for i in range(n_links + 1)], dtype=np.int64),
            kernel.I_BIT_OF: np.array([bit_of.get(i - 1, 0) for i in range(n_links + 1)], dtype=np.int64),
            kernel.I_STATE_ARGS: np.array([id(args) for args in self._state_args], dtype=np.int64),
            kernel.I_FETCHED: fetched.ravel(),
            kernel.I_DERIVED: derived.ravel(),
            kernel.F_PARAMS: np.zeros(kernel.N_PARAMS),
            kernel.F_RUN_CENTRES: np.array([offsets.get(i, 0.0) for i in range(n_links)]),
            kernel.F_SHIFTS: shifts.ravel(),
            kernel.F_EDGES: np.zeros(0),
            kernel.F_KINEMATICS: np.zeros(n_links * kernel.KIN_WIDTH),
        }
        self._work = Workspace(blocks, _START_CAPACITY)
        scalars = self._work.scalars
        scalars[kernel.S_TERRAIN] = -2
        slots = (kernel.S_CONTACTS_CALL, kernel.S_CONTACTS_ARGS, kernel.S_STATES_CALL, kernel.S_FORCE_CALL)
        for slot, obj in zip(slots + (kernel.S_ROBOT, kernel.S_FRAME, kernel.S_CLIENT), self._call_objects):
            scalars[slot] = id(obj)
        self._write_params()
        self.set_speeds(0.0, 0.0)

    def _write_params(self) -> None:
        k, p = self._kernel, self._params
        values = self._work.params
        values[k.P_MU_LATERAL] = p.lateral_friction
        values[k.P_MU_ALONG_MINUS_LATERAL] = p.friction - p.lateral_friction
        values[k.P_MU_STATIC] = p.static_friction
        values[k.P_EDGE_MU_STATIC] = self._edge_mu_static
        values[k.P_EDGE_MU_KINETIC] = self._edge_mu_kinetic
        values[k.P_STIFFNESS_PER_N] = p.stick_stiffness_per_n()
        values[k.P_DAMPING_PER_N] = p.stick_damping_per_n()
        values[k.P_DT] = self._dt
        values[k.P_MATCH2] = p.contact_match_m * p.contact_match_m
        values[k.P_SIDE_CUTOFF] = p.side_contact_cutoff
        values[k.P_RUN_PULL_IN] = self._run_pull_in
        values[k.P_MAX_FORCE] = p.max_force_n
        values[k.P_TILT_START] = _RUN_TILT_START
        values[k.P_TILT_END] = _RUN_TILT_END
        values[k.P_TILT_SPAN] = _RUN_TILT_END - _RUN_TILT_START
        values[k.P_GRIP_MARGIN] = _GRIP_MARGIN
        values[k.P_TWO] = 2.0  # see kernel.py on pow
        values[k.P_YAW_NUMBER_PER_M2] = self._yaw_number_per_m2
        values[k.P_STABILITY_LIMIT] = STICK_STABILITY_LIMIT
        values[k.P_YAW_SCALE] = 1.0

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
        k = self._kernel
        for side, speed in enumerate((left_mps, right_mps)):
            if not math.isfinite(speed):
                raise ValueError(f"belt speed must be finite, got {speed!r}")
            brake = self._params.brake_when_stopped and abs(speed) < self._params.brake_speed_threshold_mps
            self._braked[side] = brake
            self._speeds[side] = 0.0 if brake else float(speed)
        self._work.params[[k.P_SPEED0, k.P_SPEED1]] = self._speeds
        self._work.scalars[[k.S_BRAKED0, k.S_BRAKED1]] = self._braked

    def set_terrain(self, body_id: int | None, boxes: Sequence[Sequence[float]]) -> None:
        """The terrain body (a link per box, rows: centre xyz, half-extents xyz, quaternion xyzw),
        whose box edges the grousers grip. A face resting on the ground (z = 0) is no edge's side."""
        self._work.repack({self._kernel.F_EDGES: edge_rows(boxes, self._edge_engagement)})
        self._work.scalars[self._kernel.S_TERRAIN] = -2 if body_id is None else int(body_id)

    def forget_contacts(self) -> None:
        """Drop every contact's deflection and the braked yaw mode's scale (the robot was placed anew)."""
        self._work.scalars[self._kernel.S_ANCHORS] = 0
        self._work.params[self._kernel.P_YAW_SCALE] = 1.0

    def apply(self) -> None:
        """Compute and apply this substep's belt forces: one compiled pass (``kernel.py`` says why
        and how) that queries PyBullet, computes every contact's force and applies it."""
        status = self._kernel.belt_substep(self._work.ints, self._work.floats)
        if status:
            self._recover(status)

    def _recover(self, status: int) -> None:
        """The pass's rare outcomes: more contacts than its arrays hold (grow them and run it
        again), or a PyBullet call that failed (make it again from Python, for PyBullet's error)."""
        k = self._kernel
        scalars = self._work.scalars
        if status == k.GROW:
            self._work.repack({}, capacity=2 * int(scalars[k.S_NEEDED]))
            self.apply()
            return
        pb, robot, cid = self._pb, self._robot, self._cid
        if status == k.FAILED_CONTACTS:
            pb.getContactPoints(*self._contacts_args)
        elif status == k.FAILED_STATES:
            pb.getLinkStates(robot, self._belt_links, 1, 0, cid)
        elif status == k.FAILED_FORCE:
            pb.applyExternalForce(
                robot, int(scalars[k.S_FAILED_LINK]), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), pb.WORLD_FRAME, cid
            )
        raise RuntimeError(
            f"the belt model's PyBullet calls failed (kernel status {status}, robot {robot}, client {cid})"
        )
