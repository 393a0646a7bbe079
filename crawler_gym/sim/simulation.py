"""Simulation: one PyBullet client holding the ground, a box terrain and one crawler.

Every instance owns its own ``BulletClient`` (DIRECT and the Tiny renderer by default, the GUI on
request), so instances in one process do not disturb each other.

Determinism and history: ``load_terrain`` and ``reset_robot`` (after the world has been stepped)
rebuild the whole world with ``resetSimulation``. Bullet keeps contact caches, warm-start impulses
and pair orders across steps, which a teleport does not clear; a fresh world makes an episode's
states bit-identical whatever ran in that client before. It also frees the terrain's collision
shapes, which PyBullet cannot remove one by one. A rebuild costs a few milliseconds, growing with
the box count (the physics guide, "World rebuilds"); a ``reset_robot`` without stepping since the
last rebuild only moves the robot.

Physics time step 1/120 s (6 substeps a 20 Hz control step) and 15 solver iterations: the physics
guide ("The time step") says why.
"""

from __future__ import annotations

import functools
import math
import time
from typing import Any

import numpy as np

from crawler_gym.floats import clip
from crawler_gym.robot import bullet_fields as field
from crawler_gym.robot.belt import BeltModel, BeltParams, skid_steer
from crawler_gym.robot.belt.params import STICK_STABILITY_LIMIT
from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec
from crawler_gym.robot.urdf import (
    BODY_LINK,
    FLIPPER_JOINTS,
    FLIPPER_LINKS,
    FLIPPER_SIDES,
    TRACK_LINKS,
    body_com_offset_m,
    cached_urdf,
)
from crawler_gym.sim.camera import DEFAULT_CAMERA, Camera, render_robot
from crawler_gym.sim.state import RobotContact, RobotState, StepTimers

DEFAULT_PHYSICS_DT_S = 1.0 / 120.0
DEFAULT_SOLVER_ITERATIONS = 15
# Bullet position-motor gain: 0.1 (its default) leaves ~1.2 deg of error standing on the flippers,
# 0.3 about 0.4 deg; 1.0 overshoots the speed limit by 7 % (measured).
FLIPPER_POSITION_GAIN = 0.3
GRAVITY_MPS2 = 9.81
# Semi-implicit Euler keeps the stick element (spring and damper) stable below 2 (the belt model's
# limit, which its yaw mode is held to as well).
_MAX_STICK_STABILITY = STICK_STABILITY_LIMIT
_GROUND_HALF_EXTENT_M = 200.0
_TERRAIN_RGBA = (0.62, 0.60, 0.55, 1.0)
_WALL_RGBA = (0.40, 0.45, 0.60, 1.0)
_GROUND_RGBA = (0.75, 0.75, 0.72, 1.0)


def _quat_rotate(q: tuple[float, float, float, float], v: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, z, w = q
    vx, vy, vz = v
    # v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    cx = y * vz - z * vy
    cy = z * vx - x * vz
    cz = x * vy - y * vx
    return (
        vx + 2.0 * (w * cx + y * cz - z * cy),
        vy + 2.0 * (w * cy + z * cx - x * cz),
        vz + 2.0 * (w * cz + x * cy - y * cx),
    )


class Simulation:
    """The crawler in a box world (see the module docstring).

    Args:
        spec: the robot's numbers.
        belt: belt traction parameters.
        physics_dt_s: length of one physics substep.
        solver_iterations: Bullet's constraint solver iterations per substep.
        gui: open PyBullet's GUI instead of DIRECT.
    """

    def __init__(
        self,
        spec: RobotSpec = DEFAULT_SPEC,
        belt: BeltParams = BeltParams(),
        physics_dt_s: float = DEFAULT_PHYSICS_DT_S,
        solver_iterations: int = DEFAULT_SOLVER_ITERATIONS,
        gui: bool = False,
    ) -> None:
        import pybullet

        if not (math.isfinite(physics_dt_s) and 0 < physics_dt_s <= 0.05):
            raise ValueError(f"physics_dt_s must be in (0, 0.05] s, got {physics_dt_s!r}")
        if not (isinstance(solver_iterations, int) and solver_iterations >= 1):
            raise ValueError(f"solver_iterations must be an int >= 1, got {solver_iterations!r}")
        stability = belt.resolved(spec).stability_number(physics_dt_s)
        if stability > _MAX_STICK_STABILITY:
            raise ValueError(
                f"explicit belt friction would be unstable: c dt / m + (omega dt)^2 / 2 = {stability:.2f} > "
                f"{_MAX_STICK_STABILITY} (dt={physics_dt_s}, stick_deflection_m={belt.stick_deflection_m}, "
                f"stick_damping_ratio={belt.stick_damping_ratio}); use a smaller physics_dt_s or a larger "
                "BeltParams.stick_deflection_m"
            )
        self.spec = spec
        self.belt_params = belt
        self.physics_dt_s = float(physics_dt_s)
        self.solver_iterations = solver_iterations
        self.timers = StepTimers()
        self._pb = pybullet
        # The URDF's spec: the nominal one, or its centre of mass moved (set_robot_dynamics); loaded at
        # each world build, with the base's inertial origin (what Bullet reports as the base position).
        self._urdf_spec = spec
        self._urdf_path = str(cached_urdf(spec))
        self._com_offset = body_com_offset_m(spec)
        if gui:  # PyBullet ends the process, not raises, when its GUI finds no display
            from crawler_gym.sim.display import require_gui_display

            require_gui_display()
        self._client: Any = _quiet_bullet_client(pybullet.GUI if gui else pybullet.DIRECT)
        self._closed = False
        self._cid: int = self._client._client
        # positional client id: PyBullet's keyword parsing costs ~0.15 us a call (measured)
        self._step_fn = functools.partial(pybullet.stepSimulation, self._cid)
        self._boxes = np.zeros((0, 10))
        self._is_wall = np.zeros(0, dtype=bool)
        self._pose: tuple[tuple[float, float, float], tuple[float, ...], tuple[float, ...]] = (
            (0.0, 0.0, spec.pulley_radius_m),
            (0.0, 0.0, 0.0, 1.0),
            (0.0, 0.0, 0.0, 0.0),
        )
        self._belt_speeds = (0.0, 0.0)
        self._flipper_targets = (0.0, 0.0, 0.0, 0.0)  # floats: see _apply_flipper_targets
        self._dirty = False
        self._nominal_robot, self._dynamics = (spec, belt), None  # see set_robot_dynamics
        self._build_world()

    # World construction -------------------------------------------------------------------------
    def _build_world(self) -> None:
        p = self._client
        pb = self._pb
        p.resetSimulation()
        p.setGravity(0.0, 0.0, -GRAVITY_MPS2)
        p.setPhysicsEngineParameter(
            fixedTimeStep=self.physics_dt_s,
            numSubSteps=0,
            numSolverIterations=self.solver_iterations,
            # Bullet's friction (braked belts, hull) as a true cone: with the pyramid (0) a load
            # diagonal to Bullet's world-fixed friction axes gets up to 1.4 mu. The pyramid is
            # 3-5 % faster (measured); the belts' friction is computed in robot/belt/ anyway.
            enableConeFriction=1,
            deterministicOverlappingPairs=1,
        )
        # A plane collides a little cheaper than a big box (measured ~8 us a substep); the visual is a
        # thin box because PyBullet has no default visual for a plane.
        ground_shape = p.createCollisionShape(pb.GEOM_PLANE)
        ground_visual = p.createVisualShape(
            pb.GEOM_BOX,
            halfExtents=[_GROUND_HALF_EXTENT_M, _GROUND_HALF_EXTENT_M, 0.005],
            rgbaColor=_GROUND_RGBA,
            visualFramePosition=[0.0, 0.0, -0.005],
        )
        self._ground_id = p.createMultiBody(0.0, ground_shape, ground_visual, [0.0, 0.0, 0.0])
        self._terrain_id, self._wall_links = self._create_terrain_body()
        flags = pb.URDF_USE_IMPLICIT_CYLINDER | pb.URDF_USE_INERTIA_FROM_FILE
        urdf_spec = (
            self._nominal_robot[0] if self._dynamics is None else self._dynamics.urdf_spec(self._nominal_robot[0])
        )
        if urdf_spec != self._urdf_spec:
            self._urdf_spec, self._urdf_path = urdf_spec, str(cached_urdf(urdf_spec))
            self._com_offset = body_com_offset_m(urdf_spec)
        self._robot = p.loadURDF(self._urdf_path, flags=flags)
        joints = [p.getJointInfo(self._robot, j) for j in range(p.getNumJoints(self._robot))]
        names = {info[field.JOINT_INFO_LINK_NAME].decode(): j for j, info in enumerate(joints)}
        joint_names = {info[field.JOINT_INFO_NAME].decode(): j for j, info in enumerate(joints)}
        self._flipper_joints = [joint_names[n] for n in FLIPPER_JOINTS]
        self._flipper_links = [names[n] for n in FLIPPER_LINKS]
        self._flipper_links_set = frozenset(self._flipper_links)
        self._track_links = [names[n] for n in TRACK_LINKS]
        if self._dynamics is not None:
            self._dynamics.apply_link_masses(p, self._robot, {BODY_LINK: -1, **names}, self._urdf_spec)
        for body in (self._ground_id, self._terrain_id):
            if body is not None:
                for link in range(-1, p.getNumJoints(body)):
                    p.changeDynamics(body, link, lateralFriction=1.0)
        belt_links = self._track_links + self._flipper_links
        sides = [0, 1] + list(FLIPPER_SIDES)
        self._belt = BeltModel(p, self._robot, belt_links, sides, self.spec, self.belt_params, self.physics_dt_s)
        self._belt.set_terrain(self._terrain_id, self._boxes)
        self._belt.set_speeds(*self._belt_speeds)
        self._place_robot()
        self._dirty = False

    def _create_terrain_body(self) -> tuple[int | None, frozenset[int]]:
        """One static multibody, a link per box: one call, and contacts name the box by link index."""
        n = len(self._boxes)
        if n == 0:
            return None, frozenset()
        p = self._client
        pb = self._pb
        shapes = [p.createCollisionShape(pb.GEOM_BOX, halfExtents=box[3:6].tolist()) for box in self._boxes]
        visuals = [
            p.createVisualShape(
                pb.GEOM_BOX, halfExtents=box[3:6].tolist(), rgbaColor=_WALL_RGBA if wall else _TERRAIN_RGBA
            )
            for box, wall in zip(self._boxes, self._is_wall)
        ]
        body = p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=-1,
            baseVisualShapeIndex=-1,
            basePosition=[0.0, 0.0, 0.0],
            linkMasses=[0.0] * n,
            linkCollisionShapeIndices=shapes,
            linkVisualShapeIndices=visuals,
            linkPositions=self._boxes[:, 0:3].tolist(),
            linkOrientations=self._boxes[:, 6:10].tolist(),
            linkInertialFramePositions=[[0.0, 0.0, 0.0]] * n,
            linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]] * n,
            linkParentIndices=[0] * n,
            linkJointTypes=[pb.JOINT_FIXED] * n,
            linkJointAxis=[[0.0, 0.0, 1.0]] * n,
        )
        return body, frozenset(int(i) for i in np.flatnonzero(self._is_wall))

    def _place_robot(self) -> None:
        p = self._client
        position, q, angles = self._pose
        off = _quat_rotate(q, self._com_offset)
        com = [position[0] + off[0], position[1] + off[1], position[2] + off[2]]
        p.resetBasePositionAndOrientation(self._robot, com, q)
        p.resetBaseVelocity(self._robot, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        for joint, angle in zip(self._flipper_joints, angles):
            p.resetJointState(self._robot, joint, angle, 0.0)
        self._flipper_targets = tuple(float(a) for a in angles)
        self._apply_flipper_targets()
        self._belt.forget_contacts()

    # Public API -----------------------------------------------------------------------------------
    def load_terrain(self, boxes: np.ndarray, is_wall: np.ndarray | None = None) -> None:
        """Replace the terrain by static boxes (rows: centre xyz, half-extents xyz, quaternion xyzw).

        The ground plane at z = 0 always exists. Rebuilds the world (see the module docstring); the
        robot keeps its last reset pose.
        """
        boxes = np.asarray(boxes, dtype=float)
        if boxes.ndim != 2 or boxes.shape[1] != 10:
            raise ValueError(f"boxes must have shape (N, 10), got {boxes.shape}")
        if not np.all(np.isfinite(boxes)):
            raise ValueError("boxes must be finite")
        if np.any(boxes[:, 3:6] <= 0):
            raise ValueError("box half-extents (columns 3:6) must be > 0")
        norms = np.linalg.norm(boxes[:, 6:10], axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-3):
            raise ValueError(f"box quaternions (columns 6:10) must be unit length, got norms {norms}")
        if is_wall is None:
            is_wall = np.zeros(len(boxes), dtype=bool)
        is_wall = np.asarray(is_wall, dtype=bool)
        if is_wall.shape != (len(boxes),):
            raise ValueError(f"is_wall must have shape ({len(boxes)},), got {is_wall.shape}")
        self._check_open()
        self._boxes = boxes.copy()
        self._boxes[:, 6:10] /= norms[:, None]
        self._is_wall = is_wall.copy()
        self._build_world()

    def reset_robot(
        self,
        position_m: Any = (0.0, 0.0, None),
        yaw_rad: float = 0.0,
        flipper_angles_rad: Any = (0.0, 0.0, 0.0, 0.0),
        orientation_xyzw: Any = None,
    ) -> None:
        """Place the robot's body centre at ``position_m`` (z None: resting on the ground plane),
        heading ``yaw_rad`` (or the full ``orientation_xyzw``, e.g. on a slope; it overrides the
        yaw), flippers at their angles, at rest, belts stopped."""
        self._check_open()
        pos = list(position_m)
        if len(pos) != 3:
            raise ValueError(f"position_m must have 3 values, got {position_m!r}")
        if pos[2] is None:
            pos[2] = self.spec.pulley_radius_m
        position = (float(pos[0]), float(pos[1]), float(pos[2]))
        angles = self._checked_flipper_angles(flipper_angles_rad)
        if not all(math.isfinite(v) for v in (*position, yaw_rad)):
            raise ValueError(f"pose must be finite, got position={position_m!r}, yaw={yaw_rad!r}")
        if orientation_xyzw is None:
            q = tuple(self._client.getQuaternionFromEuler([0.0, 0.0, float(yaw_rad)]))
        else:
            q_arr = np.asarray(orientation_xyzw, dtype=float).reshape(-1)
            norm = float(np.linalg.norm(q_arr)) if q_arr.shape == (4,) else 0.0
            if not (math.isfinite(norm) and abs(norm - 1.0) < 1e-3):
                raise ValueError(f"orientation_xyzw must be a unit quaternion, got {orientation_xyzw!r}")
            q = tuple(float(v) for v in q_arr / norm)
        self._pose = (position, q, tuple(float(a) for a in angles))  # type: ignore[assignment]
        self._belt_speeds = (0.0, 0.0)
        if self._dirty:
            self._build_world()
        else:
            self._belt.set_speeds(0.0, 0.0)
            self._place_robot()

    def set_drive(self, v_mps: float, omega_radps: float) -> tuple[float, float]:
        """Skid steering: forward speed and yaw rate to belt speeds (returned, left and right)."""
        left, right = skid_steer(float(v_mps), float(omega_radps), self.spec)
        self.set_belt_speeds(left, right)
        return left, right

    def set_belt_speeds(self, left_mps: float, right_mps: float) -> None:
        """Belt surface speeds (m/s, positive drives forwards), clipped to the spec's maximum."""
        vmax = self.spec.belt_max_speed_mps
        for name, v in (("left_mps", left_mps), ("right_mps", right_mps)):
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v!r}")
        left = min(max(float(left_mps), -vmax), vmax)
        right = min(max(float(right_mps), -vmax), vmax)
        self._belt_speeds = (left, right)
        self._belt.set_speeds(left, right)

    @property
    def belt_speeds_mps(self) -> tuple[float, float]:
        return self._belt_speeds

    def set_flipper_targets(self, angles_rad: Any) -> None:
        """Flipper position targets (FLIPPER_NAMES order), clipped to the joint range; the joints
        move there at most at the spec's speed with at most its torque."""
        self._check_open()
        low, high = self.spec.flipper_min_rad, self.spec.flipper_max_rad
        self._flipper_targets = tuple([clip(a, low, high) for a in self._checked_flipper_angles(angles_rad)])
        self._apply_flipper_targets()

    @property
    def flipper_targets_rad(self) -> np.ndarray:
        return np.array(self._flipper_targets)

    def _checked_flipper_angles(self, angles_rad: Any) -> list[float]:
        # A list of four floats (what the env passes every step) skips NumPy's conversion.
        if type(angles_rad) is list and len(angles_rad) == 4 and all(type(a) is float for a in angles_rad):
            angles = angles_rad
        else:
            array = np.asarray(angles_rad, dtype=float).reshape(-1)
            angles = array.tolist() if array.shape == (4,) else []
        if len(angles) != 4 or not all(map(math.isfinite, angles)):
            raise ValueError(f"flipper angles must be 4 finite values (rad), got {angles_rad!r}")
        return angles

    def _apply_flipper_targets(self) -> None:
        # setJointMotorControlArray has no maxVelocity, so one call a joint; called on pybullet itself
        # with the client id, because BulletClient's per-call wrapper costs as much as the call, and
        # positionally (body, joint, mode, targetPosition, targetVelocity, force, positionGain,
        # velocityGain, maxVelocity, client; targetVelocity 0 and velocityGain 1 are its defaults):
        # keyword parsing costs about 0.5 us a call (measured).
        control = self._pb.setJointMotorControl2
        robot, mode, cid = self._robot, self._pb.POSITION_CONTROL, self._cid
        torque, speed = self.spec.flipper_max_torque_nm, self.spec.flipper_max_speed_radps
        for joint, target in zip(self._flipper_joints, self._flipper_targets):
            control(robot, joint, mode, target, 0.0, torque, FLIPPER_POSITION_GAIN, 1.0, speed, cid)

    def step(self, n_substeps: int = 1) -> None:
        """Advance ``n_substeps`` physics substeps (belt forces, then Bullet, each substep)."""
        if not (isinstance(n_substeps, (int, np.integer)) and n_substeps >= 1):
            raise ValueError(f"n_substeps must be an int >= 1, got {n_substeps!r}")
        self._check_open()
        self._dirty = True
        clock = time.perf_counter
        apply = self._belt.apply
        step = self._step_fn
        # two clock reads a substep (one substep's end is the next one's start), totals in locals
        belt_s = bullet_s = 0.0
        t0 = clock()
        for _ in range(int(n_substeps)):
            apply()
            t1 = clock()
            step()
            t2 = clock()
            belt_s += t1 - t0
            bullet_s += t2 - t1
            t0 = t2
        timers = self.timers
        timers.belt_s += belt_s
        timers.bullet_s += bullet_s
        timers.substeps += int(n_substeps)

    def robot_state(self) -> RobotState:
        """The robot's pose, velocities and flipper joints (a few batched queries)."""
        self._check_open()
        pb, cid, robot = self._pb, self._cid, self._robot  # pybullet directly, positionally: see _apply_flipper_targets
        com, q = pb.getBasePositionAndOrientation(robot, cid)
        lin, ang = pb.getBaseVelocity(robot, cid)
        ox, oy, oz = _quat_rotate(q, self._com_offset)
        # velocity of the body centre = v_com + w x (centre - com)
        rx, ry, rz = -ox, -oy, -oz
        wx, wy, wz = ang
        roll, pitch, yaw = pb.getEulerFromQuaternion(q, cid)
        joints = tuple(zip(*pb.getJointStates(robot, self._flipper_joints, cid)))  # field by field
        return RobotState(
            position_m=np.array((com[0] - ox, com[1] - oy, com[2] - oz)),
            quaternion_xyzw=np.array(q),
            roll_rad=roll,
            pitch_rad=pitch,
            yaw_rad=yaw,
            linear_velocity_mps=np.array(
                (lin[0] + wy * rz - wz * ry, lin[1] + wz * rx - wx * rz, lin[2] + wx * ry - wy * rx)
            ),
            angular_velocity_radps=np.array(ang),
            flipper_angles_rad=np.array(joints[field.JOINT_POSITION]),
            flipper_speeds_radps=np.array(joints[field.JOINT_VELOCITY]),
            flipper_torques_nm=np.array(joints[field.JOINT_APPLIED_MOTOR_TORQUE]),
        )

    def _contacts(self) -> tuple:
        return self._client.getContactPoints(bodyA=self._robot)

    def flipper_wall_contacts(self) -> int:
        """Number of flipper links touching a wall box now."""
        return self.terrain_contacts()[0]

    def terrain_contacts(self) -> tuple[int, bool]:
        """(flipper links touching a wall box, whether the robot touches a terrain box that is not a
        wall: a block, a step, a stair, a slope): one contact query for the env's wall count and its
        drive, which lets the terrain, not the yaw-rate loop, turn a robot on or against an obstacle."""
        self._check_open()
        if self._terrain_id is None:
            return 0, False
        # pybullet directly, positionally (see _apply_flipper_targets); -2: any link of either body
        contacts = self._pb.getContactPoints(self._robot, self._terrain_id, -2, -2, self._cid)
        walls = self._wall_links
        # Bullet reports points up to its breaking threshold (2 cm) apart; touching is penetrating.
        on_obstacle = any(c[field.CONTACT_DISTANCE] <= 0.0 and c[field.CONTACT_LINK_B] not in walls for c in contacts)
        if not walls:
            return 0, on_obstacle
        flippers = self._flipper_links_set
        touching = {c[field.CONTACT_LINK_A] for c in contacts if c[field.CONTACT_LINK_B] in walls}
        return len(touching & flippers), on_obstacle

    def robot_body_contacts(self) -> dict[str, int]:
        """Contact points now, by robot part: 'hull', 'tracks', 'flippers', and 'walls' (any part
        touching a wall box)."""
        self._check_open()
        counts = {"hull": 0, "tracks": 0, "flippers": 0, "walls": 0}
        tracks = set(self._track_links)
        flippers = set(self._flipper_links)
        for c in self._contacts():
            link = c[field.CONTACT_LINK_A]
            if link == -1:
                counts["hull"] += 1
            elif link in tracks:
                counts["tracks"] += 1
            elif link in flippers:
                counts["flippers"] += 1
            if c[field.CONTACT_BODY_B] == self._terrain_id and c[field.CONTACT_LINK_B] in self._wall_links:
                counts["walls"] += 1
        return counts

    def robot_contacts(self) -> list[RobotContact]:
        """The robot's contact points after the last substep: link, point, normal and normal force each."""
        self._check_open()
        names, walls = self._link_names, self._wall_links
        return [
            RobotContact(
                names[c[field.CONTACT_LINK_A]],
                np.array(c[field.CONTACT_POSITION_ON_A]),
                np.array(c[field.CONTACT_NORMAL_ON_B]),
                float(c[field.CONTACT_NORMAL_FORCE]),
                c[field.CONTACT_BODY_B] == self._terrain_id and c[field.CONTACT_LINK_B] in walls,
            )
            for c in self._contacts()
        ]

    def contact_forces_by_link(self) -> dict[str, np.ndarray]:
        """Total normal contact force (N, world frame, (3,)) on each robot link that touches something.

        Only the normal forces: Bullet's friction and the belt model's traction are not in it. At rest
        on level ground their z components add up to the robot's weight.
        """
        totals: dict[str, np.ndarray] = {}
        for contact in self.robot_contacts():
            totals[contact.link] = totals.get(contact.link, np.zeros(3)) + contact.normal_force_n * contact.normal
        return totals

    @functools.cached_property
    def _link_names(self) -> dict[int, str]:
        # Link index -> URDF link name (-1: the base); every world rebuild loads a URDF of the same
        # links (a centre-of-mass offset changes only the base's inertial).
        p = self._client
        joints = [p.getJointInfo(self._robot, j) for j in range(p.getNumJoints(self._robot))]
        names = {j: info[field.JOINT_INFO_LINK_NAME].decode() for j, info in enumerate(joints)}
        return {-1: BODY_LINK, **names}

    def render_rgb(self, width: int = 320, height: int = 240, camera: Camera = DEFAULT_CAMERA) -> np.ndarray:
        """An RGB image (H, W, 3) uint8 of the robot taken by ``camera`` (by default from behind, 15 deg
        to its left and 28 deg above; see :class:`crawler_gym.sim.camera.Camera`)."""
        self._check_open()
        state = self.robot_state()
        return render_robot(self._client, state.position_m, state.yaw_rad, width, height, camera)

    # Introspection for tests and tools -----------------------------------------------------------
    @property
    def client(self) -> Any:
        """The BulletClient (for tests and tools; the env should not need it)."""
        return self._client

    @property
    def robot_id(self) -> int:
        return self._robot

    @property
    def flipper_joint_indices(self) -> list[int]:
        return list(self._flipper_joints)

    @property
    def num_bodies(self) -> int:
        return int(self._client.getNumBodies())

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("Simulation is closed")

    def close(self) -> None:
        """Disconnect the client (calling it again does nothing)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._client.disconnect()
        except Exception:  # already gone (e.g. GUI window closed by the user)
            pass

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    def set_robot_dynamics(self, dynamics: Any = None) -> None:
        """This episode's friction, motor limits, masses and centre of mass (a
        ``crawler_gym.robot.dynamics.RobotDynamics``; None: the nominal robot). Part of the world: they
        act from its next build (``load_terrain``, or ``reset_robot``) on and hold through later
        builds; ``spec`` and ``belt_params`` then give them. A centre-of-mass offset loads the URDF
        cached for the moved spec at that build (written on its first use)."""
        self._check_open()
        spec, belt = self._nominal_robot
        if dynamics is not None:
            spec, belt = dynamics.robot(spec, belt, self.physics_dt_s)
        self.spec, self.belt_params, self._dynamics = spec, belt, dynamics
        self._dirty = True


def _quiet_bullet_client(connection_mode: int) -> Any:
    """A ``BulletClient`` connected without an options string.

    Why: ``BulletClient`` always passes ``options=""``, and pybullet then prints ``argv[0]=`` on
    stdout at every connect: one line per env reset in every evaluation worker.
    """
    import os

    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    client = BulletClient.__new__(BulletClient)
    client._shapes = {}  # the attributes BulletClient.__init__ sets (its __del__ and __getattr__ use them)
    client._pid = os.getpid()
    client._client = pybullet.connect(connection_mode)
    if client._client < 0:
        raise RuntimeError(f"pybullet.connect({connection_mode}) failed")
    return client
