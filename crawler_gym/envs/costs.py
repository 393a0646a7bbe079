"""What a traverse costs, accumulated since reset: the env's cost keys of ``info``.

Everything is sampled once per control step (``dt`` = ``CONTROL_DT_S``) from the state the env
reads anyway (:meth:`Simulation.robot_state` and :meth:`Simulation.flipper_wall_contacts`), so the
physics substeps carry no extra Python work. Each sample stands for the control period that ends
at it; at reset every accumulated cost is 0 (no time has passed).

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
  least-squares plane z = a + b x + c y through the elevation map sampled on a 5 x 3 grid over the
  main tracks' footprint (pulley to pulley along the heading, x = +-track_length_m / 2; between
  the two track centre lines across it, y = +-track_centre_y_m; the flippers left out, as their
  posture is what the policy chooses), in the yaw-aligned frame of the body centre. The plane's
  PyBullet angles are pitch = -atan(b) and roll = atan(c / sqrt(1 + b^2)) (the attitude a body
  resting flat on it would have; the controller's ``roll_pitch_from_gradient`` is the same
  formula). The excess is the body's roll (pitch) minus the plane's, wrapped to (-pi, pi]; the
  keys give its largest magnitude and its RMS over the samples. On a slope the plane is the slope
  and a robot lying on it has ~0 excess (while it climbs on sideways, the plane follows the
  incline once the track centre lines are on it, a little after the body's outer edge). On a step
  edge the plane is the least-squares ramp through the edge: a step of height h anywhere within a
  quarter of the footprint's length L from its centre tilts it by atan(1.2 h / L) (the samples at
  +-L/4 and +-L/2 set the slope; 30 deg for a 0.30 m step under the 0.61 m tracks), while the body
  itself rests on the edge or on its flippers. So the excess there is the attitude the robot took
  beyond that ramp, not zero for a perfect climb: it ranks policies on the same levels and is no
  absolute measure of comfort.
* ``rms_angular_rate_radps``: RMS over the samples of the norm of the body's angular velocity
  (all three axes; the norm is the same in the world and the body frame).
* ``rms_flipper_jerk_radps3``: RMS over the four flippers and the samples of the third difference
  of the *measured* joint angles over dt^3 (rad/s^3), the jerk of the sampled trajectory.
  Measured, not the targets: an absolute-mode target may jump by the whole joint range in one
  step, which the speed-limited drive never follows, so the targets' jerk would score the command
  rather than the motion the gearbox makes. Angles, not the measured speeds: the position loop
  reaches each new target within a fraction of the period and stops, so the speed at the
  period's end is a sample of a pulse (measured: a 0.4 rad wave at 0.25 Hz, tracked in full,
  peaked there at 0.24 of its 0.63 rad/s), while the angles integrate that pulse. Before the first step
  the earlier angles are taken equal to the angles at reset (the robot has settled at rest), so
  starting a flipper from rest counts.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from crawler_gym.robot.spec import RobotSpec

FOOTPRINT_SAMPLES_X = 5  # along the heading: both pulleys, their midpoints and the centre
FOOTPRINT_SAMPLES_Y = 3  # across: the two track centre lines and the body's centre line


class FootprintPlane:
    """The terrain's (roll, pitch) under a robot: the least-squares plane over its tracks' footprint."""

    def __init__(self, spec: RobotSpec) -> None:
        self.xs_m = np.linspace(-spec.track_length_m / 2, spec.track_length_m / 2, FOOTPRINT_SAMPLES_X)
        self.ys_m = np.linspace(-spec.track_centre_y_m, spec.track_centre_y_m, FOOTPRINT_SAMPLES_Y)
        x, y = np.meshgrid(self.xs_m, self.ys_m, indexing="ij")  # the order of sample_rotated_grid's result
        design = np.stack([np.ones(x.size), x.ravel(), y.ravel()], axis=1)
        # The points are fixed in the yaw-aligned frame, so the fit is one constant (2, N) matrix
        # applied to the sampled heights: rows give the slopes b (forward) and c (left).
        self._slopes = np.linalg.pinv(design)[1:]

    def roll_pitch_rad(self, elevation: Any, centre_xy_m: np.ndarray, yaw_rad: float) -> tuple[float, float]:
        heights = elevation.sample_rotated_grid(centre_xy_m, yaw_rad, self.xs_m, self.ys_m).ravel()
        forward, left = (float(g) for g in self._slopes @ heights.astype(np.float64))
        return math.atan(left / math.sqrt(1.0 + forward * forward)), -math.atan(forward)


def _wrapped(angle_rad: float) -> float:
    return math.remainder(angle_rad, math.tau)


class EpisodeCosts:
    """The cost keys of ``info`` since reset; :meth:`update` once per control step."""

    def __init__(self, spec: RobotSpec, dt_s: float) -> None:
        self.dt_s = float(dt_s)
        self.footprint = FootprintPlane(spec)

    def reset(self, state: Any, elevation: Any) -> None:
        self._samples = 0
        self.flipper_energy_j = 0.0
        self.flipper_collisions = 0
        self._touching_walls = 0
        self._wall_contact_periods = 0  # counted, not summed in seconds: no rounding drift over an episode
        self.distance_driven_m = 0.0
        self._xy = (float(state.position_m[0]), float(state.position_m[1]))
        self._observe_terrain(state, elevation)
        self._max_roll = self._max_pitch = self._roll_sq = self._pitch_sq = 0.0
        self._rate_sq = 0.0
        angles = np.asarray(state.flipper_angles_rad, dtype=np.float64)
        self._angles = (angles, angles, angles)  # the last three samples, newest first
        self._jerk_sq = 0.0

    def update(self, state: Any, elevation: Any, touching_walls: int) -> int:
        """Add the control period that ends at ``state``; returns the wall contacts begun in it."""
        dt = self.dt_s
        self._samples += 1
        self.flipper_energy_j += float(np.abs(state.flipper_torques_nm * state.flipper_speeds_radps).sum()) * dt

        new_contacts = max(0, touching_walls - self._touching_walls)
        self._touching_walls = touching_walls
        self.flipper_collisions += new_contacts
        if touching_walls > 0:
            self._wall_contact_periods += 1

        x, y = float(state.position_m[0]), float(state.position_m[1])
        self.distance_driven_m += math.hypot(x - self._xy[0], y - self._xy[1])
        self._xy = (x, y)

        self._observe_terrain(state, elevation)
        roll = abs(_wrapped(state.roll_rad - self.terrain_roll_rad))
        pitch = abs(_wrapped(state.pitch_rad - self.terrain_pitch_rad))
        self._max_roll, self._max_pitch = max(self._max_roll, roll), max(self._max_pitch, pitch)
        self._roll_sq += roll * roll
        self._pitch_sq += pitch * pitch

        wx, wy, wz = (float(w) for w in state.angular_velocity_radps)
        self._rate_sq += wx * wx + wy * wy + wz * wz

        angles = np.asarray(state.flipper_angles_rad, dtype=np.float64)
        a1, a2, a3 = self._angles
        jerk = (angles - 3.0 * a1 + 3.0 * a2 - a3) * (1.0 / (dt * dt * dt))
        self._jerk_sq += float(jerk @ jerk)
        self._angles = (angles, a1, a2)
        return new_contacts

    @property
    def flipper_wall_contact_s(self) -> float:
        return self._wall_contact_periods * self.dt_s

    def _observe_terrain(self, state: Any, elevation: Any) -> None:
        self.terrain_roll_rad, self.terrain_pitch_rad = self.footprint.roll_pitch_rad(
            elevation, state.position_m, float(state.yaw_rad)
        )

    def _rms(self, sum_of_squares: float, per_sample: int = 1) -> float:
        return math.sqrt(sum_of_squares / (self._samples * per_sample)) if self._samples else 0.0

    def attitude_info(self) -> dict[str, float]:
        """The attitude keys, in the contract's order."""
        return {
            "terrain_roll_rad": self.terrain_roll_rad,
            "terrain_pitch_rad": self.terrain_pitch_rad,
            "max_abs_roll_over_terrain_rad": self._max_roll,
            "rms_roll_over_terrain_rad": self._rms(self._roll_sq),
            "max_abs_pitch_over_terrain_rad": self._max_pitch,
            "rms_pitch_over_terrain_rad": self._rms(self._pitch_sq),
            "rms_angular_rate_radps": self._rms(self._rate_sq),
            "rms_flipper_jerk_radps3": self._rms(self._jerk_sq, per_sample=len(self._angles[0])),
        }
