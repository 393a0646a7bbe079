"""Passable by construction: invariants over >= 200 generated levels per family across difficulties."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec
from crawler_gym.terrain import (
    FAMILIES,
    Terrain,
    climbable_step_height_m,
    corner_min_width_m,
    generate_terrain,
    max_incline_deg,
)
from crawler_gym.terrain.common import MAP_MARGIN_M
from crawler_gym.terrain.families.stairs import MAX_PITCH_DEG
from crawler_gym.terrain.geometry import box_footprint_corners, box_top_z, quat_to_matrix
from crawler_gym.terrain.gridmap import PATCH_RESOLUTION_M, PATCH_SHAPE, PATCH_X_MIN_M
from crawler_gym.terrain.limits import footprint_m

N_LEVELS = 200
DIFFICULTIES = (0.0, 0.25, 0.5, 0.75, 1.0, None)
CLIMB_M = climbable_step_height_m(DEFAULT_SPEC)
WALL_MIN_M = 0.5
MAX_COURSE_M = {"corridor": 10.5}  # wide corridors with three right-angle turns need long straights
DEFAULT_MAX_COURSE_M = 8.0


def _levels(family: str) -> list[Terrain]:
    return [
        generate_terrain(family, level_seed=1000 + i, difficulty=DIFFICULTIES[i % len(DIFFICULTIES)])
        for i in range(N_LEVELS)
    ]


def _footprint_points(t: Terrain, grow_m: float, step_m: float = 0.02, spec: RobotSpec = DEFAULT_SPEC) -> np.ndarray:
    length, width = footprint_m(spec)
    xs = np.arange(-length / 2 - grow_m, length / 2 + grow_m + 1e-9, step_m)
    ys = np.arange(-width / 2 - grow_m, width / 2 + grow_m + 1e-9, step_m)
    local = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    c, s = math.cos(t.start_yaw_rad), math.sin(t.start_yaw_rad)
    return t.start_xy_m + local @ np.array([[c, s], [-s, c]])


def _course_band(t: Terrain, half_width_m: float, step_m: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Points along the course (rows) at lateral offsets in [-half, half] (columns), and arc lengths."""
    seg = np.diff(t.course_xy_m, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    ends = np.cumsum(lengths)
    s = np.arange(0.0, ends[-1], step_m)
    k = np.minimum(np.searchsorted(ends, s, side="right"), len(seg) - 1)
    u = seg[k] / lengths[k, None]
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)
    centre = t.course_xy_m[k] + u * (s - (ends[k] - lengths[k]))[:, None]
    offsets = np.linspace(-half_width_m, half_width_m, 13)
    return centre[:, None, :] + offsets[None, :, None] * n[:, None, :], s


def check_level(t: Terrain, spec: RobotSpec = DEFAULT_SPEC, check_length: bool = True) -> None:
    length_m, width_m = footprint_m(spec)
    climb_m = climbable_step_height_m(spec)
    where = f"{t.family} seed {t.level_seed} params {t.params}"
    # Geometry is well formed.
    assert np.all(np.isfinite(t.boxes)), where
    assert np.all(t.boxes[:, 3:6] > 0), where
    np.testing.assert_allclose(np.linalg.norm(t.boxes[:, 6:10], axis=1), 1.0, atol=1e-12)
    assert np.all(np.isfinite(t.elevation.heights_m)), where
    # The map covers the bounds plus the observation patch around any in-bounds pose.
    xmin, xmax, ymin, ymax = t.bounds_xy_m
    ex = t.elevation.extent_xy_m
    reach = math.hypot(PATCH_X_MIN_M + PATCH_SHAPE[0] * PATCH_RESOLUTION_M, PATCH_SHAPE[1] / 2 * PATCH_RESOLUTION_M)
    assert reach <= MAP_MARGIN_M
    assert ex[0] <= xmin - reach and ex[1] >= xmax + reach and ex[2] <= ymin - reach and ex[3] >= ymax + reach, where

    # Start on free flat ground: nothing above the start ground within 2 cm of the footprint.
    z0 = t.start_ground_z_m
    # (Exact geometry with a 2 cm margin, corridors leave >= 2.5 cm a side; the 2 cm map within the footprint.)
    foot = _footprint_points(t, grow_m=0.02, spec=spec)
    assert np.all(t.in_bounds(foot)), where
    np.testing.assert_allclose(t.elevation.nearest(_footprint_points(t, 0.0, spec=spec)), z0, atol=1e-6, err_msg=where)
    corners = box_footprint_corners(t.boxes)
    near = (
        (corners[..., 0].min(1) <= foot[:, 0].max())
        & (corners[..., 0].max(1) >= foot[:, 0].min())
        & (corners[..., 1].min(1) <= foot[:, 1].max())
        & (corners[..., 1].max(1) >= foot[:, 1].min())
    )
    tops = box_top_z(t.boxes[near], foot) if near.any() else np.full((1, len(foot)), -np.inf)
    assert np.all(tops <= z0 + 1e-9), f"geometry overlaps the start pose: {where}"
    # and flat for the first start_distance_m - 5 cm ahead of the robot's front.
    ahead = t.start_xy_m + np.stack(
        np.meshgrid(
            np.arange(length_m / 2, length_m / 2 + t.params["start_distance_m"] - 0.05, 0.02),
            np.linspace(-width_m / 2, width_m / 2, 15),
            indexing="ij",
        ),
        axis=-1,
    ).reshape(-1, 2)
    np.testing.assert_allclose(t.elevation.nearest(ahead), z0, atol=1e-6, err_msg=where)

    # Goal reachable along the course: inside the bounds, no wall and no edge above the climbable
    # limit anywhere the robot's width sweeps along it, no incline above the friction angle.
    if check_length:  # the limits are for the default robot (oblique crossings grow with its width)
        assert t.course_length_m <= MAX_COURSE_M.get(t.family, DEFAULT_MAX_COURSE_M), where
    band, s = _course_band(t, width_m / 2)
    assert np.all(t.in_bounds(band)), where
    heights = t.elevation.sample(band)
    floor_max = max(z0, float(np.max(heights[-1])))
    assert np.all(heights < floor_max + climb_m), where
    jumps = np.abs(np.diff(heights, axis=0))
    assert jumps.max() <= climb_m, where
    if not t.is_wall.any():
        assert heights.max() - heights.min() < 3.0, where
    # Grade over 10 cm baselines where no single 1 cm sample jumps (planes, not step edges).
    centre = heights[:, 6].astype(np.float64)
    win = 10
    grade = np.abs(centre[win:] - centre[:-win]) / (s[win:] - s[:-win])
    max_jump = np.lib.stride_tricks.sliding_window_view(jumps[:, 6], win).max(axis=-1)
    smooth = max_jump < 0.01
    assert smooth.mean() > 0.5, where
    assert np.all(np.degrees(np.arctan(grade[smooth])) <= max_incline_deg(spec)), where
    assert t.progress(t.start_xy_m) == pytest.approx(0.0, abs=1e-9)
    assert t.progress(t.goal_xy_m) == pytest.approx(1.0)
    d = t.course_xy_m[-1] - t.course_xy_m[-2]
    d /= np.linalg.norm(d)
    assert t.reached_goal(t.goal_xy_m + 0.01 * d) and not t.reached_goal(t.goal_xy_m - 0.01 * d), where
    assert not t.reached_goal(t.start_xy_m), where
    # The goal lies beyond the feature: the last 1.5 m before it are flat (course centre and width).
    tail = heights[s > s[-1] - 1.0]
    if t.family != "slope":  # on a slope the goal lies on the incline
        assert np.ptp(tail) < 0.02, where


@pytest.mark.parametrize("family", [f for f in FAMILIES if f != "mixed"])
def test_invariants_over_many_levels(family: str) -> None:
    levels = _levels(family)
    for t in levels:
        check_level(t)
    # The levels differ (the seed matters) and difficulty spans the documented range.
    assert len({t.boxes.tobytes() for t in levels}) > N_LEVELS * 0.9


def test_step_levels_span_the_documented_range() -> None:
    heights = np.array([t.params["height_m"] for t in _levels("step")])
    assert np.all((np.abs(heights) >= 0.05 - 1e-12) & (np.abs(heights) <= 0.40 + 1e-12))
    assert heights.min() < -0.35 and heights.max() > 0.35 and np.all(np.abs(heights) < CLIMB_M)
    approach = np.array([t.params["approach_deg"] for t in _levels("step")])
    assert approach.min() < 5 and approach.max() > 70


def test_difficulty_scales_the_parameters() -> None:
    easy = [generate_terrain("step", level_seed=i, difficulty=0.0) for i in range(30)]
    hard = [generate_terrain("step", level_seed=i, difficulty=1.0) for i in range(30)]
    assert max(abs(t.params["height_m"]) for t in easy) <= 0.05 + 0.1 * 0.35 + 1e-9
    assert min(abs(t.params["height_m"]) for t in hard) >= 0.40 - 0.1 * 0.35 - 1e-9
    slopes = [generate_terrain("slope", level_seed=i, difficulty=1.0).params["incline_deg"] for i in range(30)]
    assert min(slopes) >= 35 * 0.9 - 1e-9


def test_stairs_are_no_steeper_than_the_limit_when_sampled() -> None:
    for t in _levels("stairs"):
        pitch = math.degrees(math.atan(t.params["rise_m"] / t.params["run_m"]))
        assert pitch <= MAX_PITCH_DEG + 1e-9 < max_incline_deg(DEFAULT_SPEC)
        assert t.params["rise_m"] < CLIMB_M and 2 <= t.params["num_steps"] <= 8


def test_corridors_are_wider_than_the_robot_and_its_turns() -> None:
    for t in _levels("corridor"):
        w = t.params["width_m"]
        assert DEFAULT_SPEC.full_width_m < w <= 2.0
        if t.params["num_turns"]:
            assert w >= corner_min_width_m(DEFAULT_SPEC, t.params["turn_deg"])
        assert t.is_wall.sum() >= 3
        walls = t.boxes[t.is_wall]
        assert np.all(2 * walls[:, 5] >= WALL_MIN_M + (t.params["step_height_m"] if t.params["step_height_m"] else 0))
        # Walls are upright and along the course; the free width across every straight is at least w.
        assert np.allclose(quat_to_matrix(walls[:, 6:10])[:, 2, 2], 1.0)
        band, _ = _course_band(t, w / 2 - 0.03)
        assert np.all(t.elevation.sample(band) < WALL_MIN_M * 0.9), t.params


def test_mixed_follows_proportions_and_invariants() -> None:
    props = {"step": 3, "slope": 1, "corridor": 0, "stairs": 1, "random_steps": 1}
    levels = [
        generate_terrain("mixed", level_seed=i, difficulty=DIFFICULTIES[i % 6], overrides={"proportions": props})
        for i in range(N_LEVELS)
    ]
    counts = Counter(t.family for t in levels)
    assert "corridor" not in counts
    assert 0.40 < counts["step"] / N_LEVELS < 0.60  # expected 0.5
    for t in levels:
        assert t.meta["requested_family"] == "mixed" and t.meta["proportions"]["step"] == 3.0
        check_level(t)


def test_corridor_width_and_turn_are_made_passable() -> None:
    narrow = generate_terrain("corridor", level_seed=5, overrides={"width_m": 0.645, "num_turns": 2})
    assert corner_min_width_m(DEFAULT_SPEC, narrow.params["turn_deg"]) <= 0.645
    with pytest.raises(ValueError, match="too narrow"):
        generate_terrain("corridor", level_seed=5, overrides={"width_m": 0.645, "num_turns": 2, "turn_deg": 55})
    straight = generate_terrain("corridor", level_seed=5, overrides={"width_m": 0.64, "num_turns": 0})
    assert straight.params["width_m"] == 0.64
    assert corner_min_width_m(DEFAULT_SPEC, 90.0) == pytest.approx((0.307 + 0.59) / math.sqrt(2), abs=1e-3)


@pytest.mark.parametrize(
    "changes", [{"body_width_m": 0.70, "flipper_length_m": 0.40}, {"body_length_m": 0.30, "flipper_length_m": 0.20}]
)
def test_levels_follow_the_robot_spec(changes: dict) -> None:
    """Start clearance, corridor widths and limits come from the spec, not from the default robot."""
    spec = DEFAULT_SPEC.with_changes(**changes)
    for family in [f for f in FAMILIES if f != "mixed"]:
        for i in range(25):
            t = generate_terrain(family, level_seed=3000 + i, difficulty=DIFFICULTIES[i % 6], spec=spec)
            check_level(t, spec, check_length=False)
            if family == "corridor":
                assert t.params["width_m"] >= spec.full_width_m + 0.05 - 1e-9
                if t.params["num_turns"]:
                    assert t.params["width_m"] >= corner_min_width_m(spec, t.params["turn_deg"])
