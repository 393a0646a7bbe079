"""Oblique stairs (``approach_deg``, ``side``; terrain/families/stairs.py): head-on flights are the
ones built before the parameters existed, an oblique flight's risers cross the course where its
geometry says, and the reference controller drives one."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401  (registers the ids)
from crawler_gym.robot.spec import DEFAULT_SPEC
from crawler_gym.terrain import generate_terrain
from crawler_gym.terrain.common import edge_crossing, map_extent, straight_course
from crawler_gym.terrain.families import stairs
from crawler_gym.terrain.geometry import box_top_z, rect_box
from crawler_gym.terrain.limits import footprint_m
from crawler_gym.terrain.params import resolve_params

OLD_PARAMS = stairs.PARAMS[:5]  # the table before approach_deg and side were appended


def _old_head_on_build(params: dict[str, Any], spec=DEFAULT_SPEC) -> tuple[list[np.ndarray], np.ndarray, tuple, float]:
    """The stairs builder as it was before oblique flights (commit 5d176e1^), verbatim but for names:
    boxes, course, bounds and start height."""
    length, _ = footprint_m(spec)
    rise, run, n = params["rise_m"], params["run_m"], int(params["num_steps"])
    x_e = length / 2 + params["start_distance_m"]
    last_edge = x_e + (n - 1) * run
    course, bounds = straight_course(spec, last_edge)
    xmin, xmax, ymin, ymax = map_extent(bounds)
    ylo, yhi = ymin - 0.01, ymax + 0.01
    boxes = []
    if params["direction"] == "up":
        for k in range(n):
            x1 = x_e + (k + 1) * run if k < n - 1 else xmax + 0.01
            boxes.append(rect_box(x_e + k * run, x1, ylo, yhi, 0.0, (k + 1) * rise))
        start_z = 0.0
    else:
        boxes.append(rect_box(xmin - 0.01, x_e, ylo, yhi, 0.0, n * rise))
        for k in range(n - 1):
            boxes.append(rect_box(x_e + k * run, x_e + (k + 1) * run, ylo, yhi, 0.0, (n - 1 - k) * rise))
        start_z = n * rise
    return boxes, course, bounds, start_z


def _old_params(level_seed: int, difficulty: float | None, overrides: dict[str, Any]) -> dict[str, Any]:
    rng = np.random.default_rng(level_seed)
    values = resolve_params("stairs", OLD_PARAMS, rng, difficulty, overrides)
    return stairs._finalize(values, overrides, rng, DEFAULT_SPEC)


LEVELS = [(seed, d) for seed in (0, 7, 123_456, 2**30 + 5, 2**31 + 100_000 + 400) for d in (None, 0.0, 0.5, 1.0)]


@pytest.mark.parametrize(
    "overrides", [{}, {"approach_deg": 0.0}, {"approach_deg": 0.0, "side": "left", "rise_m": 0.16}]
)
def test_head_on_flights_are_the_flights_of_before(overrides: dict[str, Any]) -> None:
    """Same level seed, same flight: the new parameters are drawn after the old ones, and approach 0
    takes the head-on builder (exactly the same boxes)."""
    for seed, difficulty in LEVELS:
        terrain = generate_terrain("stairs", level_seed=seed, difficulty=difficulty, overrides=overrides)
        old = _old_params(seed, difficulty, {k: v for k, v in overrides.items() if k not in ("approach_deg", "side")})
        assert terrain.params["approach_deg"] == 0.0  # sampled flights are met head-on
        assert {k: v for k, v in terrain.params.items() if k not in ("family", "approach_deg", "side")} == old
        boxes, course, bounds, start_z = _old_head_on_build(old)
        np.testing.assert_array_equal(terrain.boxes, np.array(boxes).reshape(-1, 10))
        np.testing.assert_array_equal(terrain.course_xy_m, course)
        assert terrain.bounds_xy_m == bounds and terrain.start_ground_z_m == start_z


def _centre_line_heights(terrain, xs: np.ndarray, y: float = 0.0) -> np.ndarray:
    tops = box_top_z(terrain.boxes, np.column_stack([xs, np.full_like(xs, y)]))
    return np.maximum(tops.max(axis=0), 0.0)  # the ground plane at z = 0


def _risers(xs: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x of each jump of the height profile and its size."""
    jumps = np.flatnonzero(np.abs(np.diff(z)) > 1e-6)
    return (xs[jumps] + xs[jumps + 1]) / 2, z[jumps + 1] - z[jumps]


@pytest.mark.parametrize("direction", ["up", "down"])
@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("approach_deg", [20.0, 40.0, 45.0])
def test_oblique_risers_cross_the_course_one_rise_and_run_over_cos_apart(
    direction: str, side: str, approach_deg: float
) -> None:
    rise, run, n = 0.16, 0.32, 5
    overrides = {
        "rise_m": rise,
        "run_m": run,
        "num_steps": n,
        "direction": direction,
        "approach_deg": approach_deg,
        "side": side,
    }
    terrain = generate_terrain("stairs", level_seed=2**31 + 3, difficulty=0.5, overrides=overrides)
    assert terrain.params["approach_deg"] == approach_deg and terrain.params["side"] == side
    first = edge_crossing(DEFAULT_SPEC, approach_deg, side, terrain.params["start_distance_m"])
    a = math.radians(approach_deg)
    step = 1e-4
    xs = np.arange(terrain.bounds_xy_m[0], terrain.bounds_xy_m[1], step)
    z = _centre_line_heights(terrain, xs)
    where, size = _risers(xs, z)
    sign = 1.0 if direction == "up" else -1.0
    assert size == pytest.approx(np.full(n, sign * rise), abs=1e-9)  # one rise at each of n risers
    assert where[0] == pytest.approx(first.edge_x_m, abs=step)
    assert np.diff(where) == pytest.approx(np.full(n - 1, run / math.cos(a)), abs=2 * step)
    assert z[0] == pytest.approx(terrain.start_ground_z_m) == (0.0 if direction == "up" else n * rise)
    assert z[-1] == pytest.approx(n * rise if direction == "up" else 0.0)
    # The risers are straight lines at approach_deg to the course normal: y to the left of the course
    # they lie y tan(a) nearer when the left side meets them first (normal turned to +y), further for the right.
    y = 0.5
    shifted, _ = _risers(xs, _centre_line_heights(terrain, xs, y))
    turn = -1.0 if side == "left" else 1.0
    assert shifted == pytest.approx(where + turn * y * math.tan(a), abs=2 * step)
    # The goal lies past the last riser by the robot's clearance: the course covers the whole flight.
    assert terrain.course_xy_m[-1, 0] > where[-1] + footprint_m(DEFAULT_SPEC)[0] / 2


@pytest.mark.parametrize("approach_deg", [20.0, 40.0])
def test_oblique_treads_are_run_m_deep_along_the_fall_line(approach_deg: float) -> None:
    """Sampled on a line along the flight's fall line (the riser normal) the treads are run_m deep."""
    rise, run, n = 0.10, 0.40, 4
    overrides = {
        "rise_m": rise,
        "run_m": run,
        "num_steps": n,
        "direction": "up",
        "approach_deg": approach_deg,
        "side": "right",
    }
    terrain = generate_terrain("stairs", level_seed=2**31 + 9, difficulty=0.5, overrides=overrides)
    first = edge_crossing(DEFAULT_SPEC, approach_deg, "right", terrain.params["start_distance_m"])
    s = np.arange(-1.0, n * run + 1.0, 1e-4)
    points = np.array([first.edge_x_m, 0.0]) + s[:, None] * first.normal
    z = np.maximum(box_top_z(terrain.boxes, points).max(axis=0), 0.0)
    where, size = _risers(s, z)
    assert size == pytest.approx(np.full(n, rise)) and where == pytest.approx(run * np.arange(n), abs=2e-4)


@pytest.mark.parametrize(
    ("bad", "message"), [(-5.0, r"\[0, 45\]"), (45.5, r"\[0, 45\]"), (60.0, r"\[0, 45\]"), (float("nan"), "finite")]
)
def test_an_approach_out_of_range_raises(bad: float, message: str) -> None:
    with pytest.raises(ValueError, match=r"stairs\.approach_deg.*" + message):
        generate_terrain("stairs", level_seed=2**31, difficulty=0.5, overrides={"approach_deg": bad})
    with pytest.raises(ValueError, match="approach_deg"):
        gym.make("CrawlerStairs-v0", terrain={"approach_deg": bad})
    with pytest.raises(ValueError, match=r"side.*'left'.*'right'"):
        generate_terrain("stairs", level_seed=2**31, difficulty=0.5, overrides={"approach_deg": 20.0, "side": "front"})


def _drive_geometric(cell: str) -> dict[str, Any]:
    """The reference controller on seed 0 of a standard-suite cell, under the evaluation's episode end."""
    from crawler_gym.control import make_policy
    from crawler_gym.evaluation.protocol import EpisodeTask, episode_env_kwargs
    from crawler_gym.evaluation.suites import load_suite

    entry = next(e for e in load_suite("standard").entries if e.cell == cell)
    task = EpisodeTask(policy_spec="geometric", policy_name="geometric", suite="standard", split="test", entry=entry)
    env = gym.make(entry.env_id, **episode_env_kwargs(task))
    policy = make_policy("geometric", env)
    obs, info = env.reset(seed=entry.level_seed, options=entry.reset_options())
    assert info["terrain"]["approach_deg"] == 20.0 and info["terrain"]["rise_m"] == 0.16
    state, start, max_roll = None, True, 0.0
    while True:
        action, state = policy.predict(obs, state=state, episode_start=np.array([start]), deterministic=True)
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        max_roll = max(max_roll, abs(info["roll_rad"]))
        if terminated or truncated:
            env.close()
            return {**info, "max_abs_roll_rad": max_roll}


def test_the_reference_controller_drives_down_an_oblique_flight() -> None:
    """0.16 m rises met at 20 deg, going down (standard cell stairs-down-r0.16-a20, seed 0; all 8 seeds of
    the cell reach the goal)."""
    info = _drive_geometric("stairs-down-r0.16-a20")
    assert info["success"] and info["termination_reason"] == "goal"
    assert info["time_s"] < info["time_budget_s"] and info["stall_time_s"] == 0.0
    assert info["max_abs_roll_rad"] < math.radians(25.0)


def test_the_reference_controller_climbs_an_oblique_flight() -> None:
    """0.16 m rises met at 20 deg, going up (standard cell stairs-up-r0.16-a20, seed 0).

    On the observation's patch (benchmark v1) the controller yawed away from the fall line on the first
    risers and crabbed along one until it left the level's side (out_of_bounds after 23 s at y = -2 m);
    on the level's grid map it climbs.
    """
    info = _drive_geometric("stairs-up-r0.16-a20")
    assert info["termination_reason"] != "out_of_bounds", info["base_position_m"]  # the failure seen
    assert info["success"] and info["termination_reason"] == "goal", info["termination_reason"]
    assert info["time_s"] < info["time_budget_s"]
