"""The reference's wall clearance rule (crawler_gym/control/walls.py, docs/controller.md "Corridors").

* The rule's geometry: the swept radius R(theta) = r + hypot(L_B / 2 + L_F cos(theta), W / 2 - r)
  of the default robot, fold angles that keep that circle c inside the nearest wall, and the
  corridor's half-width across the robot, below R(raised) + c of which the rule stands aside.
* Walls are only what no flipper climbs: the other families' levels hold none, so the rule leaves
  the controller's plans there as they were.
* By simulation, corridors 0.8-1.2 m wide with two 90 deg turns: the reference reaches the goal on
  every one, and where the corridor leaves room (wide enough for the raised robot to turn on its
  centre line with c to spare, w >= 2 (R(raised) + c) = 0.884 m, and the raised robot's footprint at
  the poses the drive takes c clear of the walls) no flipper touches a wall; the paper's rule alone
  touches them there.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401  (registers the envs)
from crawler_gym.contract import PatchGrid
from crawler_gym.control import GeometricController, make_policy
from crawler_gym.control.geometric import DEFAULT_WALL_CLEARANCE_M
from crawler_gym.control.geometry import GridSampler, skeleton_joints_xy_m
from crawler_gym.control.walls import (
    WallFold,
    corridor_half_width_m,
    corridor_leaves_room,
    fold_angle_rad,
    raised_footprint_clearance_m,
    swept_radius_m,
    wall_distance_layer,
    wall_mask,
)
from crawler_gym.robot.spec import DEFAULT_SPEC
from crawler_gym.terrain.registry import generate_terrain
from crawler_gym.terrain.seeds import level_seed_for

SPEC = DEFAULT_SPEC
C = DEFAULT_WALL_CLEARANCE_M
JOINT = skeleton_joints_xy_m(SPEC, "collision")[0]  # front left; the four are mirror images
R_LEVEL = swept_radius_m(SPEC, JOINT, 0.0)
R_RAISED = swept_radius_m(SPEC, JOINT, math.pi / 2)


def test_swept_radii_of_the_default_robot() -> None:
    # By hand: the capsule axis runs 0.213 m from the centre line (0.295 - r), from x = 0.225 m out
    # to 0.225 + 0.29 m level; the circle reaches r = 0.082 m beyond it.
    assert JOINT == pytest.approx((0.225, 0.213), abs=1e-9)
    assert R_LEVEL == pytest.approx(0.082 + math.hypot(0.515, 0.213), abs=1e-9)  # 0.639 m
    assert R_RAISED == pytest.approx(0.082 + math.hypot(0.225, 0.213), abs=1e-9)  # 0.392 m
    assert all(
        swept_radius_m(SPEC, j, 0.3) == pytest.approx(swept_radius_m(SPEC, JOINT, 0.3))
        for j in skeleton_joints_xy_m(SPEC, "collision")
    )


def test_fold_angle_keeps_the_swept_circle_c_inside_the_wall() -> None:
    for d in np.linspace(R_RAISED + C, R_LEVEL + C, 40, endpoint=False):
        fold = fold_angle_rad(SPEC, JOINT, d, C)
        assert 0.0 <= fold <= SPEC.flipper_max_rad
        assert swept_radius_m(SPEC, JOINT, fold) == pytest.approx(d - C, abs=1e-9)
    # No wall within reach of the level flipper's circle, or none at all: no fold.
    assert fold_angle_rad(SPEC, JOINT, R_LEVEL + C, C) == -math.inf
    assert fold_angle_rad(SPEC, JOINT, math.inf, C) == -math.inf
    # Nearer than R(raised) + c: as compact as the robot gets, fully raised ...
    for d in (R_RAISED + C - 1e-6, R_RAISED, 0.2, 0.0):
        assert fold_angle_rad(SPEC, JOINT, d, C) == SPEC.flipper_max_rad
    # ... unless the corridor is too narrow for the raised robot to turn on its centre line with c
    # to spare (half-width below R(raised) + c = 0.442 m): then no fold at any distance.
    for d in (0.2, R_RAISED + C, 0.6):
        assert fold_angle_rad(SPEC, JOINT, d, C, half_width_m=R_RAISED + C - 1e-6) == -math.inf
        assert fold_angle_rad(SPEC, JOINT, d, C, half_width_m=R_RAISED + C) == fold_angle_rad(SPEC, JOINT, d, C)


def test_the_half_width_is_the_corridors_wherever_the_robot_is_across_it() -> None:
    res, width = 0.02, 1.0
    heights = np.zeros((200, 150))  # x along rows, y along columns
    heights[:, :25] = heights[:, 25 + round(width / res) :] = 0.6  # walls either side of a 1.0 m corridor
    layer = wall_distance_layer(heights, res, SPEC)
    sampler = GridSampler(PatchGrid(resolution_m=res, x_min_m=0.0, y_min_m=0.0, shape=heights.shape))
    y_centre = 25 * res + width / 2
    for offset, yaw in ((0.0, 0.0), (0.15, 0.0), (-0.2, 0.5), (0.1, -0.9)):
        h = corridor_half_width_m(layer, sampler, 2.0, y_centre + offset, yaw, 0.7)
        assert h == pytest.approx(width / 2, abs=res), (offset, yaw)
        d = sampler.value(layer, 2.0, y_centre + offset)
        assert d == pytest.approx(width / 2 - abs(offset), abs=res), (offset, yaw)  # a cell at the ridge


def test_the_controllers_fold_is_the_formulas() -> None:
    joints = skeleton_joints_xy_m(SPEC, "collision")
    fold = WallFold(SPEC, joints, C)
    assert fold.reach_m == pytest.approx(R_LEVEL + C) and fold.room_m == pytest.approx(R_RAISED + C)
    for d in (0.0, 0.3, R_RAISED + C, 0.5, 0.6, R_LEVEL + C, math.inf):
        for room in (True, False):
            expected = [fold_angle_rad(SPEC, j, d, C, math.inf if room else 0.0) for j in joints]
            assert fold.angles_rad(d, room) == expected, (d, room)


@pytest.mark.parametrize("width_m", [0.8, 1.0])
def test_the_room_check_answers_what_the_half_width_says(width_m: float) -> None:
    overrides = {"width_m": width_m, "num_turns": 2, "turn_deg": 90.0}
    terrain = generate_terrain("corridor", overrides=overrides, level_seed=7)
    layers = GeometricController().level_layers(terrain.elevation)
    rng = np.random.default_rng(0)
    need, reach, checked = R_RAISED + C, R_LEVEL + C, 0
    along = [terrain.point_at(s) for s in np.linspace(0.0, terrain.course_length_m, 30)]
    for x, y in np.array(along) + rng.normal(0.0, 0.1, (30, 2)):
        for yaw in rng.uniform(-math.pi, math.pi, 10):
            h = corridor_half_width_m(layers.wall_distance_m, layers.f_sampler, x, y, yaw, reach)
            # The two look at different points of the line (every 2 cm against a search that steps
            # on): near the threshold either may see it first.
            if abs(h - need) > 0.03:
                room = corridor_leaves_room(layers.wall_distance_m, layers.f_sampler, x, y, yaw, need, reach)
                assert room == (h >= need), (x, y, yaw, h)
                checked += 1
    assert checked > 150


def test_walls_are_terrain_no_flipper_climbs() -> None:
    res = 0.02
    heights = np.zeros((60, 60))
    heights[:, 40:45] = 0.5  # a corridor wall
    heights[10:20, 5:20] = 0.40  # a step the robot may climb (the step family's tallest)
    walls = wall_mask(heights, res, SPEC)
    assert walls[:, 40:45].all() and walls.sum() == 60 * 5
    distance = wall_distance_layer(heights, res, SPEC)
    assert distance[0, 30] == pytest.approx(9.5 * res)  # ten cells from the wall's first cell, half a cell to its face
    assert wall_distance_layer(np.where(walls, 0.0, heights), res, SPEC) is None


@pytest.mark.parametrize("family", ["step", "random_steps", "slope", "stairs"])
def test_levels_without_walls_leave_the_plans_as_the_papers_rule_makes_them(family: str) -> None:
    controller = GeometricController()
    for k, difficulty in enumerate((0.0, 0.5, 1.0)):
        terrain = generate_terrain(family, difficulty=difficulty, level_seed=level_seed_for("test", 70 + k))
        assert controller.level_layers(terrain.elevation).wall_distance_m is None, (family, difficulty)


def test_the_patch_and_the_level_map_see_the_same_wall() -> None:
    env = gym.make("CrawlerCorridor-v0", terrain={"width_m": 0.9, "num_turns": 1, "turn_deg": 90.0})
    on_level = make_policy("geometric", env)
    on_patch = make_policy("geometric", env, level_map=None)
    reach = R_LEVEL + C
    obs, _ = env.reset(seed=3)
    for _ in range(40):
        elevation, (x, y, _), yaw = env.unwrapped.level_map().map_view()
        layers = on_level.level_layers(elevation)
        level_d = layers.f_sampler.value(layers.wall_distance_m, x, y)
        level_h = corridor_half_width_m(layers.wall_distance_m, layers.f_sampler, x, y, yaw, reach)
        (patch_d,), (patch_h,) = on_patch.patch_walls_m(np.asarray(obs["heightmap"], np.float64)[None])
        assert patch_d == pytest.approx(level_d, abs=0.04)  # within a patch cell
        assert patch_h == pytest.approx(level_h, abs=0.04)
        obs, *_ = env.step(on_level.predict(obs, deterministic=True)[0])
    env.close()


def test_the_room_criterion_measures_the_raised_footprint() -> None:
    # One wall whose face runs along y = 0.95 m; the raised footprint's discs reach
    # W / 2 = 0.295 m to the side (heading along x) and L_B / 2 + r = 0.307 m ahead (heading along y).
    wall = np.array([[0.0, 1.0, 0.3, 2.0, 0.05, 0.3, 0.0, 0.0, 0.0, 1.0]])
    level = SimpleNamespace(boxes=wall, is_wall=[True])
    assert raised_footprint_clearance_m(SPEC, level, 0.0, 0.0, 0.0) == pytest.approx(0.95 - 0.295, abs=1e-9)
    assert raised_footprint_clearance_m(SPEC, level, 0.0, 0.0, math.pi / 2) == pytest.approx(0.95 - 0.307, abs=1e-9)
    assert raised_footprint_clearance_m(SPEC, level, 0.0, 0.75, 0.0) == pytest.approx(
        -0.095, abs=1e-9
    )  # 9.5 cm into it
    assert raised_footprint_clearance_m(SPEC, SimpleNamespace(boxes=wall, is_wall=[False]), 0, 0, 0) == math.inf


def test_a_bad_clearance_is_refused() -> None:
    for bad in (-0.01, math.nan, True, "5 cm"):
        with pytest.raises(ValueError, match="wall_clearance_m"):
            GeometricController(wall_clearance_m=bad)


def _corridor_episode(width_m: float, seed: int, **policy_kwargs) -> tuple[str, int, float]:
    """(termination reason, flipper-wall contacts, least raised-footprint clearance along the way)."""
    terrain = {"width_m": width_m, "num_turns": 2, "turn_deg": 90.0, "step_height_m": 0.0}
    env = gym.make("CrawlerCorridor-v0", terrain=terrain)
    policy = make_policy("geometric", env, **policy_kwargs)
    obs, info = env.reset(seed=seed)
    level, room, done = env.unwrapped.terrain, math.inf, False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs, deterministic=True)[0])
        done = terminated or truncated
        x, y, _ = info["base_position_m"]
        room = min(room, raised_footprint_clearance_m(SPEC, level, float(x), float(y), float(info["yaw_rad"])))
    env.close()
    return info["termination_reason"], int(info["flipper_collisions"]), room


WIDTHS_M = (0.8, 0.9, 1.0, 1.1, 1.2)
SEEDS = (0, 2, 3, 5)  # the drive's speed is drawn per level: 0.21, 0.36, 0.36 and 0.30 m/s
MIN_WIDTH_M = 2 * (R_RAISED + C)  # 0.884 m: narrower, the rule stands aside


@pytest.mark.slow
def test_the_reference_turns_without_wall_contact_where_the_corridor_leaves_room() -> None:
    rows = {(w, seed): _corridor_episode(w, seed) for w in WIDTHS_M for seed in SEEDS}
    table = "\n".join(
        f"  {w} m seed {s}: {r}, {n} contacts, room {100 * m:+.1f} cm" for (w, s), (r, n, m) in rows.items()
    )
    assert all(reason == "goal" for reason, _, _ in rows.values()), table
    with_room = [(w, s) for (w, s), (_, _, room) in rows.items() if w >= MIN_WIDTH_M and room >= C]
    assert all(rows[key][1] == 0 for key in with_room), table
    # Measured: the drive leaves room at 1.1 and 1.2 m on every level and at 1.0 m at the slower
    # speeds; at 0.8 m it puts even the raised robot against the outer wall on most levels.
    assert {(w, s) for w in (1.0, 1.1, 1.2) for s in (0, 5)} | {(w, s) for w in (1.1, 1.2) for s in SEEDS} <= set(
        with_room
    ), table
    # Without the rule (the paper's flipper rule alone) the flippers touch the walls there.
    for w in (1.0, 1.2):
        reason, contacts, _ = _corridor_episode(w, 0, wall_clearance_m=None)
        assert reason == "goal" and contacts > 0, (w, contacts)
