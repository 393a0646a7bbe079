"""GridMap layers against analytic cases (flat, step, slope), the paper's inequalities, crops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawler_gym.robot.spec import DEFAULT_SPEC
from crawler_gym.terrain import generate_terrain
from crawler_gym.terrain.common import edge_crossing
from crawler_gym.terrain.gridmap import (
    PATCH_SHAPE,
    GridMap,
    GridMapParams,
    crop_points,
    expansion_layer,
    robot_centred_crop,
    separable_median,
    smoothed_layer,
)

RES = 0.04
R = DEFAULT_SPEC.pulley_radius_m


def test_paper_parameters_satisfy_inequalities_under_half_width_reading() -> None:
    rep = GridMapParams().check_inequalities(DEFAULT_SPEC)
    assert rep.support_x_m == pytest.approx(1.20)
    assert rep.need_x_m == pytest.approx(2 * 0.29 + 0.45)
    assert rep.support_y_m == pytest.approx(0.88)
    assert rep.limit_y_m == pytest.approx(0.92)
    assert rep.holds
    GridMapParams().validate(DEFAULT_SPEC)


def test_violating_parameters_are_refused() -> None:
    with pytest.raises(ValueError, match=r"\(2\).*fails"):
        GridMapParams(k3x=5).validate(DEFAULT_SPEC)
    with pytest.raises(ValueError, match=r"\(3\).*fails"):
        GridMapParams(k3y=12).validate(DEFAULT_SPEC)
    with pytest.raises(ValueError, match="k1"):
        GridMapParams(k1=-1)
    with pytest.raises(ValueError):
        GridMap(np.zeros((10, 10)), params=GridMapParams(k3x=5))


def test_flat_ground() -> None:
    gm = GridMap(np.zeros((50, 50)))
    np.testing.assert_allclose(gm.layer("expansion"), R, atol=1e-12)
    np.testing.assert_allclose(gm.layer("smoothed"), 0.0, atol=1e-12)
    np.testing.assert_allclose(gm.gradient("smoothed", np.array([[0.5, 0.5], [1.9, 0.1]])), 0.0, atol=1e-12)
    raised = GridMap(np.full((50, 50), 0.3))
    np.testing.assert_allclose(raised.layer("expansion"), 0.3 + R, atol=1e-12)
    np.testing.assert_allclose(raised.layer("smoothed"), 0.3, atol=1e-12)


def _step(nx: int, ny: int, i_edge: int, height: float) -> np.ndarray:
    h = np.zeros((nx, ny))
    h[i_edge:, :] = height
    return h


@pytest.mark.parametrize("height", [0.05, 0.3])
def test_expansion_rounds_a_step_with_a_quarter_circle(height: float) -> None:
    i_edge = 25
    h = _step(50, 20, i_edge, height)
    hf = expansion_layer(h, RES, R)
    x = RES * np.arange(50)
    x_edge = x[i_edge]  # the first high cell's centre is where the discrete edge lies
    d = x_edge - x
    circle = np.where(d <= R + 1e-12, height + np.sqrt(np.clip(R**2 - d**2, 0, None)), -np.inf)
    analytic = np.where(d <= 0, height + R, np.maximum(R, circle))
    np.testing.assert_allclose(hf[:, 10], analytic, atol=1e-12)
    # The quarter circle starts a full r before the edge: the cells within r rise above the flat r.
    assert hf[i_edge - 1, 10] == pytest.approx(height + math.sqrt(R**2 - RES**2))
    assert hf[i_edge - 3, 10] == pytest.approx(max(R, 0.0))
    # Along y nothing changes.
    np.testing.assert_allclose(hf, np.repeat(hf[:, 10:11], 20, axis=1), atol=1e-12)


def test_expansion_of_a_rotated_step_crop_is_within_a_cell_of_analytic() -> None:
    t = generate_terrain("step", level_seed=7, overrides={"height_m": 0.3, "approach_deg": 30, "side": "left"})
    e = edge_crossing(DEFAULT_SPEC, 30, "left", t.params["start_distance_m"])
    base, yaw = np.array([e.edge_x_m - 0.2, 0.1]), 0.4
    gm = GridMap.from_crop(t.elevation, base, yaw)
    pts_world = crop_points(base, yaw)
    dist = (pts_world - [e.edge_x_m, 0.0]) @ e.normal  # signed distance to the edge line
    hf = gm.layer("expansion")

    def analytic(d: np.ndarray) -> np.ndarray:
        near = np.where(-d <= R, 0.3 + np.sqrt(np.clip(R**2 - d**2, 0, None)), -np.inf)
        return np.where(d >= 0, 0.3 + R, np.maximum(R, near))

    # Moving the edge by one cell diagonal (either way) brackets the discrete layer: the disc's
    # offsets and the crop's sample points sit on the grid, not on the edge's normal, and the
    # crop's bilinear look-up blurs the edge over one world cell.
    cell = math.sqrt(2) * (RES + t.elevation.resolution_m)
    lo = analytic(dist - cell)
    hi = analytic(dist + cell)
    assert np.all(hf >= lo - 1e-5) and np.all(hf <= hi + 1e-5)
    assert np.mean(np.abs(hf - analytic(dist)) < 0.01) > 0.9


def test_smoothed_layer_of_a_step_is_continuous_and_monotone() -> None:
    nx, ny, i_edge, height = 120, 48, 60, 0.3
    hr = smoothed_layer(_step(nx, ny, i_edge, height), GridMapParams())
    profile = hr[:, ny // 2]
    assert np.all(np.diff(profile) >= -1e-12)  # monotone
    # Continuous: no jump between neighbours larger than a small part of the step.
    assert np.max(np.diff(profile)) < 0.1 * height
    # The ramp spans about the dilation+box support; far away it is the terrain itself.
    assert profile[0] == pytest.approx(0.0, abs=1e-3) and profile[-1] == pytest.approx(height, abs=1e-3)
    # The dilation (k2) shifts the ramp toward the low side: it starts rising before the edge.
    assert profile[i_edge - 5] > 0.05 * height
    np.testing.assert_allclose(hr, np.repeat(hr[:, :1], ny, axis=1), atol=1e-9)


@pytest.mark.parametrize("incline_deg, direction_deg", [(10.0, 0.0), (30.0, 90.0), (20.0, 35.0)])
def test_slope_gradient_is_tan_of_its_angle(incline_deg: float, direction_deg: float) -> None:
    n = 140
    x = RES * np.arange(n)
    a, phi = math.radians(incline_deg), math.radians(direction_deg)
    plane = math.tan(a) * (x[:, None] * math.cos(phi) + x[None, :] * math.sin(phi))
    gm = GridMap(plane)
    expected = math.tan(a) * np.array([math.cos(phi), math.sin(phi)])
    pts = np.array([[2.8, 2.8], [2.5, 3.0], [3.1, 2.6]])  # interior: filter supports stay inside
    np.testing.assert_allclose(gm.gradient("elevation", pts), np.tile(expected, (3, 1)), atol=1e-9)
    np.testing.assert_allclose(gm.gradient("smoothed", pts), np.tile(expected, (3, 1)), atol=1e-6)
    np.testing.assert_allclose(gm.gradient("expansion", pts), np.tile(expected, (3, 1)), atol=1e-6)
    assert gm.height("elevation", pts[0]) == pytest.approx(math.tan(a) * 2.8 * (math.cos(phi) + math.sin(phi)))


def test_separable_median_keeps_planes_and_straight_edges_and_removes_spikes() -> None:
    x = RES * np.arange(60)
    plane = 0.3 * x[:, None] + 0.2 * x[None, :]
    np.testing.assert_allclose(separable_median(plane, 7)[10:-10, 10:-10], plane[10:-10, 10:-10], atol=1e-12)
    i, j = np.meshgrid(np.arange(60), np.arange(60), indexing="ij")
    edge = np.where(0.6 * i + 0.8 * j >= 40.3, 0.2, 0.0)
    np.testing.assert_array_equal(separable_median(edge, 7), edge)
    spiky = np.zeros((40, 40))
    spiky[20, 20] = 1.0
    spiky[5:8, 30:33] = 0.5  # 3 x 3 pole, narrower than k + 1 = 8 cells
    np.testing.assert_array_equal(separable_median(spiky, 7), 0.0)


@pytest.mark.parametrize("pad_mode", ["edge", "symmetric"])
@pytest.mark.parametrize("half_width", [1, 3, 7, 12, 16])
def test_separable_median_is_the_exact_windowed_median(half_width: int, pad_mode: str) -> None:
    # The 1-D filter over all lines laid end to end must give the very values np.median of each
    # padded window gives, ties included (heights rounded to centimetres repeat a lot).
    rng = np.random.default_rng(half_width)
    h = np.round(rng.normal(0.0, 0.1, size=(2, 37, 29)), 2)
    expected = h
    for axis in (-2, -1):
        pad = [(0, 0)] * 3
        pad[axis] = (half_width, half_width)
        padded = np.pad(expected, pad, mode=pad_mode)
        n = expected.shape[axis]
        windows = np.stack([np.take(padded, np.arange(s, s + n), axis=axis) for s in range(2 * half_width + 1)])
        expected = np.median(windows, axis=0)
    np.testing.assert_array_equal(separable_median(h, half_width, pad_mode), expected)
    np.testing.assert_array_equal(
        separable_median(h.astype(np.float32), half_width, pad_mode), expected.astype(np.float32)
    )


def test_smoothed_layer_linear_stages_match_scipy_filters() -> None:
    from scipy import ndimage

    rng = np.random.default_rng(3)
    h = rng.uniform(0.0, 0.3, size=(64, 48))
    p = GridMapParams()
    m = ndimage.maximum_filter(separable_median(h, p.k1), size=2 * p.k2 + 1, mode="nearest")
    chain = ndimage.gaussian_filter(
        ndimage.uniform_filter(m, size=(2 * p.k3x + 1, 2 * p.k3y + 1), mode="nearest"), p.sigma, mode="nearest"
    )
    np.testing.assert_allclose(smoothed_layer(h, p), chain, atol=1e-12)


@pytest.mark.parametrize("edge_fraction", [0.05, 0.3, 0.5, 0.7, 0.95])
def test_expansion_margin_covers_an_edge_anywhere_between_cell_centres(edge_fraction: float) -> None:
    # A 0.2 m riser at x_e, a fraction of a cell past a cell centre, sampled at the centres. Its true
    # expansion D(x; x_e) is the quarter circle of radius r before x_e. The grid sees the riser at the
    # first high centre, up to a cell late; a margin of m cells moves it m cells earlier, so h_F lies
    # between D with the edge moved (1 - m) cells later and D with it m cells earlier: with m = 1 it
    # never under-dilates, with m = 0.5 it errs by at most half a cell either way.
    height, i_low = 0.2, 20
    x = RES * np.arange(50)
    x_edge = x[i_low] + edge_fraction * RES
    h = np.where(x >= x_edge, height, 0.0)[:, None].repeat(5, axis=1)

    def expanded(edge_m: float) -> np.ndarray:
        d = edge_m - x
        quarter = np.where(d <= R, height + np.sqrt(np.clip(R**2 - d**2, 0.0, None)), R)
        return np.where(d <= 0, height + R, np.maximum(R, quarter))

    disc_tol = 0.003  # the discrete disc approaches the continuous one from below by up to ~2 mm
    for margin in (0.0, 0.5, 1.0):
        hf = expansion_layer(h, RES, R, margin)[:, 2]
        assert np.all(hf >= expanded(x_edge + (1 - margin) * RES) - disc_tol), margin
        assert np.all(hf <= expanded(x_edge - margin * RES) + 1e-12), margin
    # Flat ground stays at r whatever the margin; a plane of slope a rises by margin * res * tan(a).
    flat = expansion_layer(np.zeros((20, 20)), RES, R, 0.5)
    np.testing.assert_allclose(flat, R, atol=1e-12)
    # (Against the continuous dilation h + r sqrt(1 + g^2), which the discrete disc approaches from below.)
    g = 0.3  # 16.7 deg
    plane = g * RES * np.arange(30)[:, None].repeat(30, axis=1)
    continuous = plane + R * math.sqrt(1 + g * g)
    for margin in (0.5, 1.0):
        lift = (expansion_layer(plane, RES, R, margin) - continuous)[10:20, 10:20]
        assert -0.003 <= float(lift.min()) and float(lift.max()) <= margin * RES * g + 1e-12
    with pytest.raises(ValueError, match="margin_cells"):
        expansion_layer(h, RES, R, -1.0)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("radius_m, margin", [(R, 0.0), (R, 0.5), (R, 1.0), (0.13, 0.0), (0.01, 0.0)])
def test_expansion_is_exactly_the_max_over_the_disc(dtype, radius_m: float, margin: float) -> None:
    # The layer is computed a lift at a time on column-span maxima (gridmap._disc_plan): it must give
    # bit for bit the definition, max over every disc offset d of h(p + d) + lift(d), edge-clamped.
    from crawler_gym.terrain.gridmap import _disc_offsets

    rng = np.random.default_rng(3)
    h = np.round(rng.uniform(-0.3, 0.3, size=(2, 23, 17)), 2).astype(dtype)  # ties, as on box terrain
    offsets, lift = _disc_offsets(RES, radius_m, margin)
    m = int(np.abs(offsets).max())
    padded = np.pad(h, ((0, 0), (m, m), (m, m)), mode="edge")
    expected = np.full(h.shape, -np.inf, dtype)
    for (di, dj), z in zip(offsets, lift.astype(dtype)):
        expected = np.maximum(expected, padded[:, m + di : m + di + 23, m + dj : m + dj + 17] + z)
    got = expansion_layer(h, RES, radius_m, margin)
    assert got.dtype == dtype
    np.testing.assert_array_equal(got, expected)


def test_layers_work_on_batches() -> None:
    rng = np.random.default_rng(0)
    batch = rng.uniform(0, 0.3, size=(3, 2, 30, 20))
    hf = expansion_layer(batch, RES, R)
    hr = smoothed_layer(batch, GridMapParams())
    assert hf.shape == batch.shape and hr.shape == batch.shape
    for idx in np.ndindex(3, 2):
        np.testing.assert_allclose(hf[idx], expansion_layer(batch[idx], RES, R), atol=1e-12)
        np.testing.assert_allclose(hr[idx], smoothed_layer(batch[idx], GridMapParams()), atol=1e-12)


def test_robot_centred_crop_follows_equation_1() -> None:
    t = generate_terrain("step", level_seed=9, overrides={"height_m": 0.2, "approach_deg": 0})
    edge_x = edge_crossing(DEFAULT_SPEC, 0, "left", t.params["start_distance_m"]).edge_x_m
    # Robot 0.51 m before the edge, heading +x: the step appears 0.51 m ahead in the base frame
    # (cell centres at -1.18, -1.14, ...; the edge falls between two of them).
    crop = robot_centred_crop(t.elevation, np.array([edge_x - 0.51, 0.0]), 0.0)
    assert crop.shape == PATCH_SHAPE and crop.dtype == np.float32
    bx = -1.20 + RES * (np.arange(PATCH_SHAPE[0]) + 0.5)
    np.testing.assert_allclose(crop[:, 24], np.where(bx >= 0.51, 0.2, 0.0), atol=1e-5)
    # Heading +y (yaw 90 deg) at the same spot: the step lies to the robot's right (negative base y).
    crop = robot_centred_crop(t.elevation, np.array([edge_x - 0.51, 0.0]), math.pi / 2)
    by = -0.96 + RES * (np.arange(PATCH_SHAPE[1]) + 0.5)
    np.testing.assert_allclose(crop[30, :], np.where(by <= -0.51, 0.2, 0.0), atol=1e-5)
    # The same cell centres as the env's observation grid.
    contract = pytest.importorskip("crawler_gym.contract")
    np.testing.assert_allclose(crop_points(np.zeros(2), 0.0), contract.PatchGrid().cell_centres_base(), atol=1e-12)
    # Batched poses give the same as one at a time.
    poses = np.array([[edge_x - 0.5, 0.0], [edge_x, 0.3]])
    yaws = np.array([0.0, 0.7])
    both = robot_centred_crop(t.elevation, poses, yaws)
    np.testing.assert_allclose(both[1], robot_centred_crop(t.elevation, poses[1], 0.7))


def test_unknown_layer() -> None:
    with pytest.raises(ValueError, match="allowed"):
        GridMap(np.zeros((8, 8))).height("roughness", np.zeros(2))


def _patch_edge_leak(
    params: GridMapParams, levels_per_family: int = 10, poses_per_level: int = 6
) -> dict[str, np.ndarray]:
    """Per family, (poses, 2): max |h_R(patch) - h_R(ample terrain)| (m) and max slope difference
    (deg) over where the controller reads h_R (body and flippers, x in [-0.6, 0.8] m, |y| <= 0.35 m),
    for poses along levels' courses; the patch's ``params.boundary`` stands in for the terrain beyond it."""
    from crawler_gym.terrain import FAMILIES
    from crawler_gym.terrain.gridmap import PATCH_RESOLUTION_M, PATCH_X_MIN_M

    res = PATCH_RESOLUTION_M
    pad = 40  # cells added on each side: more than the chain's support (about 1.3 m in x, 1.1 m in y)
    big_shape = (PATCH_SHAPE[0] + 2 * pad, PATCH_SHAPE[1] + 2 * pad)
    y_min = -PATCH_SHAPE[1] * res / 2
    xs = PATCH_X_MIN_M + res * (np.arange(PATCH_SHAPE[0]) + 0.5)
    ys = y_min + res * (np.arange(PATCH_SHAPE[1]) + 0.5)
    region = (xs[:, None] >= -0.6) & (xs[:, None] <= 0.8) & (np.abs(ys[None, :]) <= 0.35)
    out = {}
    for family in FAMILIES:
        if family == "mixed":  # its levels are the other families'
            continue
        leaks = []
        for i in range(levels_per_family):
            t = generate_terrain(family, level_seed=20_000 + i, difficulty=0.5 + 0.5 * (i % 2))
            rng = np.random.default_rng(i)
            course = t.course_xy_m
            for s in rng.uniform(0.0, 1.0, size=poses_per_level):
                k = min(int(s * (len(course) - 1)), len(course) - 2)
                a, b = course[k], course[k + 1]
                xy = a + (b - a) * (s * (len(course) - 1) - k)
                yaw = math.atan2(b[1] - a[1], b[0] - a[0]) + rng.uniform(-0.3, 0.3)
                small = robot_centred_crop(t.elevation, xy, yaw, PATCH_SHAPE, res, PATCH_X_MIN_M, y_min)
                big = robot_centred_crop(
                    t.elevation, xy, yaw, big_shape, res, PATCH_X_MIN_M - pad * res, y_min - pad * res
                )
                hr_small = smoothed_layer(small.astype(np.float64), params)
                hr_big = smoothed_layer(big.astype(np.float64), GridMapParams())[pad:-pad, pad:-pad]
                slope_small = np.arctan(np.stack(np.gradient(hr_small, res), -1)[region])
                slope_big = np.arctan(np.stack(np.gradient(hr_big, res), -1)[region])
                leaks.append(
                    (np.abs(hr_small - hr_big)[region].max(), np.degrees(np.abs(slope_small - slope_big)).max())
                )
        out[family] = np.array(leaks)
    return out


def test_the_patch_edge_leaks_little_into_where_the_controller_reads_the_smoothed_layer() -> None:
    """h_R's chain reaches beyond the 64 x 48 patch, so its edge clamping leaks in; the patch is
    sized so that, where the controller evaluates h_R, the typical leak stays small, and the default
    boundary (edge clamping) leaks less than reflecting the patch."""
    nearest = _patch_edge_leak(GridMapParams(boundary="nearest"))
    for family, leaks in nearest.items():
        median_height_m, median_slope_deg = np.median(leaks, axis=0)
        assert median_height_m < 0.01, family
        assert median_slope_deg < 2.0, family
    reflect = _patch_edge_leak(GridMapParams(boundary="reflect"))
    assert (
        np.median(np.concatenate(list(nearest.values())), axis=0)[0]
        < np.median(np.concatenate(list(reflect.values())), axis=0)[0]
    )
