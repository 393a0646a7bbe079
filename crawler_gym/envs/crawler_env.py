"""CrawlerEnv: the one environment class; the registered ids differ only in their terrain family.

Data flow of a step: action -> (validate, clip) -> flipper targets and (v, omega) -> Simulation
(substeps with belt traction) -> robot state -> terrain progress, reward terms, termination ->
observation (proprioception + elevation patch in the base frame).
"""

from __future__ import annotations

import copy
import inspect
import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from crawler_gym.contract import (
    ACTION_MODES,
    CONTROL_DT_S,
    CONTROL_MODES,
    DEFAULT_RESIDUAL_SCALE,
    HEIGHTMAP_CLIP_M,
    PROPRIO_SIZE,
    SPLITS,
    PatchGrid,
)
from crawler_gym.envs import validation as check
from crawler_gym.envs.actions import ActionMapper
from crawler_gym.envs.command import PathFollower
from crawler_gym.envs.costs import EpisodeCosts
from crawler_gym.envs.episode_guard import BEFORE_FIRST_RESET, reset_needed
from crawler_gym.envs.observation import PROPRIO_HIGH, observation_space
from crawler_gym.envs.randomization import DomainRandomization
from crawler_gym.envs.reward import RewardWeights, reward_terms, zero_terms
from crawler_gym.envs.termination import (
    StuckDetector,
    TerminationParams,
    out_of_bounds,
    physics_broken,
    tilt_rad,
    time_budget_s,
)
from crawler_gym.floats import clip
from crawler_gym.robot.drive import YawRateLoop, heading_rate_radps
from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec

SETTLE_TIME_S = 0.25  # let the robot come to rest on its tracks before the first observation
MAP_NOISE_STREAM = 0x6D6170  # seeds the map's noise with the level seed (see CrawlerEnv.level_map)
_PROPRIO_BOUNDS = [(-high, high) for high in PROPRIO_HIGH.astype(np.float64).tolist()]  # as floats, for the step


class CrawlerEnv(gym.Env, EzPickle):
    """Base class; see the concrete envs in :mod:`crawler_gym.envs.registered` for their specs."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": round(1.0 / CONTROL_DT_S)}
    family: str = "step"

    def __init__(
        self,
        difficulty: float | None = None,
        split: str = "train",
        terrain: dict[str, Any] | None = None,
        action_mode: str = "absolute",
        control: str = "flippers",
        render_mode: str | None = None,
        *,
        speed_range_mps: tuple[float, float] = (0.2, 0.4),
        yaw_rate_loop: bool | None = None,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
        heightmap_noise_m: float = 0.0,
        proprio_noise_std: float = 0.0,
        # The reward and termination defaults live in their dataclasses; the env only passes them on.
        progress_weight: float = RewardWeights.progress_weight,
        tilt_weight: float = RewardWeights.tilt_weight,
        roll_threshold_deg: float = RewardWeights.roll_threshold_deg,
        pitch_threshold_deg: float = RewardWeights.pitch_threshold_deg,
        angular_speed_weight: float = RewardWeights.angular_speed_weight,
        effort_weight: float = RewardWeights.effort_weight,
        jerk_weight: float = RewardWeights.jerk_weight,
        collision_weight: float = RewardWeights.collision_weight,
        goal_bonus: float = RewardWeights.goal_bonus,
        tip_over_penalty: float = RewardWeights.tip_over_penalty,
        tip_over_deg: float = TerminationParams.tip_over_deg,
        stuck_time_s: float | None = TerminationParams.stuck_time_s,
        time_budget_factor: float | None = None,
        robot_spec: RobotSpec = DEFAULT_SPEC,
        domain_randomization: str | dict[str, tuple[float, float]] | None = None,
        render_size: tuple[int, int] = (480, 360),
        **unknown: Any,
    ) -> None:
        given = dict(locals())  # the arguments as passed, before any other local exists
        if unknown:
            allowed = [n for n in inspect.signature(CrawlerEnv.__init__).parameters if n not in ("self", "unknown")]
            raise TypeError(f"unknown argument(s) {sorted(unknown)} for {type(self).__name__}; allowed: {allowed}")
        EzPickle.__init__(
            self,
            difficulty,
            split,
            terrain,
            action_mode,
            control,
            render_mode,
            speed_range_mps=speed_range_mps,
            yaw_rate_loop=yaw_rate_loop,
            residual_scale=residual_scale,
            heightmap_noise_m=heightmap_noise_m,
            proprio_noise_std=proprio_noise_std,
            progress_weight=progress_weight,
            tilt_weight=tilt_weight,
            roll_threshold_deg=roll_threshold_deg,
            pitch_threshold_deg=pitch_threshold_deg,
            angular_speed_weight=angular_speed_weight,
            effort_weight=effort_weight,
            jerk_weight=jerk_weight,
            collision_weight=collision_weight,
            goal_bonus=goal_bonus,
            tip_over_penalty=tip_over_penalty,
            tip_over_deg=tip_over_deg,
            stuck_time_s=stuck_time_s,
            time_budget_factor=time_budget_factor,
            robot_spec=robot_spec,
            domain_randomization=domain_randomization,
            render_size=render_size,
        )
        self.robot_spec = check.robot_spec(robot_spec)
        self.randomization = DomainRandomization.from_config(domain_randomization, self.robot_spec)
        self._robot_dynamics: dict[str, float] | None = None
        self.difficulty = check.difficulty("difficulty", difficulty)
        self.split = check.choice("split", split, SPLITS)
        self.terrain_overrides = check.terrain_overrides("terrain", terrain)
        self._check_terrain_overrides()
        self.render_mode = check.choice("render_mode", render_mode, [*self.metadata["render_modes"], None])
        from crawler_gym.sim.display import gui_display_available, require_gui_display

        if render_mode == "human":
            require_gui_display()  # fail here, not at the first reset
        # The class lists every mode (gym.make reads it); an env lists the modes it can render here,
        # as Gymnasium's check_env makes each listed one: without a display, "human" cannot open a window.
        if not gui_display_available():
            self.metadata = {
                **self.metadata,
                "render_modes": [m for m in self.metadata["render_modes"] if m != "human"],
            }
        self.speed_range_mps = check.speed_range(speed_range_mps, robot_spec)
        self.heightmap_noise_m = check.real("heightmap_noise_m", heightmap_noise_m, 0.0)
        self.proprio_noise_std = check.real("proprio_noise_std", proprio_noise_std, 0.0)
        self.weights = RewardWeights(**check.reward_weights(given))
        self.termination = TerminationParams(**check.termination(tip_over_deg, stuck_time_s))
        # The level's own time limit (truncation), a multiple of its nominal time; None: only TimeLimit's.
        self.time_budget_factor = check.time_budget_factor(time_budget_factor)
        self.action_mode = check.choice("action_mode", action_mode, ACTION_MODES)
        self.control = check.choice("control", control, CONTROL_MODES)
        residual_scale = check.real("residual_scale", residual_scale, 0.0, 2.0, low_open=True)
        self.actions = ActionMapper(robot_spec, action_mode, control, CONTROL_DT_S, residual_scale)
        self.render_size = check.render_size(render_size)

        self.grid = PatchGrid()
        cells = self.grid.cell_centres_base()
        self._patch_xs, self._patch_ys = cells[:, 0, 0].copy(), cells[0, :, 1].copy()  # contiguous, for the kernel
        self._raw_heights = np.empty(self.grid.shape, np.float32)
        self.observation_space = observation_space(self.grid)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.actions.size,), dtype=np.float32)
        self._follower = PathFollower()
        # The drive's inner loop on the measured yaw rate: on for the task's command; an agent that
        # drives itself (control='full') commands the belts' no-slip rate unless it asks for the loop.
        use_loop = check.optional_bool("yaw_rate_loop", yaw_rate_loop)
        if use_loop is None:
            use_loop = self.control == "flippers"
        self._yaw_loop = YawRateLoop(robot_spec, CONTROL_DT_S) if use_loop else None
        self._stuck = StuckDetector(self.termination)
        self._sim: Any = None
        self._reference: Any = (
            None  # reference_controller(robot_spec, its true level map), built on first use in residual mode
        )
        self.terrain: Any = None
        self._costs = EpisodeCosts(self.robot_spec, CONTROL_DT_S)
        self._refused_step: str | None = BEFORE_FIRST_RESET  # why step() must wait for a reset; None in an episode

    # Gymnasium API ------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        from crawler_gym.terrain import generate_terrain, sample_level_seed

        # Checked before anything changes: a reset refused for its arguments leaves the env as it was.
        options = check.reset_options(options, self.split)
        # A level refused for its terrain options (known only once generated) changes nothing either:
        # the generator is put back, so the next reset draws what it would have drawn without this one.
        previous_rng = (copy.deepcopy(self._np_random), self._np_random_seed)
        try:
            super().reset(seed=check.seed(seed))
            difficulty = options.get("difficulty", self.difficulty)
            if difficulty is None:
                difficulty = float(self.np_random.uniform(0.0, 1.0))
            level_seed = options.get("level_seed")
            if level_seed is None:
                level_seed = sample_level_seed(self.split, self.np_random)
            overrides = {**self.terrain_overrides, **options["terrain"]}
            terrain = generate_terrain(
                self.family,
                np.random.default_rng(int(level_seed)),
                difficulty=difficulty,
                overrides=overrides,
                spec=self.robot_spec,
                level_seed=int(level_seed),
            )
        except Exception:
            self._np_random, self._np_random_seed = previous_rng
            raise
        self._refused_step = "the last reset() raised an error"  # until this one has finished
        self.terrain = terrain
        self._episode_difficulty = float(difficulty)
        self._course_length_m = self.terrain.course_length_m
        self._terrain_info = {"family": self.terrain.family, **self.terrain.params}  # info's, copied each step
        self._level_seed = int(self.terrain.level_seed)

        sim = self._simulation()
        if self.randomization is not None:  # off: np_random draws nothing here
            dynamics, self._robot_dynamics = self.randomization.sample(self.np_random)
            sim.set_robot_dynamics(dynamics)  # acts from the world built by load_terrain
        sim.load_terrain(self.terrain.boxes, self.terrain.is_wall)
        start_xy = np.asarray(self.terrain.start_xy_m, dtype=np.float64)
        body_z = self.terrain.start_ground_z_m + self.robot_spec.pulley_radius_m + 0.005
        self._targets = [0.0, 0.0, 0.0, 0.0]  # floats: a step's arithmetic on four values costs less than NumPy's calls
        sim.reset_robot((start_xy[0], start_xy[1], body_z), self.terrain.start_yaw_rad, self._targets)
        sim.set_flipper_targets(self._targets)
        sim.set_drive(0.0, 0.0)
        sim.step(max(1, round(SETTLE_TIME_S / sim.physics_dt_s)))

        self._substeps = max(1, round(CONTROL_DT_S / sim.physics_dt_s))
        self._speed_mps = float(self.np_random.uniform(*self.speed_range_mps))
        self._command = (self._speed_mps, 0.0)
        self._time_budget_s = (
            None
            if self.time_budget_factor is None
            else time_budget_s(self._course_length_m, self._speed_mps, self.time_budget_factor)
        )
        if self._yaw_loop is not None:
            self._yaw_loop.reset()
        self._measured_yaw_rate = 0.0
        self._on_obstacle = False
        self._delta_targets = [0.0, 0.0, 0.0, 0.0]
        self._steps = 0
        self._observed_map = self.terrain.elevation
        if self.heightmap_noise_m > 0:  # its own generator: the episode's draws stay those of an env without a map
            rng = np.random.default_rng((MAP_NOISE_STREAM, int(level_seed)))
            self._observed_map = self.terrain.elevation.with_noise(self.heightmap_noise_m, rng)
        self._set_state(sim.robot_state())
        self._progress_m = self._course_progress_m(self._position)
        self._stuck.reset(self._progress_m)
        self._update_command()
        obs = self._observe()
        self._costs.reset(self._state, self._clean_obs["heightmap"])
        self._refused_step = None
        return obs, self._info(None, zero_terms())

    def step(self, action):
        if self._refused_step is not None:
            raise reset_needed(self._refused_step)
        # Floats from here on: the action is checked once, and every later value is one of a handful.
        a = self.actions.clipped(action)
        reference = self._reference_angles().tolist() if self.action_mode == "residual" else None
        targets = self.actions.flipper_target_values(a, self._targets, reference)
        delta = [t - p for t, p in zip(targets, self._targets)]
        previous_delta, self._delta_targets, self._targets = self._delta_targets, delta, targets
        v, omega = self.actions.drive(a, self._command)

        sim = self._sim
        sim.set_flipper_targets(targets)
        if self._yaw_loop is not None:
            s = self._state
            a0, a1, a2, a3 = s.flipper_angles_rad.tolist()
            omega = self._yaw_loop.belt_yaw_rate(
                omega,
                self._measured_yaw_rate,
                (0.0 + a0 + a1 + a2 + a3) / 4,  # np.mean's sum: from 0.0, left to right
                tilt_rad(s.roll_rad, s.pitch_rad),
                self._on_obstacle,
            )
        sim.set_drive(v, omega)
        sim.step(self._substeps)
        state = sim.robot_state()
        self._measured_yaw_rate = heading_rate_radps(self._state.yaw_rad, state.yaw_rad, CONTROL_DT_S)

        position = state.position_m.tolist()
        if physics_broken(position, state.linear_velocity_mps.tolist(), self.termination):
            # Keep the last valid observation so the returned obs stays finite and inside the space.
            terms = zero_terms()
            self._refused_step = "step() was called after the episode terminated (physics_error)"
            return self._last_obs, 0.0, True, False, self._info("physics_error", terms)
        self._set_state(state, position)
        self._steps += 1
        flippers_on_walls, self._on_obstacle = sim.terrain_contacts()
        new_contacts = self._costs.update(state, flippers_on_walls)

        x, y, _ = position
        arc_length_m, _, _, self._course_segment = self.terrain.project_xy(x, y)
        progress_m = min(max(arc_length_m, 0.0), self._course_length_m)
        delta_progress_m, self._progress_m = progress_m - self._progress_m, progress_m
        reason = self._termination_reason(state, progress_m)
        terms = reward_terms(
            self.weights,
            delta_progress_m=delta_progress_m,
            roll_rad=state.roll_rad,
            pitch_rad=state.pitch_rad,
            angular_velocity=state.angular_velocity_radps.tolist(),
            delta_targets_rad=delta,
            previous_delta_targets_rad=previous_delta,
            max_delta_rad=self.actions.max_delta_rad,
            new_wall_contacts=new_contacts,
            reached_goal=reason == "goal",
            tipped_over=reason == "tipped_over",
            dt_s=CONTROL_DT_S,
        )
        self._update_command()
        obs = self._observe()
        self._costs.add_attitude(state, self._clean_obs["heightmap"])
        out_of_time = (
            reason is None
            and self._time_budget_s is not None
            and self._steps * CONTROL_DT_S >= self._time_budget_s - 1e-9
        )
        if reason is not None:
            self._refused_step = f"step() was called after the episode terminated ({reason})"
        elif out_of_time:
            self._refused_step = "step() was called after the episode was truncated (the level's time budget)"
        return obs, float(sum(terms.values())), reason is not None, out_of_time, self._info(reason, terms)

    def render(self):
        if self.render_mode == "rgb_array":
            width, height = self.render_size
            return self._simulation().render_rgb(width, height)
        return None

    def close(self) -> None:
        if self._sim is not None:
            self._sim.close()
            self._sim = None

    # Reference controller hook (residual mode) -----------------------------------------------------
    def set_reference_controller(self, controller: Any) -> None:
        """Use ``controller.flipper_angles_rad(obs) -> (4,)`` as the base of residual actions."""
        self._reference = controller

    def _reference_angles(self) -> np.ndarray:
        if self._reference is None:
            from crawler_gym.control.geometric import reference_controller

            # The true map: the reference's angles depend on the terrain, not on the sensor's noise.
            self._reference = reference_controller(self.robot_spec, level_map=EnvLevelMap(self, observed=False))
        return np.asarray(self._reference.flipper_angles_rad(self._clean_obs), dtype=np.float64).reshape(4)

    def level_map(self) -> EnvLevelMap:
        """The level map a controller reads besides the observation: a live
        :class:`crawler_gym.control.LevelMap`, whose ``map_view()`` gives this env's level map, the
        body centre's position and the yaw at the current step (what ``make_policy("geometric", env)``
        passes to :class:`crawler_gym.control.GeometricController` as ``level_map``).

        Privileged information, for the built-in controllers only
        (:data:`crawler_gym.contract.LEVEL_MAP_POLICIES`); agents see the observation alone. With
        ``heightmap_noise_m`` > 0 the map carries that noise too, on each of its cells, drawn from the
        level seed (a mapped terrain's error, which the map keeps; the same for every episode of the
        level): a policy reading the map sees the sensor noise the patch carries. The env's own
        residual reference reads the same map without the noise.
        """
        return EnvLevelMap(self, observed=True)

    def _map_view(self, observed: bool) -> tuple[Any, tuple[float, float, float], float]:
        """The level map's view with the observed map (``observed``) or the level's true one."""
        if self.terrain is None:
            raise RuntimeError("the level map needs a level: call reset() first")
        return (self._observed_map if observed else self.terrain.elevation, *self._pose())

    def _pose(self) -> tuple[tuple[float, float, float], float]:
        return self._position, self._state.yaw_rad

    @property
    def task_command(self) -> tuple[float, float]:
        """The (v, omega) the task asks for now (what the robot drives with ``control="flippers"``)."""
        return self._command

    @property
    def flipper_targets_rad(self) -> np.ndarray:
        return np.array(self._targets)

    @property
    def sim(self) -> Any:
        """The env's :class:`~crawler_gym.sim.Simulation` (read-only; for diagnostics, tracing and
        rendering: contacts by link, cameras). None before the first ``reset``."""
        return self._sim

    # Internals ------------------------------------------------------------------------------------
    def _simulation(self):
        if self._sim is None:
            from crawler_gym.sim import Simulation

            self._sim = Simulation(spec=self.robot_spec, gui=self.render_mode == "human")
        return self._sim

    def _check_terrain_overrides(self) -> None:
        """Fail at construction, not at the first reset, on a bad ``terrain`` kwarg."""
        from crawler_gym.terrain import generate_terrain

        generate_terrain(
            self.family,
            np.random.default_rng(0),
            difficulty=0.5,
            overrides=self.terrain_overrides,
            spec=self.robot_spec,
        )

    def _set_state(self, state: Any, position: list[float] | None = None) -> None:
        """The state of this step, read once: ``_position`` holds its body centre as floats."""
        self._state = state
        self._position = tuple(state.position_m.tolist() if position is None else position)

    def _course_progress_m(self, position_m) -> float:
        """Arc length of the robot's projection on the course (m), clipped to the course."""
        s = self.terrain.project_xy(float(position_m[0]), float(position_m[1]))[0]
        return min(max(s, 0.0), self._course_length_m)

    def _update_command(self) -> None:
        x, y, _ = self._position
        omega = self._follower.yaw_rate(self.terrain, self._progress_m, x, y, self._state.yaw_rad, self._speed_mps)
        self._command = (self._speed_mps, omega)

    def _termination_reason(self, state, progress_m: float) -> str | None:
        """Why the episode ends at ``state``, the step's (None: it goes on)."""
        x, y, _ = self._position
        if self.terrain.reached_goal_xy(x, y, self._course_segment):  # the step's projection
            return "goal"
        if tilt_rad(state.roll_rad, state.pitch_rad) > math.radians(self.termination.tip_over_deg):
            return "tipped_over"
        if out_of_bounds(self._position, self.terrain.bounds_xy_m, self.termination):
            return "out_of_bounds"
        if self._stuck.update(progress_m, CONTROL_DT_S):
            return "stuck"
        return None

    def _observe(self) -> dict[str, np.ndarray]:
        s = self._state
        x, y, z = self._position
        yaw = s.yaw_rad
        c, si = math.cos(yaw), math.sin(yaw)
        heightmap = np.empty(self.grid.shape, np.float32)  # a new array each step: the caller may keep it
        raw = self._raw_heights  # unclipped, for the noise below; overwritten each step
        self.terrain.elevation.sample_patch(
            x, y, c, si, self._patch_xs, self._patch_ys, z, HEIGHTMAP_CLIP_M, raw, heightmap
        )
        wx, wy, wz = s.angular_velocity_radps.tolist()
        vx, vy, vz = s.linear_velocity_mps.tolist()
        values = [
            s.roll_rad,
            s.pitch_rad,
            c * wx + si * wy,  # the base frame: rotated by -yaw
            -si * wx + c * wy,
            wz,
            c * vx + si * vy,
            -si * vx + c * vy,
            vz,
            *s.flipper_angles_rad.tolist(),
            *s.flipper_speeds_radps.tolist(),
            *self._command,
        ]
        assert len(values) == PROPRIO_SIZE
        # floats.clip inlined (a NaN stays NaN): 18 calls would cost more than the rest of the proprio
        clipped = [low if low > v else (high if high < v else v) for v, (low, high) in zip(values, _PROPRIO_BOUNDS)]
        self._clean_obs = {"proprio": np.array(clipped, dtype=np.float32), "heightmap": heightmap}
        obs = self._clean_obs
        if self.heightmap_noise_m > 0 or self.proprio_noise_std > 0:
            rng = self.np_random
            proprio = np.array(clipped)
            obs = {
                "proprio": np.clip(
                    proprio + rng.normal(0.0, self.proprio_noise_std, proprio.shape), -PROPRIO_HIGH, PROPRIO_HIGH
                ).astype(np.float32),
                "heightmap": np.clip(
                    raw + rng.normal(0.0, self.heightmap_noise_m, raw.shape),
                    -HEIGHTMAP_CLIP_M,
                    HEIGHTMAP_CLIP_M,
                ).astype(np.float32),
            }
        self._last_obs = obs
        return obs

    def _info(self, reason: str | None, terms: dict[str, float]) -> dict[str, Any]:
        s, costs = self._state, self._costs
        return {
            "success": reason == "goal",
            "termination_reason": reason,
            "progress": clip(self._progress_m / max(self._course_length_m, 1e-9), 0.0, 1.0),
            "roll_rad": s.roll_rad,
            "pitch_rad": s.pitch_rad,
            "flipper_collisions": costs.flipper_collisions,
            "reward_terms": dict(terms),
            "terrain": self._terrain_info.copy(),
            "level_seed": self._level_seed,
            "difficulty": self._episode_difficulty,
            "base_position_m": self._position,
            "yaw_rad": s.yaw_rad,
            "command": self._command,
            "flipper_targets_rad": tuple(self._targets),
            "time_s": self._steps * CONTROL_DT_S,
            "time_budget_s": self._time_budget_s,
            "stall_time_s": self._stuck.stall_time_s,
            "flipper_energy_j": costs.flipper_energy_j,
            "flipper_wall_contact_s": costs.flipper_wall_contact_s,
            "distance_driven_m": costs.distance_driven_m,
            "progress_m": self._progress_m,
            **costs.attitude_info(),
            "robot_dynamics": None if self._robot_dynamics is None else dict(self._robot_dynamics),
        }


class EnvLevelMap:
    """A :class:`crawler_gym.control.LevelMap` of an env (:meth:`CrawlerEnv.level_map`): its level's
    observed map (``observed``, with the height noise) or true one, and the robot's pose, read at the
    env's current step."""

    def __init__(self, env: CrawlerEnv, observed: bool = True) -> None:
        self._env = env
        self._observed = bool(observed)

    def map_view(self) -> tuple[Any, tuple[float, float, float], float]:
        return self._env._map_view(self._observed)
