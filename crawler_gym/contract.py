"""The public contract of crawler_gym: the names a user, a policy or an evaluator may rely on.

Every package (envs, control, terrain, evaluation, the CLIs) reads them from here and none restates
them. This module imports nothing but numpy, so it sits above all of them.

* The env table (:data:`ENV_TABLE`, :data:`ENV_IDS`): id, class name, terrain family, time limit.
* Level-seed splits (:data:`SPLIT_RANGES`, :data:`SPLITS`): disjoint seed ranges, so no test level
  can appear in training.
* Actions: :data:`ACTION_MODES`, :data:`CONTROL_MODES`, the control period :data:`CONTROL_DT_S` and
  the residual scale's default :data:`DEFAULT_RESIDUAL_SCALE`.
* ``info``: the keys every reset and step returns (:data:`INFO_FIELDS`, :data:`INFO_KEYS`), the
  subset the evaluator needs from any env (:data:`REQUIRED_INFO_KEYS`) and the values of
  ``info["termination_reason"]`` (:data:`TERMINATION_REASONS`).
* The built-in policies of :func:`crawler_gym.control.make_policy` (:data:`POLICY_NAMES`) and
  those of them that read the level map (:data:`LEVEL_MAP_POLICIES`).
* What a policy sees. An agent (a learned policy, anything the evaluator scores) sees the
  observation only. The paper's controller plans on a map of the terrain around the robot with the
  robot localised in it, so the policies of :data:`LEVEL_MAP_POLICIES` built by ``make_policy(name,
  env)`` also read the env's level map, passed to them as the explicit argument ``level_map`` (a
  :class:`crawler_gym.control.LevelMap`, from ``env.unwrapped.level_map()``: the level's elevation map,
  with the observation's height noise, and the robot's body-centre position and yaw at the current
  step). In the residual action mode the reference that ``make_policy`` gives a policy reads it
  too, and the env's own reference reads the same map without the noise. Built with
  ``level_map=None`` they too need only an observation and a RobotSpec.
* The observation layout, shared by the envs that build observations and the policies that read
  them:

  * ``obs["proprio"]``: float32 vector, fields in :data:`PROPRIO_FIELDS` order (slices in :data:`PROPRIO`).
  * ``obs["heightmap"]``: float32 (64, 48) patch in the paper's base frame (eq. (1): origin below the
    robot's centre, x along the heading, y left, rotated by yaw only), values = terrain height minus
    the body centre's height (m). Row i is x, column j is y; see :class:`PatchGrid`.

  The patch is as large as the reference controller needs to compute both grid-map layers from the
  observation alone (``GeometricController()`` without a level map; given one it reads the level's
  layers instead, computed once per level): the robot with its flippers level spans x in [-0.60, 0.60] m, the next-pose
  look-ahead adds up to 0.2 m in front, and the smoothed layer's filter chain needs about 1.1 m of
  margin in x and 0.9 m in y around the points where it is evaluated. Hence x in [-1.20, 1.36) m and
  y in [-0.96, 0.96) m at the paper's resolution of 0.04 m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EnvEntry:
    """One registered env: its id, the class ``crawler_gym.envs.registered`` makes for it, its
    terrain family, its time limit (Gymnasium's ``max_episode_steps``) and a one-line description."""

    env_id: str
    class_name: str
    family: str
    max_episode_steps: int
    description: str


ENV_TABLE: tuple[EnvEntry, ...] = (
    EnvEntry(
        "CrawlerStep-v0",
        "CrawlerStepEnv",
        "step",
        800,
        "one step up or down (0.05-0.40 m) approached at 0-75 deg from its normal (the paper's tasks a, d).",
    ),
    EnvEntry(
        "CrawlerRandomSteps-v0",
        "CrawlerRandomStepsEnv",
        "random_steps",
        800,
        "a field of blocks of random heights (0-0.30 m) and sizes (the paper's task a).",
    ),
    EnvEntry(
        "CrawlerSlope-v0",
        "CrawlerSlopeEnv",
        "slope",
        800,
        "an incline of 0-35 deg approached from head-on to fully sideways (the paper's task c).",
    ),
    EnvEntry(
        "CrawlerStairs-v0",
        "CrawlerStairsEnv",
        "stairs",
        1000,
        "a flight of 2-8 stairs, rise 0.10-0.22 m, run 0.25-0.50 m, up or down.",
    ),
    EnvEntry(
        "CrawlerCorridor-v0",
        "CrawlerCorridorEnv",
        "corridor",
        1000,
        "a narrow corridor with 0-3 turns of 30-90 deg, the robot turning close to its walls (task b).",
    ),
    EnvEntry(
        "CrawlerMixed-v0",
        "CrawlerMixedEnv",
        "mixed",
        1000,
        "every family, sampled by `proportions`: the curriculum and leaderboard env.",
    ),
)
ENV_IDS: tuple[str, ...] = tuple(entry.env_id for entry in ENV_TABLE)

# Level seeds of each split: [low, high). A level is a pure function of its seed, so disjoint
# ranges keep every test level out of training (Procgen / MetaDrive style).
SPLIT_RANGES: dict[str, tuple[int, int]] = {
    "train": (0, 2**30),
    "validation": (2**30, 2**31),
    "test": (2**31, 2**32),
}
SPLITS: tuple[str, ...] = tuple(SPLIT_RANGES)

ACTION_MODES: tuple[str, ...] = ("absolute", "delta", "residual")
CONTROL_MODES: tuple[str, ...] = ("flippers", "full")  # the policy sets the flippers, or also (v, omega)
CONTROL_DT_S = 0.05  # the control period: 20 Hz, as FTR-Bench; render_fps and GIFs follow it
# A residual of 1 adds this fraction of the half joint range to the reference controller's angle.
DEFAULT_RESIDUAL_SCALE = 0.25

# Every key of the env's info (reset and step), in the order the env writes them, with its meaning.
INFO_FIELDS: tuple[tuple[str, str], ...] = (
    ("success", "bool: the robot reached the goal"),
    ("termination_reason", "one of TERMINATION_REASONS (None while the episode runs or when truncated)"),
    ("progress", "fraction of the course done, in [0, 1]"),
    ("roll_rad", "body roll, + left side up"),
    ("pitch_rad", "body pitch, + nose down"),
    ("flipper_collisions", "flipper-wall contact events since reset: flippers newly touching a wall at a control step"),
    ("reward_terms", "dict of signed reward terms of this step; they sum to the reward"),
    ("terrain", "the level: its family (key 'family') and its terrain parameters"),
    ("level_seed", "the level's seed (its split follows from SPLIT_RANGES)"),
    ("difficulty", "the episode's difficulty in [0, 1]"),
    ("base_position_m", "(x, y, z) of the body centre, world frame"),
    ("yaw_rad", "heading, world frame"),
    ("command", "the task's (v m/s, omega rad/s) at this step"),
    ("flipper_targets_rad", "the four flipper joint targets, FL FR RL RR"),
    ("time_s", "simulated seconds since reset"),
    (
        "time_budget_s",
        "None, or the level's time budget with time_budget_factor: factor x course length / commanded speed, s",
    ),
    (
        "stall_time_s",
        "seconds since reset in spells of >= 2 s without 5 cm of new course progress (envs/termination.py)",
    ),
    ("flipper_energy_j", "mechanical energy of the four flipper drives since reset, J"),
    # The costs of the traverse since reset, sampled once a control step; definitions in envs/costs.py.
    (
        "flipper_wall_contact_s",
        "flipper-wall contact time since reset, s: control periods ending with a flipper on a wall x dt",
    ),
    ("distance_driven_m", "path length of the body centre's (x, y) since reset, m"),
    ("progress_m", "course progress, m: arc length of the robot's projection on the course, clipped to it"),
    (
        "terrain_roll_rad",
        "roll of the terrain under the robot: least-squares plane of its heights over the body's footprint",
    ),
    ("terrain_pitch_rad", "pitch of that plane, + = its surface drops ahead (the body's convention)"),
    ("max_abs_roll_over_terrain_rad", "largest abs(roll_rad - terrain_roll_rad) since reset"),
    ("rms_roll_over_terrain_rad", "RMS of roll_rad - terrain_roll_rad over the control steps since reset"),
    ("max_abs_pitch_over_terrain_rad", "largest abs(pitch_rad - terrain_pitch_rad) since reset"),
    ("rms_pitch_over_terrain_rad", "RMS of pitch_rad - terrain_pitch_rad over the control steps since reset"),
    (
        "rms_angular_rate_radps",
        "RMS of the norm of the body's angular velocity over the control steps since reset, rad/s",
    ),
    ("rms_flipper_jerk_radps3", "RMS of the measured flipper angles' third difference / dt^3 since reset, rad/s^3"),
    ("robot_dynamics", "None, or the episode's domain-randomised parameters (name -> value, envs/randomization.py)"),
)
INFO_KEYS: tuple[str, ...] = tuple(name for name, _ in INFO_FIELDS)
# What the evaluator reads from any env it scores (a third-party one too); the rest is optional.
REQUIRED_INFO_KEYS: tuple[str, ...] = (
    "success",
    "termination_reason",
    "progress",
    "roll_rad",
    "pitch_rad",
    "flipper_collisions",
)
# info["termination_reason"]: None (running, or truncated by the time limit or budget) or why it terminated.
TERMINATION_REASONS: tuple[str | None, ...] = (None, "goal", "tipped_over", "stuck", "out_of_bounds", "physics_error")

POLICY_NAMES: tuple[str, ...] = (
    "geometric",
    "fixed",
    "synced",
    "random",
    "residual-random",
)  # crawler_gym.control.make_policy
# The built-in policies that read the env's level map (make_policy passes it as level_map); agents do not.
LEVEL_MAP_POLICIES: tuple[str, ...] = ("geometric", "synced", "residual-random")

PROPRIO_FIELDS: tuple[tuple[str, int, str], ...] = (
    ("roll", 1, "rad"),
    ("pitch", 1, "rad"),
    ("angular_velocity_base", 3, "rad/s, base frame (x forward, y left, z up)"),
    ("linear_velocity_base", 3, "m/s, base frame"),
    ("flipper_angles", 4, "rad, FL FR RL RR, 0 level, + tip up"),
    ("flipper_speeds", 4, "rad/s"),
    ("command", 2, "commanded forward speed (m/s) and yaw rate (rad/s)"),
)


def _slices() -> dict[str, slice]:
    out, start = {}, 0
    for name, size, _ in PROPRIO_FIELDS:
        out[name] = slice(start, start + size)
        start += size
    return out


PROPRIO: dict[str, slice] = _slices()
PROPRIO_SIZE = sum(n for _, n, _ in PROPRIO_FIELDS)
HEIGHTMAP_CLIP_M = 3.0


@dataclass(frozen=True)
class PatchGrid:
    """Cell centres of the elevation patch in the base frame; row i = x, column j = y."""

    resolution_m: float = 0.04
    x_min_m: float = -1.20
    y_min_m: float = -0.96
    shape: tuple[int, int] = (64, 48)

    def cell_centres_base(self) -> np.ndarray:
        """(H, W, 2) base-frame x, y of every cell centre."""
        xs = self.x_min_m + (np.arange(self.shape[0]) + 0.5) * self.resolution_m
        ys = self.y_min_m + (np.arange(self.shape[1]) + 0.5) * self.resolution_m
        return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)


PATCH_GRID = PatchGrid()
