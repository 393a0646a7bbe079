"""The paper's geometric flipper controller, on the level's grid map or on an observation's patch.

The method of K. Kanazawa, N. Sato and Y. Morita, "Obstacle-aware Autonomous Flipper Control Method
Based on Terrain Geometry" (section 2). Pipeline, batched over a leading dim n of observations:

1. The grid map's layers h_F = :func:`crawler_gym.terrain.gridmap.expansion_layer` (the height of
   a pulley centre of radius r resting on the terrain) and h_R =
   :func:`crawler_gym.terrain.gridmap.smoothed_layer` (the TAMOLS-like smoothed terrain), from one of
   two sources:

   * **the level map** (``level_map=env.unwrapped.level_map()``, a
     :class:`~crawler_gym.control.LevelMap`, what :func:`crawler_gym.control.make_policy` passes and
     what the env's residual reference reads): both layers of the whole level, computed once when a
     level first meets the controller (:meth:`GeometricController.level_layers`), and looked up at
     the robot's pose (``map_view()``: the level's map, the body centre and the yaw). This is the
     paper's setting, a map of the terrain around the robot with the robot localised in it ("we
     assumed that the terrain was accurately represented as a point-cloud map"); each step then
     costs only the look-ups, about a tenth of an env step. The terrain is the same one the
     observation's patch is sampled from; only the layers' grids differ (world axes, and h_F on the
     level's own 2 cm cells).
   * **the observation's patch** (``level_map=None``: ``GeometricController()`` on observations alone,
     e.g. hand-made ones or a SubprocVecEnv's): both layers on the whole 64 x 48 patch on every call
     (the smoothed layer's filter chain reaches across all of it, which was sized for it), about half
     an env step. The two sources place edges up to a cell apart, so their plans differ by a few
     degrees near edges.
2. Next pose by eq. (4) from the command (v, omega) in ``proprio["command"]``, over ``horizon_s``.
3. Target body height, roll and pitch from h_R's height and gradient at the next pose.
4. Each flipper's angle: the largest candidate angle in the joint range at which its skeleton
   (eq. (5), points from r to L_F along the flipper) touches or is below h_F, the body being at its
   target pose. The search is one compiled loop over observations, flippers, candidates from the
   top down and skeleton points (:mod:`crawler_gym.control.skeleton_kernel`), which stops at the
   first touching candidate; steps 2-3 are a few dozen scalars per observation and run in plain
   Python, which is cheaper than NumPy calls on them.

``plan(obs)`` returns a :class:`GeometricPlan` (next pose, target z / roll / pitch, angles) and the
last one is kept in ``last_plan`` for plotting. ``plan_from_layers(h_f, h_r, command, roll, pitch)``
runs steps 2-4 on patch layers from elsewhere (analytic tests); ``plan_on_level(elevation, position,
yaw, command, roll, pitch)`` runs them on a level's layers at a given pose.

The project's controller guide gives the measurements behind the choices below (success rates,
accuracy, cost), each with the command that makes it.

Conventions (the robot's, see :mod:`crawler_gym.robot.spec`, and PyBullet's)
----------------------------------------------------------------------------
* Base frame: the observation's frame: x along the heading, y left, z up, yaw-only rotation, origin
  at the *current body centre* (the heightmap holds terrain height minus body-centre height).
* Roll and pitch are PyBullet's ``getEulerFromQuaternion`` angles of the body, R = Rz(yaw) Ry(pitch)
  Rx(roll) (a quaternion from rpy (0, 0.1, 0) turns body x to (0.995, 0, -0.100)).
  So **positive pitch = nose down**, **positive roll = left side up**; that is what the env reports in
  ``proprio["roll"]``, ``proprio["pitch"]`` and ``info["roll_rad"/"pitch_rad"]``, and what the
  targets here use.
* Flipper angle: 0 level, positive raises the tip, front and rear alike (eq. (5): z = L_F sin(theta)).
* The patch cell centres are those of :data:`crawler_gym.contract.PATCH_GRID` (what the env
  observes), x_i = -1.18 + 0.04 i, y_j = -0.94 + 0.04 j.

Where the paper is ambiguous, and what we chose
-----------------------------------------------
* **Base frame z (eq. (1))**: "z = 0 below the centre of the robot". Only height differences matter,
  so we keep the observation's origin at the current body centre; the target height ``target_z_m``
  is therefore relative to the current body centre (0 on flat ground at rest).
* **R(psi, theta, 0)** names a pitch but the text says "rotation matrix with yaw angle psi": yaw only,
  as the observation is built.
* **Delta t of eq. (4)**: "a time step"; the pose and posture are those "in the next step", and the
  targets "are calculated at each time step". So ``horizon_s`` defaults to the control period
  (``control_dt_s``: 1-2 cm ahead). A longer horizon predicts the pose at the *commanded* speed,
  which a robot blocked by the obstacle it is climbing never reaches: the predicted front pulley
  lies inside the expanded step, the front flippers stand up on the edge instead of resting on the
  step top, and the robot stalls. v_max * horizon_s must stay within the patch's 0.2 m look-ahead
  margin (checked).
* **Eq. (4) at omega -> 0**: written with sinc-like factors, x = v dt sin(phi)/phi,
  y = v dt (1 - cos(phi))/phi = v dt sin(phi/2) sinc(phi/2), phi = omega dt, exact at phi = 0.
  The predicted heading is phi.
* **"Velocity converted to the base frame"**: V_x^B = v cos(pitch), omega_z^B = omega cos(roll)
  cos(pitch) (the body x and z axes rotated by the measured roll and pitch).
* **Target height from h_R**: h_R is the smoothed *terrain*, so the body centre (on the pulley-axis
  line, r above the track's contact line) is placed r along the smoothed surface's normal:
  z' = h_R(x', y') + r sqrt(1 + |grad h_R|^2). (The chain's max filter lifts a plane of slope a by
  k2 res tan(a), so on a slope the target lies above the resting body and all four flippers press
  down to reach it.)
* **Roll and pitch "from the slope"**: the body's z axis is set to the normal of the plane with
  gradient (g_f, g_l) along the predicted heading and its left (the base-frame gradient rotated by
  phi); for R = Ry(pitch) Rx(roll) this gives exactly pitch = -atan(g_f) and
  roll = atan(g_l / sqrt(1 + g_f^2)) (a side slope of angle a gives roll = a). The gradient is a
  central difference of bilinear h_R over +-``gradient_step_m`` (default one cell).
* **Sign (-1)^floor((i-1)/2) of eq. (5)**: i = 1, 2, 3, 4 -> +1, +1, -1, -1, i.e. FL, FR (front,
  pointing to +x) and RL, RR (rear, pointing to -x); y^R = y_i the flipper's own plane.
* **"L_F to r are the values of the range of contact"**: the skeleton is checked at points at
  distances s in [r, L_F] from the joint (every <= ``skeleton_step_m``), not from s = 0: the joint
  itself sits on the main track's pulley axis, which rests on h_F, so a check from s = 0 would find
  contact at every angle.
* **"The maximum angle at which each flipper contacts the ground"**: candidates every
  ``angle_step_deg`` (default 2 deg) from 0 both ways plus the range's ends; a candidate touches when
  any skeleton point is at or below h_F + ``contact_tol_m`` (1 mm, so that float32 rounding of a flat
  patch does not matter). The answer is the largest touching candidate, refined (``interpolate``) to
  where the skeleton's clearance above h_F (its minimum over the points, continuous in theta) crosses
  zero before the next candidate: continuous angles from the same look-ups. Sweeping down from
  +90 deg this is the first angle at which the flipper meets the expanded terrain. Like any grid,
  the candidates can miss a touching band of angles narrower than the step (when terrain lies within
  r of the joint, where the checked range starts). If no angle touches (terrain out of reach below),
  the flipper goes to the lowest angle of its range: it reaches for the ground, continuous with the
  angle it takes once the ground comes into reach.
* Left and right flippers are independent (their skeletons lie in their own planes y = +-y_i).
* **y_i of eq. (5): the plane of the skeleton** (``skeleton_plane``). The skeleton model is a line
  that touches h_F, the terrain dilated by a ball of radius r: it stands for the capsule of radius r
  around that line. The simulated flipper *is* such a capsule, but its axis is not the joint's
  y (``RobotSpec.flipper_joint_xy_m``, the middle of the real 6 cm flipper): it is shifted inwards
  by r - flipper_width / 2 = 5.2 cm so that its outer face is the real flipper's
  (:func:`crawler_gym.robot.urdf.flipper_collision_y_m`). ``"collision"`` (default) puts the
  skeleton on that axis, so "skeleton touches h_F" is exactly "the robot's flipper touches the
  terrain"; ``"joint"`` checks the joint's plane, 5.2 cm outboard of what
  collides, and lets the flipper's inboard part jam against oblique step faces.
* **Where h_F puts an edge** (``expansion_margin_cells``, default 0: the paper's layer). The patch is
  sampled at cell centres, so it places a riser only to within a cell, and h_F expanded from the
  centres reaches a riser's height up to a cell (4 cm) late; right in front of the riser that is a
  height error of up to r (``tests/terrain/test_gridmap.py`` bounds it). On stairs this is a dead point: the
  front flipper tips, at full reach, press the next riser just below its nosing while h_F, short of
  the riser there, says they touch nothing above the tread, and the robot stalls with its belts
  running (``tests/control/test_env_skeleton.py`` reproduces it, and the margin freeing it). A margin
  of m cells expands each cell's height from the square of half-width m around its centre: m = 0.5
  reads a cell as a column, m = 1 never under-expands. The trade-off: a margin climbs more stairs
  and touches walls less, but the front flippers rise earlier and the biggest single steps tip
  over more often; not a clear gain overall, so the default stays the paper's layer (the residual
  baselines are trained on it) and the margins are variants (:mod:`crawler_gym.control.variants`).
* All checked points lie inside the patch for any pose (checked at construction; commands faster
  than the patch's look-ahead are predicted at 0.2 m), so the patch's look-ups need no clamping; a
  level's are edge-clamped (its map covers the level's bounds and a margin wider than the patch).
* No rate limit or smoothing of the angles between steps (the paper notes continuity is not
  guaranteed); the joints' speed limit in the simulator bounds the motion.

Walls: the clearance rule (ours; ``wall_clearance_m``)
-------------------------------------------------------
The paper's flippers rise at a wall only on contact; ours fold before a turn, on level floor, to keep
their swept circle c inside the nearest wall where the corridor leaves room (:mod:`~crawler_gym.control.walls`).

Cost (``crawler-gym bench --sections control`` measures it): on the level map the layers are
computed once a level and a predict is look-ups, pose arithmetic and the compiled angle search, a
small share of an env step; on the patch the layers' filters run on every predict and dominate it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from crawler_gym.contract import CONTROL_DT_S, DEFAULT_RESIDUAL_SCALE, PATCH_GRID, PROPRIO, PatchGrid
from crawler_gym.control.base import AngleActionPolicy, Obs, as_batch
from crawler_gym.control.geometry import (  # noqa: F401  (next_pose ... are part of this module's API)
    SKELETON_PLANES,
    GridSampler,
    LevelLayers,
    candidate_angles_rad,
    next_pose,
    roll_pitch_from_gradient,
    rotation_matrix,
    skeleton_distances_m,
    skeleton_joints_xy_m,
)
from crawler_gym.control.level_map import LevelMap
from crawler_gym.control.skeleton_kernel import largest_touching_angles
from crawler_gym.control.walls import (
    WallFold,
    checked_clearance_m,
    patch_walls_m,
    wall_distance_layer,
)
from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec
from crawler_gym.terrain.elevation import ElevationMap
from crawler_gym.terrain.gridmap import GridMapParams, expansion_layer, smoothed_layer

MAX_LOOKAHEAD_M = 0.2  # the patch's look-ahead margin in front of the body (see crawler_gym.contract)
DEFAULT_WALL_CLEARANCE_M = 0.05  # c of the wall clearance rule (module docstring, "Walls")
WALL_RULE_MAX_TILT_DEG = 5.0  # the wall rule acts on level floor only: target roll and pitch within this


def reference_controller(spec: RobotSpec = DEFAULT_SPEC, level_map: Any = None) -> GeometricController:
    """The residual action mode's reference: the paper's controller with its defaults for ``spec``,
    reading ``level_map`` (a :class:`~crawler_gym.control.LevelMap` of the env it runs in, or None).

    The env applies residual actions on its angles and :func:`crawler_gym.control.make_policy` gives
    the policies the same reference, so both always agree on it.
    """
    return GeometricController(spec=spec, level_map=level_map)


@dataclass(frozen=True)
class GeometricPlan:
    """The controller's intermediate quantities (base frame of the current pose; leading dim n if batched)."""

    next_xy_m: np.ndarray  # (n, 2) predicted body-centre x, y by eq. (4)
    next_yaw_rad: np.ndarray  # (n,) predicted heading change omega_B * dt
    target_z_m: np.ndarray  # (n,) target body-centre height, relative to the current body centre
    target_roll_rad: np.ndarray  # (n,) PyBullet roll, + = left side up
    target_pitch_rad: np.ndarray  # (n,) PyBullet pitch, + = nose down
    flipper_angles_rad: np.ndarray  # (n, 4) FL FR RL RR, 0 level, + tip up
    contact_found: np.ndarray  # (n, 4) False where no candidate angle touched h_F (angle = range min)

    def single(self) -> GeometricPlan:
        """The first (only) observation's plan without the leading dim."""
        return GeometricPlan(**{k: v[0] for k, v in self.__dict__.items()})


def _level_sources(level_map: Any) -> tuple[LevelMap, ...] | None:
    """``level_map`` as a tuple of :class:`LevelMap` (one per observation of a batch), or None."""
    if level_map is None:
        return None
    levels = tuple(level_map) if isinstance(level_map, (list, tuple)) else (level_map,)
    for source in levels:
        if not callable(getattr(source, "map_view", None)):
            raise ValueError(
                f"level_map={source!r} has no map_view(): give env.unwrapped.level_map() (or a list of them, "
                "one per observation of a batch), or None to compute the layers on each observation's patch"
            )
    return levels


class GeometricController(AngleActionPolicy):
    """The paper's controller as a policy: ``predict`` (SB3 style), ``flipper_angles_rad`` and ``plan``.

    Args:
        spec: the robot.
        gridmap_params: resolution and filter sizes of the two grid-map layers (the paper's by default).
        action_mode, control: the env's, to convert angles into its actions (see :mod:`.base`).
        horizon_s: Delta t of eq. (4), the look-ahead of the next pose (default: ``control_dt_s``).
        angle_step_deg: spacing of the candidate flipper angles (all evaluated at once).
        interpolate: refine the largest touching candidate to where the skeleton's clearance above
            h_F crosses zero on the way to the next candidate (continuous angles, no extra look-ups).
        skeleton_step_m: largest spacing of the checked points along a flipper (default half a cell).
        contact_tol_m: a skeleton point counts as touching h_F within this margin.
        gradient_step_m: half-baseline of the central difference for h_R's gradient (default one cell).
        skeleton_plane: ``"collision"`` (the simulated flipper capsule's axis) or ``"joint"`` (the
            joint's y, eq. (5) read literally); see the module docstring.
        level_roll: hold the target roll at 0 instead of following h_R's cross slope (a mechanism
            test of the roll target, not the paper's method).
        control_dt_s: the env's control period (delta mode, default horizon); residual_scale: unused by this policy
            (its residual is zero by definition), accepted for a uniform constructor.
        reference: the residual mode's reference, for subclasses whose angles are a residual on it
            (:class:`~crawler_gym.control.SyncedPolicy`); this controller needs none.
        level_map: where the layers come from: a :class:`~crawler_gym.control.LevelMap`
            (``env.unwrapped.level_map()``), a list of them (observation i of a batch is level i's
            current step), or None (each observation's patch).
        wall_clearance_m: c of the wall clearance rule (module docstring, "Walls"): on level floor
            each flipper folds so that the circle it sweeps when the robot turns stays c inside the
            nearest wall; None: the paper's rule alone.
    """

    uses_reference = False  # it *is* the env's reference: its residual is zero
    reads_level_map = True  # make_policy passes it the env's level map (see ``level_map``)

    def __init__(
        self,
        spec: RobotSpec = DEFAULT_SPEC,
        gridmap_params: GridMapParams | None = None,
        action_mode: str = "absolute",
        control: str = "flippers",
        horizon_s: float | None = None,
        angle_step_deg: float = 2.0,
        interpolate: bool = True,
        skeleton_step_m: float | None = None,
        contact_tol_m: float = 1e-3,
        gradient_step_m: float | None = None,
        skeleton_plane: str = "collision",
        expansion_margin_cells: float = 0.0,
        level_roll: bool = False,
        control_dt_s: float = CONTROL_DT_S,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
        reference: Callable[[Obs], np.ndarray] | None = None,
        level_map: LevelMap | list[LevelMap] | None = None,
        wall_clearance_m: float | None = DEFAULT_WALL_CLEARANCE_M,
    ) -> None:
        super().__init__(spec, action_mode, control, control_dt_s, residual_scale, reference)
        self.wall_clearance_m = checked_clearance_m(wall_clearance_m)
        self._levels = _level_sources(level_map)
        self.gridmap_params = GridMapParams() if gridmap_params is None else gridmap_params
        if not math.isclose(self.gridmap_params.resolution_m, PATCH_GRID.resolution_m):
            raise ValueError(
                f"gridmap_params.resolution_m={self.gridmap_params.resolution_m} must equal the observation "
                f"patch's resolution {PATCH_GRID.resolution_m} m"
            )
        res = PATCH_GRID.resolution_m
        skeleton_step_m = 0.5 * res if skeleton_step_m is None else skeleton_step_m
        gradient_step_m = res if gradient_step_m is None else gradient_step_m
        horizon_s = self.control_dt_s if horizon_s is None else horizon_s
        for name, value in (
            ("horizon_s", horizon_s),
            ("angle_step_deg", angle_step_deg),
            ("skeleton_step_m", skeleton_step_m),
            ("gradient_step_m", gradient_step_m),
        ):
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not (math.isfinite(value) and value > 0)
            ):
                raise ValueError(f"{name}={value!r} must be a finite number > 0")
        if not (math.isfinite(contact_tol_m) and contact_tol_m >= 0):
            raise ValueError(f"contact_tol_m={contact_tol_m!r} must be a finite number >= 0")
        if horizon_s * spec.belt_max_speed_mps > MAX_LOOKAHEAD_M + 1e-9:
            raise ValueError(
                f"horizon_s={horizon_s!r} looks {horizon_s * spec.belt_max_speed_mps:.3f} m ahead at top speed; "
                f"the observation patch allows at most {MAX_LOOKAHEAD_M} m "
                f"(horizon_s <= {MAX_LOOKAHEAD_M / spec.belt_max_speed_mps:.3f} s)"
            )
        if angle_step_deg > 0.5 * (spec.flipper_max_deg - spec.flipper_min_deg):
            raise ValueError(f"angle_step_deg={angle_step_deg!r} must be at most half the joint range")
        self.horizon_s = float(horizon_s)
        if not (isinstance(expansion_margin_cells, (int, float)) and 0.0 <= expansion_margin_cells <= 2.0):
            raise ValueError(f"expansion_margin_cells={expansion_margin_cells!r} must be a number in [0, 2]")
        self.expansion_margin_cells = float(expansion_margin_cells)
        self.level_roll = bool(level_roll)
        self.interpolate = bool(interpolate)
        self.contact_tol_m = float(contact_tol_m)
        self.gradient_step_m = float(gradient_step_m)
        self.angles_rad = candidate_angles_rad(spec, math.radians(angle_step_deg))  # (A,)
        self.skeleton_m = skeleton_distances_m(spec, skeleton_step_m)  # (S,)
        # Skeleton point = joint + s cos(theta) e1 + s sin(theta) e2 (eq. (5) in the base frame): per pose,
        # a (u, v, z) x (joint, e1, e2) frame times these fixed s cos(theta), s sin(theta), (S, A).
        self._s_cos = np.ascontiguousarray(self.skeleton_m[:, None] * np.cos(self.angles_rad))
        self._s_sin = np.ascontiguousarray(self.skeleton_m[:, None] * np.sin(self.angles_rad))
        if skeleton_plane not in SKELETON_PLANES:
            raise ValueError(f"skeleton_plane={skeleton_plane!r} is not one of {SKELETON_PLANES}")
        self.skeleton_plane = skeleton_plane
        self._joints_xy = skeleton_joints_xy_m(spec, skeleton_plane)
        # The swept circle is the collision capsule's, whichever plane the skeleton is checked in.
        self._capsule_joints_xy = skeleton_joints_xy_m(spec, "collision")
        self._wall_rule_max_tilt_rad = math.radians(WALL_RULE_MAX_TILT_DEG)
        self._wall_fold = WallFold(spec, self._capsule_joints_xy, self.wall_clearance_m or 0.0)
        self._direction = tuple(float(d) for d in spec.flipper_direction())  # eq. (5)'s (-1)^floor((i-1)/2)
        self._sample = GridSampler(PATCH_GRID)
        self._check_reach_inside_patch()
        self.last_plan: GeometricPlan | None = None
        self._level_cache: tuple[ElevationMap, LevelLayers] | None = None

    # Public ------------------------------------------------------------------------------------------
    def layers(self, heightmap: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(h_F, h_R) of a (n, H, W) or (H, W) heightmap, same shape, from :mod:`crawler_gym.terrain.gridmap`."""
        h = np.asarray(heightmap, dtype=np.float64)
        h_f = expansion_layer(
            h, self.gridmap_params.resolution_m, self.spec.pulley_radius_m, self.expansion_margin_cells
        )
        h_r = smoothed_layer(h, self.gridmap_params)
        return np.asarray(h_f, dtype=np.float64), np.asarray(h_r, dtype=np.float64)

    def plan(self, obs: Obs) -> GeometricPlan:
        """Next pose, target pose and flipper angles for one obs (no leading dim) or a batch."""
        proprio, heightmap, single = as_batch(obs)
        plan = self._plan(proprio, heightmap)
        return plan.single() if single else plan

    def plan_from_layers(
        self,
        h_f: np.ndarray,
        h_r: np.ndarray,
        command: np.ndarray,
        roll_rad: np.ndarray | float = 0.0,
        pitch_rad: np.ndarray | float = 0.0,
        wall_distance_m: np.ndarray | float | None = None,
        half_width_m: np.ndarray | float | None = None,
    ) -> GeometricPlan:
        """The geometry alone, on given layers (n, H, W), commands (n, 2) and measured roll, pitch (n,);
        for the wall clearance rule ``wall_distance_m`` (n,), the body centre's distance to the nearest
        wall (None: no wall), and ``half_width_m`` (n,), the corridor's half-width across the robot
        (None: unbounded)."""
        h_f = np.asarray(h_f, dtype=np.float64)
        h_r = np.asarray(h_r, dtype=np.float64)
        if h_f.ndim != 3 or h_f.shape[1:] != PATCH_GRID.shape or h_r.shape != h_f.shape:
            raise ValueError(f"h_f and h_r must both have shape (n, *{PATCH_GRID.shape}), got {h_f.shape}, {h_r.shape}")
        n = h_f.shape[0]
        command = np.asarray(command, dtype=np.float64).reshape(n, 2)
        tilt = np.empty((n, 2))
        tilt[:, 0], tilt[:, 1] = roll_rad, pitch_rad
        if not (np.isfinite(command).all() and np.isfinite(tilt).all()):
            raise ValueError(f"command and roll/pitch must be finite, got command={command!r}, roll, pitch={tilt!r}")
        # Per observation the pose is a few dozen scalars: plain Python is ~10x cheaper than NumPy calls here.
        value, sample = self._sample.value, self._sample
        poses = [
            self._target_pose(functools.partial(value, h_r[i]), *command[i].tolist(), *tilt[i].tolist())
            for i in range(n)
        ]
        pose = np.array(poses).reshape(n, 6)
        frames = np.array([self._skeleton_frame(sample, *p) for p in poses]).reshape(n, 3, 4, 3)
        angles, found = self._flipper_angles(h_f, frames)
        if wall_distance_m is not None:
            distances = np.broadcast_to(np.asarray(wall_distance_m, dtype=np.float64), (n,)).tolist()
            widths = np.broadcast_to(np.asarray(np.inf if half_width_m is None else half_width_m, float), (n,))
            for i, (d, h) in enumerate(zip(distances, widths.tolist())):
                if self._on_level_floor(poses[i][4], poses[i][5]):
                    self._wall_fold.raise_for_wall(angles[i], d, h >= self._wall_fold.room_m)
        angles = self._on_action_grid(angles)
        plan = GeometricPlan(pose[:, :2], pose[:, 2], pose[:, 3], pose[:, 4], pose[:, 5], angles, found)
        self.last_plan = plan
        return plan

    def level_layers(self, elevation: ElevationMap) -> LevelLayers:
        """(h_F, h_R) of a whole level on world axes (cached for the last level).

        The paper's grid map of the terrain around the robot, computed once for the level instead of
        on every observation's patch: the filters run once, and each step only looks values up.
        h_R is on the paper's grid (the patch's resolution, which its filter sizes are in cells of);
        h_F, a dilation by a disc of radius r in metres, is on the level's own finer grid (its cells
        are the terrain's exact heights, no resampling): on a grid of world axes a riser at an angle
        to them is a staircase of cells, and at the patch's resolution a bilinear look-up between
        them moves where h_F puts the riser by up to a cell, enough to stall the robot on an
        oblique step.
        """
        cached = self._level_cache
        if cached is not None and cached[0] is elevation:
            return cached[1]
        res = PATCH_GRID.resolution_m
        fine = float(elevation.resolution_m)
        heights = np.asarray(elevation.heights_m, dtype=np.float64).T  # rows along x, as the patch
        ox, oy = (float(v) for v in elevation.origin_xy_m)
        margin = self.expansion_margin_cells * res / fine  # the margin is in the patch's cells
        h_f = expansion_layer(heights, fine, self.spec.pulley_radius_m, margin)
        xmin, xmax, ymin, ymax = elevation.extent_xy_m
        xs = xmin + res * np.arange(int(math.floor((xmax - xmin) / res + 1e-9)) + 1)
        ys = ymin + res * np.arange(int(math.floor((ymax - ymin) / res + 1e-9)) + 1)
        coarse = elevation.sample(np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1))
        h_r = np.asarray(smoothed_layer(np.asarray(coarse, dtype=np.float64), self.gridmap_params), dtype=np.float64)
        f_grid = PatchGrid(resolution_m=fine, x_min_m=ox - 0.5 * fine, y_min_m=oy - 0.5 * fine, shape=h_f.shape)
        r_grid = PatchGrid(resolution_m=res, x_min_m=xmin - 0.5 * res, y_min_m=ymin - 0.5 * res, shape=h_r.shape)
        walls = wall_distance_layer(heights, fine, self.spec)  # on h_F's grid: the terrain's own cells
        layers = LevelLayers(np.ascontiguousarray(h_f[None]), GridSampler(f_grid), h_r, GridSampler(r_grid), walls)
        self._level_cache = (elevation, layers)
        return layers

    def plan_on_level(
        self,
        elevation: ElevationMap,
        position_m: tuple[float, float, float],
        yaw_rad: float,
        command: tuple[float, float],
        roll_rad: float,
        pitch_rad: float,
    ) -> GeometricPlan:
        """The plan (base frame, as :meth:`plan`) of a robot at ``position_m`` (body centre), ``yaw_rad``
        on a level, from the level's layers (:meth:`level_layers`) instead of an observation's patch."""
        level = self.level_layers(elevation)
        px, py, pz = (float(p) for p in position_m)
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        value, h_r = level.r_sampler.value, level.h_r

        def height(x: float, y: float) -> float:  # h_R at a base-frame point, relative to the body centre
            return value(h_r, px + c * x - s * y, py + s * x + c * y) - pz

        v, omega = (float(u) for u in command)
        x, y, yaw, z, roll, pitch = self._target_pose(height, v, omega, float(roll_rad), float(pitch_rad))
        frame = self._skeleton_frame(
            level.f_sampler, px + c * x - s * y, py + s * x + c * y, yaw_rad + yaw, z + pz, roll, pitch
        )
        angles, found = self._flipper_angles(level.h_f, np.array(frame).reshape(1, 3, 4, 3), clamp=True)
        if level.wall_distance_m is not None and self._on_level_floor(roll, pitch):
            self._wall_fold.raise_on_level(angles[0], level, px, py, yaw_rad)
        angles = self._on_action_grid(angles)
        plan = GeometricPlan(
            np.array([[x, y]]), np.array([yaw]), np.array([z]), np.array([roll]), np.array([pitch]), angles, found
        )
        self.last_plan = plan
        return plan.single()

    # Internals ---------------------------------------------------------------------------------------
    def _on_action_grid(self, angles_rad: np.ndarray) -> np.ndarray:
        """The nearest angles that a float32 ``absolute`` action expresses exactly (< 1e-7 rad away).

        Why: the env maps an absolute action a to centre + a * half_range from the float32 a, while
        in residual mode it adds the residual to this controller's angles; on this grid both give
        bit-identical targets, so a zero residual reproduces the controller exactly (contacts amplify
        a 1e-7 rad difference to millimetres within a few seconds).
        """
        centre, half = self._centre_rad, self._half_range_rad
        actions = ((angles_rad - centre) / half).astype(np.float32).astype(np.float64)
        return centre + actions * half

    def _on_level_floor(self, target_roll_rad: float, target_pitch_rad: float) -> bool:
        """Whether the wall rule acts: on, and the target roll and pitch within WALL_RULE_MAX_TILT_DEG."""
        limit = self._wall_rule_max_tilt_rad
        return self.wall_clearance_m is not None and abs(target_roll_rad) <= limit and abs(target_pitch_rad) <= limit

    def patch_walls_m(self, heightmap: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """(d, h) of (n, H, W) patches for the wall rule (:func:`crawler_gym.control.walls.patch_walls_m`):
        the body centre's distance to the nearest wall and the corridor's half-width; None: rule off."""
        if self.wall_clearance_m is None:
            return None
        return patch_walls_m(heightmap, self._sample, self.spec, self._wall_fold.reach_m)

    def _plan(self, proprio: np.ndarray, heightmap: np.ndarray) -> GeometricPlan:
        if self._levels is not None:
            return self._plan_on_levels(proprio)
        h_f, h_r = self.layers(heightmap)
        return self.plan_from_layers(
            h_f,
            h_r,
            proprio[:, PROPRIO["command"]],
            proprio[:, PROPRIO["roll"]][:, 0],
            proprio[:, PROPRIO["pitch"]][:, 0],
            *(self.patch_walls_m(heightmap) or (None, None)),
        )

    def _plan_on_levels(self, proprio: np.ndarray) -> GeometricPlan:
        """Plans of a batch whose observation i is the current step of ``self._levels[i]``."""
        n, levels = proprio.shape[0], self._levels
        if n != len(levels):
            raise ValueError(
                f"this controller reads the level maps of {len(levels)} env(s), got a batch of {n} observations"
            )
        command = proprio[:, PROPRIO["command"]].tolist()
        roll, pitch = proprio[:, PROPRIO["roll"]][:, 0].tolist(), proprio[:, PROPRIO["pitch"]][:, 0].tolist()
        plans = [self.plan_on_level(*levels[i].map_view(), command[i], roll[i], pitch[i]) for i in range(n)]
        if n == 1:
            plan = GeometricPlan(**{k: v[None] for k, v in plans[0].__dict__.items()})
        else:
            plan = GeometricPlan(**{k: np.stack([getattr(p, k) for p in plans]) for k in plans[0].__dict__})
        self.last_plan = plan
        return plan

    def _angles_rad(self, proprio: np.ndarray, heightmap: np.ndarray) -> np.ndarray:
        return self._plan(proprio, heightmap).flipper_angles_rad

    def _flipper_actions(self, proprio: np.ndarray, heightmap: np.ndarray, obs: Obs) -> np.ndarray:
        if self.action_mode == "residual":
            # This controller is the env's reference: its residual is zero by definition, and the env
            # computes the angles itself (its own controller's last_plan holds them), so skip the work.
            return np.zeros((proprio.shape[0], 4))
        return super()._flipper_actions(proprio, heightmap, obs)

    def _check_reach_inside_patch(self) -> None:
        """Every checked point lies inside the patch for any pose (so no look-up needs clamping)."""
        x, y = self._joints_xy[0]
        reach = math.hypot(abs(x) + self.spec.flipper_length_m, abs(y)) + MAX_LOOKAHEAD_M + PATCH_GRID.resolution_m
        g = PATCH_GRID
        room = min(
            -g.x_min_m, g.x_min_m + g.shape[0] * g.resolution_m, -g.y_min_m, g.y_min_m + g.shape[1] * g.resolution_m
        )
        if reach > room:
            raise ValueError(f"the flippers reach {reach:.2f} m from the body centre, beyond the patch ({room:.2f} m)")

    def _target_pose(
        self,
        height: Callable[[float, float], float],
        v_mps: float,
        omega_radps: float,
        roll_rad: float,
        pitch_rad: float,
    ) -> tuple[float, float, float, float, float, float]:
        """(x, y, yaw, z, roll, pitch) of the target pose (base frame); ``height(x, y)``: h_R at a base-frame point."""
        cos_pitch = math.cos(pitch_rad)
        # The patch looks ahead at most MAX_LOOKAHEAD_M: a faster command is predicted at that distance.
        limit = MAX_LOOKAHEAD_M / self.horizon_s
        v = min(max(v_mps * cos_pitch, -limit), limit)
        x, y, yaw = next_pose(v, omega_radps * math.cos(roll_rad) * cos_pitch, self.horizon_s)
        d = self.gradient_step_m
        gx = (height(x + d, y) - height(x - d, y)) / (2 * d)
        gy = (height(x, y + d) - height(x, y - d)) / (2 * d)
        cy, sy = math.cos(yaw), math.sin(yaw)
        roll, pitch = roll_pitch_from_gradient(cy * gx + sy * gy, cy * gy - sy * gx)
        z = height(x, y) + self.spec.pulley_radius_m * math.sqrt(1.0 + gx * gx + gy * gy)
        return x, y, yaw, z, 0.0 if self.level_roll else roll, pitch

    def _skeleton_frame(
        self, sampler: GridSampler, x: float, y: float, yaw: float, z: float, roll: float, pitch: float
    ) -> list[float]:
        """36 numbers (3, 4, 3): for u, v (``sampler``'s grid units) and z (m), per flipper, the joint, e1 and e2 terms."""
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation_matrix(yaw, pitch, roll)
        k = sampler.inv_res
        u0, v0 = x * k - sampler.u_offset, y * k - sampler.v_offset
        pairs = tuple(zip(self._joints_xy, self._direction))
        out: list[float] = []
        for (jx, jy), d in pairs:
            out += (u0 + k * (r00 * jx + r01 * jy), k * d * r00, k * r02)
        for (jx, jy), d in pairs:
            out += (v0 + k * (r10 * jx + r11 * jy), k * d * r10, k * r12)
        for (jx, jy), d in pairs:
            out += (z + r20 * jx + r21 * jy, d * r20, r22)
        return out

    def _flipper_angles(
        self, h_f: np.ndarray, frames: np.ndarray, clamp: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """(n, 4) largest touching angle per flipper and (n, 4) whether any candidate touched
        (:func:`crawler_gym.control.skeleton_kernel.largest_touching_angles`)."""
        n = frames.shape[0]
        angles, found = np.empty((n, 4)), np.empty((n, 4), dtype=np.bool_)
        largest_touching_angles(
            np.ascontiguousarray(h_f, dtype=np.float64),
            np.ascontiguousarray(frames, dtype=np.float64),
            self._s_cos,
            self._s_sin,
            self.angles_rad,
            self.contact_tol_m,
            clamp,
            self.interpolate,
            self.spec.flipper_min_rad,
            angles,
            found,
        )
        return angles, found
