"""ElevationMap: ground-truth 2.5D heights of a level, rasterised from its boxes."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from crawler_gym.terrain.geometry import box_footprint_corners, quat_to_matrix
from crawler_gym.terrain.patch_kernel import sample_patch

DEFAULT_RESOLUTION_M = 0.02


@dataclass(frozen=True, eq=False)
class ElevationMap:
    """Heights (metres, float32) on a regular grid; row index i runs along y, column j along x.

    ``heights_m[i, j]`` is the height at world (origin_x + j * res, origin_y + i * res), i.e.
    ``origin_xy_m`` is the centre of cell [0, 0]. Look-ups outside the grid take the nearest edge
    cell (the map of a level covers its bounds plus a margin wider than any observation patch, so
    in-bounds look-ups never leave it).
    """

    heights_m: np.ndarray
    origin_xy_m: np.ndarray
    resolution_m: float

    def __post_init__(self) -> None:
        if self.heights_m.ndim != 2 or min(self.heights_m.shape) < 2:
            raise ValueError(f"heights_m must be (H, W) with H, W >= 2, got {self.heights_m.shape}")
        if not self.resolution_m > 0:
            raise ValueError(f"resolution_m must be > 0, got {self.resolution_m}")

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.heights_m.shape[0]), int(self.heights_m.shape[1]))

    @property
    def extent_xy_m(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the cell centres."""
        h, w = self.shape
        ox, oy = float(self.origin_xy_m[0]), float(self.origin_xy_m[1])
        return (ox, ox + (w - 1) * self.resolution_m, oy, oy + (h - 1) * self.resolution_m)

    def with_noise(self, std_m: float, rng: np.random.Generator) -> ElevationMap:
        """A copy with Gaussian noise of ``std_m`` added to every cell's height (a mapped terrain's error)."""
        noise = rng.normal(0.0, std_m, self.heights_m.shape).astype(np.float32)
        return ElevationMap(self.heights_m + noise, self.origin_xy_m, self.resolution_m)

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """x (W,) and y (H,) coordinates of the cell centres."""
        h, w = self.shape
        xs = self.origin_xy_m[0] + self.resolution_m * np.arange(w)
        ys = self.origin_xy_m[1] + self.resolution_m * np.arange(h)
        return xs, ys

    def sample(self, xy: np.ndarray) -> np.ndarray:
        """Bilinear heights at world points ``xy`` (..., 2) -> (...) float32, edge-clamped."""
        xy = np.asarray(xy, dtype=np.float64)
        u = (xy[..., 0] - self.origin_xy_m[0]) * (1.0 / self.resolution_m)
        v = (xy[..., 1] - self.origin_xy_m[1]) * (1.0 / self.resolution_m)
        return self._bilinear(u, v)

    def sample_rotated_grid(
        self, centre_xy_m: np.ndarray, yaw_rad: float, xs_m: np.ndarray, ys_m: np.ndarray
    ) -> np.ndarray:
        """Heights on the grid ``xs_m`` x ``ys_m`` of a frame at ``centre_xy_m`` rotated by ``yaw_rad``.

        Equal to ``sample`` of the rotated points, but the map coordinates of an affine grid are
        outer sums of two vectors, which saves building the (H, W, 2) point array (the env's
        observation patch, every step).
        """
        return self._rotated_grid(centre_xy_m, np.cos(yaw_rad), np.sin(yaw_rad), xs_m, ys_m)

    def _rotated_grid(
        self, centre_xy_m: np.ndarray, c: float, s: float, xs_m: np.ndarray, ys_m: np.ndarray
    ) -> np.ndarray:
        inv = 1.0 / self.resolution_m
        u0 = (centre_xy_m[0] - self.origin_xy_m[0]) * inv
        v0 = (centre_xy_m[1] - self.origin_xy_m[1]) * inv
        u = np.add.outer(u0 + xs_m * (c * inv), ys_m * (-s * inv))
        v = np.add.outer(v0 + xs_m * (s * inv), ys_m * (c * inv))
        return self._bilinear(u, v)

    def sample_patch(
        self,
        centre_x_m: float,
        centre_y_m: float,
        cos_yaw: float,
        sin_yaw: float,
        xs_m: np.ndarray,
        ys_m: np.ndarray,
        offset_m: float,
        clip_m: float,
        raw_out: np.ndarray,
        clipped_out: np.ndarray,
    ) -> None:
        """:meth:`sample_rotated_grid` less ``offset_m`` into ``raw_out`` (float32), and that clipped
        to +-``clip_m`` into ``clipped_out``: the env's observation patch, in one compiled pass
        (:mod:`crawler_gym.terrain.patch_kernel`) that gives the same bits. The frame's heading comes
        as its cosine and sine; the outputs are float32 arrays of shape (len(xs_m), len(ys_m)).
        """
        if self.heights_m.dtype != np.float32:  # the kernel's arithmetic is the float32 map's
            heights = self._rotated_grid(np.array([centre_x_m, centre_y_m]), cos_yaw, sin_yaw, xs_m, ys_m)
            heights -= np.float32(offset_m)
            raw_out[...] = heights
            clipped_out[...] = np.clip(heights, -clip_m, clip_m)
            return
        inv = 1.0 / self.resolution_m
        ox, oy = self._origin
        sample_patch(
            self.heights_m,
            (centre_x_m - ox) * inv,
            (centre_y_m - oy) * inv,
            cos_yaw * inv,
            -sin_yaw * inv,
            sin_yaw * inv,
            cos_yaw * inv,
            xs_m,
            ys_m,
            np.float32(offset_m),
            np.float32(clip_m),
            raw_out,
            clipped_out,
        )

    @functools.cached_property
    def _origin(self) -> tuple[float, float]:
        return float(self.origin_xy_m[0]), float(self.origin_xy_m[1])

    def _bilinear(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Bilinear interpolation at fractional cell coordinates (u along x, v along y), clamped."""
        h, w = self.shape
        np.clip(u, 0.0, w - 1.0, out=u)
        np.clip(v, 0.0, h - 1.0, out=v)
        j0 = np.minimum(u.astype(np.intp), w - 2)
        i0 = np.minimum(v.astype(np.intp), h - 2)
        fu = (u - j0).astype(np.float32)
        fv = (v - i0).astype(np.float32)
        flat = self.heights_m.reshape(-1)
        k = i0 * w + j0  # flat gathers are cheaper than 2-D fancy indexing
        h00 = flat.take(k)
        h01 = flat.take(k + 1)
        h10 = flat.take(k + w)
        h11 = flat.take(k + w + 1)
        top = h00 + (h01 - h00) * fu
        bottom = h10 + (h11 - h10) * fu
        return top + (bottom - top) * fv

    def nearest(self, xy: np.ndarray) -> np.ndarray:
        """Height of the cell containing each point (no interpolation), edge-clamped."""
        xy = np.asarray(xy, dtype=np.float64)
        h, w = self.shape
        j = np.clip(np.rint((xy[..., 0] - self.origin_xy_m[0]) / self.resolution_m), 0, w - 1).astype(np.intp)
        i = np.clip(np.rint((xy[..., 1] - self.origin_xy_m[1]) / self.resolution_m), 0, h - 1).astype(np.intp)
        return self.heights_m[i, j]


def rasterise_boxes(
    boxes: np.ndarray,
    extent_xy_m: tuple[float, float, float, float],
    resolution_m: float = DEFAULT_RESOLUTION_M,
) -> ElevationMap:
    """Top surface of ground (z = 0) and boxes, sampled at cell centres covering ``extent_xy_m``.

    Each box is evaluated only on the cells under its footprint's bounding rectangle, vectorised
    over those cells; tilted boxes give their exact (inclined) top face.
    """
    xmin, xmax, ymin, ymax = extent_xy_m
    w = int(np.floor((xmax - xmin) / resolution_m + 1e-9)) + 1
    h = int(np.floor((ymax - ymin) / resolution_m + 1e-9)) + 1
    origin = np.array([xmin, ymin], dtype=np.float64)
    heights = np.zeros((h, w), dtype=np.float64)
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 10)
    if len(boxes):
        corners = box_footprint_corners(boxes)
        lo = corners.min(axis=1)
        hi = corners.max(axis=1)
        rots = quat_to_matrix(boxes[:, 6:10])
        for k in range(len(boxes)):
            j0 = max(0, int(np.ceil((lo[k, 0] - xmin) / resolution_m - 1e-9)))
            j1 = min(w - 1, int(np.floor((hi[k, 0] - xmin) / resolution_m + 1e-9)))
            i0 = max(0, int(np.ceil((lo[k, 1] - ymin) / resolution_m - 1e-9)))
            i1 = min(h - 1, int(np.floor((hi[k, 1] - ymin) / resolution_m + 1e-9)))
            if j1 < j0 or i1 < i0:
                continue
            xs = xmin + resolution_m * np.arange(j0, j1 + 1) - boxes[k, 0]
            ys = ymin + resolution_m * np.arange(i0, i1 + 1) - boxes[k, 1]
            window = heights[i0 : i1 + 1, j0 : j1 + 1]
            _raster_box(window, xs, ys, boxes[k], rots[k])
    return ElevationMap(heights_m=heights.astype(np.float32), origin_xy_m=origin, resolution_m=float(resolution_m))


def _raster_box(window: np.ndarray, xs: np.ndarray, ys: np.ndarray, box: np.ndarray, rot: np.ndarray) -> None:
    """Raise ``window`` (rows = ys, cols = xs, relative to the box centre) to the box's top surface.

    In the box frame the vertical line through (x, y) is a_i + t b_i with a_i = x R[0,i] + y R[1,i]
    - c_z R[2,i] and b_i = R[2,i]; it is inside while |a_i + t b_i| <= e_i for all i, so its top is
    the smallest upper bound on t. b is constant per box, which keeps every operation 2-D.
    """
    eps = 1e-12
    half = box[3:6]
    b = rot[2, :]
    if abs(b[0]) < eps and abs(b[1]) < eps:
        # Upright box (any yaw): flat top at c_z + e_z over its rotated rectangle.
        top = box[2] + abs(b[2]) * half[2]
        c, s = rot[0, 0], rot[1, 0]
        if abs(s) < eps or abs(c) < eps:
            # Axis-aligned: the rectangle is a sub-window.
            ex, ey = (half[0], half[1]) if abs(s) < eps else (half[1], half[0])
            cols = np.abs(xs) <= ex + 1e-9
            rows = np.abs(ys) <= ey + 1e-9
            sub = window[np.ix_(rows, cols)]
            window[np.ix_(rows, cols)] = np.maximum(sub, top)
            return
        ax = xs[None, :] * rot[0, 0] + ys[:, None] * rot[1, 0]
        ay = xs[None, :] * rot[0, 1] + ys[:, None] * rot[1, 1]
        inside = (np.abs(ax) <= half[0] + 1e-9) & (np.abs(ay) <= half[1] + 1e-9)
        np.maximum(window, np.where(inside, top, -np.inf), out=window)
        return
    upper = np.full(window.shape, np.inf)
    lower = np.full(window.shape, -np.inf)
    inside = np.ones(window.shape, dtype=bool)
    for i in range(3):
        a = xs[None, :] * rot[0, i] + ys[:, None] * rot[1, i] - box[2] * b[i]
        if abs(b[i]) < eps:
            inside &= np.abs(a) <= half[i] + 1e-9
            continue
        t_hi = (half[i] - a) / b[i]
        t_lo = (-half[i] - a) / b[i]
        if b[i] < 0:
            t_hi, t_lo = t_lo, t_hi
        np.minimum(upper, t_hi, out=upper)
        np.maximum(lower, t_lo, out=lower)
    inside &= lower <= upper
    np.maximum(window, np.where(inside, upper, -np.inf), out=window)
