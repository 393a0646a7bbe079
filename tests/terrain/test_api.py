"""Terrain / ElevationMap / generate_terrain interface: shapes, determinism, errors, course helpers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from crawler_gym.robot.spec import DEFAULT_SPEC
from crawler_gym.terrain import (
    FAMILIES,
    PARAMETER_TABLES,
    ElevationMap,
    generate_terrain,
    level_seed_for,
    rasterise_boxes,
    sample_level_seed,
    split_of,
)
from crawler_gym.terrain.common import edge_crossing
from crawler_gym.terrain.geometry import box_row, box_top_z
from tests.paths import REPO_ROOT


@pytest.mark.parametrize("family", FAMILIES)
def test_terrain_shapes_and_types(family: str) -> None:
    t = generate_terrain(family, np.random.default_rng(0), difficulty=0.5)
    assert t.family in FAMILIES
    assert t.boxes.dtype == np.float64 and t.boxes.ndim == 2 and t.boxes.shape[1] == 10
    assert t.is_wall.dtype == bool and t.is_wall.shape == (len(t.boxes),)
    assert t.elevation.heights_m.dtype == np.float32
    assert t.elevation.resolution_m <= 0.02
    assert t.start_xy_m.shape == (2,)
    assert t.course_xy_m.ndim == 2 and t.course_xy_m.shape[1] == 2 and len(t.course_xy_m) >= 2
    xmin, xmax, ymin, ymax = t.bounds_xy_m
    ex = t.elevation.extent_xy_m
    assert ex[0] < xmin and ex[1] > xmax and ex[2] < ymin and ex[3] > ymax
    json.dumps(t.to_dict())
    json.dumps(t.params)


@pytest.mark.parametrize("family", FAMILIES)
def test_same_seed_is_byte_identical(family: str) -> None:
    a = generate_terrain(family, level_seed=12345, difficulty=0.7)
    b = generate_terrain(family, level_seed=12345, difficulty=0.7)
    c = generate_terrain(family, level_seed=12346, difficulty=0.7)
    assert a.boxes.tobytes() == b.boxes.tobytes()
    assert a.elevation.heights_m.tobytes() == b.elevation.heights_m.tobytes()
    assert a.params == b.params
    assert a.params != c.params or a.boxes.tobytes() != c.boxes.tobytes()


def test_rng_only_picks_the_level_seed() -> None:
    t = generate_terrain("step", np.random.default_rng(7), difficulty=0.3)
    again = generate_terrain("step", level_seed=t.level_seed, difficulty=0.3)
    assert split_of(t.level_seed) == "train"
    assert t.boxes.tobytes() == again.boxes.tobytes()


def test_overrides_replace_and_keep_the_rest() -> None:
    base = generate_terrain("step", level_seed=99, difficulty=0.5)
    over = generate_terrain("step", level_seed=99, difficulty=0.5, overrides={"height_m": 0.3, "approach_deg": 45})
    assert over.params["height_m"] == 0.3 and over.params["approach_deg"] == 45.0
    assert over.params["side"] == base.params["side"]
    assert over.params["start_distance_m"] == base.params["start_distance_m"]


@pytest.mark.parametrize(
    "family, overrides, words",
    [
        ("step", {"heigth_m": 0.2}, ["heigth_m", "height_m", "approach_deg"]),
        ("step", {"height_m": 0.5}, ["height_m", "0.5", "[-0.4, 0.4]"]),
        ("step", {"height_m": 0.01}, ["height_m", "0.05"]),
        ("step", {"approach_deg": 80}, ["approach_deg", "[0, 75]"]),
        ("step", {"side": "up"}, ["side", "left", "right"]),
        ("slope", {"incline_deg": 40}, ["incline_deg", "[0, 35]"]),
        ("slope", {"approach_deg": "steep"}, ["approach_deg"]),
    ],
)
def test_bad_parameters_raise_with_allowed_values(family: str, overrides: dict, words: list[str]) -> None:
    with pytest.raises(ValueError) as err:
        generate_terrain(family, level_seed=1, overrides=overrides)
    for w in words:
        assert w in str(err.value)


def test_bad_family_and_difficulty() -> None:
    with pytest.raises(ValueError, match="allowed"):
        generate_terrain("lava", level_seed=1)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        generate_terrain("step", level_seed=1, difficulty=1.5)


def test_parameter_tables_document_units_and_ranges() -> None:
    for family, table in PARAMETER_TABLES.items():
        assert table, family
        for p in table:
            assert p.unit and p.doc and p.range_text()


def test_level_seed_splits_are_disjoint() -> None:
    rng = np.random.default_rng(0)
    train = {sample_level_seed("train", rng) for _ in range(2000)}
    test = {sample_level_seed("test", rng) for _ in range(2000)}
    val = {sample_level_seed("validation", rng) for _ in range(2000)}
    assert not train & test and not train & val and not val & test
    assert {split_of(s) for s in train} == {"train"}
    assert {split_of(s) for s in test} == {"test"}
    assert max(train) < 2**30 <= min(val) and max(val) < 2**31 <= min(test) and max(test) < 2**32
    assert level_seed_for("test", 0) == 2**31 and level_seed_for("train", 5) == 5
    assert split_of(level_seed_for("validation", 3)) == "validation"
    with pytest.raises(ValueError, match="split"):
        level_seed_for("dev", 0)
    with pytest.raises(ValueError):
        split_of(2**32)


def test_elevation_sample_is_bilinear_and_clamped() -> None:
    hm = np.array([[0.0, 1.0, 2.0], [10.0, 11.0, 12.0]], dtype=np.float32)
    emap = ElevationMap(hm, np.array([1.0, 2.0]), 0.5)
    pts = np.array([[1.0, 2.0], [1.25, 2.0], [1.5, 2.25], [0.0, 0.0], [9.0, 9.0], [1.75, 2.5]])
    np.testing.assert_allclose(emap.sample(pts), [0.0, 0.5, 6.0, 0.0, 12.0, 11.5], atol=1e-5)
    grid = emap.sample(np.zeros((4, 5, 2)) + [1.25, 2.25])
    assert grid.shape == (4, 5) and grid.dtype == np.float32
    np.testing.assert_allclose(grid, 5.5, atol=1e-5)


def test_rasterised_step_edge_matches_the_edge_line() -> None:
    t = generate_terrain("step", level_seed=3, overrides={"height_m": 0.3, "approach_deg": 40, "side": "left"})
    e = edge_crossing(DEFAULT_SPEC, 40, "left", t.params["start_distance_m"])
    xs, ys = t.elevation.cell_centres()
    x, y = np.meshgrid(xs, ys)
    signed = (x - e.edge_x_m) * e.normal[0] + y * e.normal[1]
    expected = np.where(signed >= 0, 0.3, 0.0)
    np.testing.assert_array_equal(t.elevation.heights_m, expected.astype(np.float32))


def test_rasterised_slope_is_the_plane() -> None:
    t = generate_terrain("slope", level_seed=3, overrides={"incline_deg": 30, "approach_deg": 40, "side": "right"})
    e = edge_crossing(DEFAULT_SPEC, 40, "right", t.params["start_distance_m"])
    xs, ys = t.elevation.cell_centres()
    x, y = np.meshgrid(xs, ys)
    plane = np.maximum(0.0, math.tan(math.radians(30)) * ((x - e.edge_x_m) * e.normal[0] + y * e.normal[1]))
    np.testing.assert_allclose(t.elevation.heights_m, plane, atol=2e-6)


def test_rasterise_tilted_box_agrees_with_direct_top() -> None:
    boxes = np.stack(
        [
            box_row((0.3, -0.2, 0.1), (0.4, 0.25, 0.15), yaw_rad=0.7, pitch_rad=0.4),
            box_row((-0.5, 0.4, 0.05), (0.203, 0.307, 0.2), yaw_rad=0.0),
            box_row((0.0, 0.6, 0.3), (0.5, 0.05, 0.3), yaw_rad=1.1),
        ]
    )
    emap = rasterise_boxes(boxes, (-1.2, 1.2, -1.0, 1.0), 0.02)
    xs, ys = emap.cell_centres()
    pts = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    direct = np.maximum(0.0, box_top_z(boxes, pts).max(axis=0)).reshape(emap.shape)
    np.testing.assert_allclose(emap.heights_m, direct, atol=1e-6)
    assert emap.heights_m.max() > 0.4


def test_course_helpers_on_a_straight_course() -> None:
    t = generate_terrain("step", level_seed=4, overrides={"height_m": 0.2, "approach_deg": 0})
    goal = t.course_xy_m[-1]
    assert t.progress(t.start_xy_m) == pytest.approx(0.0)
    assert t.progress(goal) == pytest.approx(1.0)
    assert t.progress(goal / 2 + [0, 0.7]) == pytest.approx(0.5)
    assert t.lateral_offset_m(goal / 2 + [0, 0.7]) == pytest.approx(0.7)
    assert t.course_heading(goal / 3) == pytest.approx(0.0)
    assert not t.reached_goal(goal - [0.01, 0])
    assert t.reached_goal(goal + [0.01, 0.5])
    both = t.reached_goal(np.array([goal - [0.01, 0], goal + [0.01, 0]]))
    assert both.tolist() == [False, True]


def test_docs_parameter_tables_are_current() -> None:
    from crawler_gym.terrain import parameter_tables_markdown

    readme = REPO_ROOT / "docs" / "terrain" / "README.md"
    if not readme.exists():
        pytest.skip("docs/terrain/README.md not in this checkout")
    assert parameter_tables_markdown() in readme.read_text(), (
        "docs/terrain/README.md is stale: paste crawler_gym.terrain.parameter_tables_markdown() into it"
    )
