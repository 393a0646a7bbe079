"""Traced episodes of task (a) (what Fig. 5 plots) and a drive measurement, through public seams:
the env's :attr:`~crawler_gym.envs.CrawlerEnv.sim`, its contacts by link and its camera."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from crawler_gym.robot.spec import FLIPPER_NAMES
from crawler_gym.robot.urdf import BODY_LINK, FLIPPER_LINKS, TRACK_LINKS
from crawler_gym.sim import Camera
from evaluate.paper_study.suite import STEP_ANGLES_DEG, STEP_HEIGHT_M, SUITE_DIFFICULTY, level_seed

STEP_CONTACT_Z_M = 0.05  # a contact point this high above the floor lies on the step, not on the floor
PARTS: tuple[str, ...] = (*FLIPPER_NAMES, "track_left", "track_right", "hull")
PART_OF_LINK: Mapping[str, str] = {
    **dict(zip(FLIPPER_LINKS, PARTS[:4])),
    **dict(zip(TRACK_LINKS, PARTS[4:6])),
    BODY_LINK: "hull",
}
# (name, yaw offset from behind, camera pitch, distance): behind the robot, and its left side (the one
# that meets the step last).
FRAME_CAMERAS: dict[str, Camera] = {  # the failure figure's rows: a view from behind and one from the left
    "behind": Camera(distance_m=1.9, yaw_offset_deg=0.0, pitch_deg=-12.0, fov_deg=50.0),
    "left side": Camera(distance_m=1.9, yaw_offset_deg=-90.0, pitch_deg=-12.0, fov_deg=50.0),
}


@dataclass
class Trace:
    """One episode of task (a) step by step (time t_k, k >= 1: the state after step k and the targets
    the controller set for it from the observation at t_{k-1})."""

    approach_deg: float
    seed_index: int
    level_seed: int
    speed_mps: float
    time_s: np.ndarray
    z_m: np.ndarray
    target_z_m: np.ndarray
    roll_rad: np.ndarray
    target_roll_rad: np.ndarray
    pitch_rad: np.ndarray
    target_pitch_rad: np.ndarray
    flipper_rad: np.ndarray  # (T, 4) FL FR RL RR, measured
    target_flipper_rad: np.ndarray  # (T, 4) the controller's angles
    on_step: np.ndarray  # (T, len(PARTS)) part touches the step (a contact point above STEP_CONTACT_Z_M)
    end_reason: str
    success: bool
    end_loads_n: dict[str, dict[str, float]]  # part -> {"step": N, "floor": N} normal force at the last step
    frames: list[tuple[float, tuple[np.ndarray, ...]]] = field(
        default_factory=list
    )  # (time_s, one RGB image per FRAME_CAMERAS)

    def first_touch_s(self, part: str) -> float | None:
        """Time the part first touches the step, or None."""
        hits = np.flatnonzero(self.on_step[:, PARTS.index(part)])
        return None if hits.size == 0 else float(self.time_s[hits[0]])

    def max_abs_roll_before_deg(self, time_s: float | None) -> float:
        """Largest |roll| up to ``time_s`` (the whole episode if None)."""
        keep = self.time_s <= (np.inf if time_s is None else time_s)
        return float(np.degrees(np.abs(self.roll_rad[keep])).max()) if keep.any() else float("nan")

    def summary(self) -> dict[str, Any]:
        touches = {p: self.first_touch_s(p) for p in PARTS[:4]}
        lf = touches["front_left"]
        return {
            "approach_deg": self.approach_deg,
            "seed_index": self.seed_index,
            "level_seed": self.level_seed,
            "speed_mps": self.speed_mps,
            "end_reason": self.end_reason,
            "success": self.success,
            "duration_s": float(self.time_s[-1]) if self.time_s.size else 0.0,
            "first_step_contact_s": touches,
            "roll_at_left_front_contact_deg": None
            if lf is None
            else float(np.degrees(np.interp(lf, self.time_s, self.roll_rad))),
            "max_abs_roll_before_left_front_contact_deg": self.max_abs_roll_before_deg(lf),
            "max_abs_roll_deg": self.max_abs_roll_before_deg(None),
            "end_loads_n": self.end_loads_n,
        }


def loads_by_part(sim: Any) -> dict[str, dict[str, float]]:
    """Normal force (N) on each part now, split into contacts on the step and on the floor."""
    loads = {p: {"step": 0.0, "floor": 0.0} for p in PARTS}
    for contact in sim.robot_contacts():
        where = "step" if contact.position_m[2] > STEP_CONTACT_Z_M else "floor"
        loads[PART_OF_LINK[contact.link]][where] += contact.normal_force_n
    return loads


def trace_step_episode(
    approach_deg: float,
    seed_index: int = 0,
    policy_kwargs: Mapping[str, Any] | None = None,
    frame_every_s: float | None = None,
    frame_size: tuple[int, int] = (360, 270),
) -> Trace:
    """Run task (a)'s suite level at ``approach_deg`` (seed ``seed_index``) with the geometric
    controller, recording its targets, the robot's state and which parts touch the step."""
    import gymnasium as gym

    import crawler_gym  # noqa: F401  (registers the ids)
    from crawler_gym.contract import PROPRIO
    from crawler_gym.control import make_policy

    angles = list(STEP_ANGLES_DEG)
    if float(approach_deg) not in angles:
        raise ValueError(f"approach_deg={approach_deg!r} is not one of the sweep's angles {angles}")
    seed = level_seed("step_approach", angles.index(float(approach_deg)), seed_index)
    terrain = {"height_m": STEP_HEIGHT_M, "approach_deg": float(approach_deg), "side": "right"}
    env = gym.make("CrawlerStep-v0", split="test")
    try:
        policy = make_policy("geometric", env, **dict(policy_kwargs or {}))
        obs, info = env.reset(
            seed=seed, options={"level_seed": seed, "difficulty": SUITE_DIFFICULTY, "terrain": terrain}
        )
        sim = env.unwrapped.sim
        dt = 1.0 / env.metadata["render_fps"]
        rows: list[list[float]] = []
        flags: list[list[bool]] = []
        frames: list[tuple[float, tuple[np.ndarray, ...]]] = []
        next_frame_s = 0.0
        step, done = 0, False
        while not done:
            z_before = float(info["base_position_m"][2])
            action, _ = policy.predict(obs)
            plan = policy.last_plan.single()
            obs, _, terminated, truncated, info = env.step(action)
            step += 1
            done = terminated or truncated
            t = step * dt
            rows.append(
                [
                    t,
                    info["base_position_m"][2],
                    z_before + float(plan.target_z_m),
                    info["roll_rad"],
                    float(plan.target_roll_rad),
                    info["pitch_rad"],
                    float(plan.target_pitch_rad),
                    *obs["proprio"][PROPRIO["flipper_angles"]],
                    *plan.flipper_angles_rad,
                ]
            )
            loads = loads_by_part(sim)
            flags.append([loads[p]["step"] > 0.0 for p in PARTS])
            if frame_every_s is not None and (t >= next_frame_s - 1e-9 or done):
                frames.append((t, tuple(sim.render_rgb(*frame_size, camera) for camera in FRAME_CAMERAS.values())))
                next_frame_s += frame_every_s
        end_loads = loads_by_part(sim)
        speed = float(info["command"][0])
    finally:
        env.close()
    data = np.asarray(rows)
    reason = info["termination_reason"] or ("time_limit" if truncated else "none")
    return Trace(
        float(approach_deg),
        seed_index,
        seed,
        speed,
        data[:, 0],
        data[:, 1],
        data[:, 2],
        data[:, 3],
        data[:, 4],
        data[:, 5],
        data[:, 6],
        data[:, 7:11],
        data[:, 11:15],
        np.asarray(flags, dtype=bool),
        reason,
        bool(info["success"]),
        end_loads,
        frames,
    )


def yaw_tracking(
    command: tuple[float, float] = (0.3, -0.9), flipper_deg: Sequence[float] = (0.0, 90.0), duration_s: float = 2.0
) -> list[dict[str, float]]:
    """Yaw rate the simulated robot reaches on flat ground for a (v, omega) command, per flipper
    angle, with the belts driven open-loop (``fraction_open``) and through the env's yaw-rate loop
    (``fraction``, :mod:`crawler_gym.robot.drive`)."""
    from crawler_gym.contract import CONTROL_DT_S
    from crawler_gym.robot.drive import YawRateLoop, heading_rate_radps
    from crawler_gym.sim import Simulation

    out = []
    with Simulation() as sim:
        sim.load_terrain(np.zeros((0, 10)), np.zeros(0, dtype=bool))
        substeps = max(1, round(CONTROL_DT_S / sim.physics_dt_s))
        for angle in flipper_deg:
            fractions = {}
            for closed in (False, True):
                targets = [math.radians(angle)] * 4
                sim.reset_robot((0.0, 0.0, None), 0.0, targets)
                sim.set_flipper_targets(targets)
                sim.step(max(1, round(0.5 / sim.physics_dt_s)))  # settle
                loop = YawRateLoop(sim.spec, CONTROL_DT_S)
                measured, previous, turned = 0.0, sim.robot_state().yaw_rad, 0.0
                settle_steps = round(1.0 / CONTROL_DT_S)  # reach the steady turn
                for k in range(settle_steps + round(duration_s / CONTROL_DT_S)):
                    omega = loop.belt_yaw_rate(command[1], measured) if closed else command[1]
                    sim.set_drive(command[0], omega)
                    sim.step(substeps)
                    yaw = sim.robot_state().yaw_rad
                    measured, previous = heading_rate_radps(previous, yaw, CONTROL_DT_S), yaw
                    if k >= settle_steps:
                        turned += measured * CONTROL_DT_S
                fractions[closed] = turned / duration_s / command[1]
            out.append(
                {
                    "flipper_deg": float(angle),
                    "command_v_mps": command[0],
                    "command_omega_radps": command[1],
                    "yaw_rate_radps": fractions[True] * command[1],
                    "fraction": fractions[True],
                    "fraction_open": fractions[False],
                }
            )
    return out
