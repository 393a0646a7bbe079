"""What a traverse costs, accumulated since reset: the env's cost keys of ``info``.

Everything is sampled once per control step (``dt`` = ``CONTROL_DT_S``) from what the env reads
anyway (:meth:`Simulation.robot_state`, :meth:`Simulation.flipper_wall_contacts` and the
observation's elevation patch), so the physics substeps carry no extra Python work. Each sample
stands for the control period that ends at it; at reset every accumulated cost is 0 (no time has
passed).

Definitions (the units are in the names):

* ``flipper_energy_j``: sum over the four flipper joints of |torque x speed| x dt; the torque is the
  motor's in the period's last substep.
* ``flipper_collisions``: contact *events*, flipper links newly touching a wall box at a sample
  (``max(0, touching now - touching at the previous sample)``).
* ``flipper_wall_contact_s``: contact *time*, dt x the number of periods at whose end at least one
  flipper touches a wall. Not flipper-seconds: two flippers scraping at once are one robot pressed
  against one wall for that long, and the events already count the flippers. A contact that
  begins and ends between two samples is missed by both.
* ``distance_driven_m``: path length of the body centre's (x, y), the sum of the straight chords
  between samples (motion that reverses within one period is not seen).
* Attitude beyond the terrain: the terrain's own roll and pitch under the robot come from the
  least-squares plane z = a + b x + c y through the clean (noise-free) observation patch's cells
  whose centres lie in the body's footprint: pulley to pulley along the heading
  (|x| <= track_length_m / 2) and track edge to track edge across it (|y| <= body_width_m / 2),
  16 x 12 cells of 0.04 m for the default robot, in the yaw-aligned base frame; the flippers are
  left out, as their posture is what the policy chooses. (The patch is the elevation map the env
  samples for the observation anyway, so the fit costs one small matrix product.) The plane's
  PyBullet angles are pitch = -atan(b) and roll = atan(c / sqrt(1 + b^2)), the attitude of a body
  lying flat on it (the controller's ``roll_pitch_from_gradient`` is the same formula). The
  excess is the body's roll (pitch) minus the plane's, wrapped to [-pi, pi]; the keys give its
  largest magnitude and its RMS over the samples. On a slope the plane is the slope and a robot
  lying on it has ~0 excess. On a step edge the plane is the least-squares ramp through the
  edge: for a step of height h at distance e ahead of the centre of a footprint of length L
  (densely sampled) its slope is 1.5 h / L (1 - (2 e / L)^2), i.e. atan(1.5 h / L) = 35 deg for a
  0.30 m edge under the middle of the 0.64 m of cells, while the body itself rests on the edge or
  on its flippers. So the excess there is the attitude the robot took beyond that ramp, not zero
  for a perfect climb: it ranks policies on the same levels and is no absolute measure of comfort.
* ``rms_angular_rate_radps``: RMS over the samples of the norm of the body's angular velocity
  (all three axes; the norm is the same in the world and the body frame).
* ``rms_flipper_jerk_radps3``: RMS over the four flippers and the samples of the third difference
  of the *measured* joint angles over dt^3 (rad/s^3), the jerk of the sampled trajectory.
  Measured, not the targets: an absolute-mode target may jump by the whole joint range in one
  step, which the speed-limited drive never follows, so the targets' jerk would score the command
  rather than the motion the gearbox makes. Angles, not the measured speeds: the position loop
  reaches each new target within a fraction of the period and stops, so the speed at the
  period's end is a sample of a pulse (measured: a 0.4 rad wave at 0.25 Hz, tracked in full,
  peaked there at 0.24 of its 0.63 rad/s), while the angles integrate that pulse. Before the
  first step the earlier angles are taken equal to the angles at reset (the robot has settled at
  rest), so starting a flipper from rest counts.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from crawler_gym.contract import PATCH_GRID, PatchGrid
from crawler_gym.robot.spec import RobotSpec


class FootprintPlane:
    """The terrain's (roll, pitch) under a robot: the least-squares plane of the observation patch
    over the body's footprint."""

    def __init__(self, spec: RobotSpec, grid: PatchGrid = PATCH_GRID) -> None:
        cells = grid.cell_centres_base()
        xs, ys = cells[:, 0, 0], cells[0, :, 1]
        rows = np.flatnonzero(np.abs(xs) <= spec.track_length_m / 2)
        columns = np.flatnonzero(np.abs(ys) <= spec.body_width_m / 2)
        # Cells on the patch's border could hide terrain beyond it: the footprint must lie inside.
        inside = len(rows) >= 2 and len(columns) >= 2 and 0 < rows[0] and rows[-1] < len(xs) - 1
        if not (inside and 0 < columns[0] and columns[-1] < len(ys) - 1):
            raise ValueError(
                f"the body's footprint ({spec.track_length_m:.3f} x {spec.body_width_m:.3f} m) does not fit inside "
                f"the observation patch {grid}"
            )
        self.rows = slice(int(rows[0]), int(rows[-1]) + 1)
        self.columns = slice(int(columns[0]), int(columns[-1]) + 1)
        x, y = np.meshgrid(xs[self.rows], ys[self.columns], indexing="ij")  # the patch's order, row i = x
        design = np.stack([np.ones(x.size), x.ravel(), y.ravel()], axis=1)
        # The cells are fixed in the base frame, so the fit is one constant (2, cells) matrix applied
        # to their heights: its rows give the slopes b (forward) and c (left).
        self._slopes = np.linalg.pinv(design)[1:]
        # The footprint's cells as flat indices of the patch: one take, then NumPy's dot of float64s
        # (the same BLAS product the matrix product of the slice ran, without its casting loop).
        self._cells = np.arange(grid.shape[0] * grid.shape[1]).reshape(grid.shape)[self.rows, self.columns].ravel()

    def roll_pitch_rad(self, heightmap: np.ndarray) -> tuple[float, float]:
        """(roll, pitch) of the plane through ``heightmap``'s footprint cells (a (64, 48) patch)."""
        forward, left = np.dot(self._slopes, heightmap.take(self._cells).astype(np.float64)).tolist()
        return math.atan(left / math.sqrt(1.0 + forward * forward)), -math.atan(forward)


def _wrapped(angle_rad: float) -> float:
    return math.remainder(angle_rad, math.tau)


class EpisodeCosts:
    """The cost keys of ``info`` since reset: :meth:`reset` once the reset's observation is made,
    then each control step :meth:`update` with the new state and :meth:`add_attitude` once that
    state's observation is made."""

    def __init__(self, spec: RobotSpec, dt_s: float) -> None:
        self.dt_s = float(dt_s)
        self.footprint = FootprintPlane(spec)

    def reset(self, state: Any, heightmap: np.ndarray) -> None:
        self._steps = 0
        self.flipper_energy_j = 0.0
        self.flipper_collisions = 0
        self._touching_walls = 0
        self._wall_contact_periods = 0  # counted, not summed in seconds: no rounding drift over an episode
        self.distance_driven_m = 0.0
        self._xy = (float(state.position_m[0]), float(state.position_m[1]))
        self._rate_sq = 0.0
        angles = state.flipper_angles_rad.tolist()
        self._angles = (angles, angles, angles)  # the last three samples, newest first
        self._jerk_sq = 0.0
        self.terrain_roll_rad, self.terrain_pitch_rad = self.footprint.roll_pitch_rad(heightmap)
        self._attitude_samples = 0
        self._max_roll = self._max_pitch = self._roll_sq = self._pitch_sq = 0.0

    def update(self, state: Any, touching_walls: int) -> int:
        """Add the control period that ends at ``state``; returns the wall contacts begun in it."""
        # Plain floats throughout: a handful of values, where each NumPy call costs more than the
        # arithmetic (the env runs this every control step).
        dt = self.dt_s
        self._steps += 1
        t0, t1, t2, t3 = state.flipper_torques_nm.tolist()
        w0, w1, w2, w3 = state.flipper_speeds_radps.tolist()
        self.flipper_energy_j += (abs(t0 * w0) + abs(t1 * w1) + abs(t2 * w2) + abs(t3 * w3)) * dt

        new_contacts = max(0, touching_walls - self._touching_walls)
        self._touching_walls = touching_walls
        self.flipper_collisions += new_contacts
        if touching_walls > 0:
            self._wall_contact_periods += 1

        x, y, _ = state.position_m.tolist()
        self.distance_driven_m += math.hypot(x - self._xy[0], y - self._xy[1])
        self._xy = (x, y)

        wx, wy, wz = state.angular_velocity_radps.tolist()
        self._rate_sq += wx * wx + wy * wy + wz * wz

        angles = state.flipper_angles_rad.tolist()
        a1, a2, a3 = self._angles
        scale = 1.0 / (dt * dt * dt)
        for now, one, two, three in zip(angles, a1, a2, a3):
            jerk = (now - 3.0 * one + 3.0 * two - three) * scale
            self._jerk_sq += jerk * jerk
        self._angles = (angles, a1, a2)
        return new_contacts

    def add_attitude(self, state: Any, heightmap: np.ndarray) -> None:
        """Add the attitude beyond the terrain at ``state``, from the clean patch observed there."""
        self.terrain_roll_rad, self.terrain_pitch_rad = self.footprint.roll_pitch_rad(heightmap)
        roll = abs(_wrapped(state.roll_rad - self.terrain_roll_rad))
        pitch = abs(_wrapped(state.pitch_rad - self.terrain_pitch_rad))
        self._attitude_samples += 1
        self._max_roll, self._max_pitch = max(self._max_roll, roll), max(self._max_pitch, pitch)
        self._roll_sq += roll * roll
        self._pitch_sq += pitch * pitch

    @property
    def flipper_wall_contact_s(self) -> float:
        return self._wall_contact_periods * self.dt_s

    @staticmethod
    def _rms(sum_of_squares: float, samples: int) -> float:
        return math.sqrt(sum_of_squares / samples) if samples else 0.0

    def attitude_info(self) -> dict[str, float]:
        """The attitude, rate and jerk keys, in the contract's order."""
        return {
            "terrain_roll_rad": self.terrain_roll_rad,
            "terrain_pitch_rad": self.terrain_pitch_rad,
            "max_abs_roll_over_terrain_rad": self._max_roll,
            "rms_roll_over_terrain_rad": self._rms(self._roll_sq, self._attitude_samples),
            "max_abs_pitch_over_terrain_rad": self._max_pitch,
            "rms_pitch_over_terrain_rad": self._rms(self._pitch_sq, self._attitude_samples),
            "rms_angular_rate_radps": self._rms(self._rate_sq, self._steps),
            "rms_flipper_jerk_radps3": self._rms(self._jerk_sq, self._steps * len(self._angles[0])),
        }
