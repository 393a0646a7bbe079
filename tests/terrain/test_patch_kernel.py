"""The compiled observation patch gives the NumPy sampler's heights bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawler_gym.contract import HEIGHTMAP_CLIP_M, PATCH_GRID
from crawler_gym.terrain import generate_terrain
from crawler_gym.terrain.elevation import ElevationMap

CELLS = PATCH_GRID.cell_centres_base()
XS, YS = CELLS[:, 0, 0].copy(), CELLS[0, :, 1].copy()


def _numpy_patch(
    elevation: ElevationMap, x: float, y: float, yaw: float, offset: float, xs: np.ndarray = XS, ys: np.ndarray = YS
) -> tuple[np.ndarray, np.ndarray]:
    """The env's patch before the kernel: sample_rotated_grid, less the height, clipped."""
    heights = elevation.sample_rotated_grid(np.array([x, y]), yaw, xs, ys)
    heights -= np.float32(offset)
    return heights, np.clip(heights, -HEIGHTMAP_CLIP_M, HEIGHTMAP_CLIP_M).astype(np.float32)


def _kernel_patch(
    elevation: ElevationMap, x: float, y: float, yaw: float, offset: float, xs: np.ndarray = XS, ys: np.ndarray = YS
) -> tuple[np.ndarray, np.ndarray]:
    raw, clipped = np.empty((len(xs), len(ys)), np.float32), np.empty((len(xs), len(ys)), np.float32)
    elevation.sample_patch(x, y, math.cos(yaw), math.sin(yaw), xs, ys, offset, HEIGHTMAP_CLIP_M, raw, clipped)
    return raw, clipped


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype == np.float32 and np.array_equal(a.view(np.uint32), b.view(np.uint32))


@pytest.mark.parametrize("family", ["step", "stairs", "random_steps"])
def test_the_kernel_gives_the_numpy_patch_on_levels_inside_and_beyond_their_map(family: str) -> None:
    terrain = generate_terrain(family, level_seed=5)
    elevation = terrain.elevation
    xmin, xmax, ymin, ymax = elevation.extent_xy_m
    rng = np.random.default_rng(0)
    poses = [
        (float(terrain.start_xy_m[0]), float(terrain.start_xy_m[1]), yaw, 0.1)
        for yaw in (0.0, math.pi / 2, -math.pi, 3.0)
    ]
    for _ in range(200):  # beyond the map by 2 m on every side: the edge cells are taken
        x, y = rng.uniform(xmin - 2.0, xmax + 2.0), rng.uniform(ymin - 2.0, ymax + 2.0)
        poses.append((x, y, rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0)))  # heights beyond the clip too
    for pose in poses:
        raw, clipped = _kernel_patch(elevation, *pose)
        raw_np, clipped_np = _numpy_patch(elevation, *pose)
        assert _same_bits(raw, raw_np) and _same_bits(clipped, clipped_np), pose


def test_the_kernel_keeps_numpys_signed_zeros() -> None:
    """Cells at +-0.0 of a frame at the map's origin, over a map of signed zeros: coordinates of -0.0
    meet the clip's 0.0 bound (NumPy's clip keeps them -0.0) and the heights' zeros keep or lose
    their signs through the interpolation; the kernel gives the same signed zeros."""
    heights = np.zeros((6, 5), np.float32)
    heights[::2] = -0.0
    elevation = ElevationMap(heights, np.array([0.0, 0.0]), 0.02)
    zeros = np.array([-0.0, 0.0, 0.01])
    for x, y in ((-0.0, -0.0), (0.0, 0.0), (-0.0, 0.01), (0.02, -0.0)):
        for yaw in (0.0, -0.0):
            for offset in (0.0, -0.0):
                raw, clipped = _kernel_patch(elevation, x, y, yaw, offset, zeros, zeros)
                raw_np, clipped_np = _numpy_patch(elevation, x, y, yaw, offset, zeros, zeros)
                assert _same_bits(raw, raw_np) and _same_bits(clipped, clipped_np), (x, y, yaw, offset)
    u = np.add.outer(-0.0 * 50.0 + zeros * 50.0, zeros * (-0.0 * 50.0))  # sample_rotated_grid's u at yaw 0
    assert np.signbit(u[0, 1]) and u[0, 1] == 0.0  # the clip's tie is met


def test_a_float64_map_takes_the_numpy_path() -> None:
    xs = np.arange(0.0, 4.0, 0.02)
    x, y = np.meshgrid(xs, xs, indexing="xy")
    elevation = ElevationMap(np.sin(x) * np.cos(y) * 4.0, np.array([0.0, 0.0]), 0.02)
    raw, clipped = _kernel_patch(elevation, 2.0, 1.5, 0.7, 0.2)
    heights = elevation.sample_rotated_grid(np.array([2.0, 1.5]), 0.7, XS, YS) - np.float32(0.2)
    assert np.array_equal(raw, heights.astype(np.float32))
    assert np.array_equal(clipped, np.clip(heights, -HEIGHTMAP_CLIP_M, HEIGHTMAP_CLIP_M).astype(np.float32))
    assert clipped.max() == np.float32(HEIGHTMAP_CLIP_M) and raw.max() > HEIGHTMAP_CLIP_M  # the clip acts


def test_the_kernel_writes_into_any_layout() -> None:
    elevation = generate_terrain("step", level_seed=2).elevation
    x, y = (float(v) for v in generate_terrain("step", level_seed=2).start_xy_m)
    raw, clipped = np.empty(PATCH_GRID.shape[::-1], np.float32).T, np.empty((64, 96), np.float32)[:, ::2]
    elevation.sample_patch(x, y, math.cos(0.4), math.sin(0.4), XS, YS, 0.1, HEIGHTMAP_CLIP_M, raw, clipped)
    raw_np, clipped_np = _numpy_patch(elevation, x, y, 0.4, 0.1)
    assert _same_bits(np.ascontiguousarray(raw), raw_np) and _same_bits(np.ascontiguousarray(clipped), clipped_np)
