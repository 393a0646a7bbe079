"""The paper's grid map (section 2.1): elevation, expansion h_F and smoothed h_R layers.

Conventions
-----------
Grid-map arrays are indexed ``[..., i, j]`` with ``i`` along the base frame's x (forward) and
``j`` along its y (left): the observation patch is 64 (x) x 48 (y). Cell (i, j) sits at
``(x0 + i * res, y0 + j * res)``. Any leading dimensions are a batch. (The world
:class:`~crawler_gym.terrain.ElevationMap` is an image, rows along y; :func:`robot_centred_crop`
converts.) The base frame is equation (1): origin at (x, y, 0) below the robot centre, rotated by
the yaw only.

Layers
------
* ``expansion`` h_F (Yuan et al.): the height of a pulley centre of radius r resting on the
  terrain, ``max_{|d| <= r} h(p + d) + sqrt(r^2 - |d|^2)``: a grey dilation with a hemispherical
  structuring element. On flat ground it is r; at a step edge it rounds the corner with a
  quarter circle of radius r; next to a wall it rises to the wall's height within r of it. The
  skeleton (straight links between pulley centres) touching h_F means the real belt touches.
* ``smoothed`` h_R (after TAMOLS, Jenelten et al. 2022): a chain of filters whose sizes are the
  paper's k1, k2, k3x, k3y, sigma, read as below.

Reading of the paper's filter parameters (k1 = 7, k2 = 4, k3x = 11, k3y = 7, sigma = 5.0, alpha = 0.04)
-----------------------------------------------------------------------------------------------
The paper lists the numbers but not the filters; TAMOLS' chain is median -> dilation -> box ->
Gaussian, so h_R = Gauss_sigma(Box_{k3x, k3y}(Max_{k2}(Median_{k1}(h)))) (the median separable, see
:func:`separable_median`). Each k is a half-width
(radius) in cells, i.e. a window of 2k + 1 cells; sigma is in cells (0.20 m). Why half-widths: the
paper's inequalities must hold for its own numbers.

* (2) ``(k2 + k3x) alpha >= 2 L_F + L_R`` read literally (full widths) gives 0.60 >= 1.03: false.
  With half-widths the dilation + box support along x is 2 (k2 + k3x) alpha = 1.20 m >= 1.03 m
  (flipper tip to flipper tip), so the body reference sees a whole robot-length of terrain at
  once and pitches smoothly over a step instead of following its edge.
* (3) ``(k2 + k3y) alpha <= 2 W_R``: 2 (k2 + k3y) alpha = 0.88 m <= 0.92 m, so the lateral support
  stays within twice the body width and roll still follows a side slope.

L_R and W_R are read as the body length L_B and width W_B (the paper's symbols for the robot).
Both hold for the paper's numbers only under the half-width reading; :meth:`GridMapParams.check_inequalities`
reports them for any spec.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from scipy import ndimage

from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec
from crawler_gym.terrain.elevation import ElevationMap

LAYERS = ("elevation", "expansion", "smoothed")
# scipy.ndimage mode -> numpy.pad mode for the patch's boundary.
BOUNDARY_MODES = {"nearest": "edge", "reflect": "symmetric"}

# The env's observation patch (base frame): 64 x 48 cells of 0.04 m covering x in [-1.20, 1.36), y in [-0.96, 0.96).
PATCH_SHAPE = (64, 48)
PATCH_RESOLUTION_M = 0.04
PATCH_X_MIN_M = -1.20


class InequalityReport(NamedTuple):
    """Inequalities (2) and (3) of the paper under the half-width reading (metres)."""

    support_x_m: float  # 2 (k2 + k3x) alpha
    need_x_m: float  # 2 L_F + L_B
    support_y_m: float  # 2 (k2 + k3y) alpha
    limit_y_m: float  # 2 W_B
    holds_x: bool
    holds_y: bool

    @property
    def holds(self) -> bool:
        return self.holds_x and self.holds_y


@dataclass(frozen=True)
class GridMapParams:
    """Grid resolution and the smoothed layer's filter half-widths (cells) and Gaussian sigma (cells)."""

    resolution_m: float = 0.04
    k1: int = 7
    k2: int = 4
    k3x: int = 11
    k3y: int = 7
    sigma: float = 5.0
    boundary: str = "nearest"

    def __post_init__(self) -> None:
        if not (isinstance(self.resolution_m, (int, float)) and self.resolution_m > 0):
            raise ValueError(f"resolution_m must be > 0, got {self.resolution_m!r}")
        for name in ("k1", "k2", "k3x", "k3y"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
                raise ValueError(f"GridMapParams.{name} must be an integer >= 0 (half-width in cells), got {v!r}")
        if self.boundary not in BOUNDARY_MODES:
            raise ValueError(f"GridMapParams.boundary must be one of {list(BOUNDARY_MODES)}, got {self.boundary!r}")
        if not (isinstance(self.sigma, (int, float)) and self.sigma >= 0 and math.isfinite(self.sigma)):
            raise ValueError(f"GridMapParams.sigma must be >= 0 (cells), got {self.sigma!r}")

    def check_inequalities(self, spec: RobotSpec = DEFAULT_SPEC) -> InequalityReport:
        """Evaluate (2) 2 (k2 + k3x) alpha >= 2 L_F + L_B and (3) 2 (k2 + k3y) alpha <= 2 W_B."""
        sx = 2 * (self.k2 + self.k3x) * self.resolution_m
        need = 2 * spec.flipper_length_m + spec.body_length_m
        sy = 2 * (self.k2 + self.k3y) * self.resolution_m
        limit = 2 * spec.body_width_m
        return InequalityReport(sx, need, sy, limit, sx >= need - 1e-9, sy <= limit + 1e-9)

    def validate(self, spec: RobotSpec = DEFAULT_SPEC) -> None:
        """Raise ValueError when (2) or (3) fails for ``spec``."""
        r = self.check_inequalities(spec)
        if not r.holds:
            raise ValueError(
                f"GridMapParams {self} violate the paper's inequalities for this robot: "
                f"(2) 2(k2+k3x)alpha = {r.support_x_m:.3f} m must be >= 2 L_F + L_B = {r.need_x_m:.3f} m "
                f"({'ok' if r.holds_x else 'fails'}); (3) 2(k2+k3y)alpha = {r.support_y_m:.3f} m must be "
                f"<= 2 W_B = {r.limit_y_m:.3f} m ({'ok' if r.holds_y else 'fails'})"
            )

    def half_support_cells(self, gaussian_truncate: float = 2.0) -> tuple[int, int]:
        """Cells (x, y) from which a value can still reach a cell through the chain (Gaussian cut at truncate*sigma)."""
        g = int(math.ceil(gaussian_truncate * self.sigma))
        return (self.k1 + self.k2 + self.k3x + g, self.k1 + self.k2 + self.k3y + g)


# Layers -------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=32)
def _disc_offsets(resolution_m: float, radius_m: float, margin_cells: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Cell offsets within ``radius_m`` of a cell's square of half-width ``margin_cells``, and their lift.

    Cached: building them costs more than the expansion itself (~90 us against ~60 us).
    """
    m = int(math.floor(radius_m / resolution_m + margin_cells + 1e-9))
    di, dj = np.meshgrid(np.arange(-m, m + 1), np.arange(-m, m + 1), indexing="ij")
    gap_i = np.maximum(np.abs(di) - margin_cells, 0.0)
    gap_j = np.maximum(np.abs(dj) - margin_cells, 0.0)
    d2 = (gap_i**2 + gap_j**2) * resolution_m**2
    keep = d2 <= radius_m**2 + 1e-12
    offsets, lift = np.stack([di[keep], dj[keep]], axis=1), np.sqrt(np.maximum(radius_m**2 - d2[keep], 0.0))
    offsets.setflags(write=False)
    lift.setflags(write=False)
    return offsets, lift


def expansion_layer(
    heights: np.ndarray, resolution_m: float, pulley_radius_m: float, margin_cells: float = 0.0
) -> np.ndarray:
    """h_F: max over |d| <= r of h(p + d) + sqrt(r^2 - |d|^2), over the last two axes (edge-clamped).

    ``margin_cells`` > 0 counts each cell's height over the square of that half-width around its
    centre before the disc (|d| measured to the square): a grid sampled at cell centres places an
    edge only to within a cell, and without the margin it under-dilates a riser by up to a cell,
    which next to the riser is a height error of up to r (see ``GeometricController``). Flat ground
    is unchanged; a plane of slope a is raised by margin * resolution * tan(a).
    """
    if not (math.isfinite(margin_cells) and 0.0 <= margin_cells <= 2.0):
        raise ValueError(f"margin_cells={margin_cells!r} must be in [0, 2]")
    h = np.asarray(heights)
    dtype = h.dtype if np.issubdtype(h.dtype, np.floating) else np.float64
    h = h.astype(dtype, copy=False)
    ni = h.shape[-2]
    plan = _disc_plan(resolution_m, pulley_radius_m, margin_cells)
    m = max(abs(di) for _, rows in plan for di, _ in rows)
    hp = _pad_axis(h, m, -2, "edge")  # rows only: the column maxima clamp the columns themselves
    row_max = _column_span_maxima(hp, max(w for _, rows in plan for _, w in rows))
    out = None
    for z, rows in plan:
        views = [row_max[w][..., m + di : m + di + ni, :] for di, w in rows]
        if len(views) == 1:
            disc = np.add(views[0], dtype.type(z))
        else:
            disc = np.maximum(views[0], views[1])
            for view in views[2:]:
                np.maximum(disc, view, out=disc)
            disc += dtype.type(z)
        out = disc if out is None else np.maximum(out, disc, out=out)
    return out


def _column_span_maxima(h: np.ndarray, widest: int) -> list[np.ndarray]:
    """[M_0 = h, M_1, ..., M_widest]: M_w[..., j] = max of h[..., j - w : j + w + 1], columns edge-clamped.

    M_w = max(M_{w-1} shifted one column either way), each shift one NumPy call on the flattened
    array (a 2-D slice that drops a column runs row by row, ~4x slower); the two calls wrap at row
    ends, so the first and last columns are then redone with their one neighbour (the edge clamp).
    """
    out = [np.ascontiguousarray(h)]
    if h.shape[-1] < 2:
        return out * (widest + 1)
    for _ in range(widest):
        previous = out[-1]
        wider = previous.copy()
        flat, flat_previous = wider.reshape(-1), previous.reshape(-1)
        np.maximum(flat[1:], flat_previous[:-1], out=flat[1:])
        np.maximum(flat[:-1], flat_previous[1:], out=flat[:-1])
        np.maximum(previous[..., 0], previous[..., 1], out=wider[..., 0])
        np.maximum(previous[..., -1], previous[..., -2], out=wider[..., -1])
        out.append(wider)
    return out


@functools.lru_cache(maxsize=32)
def _disc_plan(
    resolution_m: float, radius_m: float, margin_cells: float
) -> tuple[tuple[float, tuple[tuple[int, int], ...]], ...]:
    """The disc of :func:`_disc_offsets` as (lift z, ((row offset, half-width of its column span), ...)).

    One entry per distinct lift, the largest (the centre) first; each covers every offset whose own
    lift is at least z, a filled disc, which is a column span symmetric about 0 on each row. Why that
    gives the layer exactly: rounding is monotonic, so an offset counted with a lift below its own
    never beats its own term, and max_d fl(h(p + d) + z) = fl(max_d h(p + d) + z) over the offsets that
    share a lift z: one addition a lift instead of one an offset, on maxima over column spans.
    """
    offsets, lift = _disc_offsets(resolution_m, radius_m, margin_cells)
    plan = []
    for z in sorted(set(lift.tolist()), reverse=True):
        inside = offsets[lift >= z]
        rows = tuple((int(di), int(np.abs(inside[inside[:, 0] == di, 1]).max())) for di in np.unique(inside[:, 0]))
        plan.append((z, rows))
    return tuple(plan)


def smoothed_layer(heights: np.ndarray, params: GridMapParams = GridMapParams()) -> np.ndarray:
    """h_R: Gauss_sigma(Box_{k3x,k3y}(Max_{k2}(Median_{k1}(h)))) over the last two axes (x, y), edge-clamped.

    The box and Gaussian stages are linear and separable, so they run as K_x @ M @ K_y^T with
    their (H, H) and (W, W) matrices (built once from scipy's own filters, so the result is
    scipy's to rounding): two small matrix products instead of four filter passes.
    """
    h = np.asarray(heights)
    if not np.issubdtype(h.dtype, np.floating):
        h = h.astype(np.float64)
    if h.ndim == 3 and h.shape[0] == 1:
        # A batch of one (the controller's every step) as one patch: 2-D filters and matrix products skip
        # the batch loops (~10 us of ~100), and give the same values.
        return smoothed_layer(h[0], params)[None]
    lead = (1,) * (h.ndim - 2)
    out = h
    mode = params.boundary
    if params.k1 > 0:
        out = separable_median(out, params.k1, BOUNDARY_MODES[mode])
    if params.k2 > 0:
        out = ndimage.maximum_filter(out, size=lead + (2 * params.k2 + 1,) * 2, mode=mode)
    if params.k3x > 0 or params.k3y > 0 or params.sigma > 0:
        rows = _linear_stage_matrix(out.shape[-2], params.k3x, float(params.sigma), mode)
        cols = _linear_stage_matrix(out.shape[-1], params.k3y, float(params.sigma), mode)
        out = rows @ np.asarray(out, dtype=np.float64) @ cols.T
    return out.astype(h.dtype, copy=False)


@functools.lru_cache(maxsize=16)
def _linear_stage_matrix(n: int, box_half_width: int, sigma: float, mode: str) -> np.ndarray:
    """(n, n) matrix of the box (half-width in cells) then the Gaussian filter along one axis of length n."""
    out = np.eye(n)
    if box_half_width > 0:
        out = ndimage.uniform_filter1d(out, 2 * box_half_width + 1, axis=0, mode=mode)
    if sigma > 0:
        out = ndimage.gaussian_filter1d(out, sigma, axis=0, mode=mode)
    out.setflags(write=False)
    return out


def separable_median(heights: np.ndarray, half_width: int, pad_mode: str = "edge") -> np.ndarray:
    """Median over 2k+1 cells along x, then along y (edge-clamped): Narendra's separable median.

    Why not the square median: scipy's 15 x 15 median takes ~9 ms on a 50 x 50 patch, the
    separable one well under 1 ms. Both leave planes and straight edges of any direction unchanged
    (a line through a symmetric window leaves its centre on the majority side) and remove features
    narrower than k + 1 cells; they differ at corners and on noise, which the box and Gaussian
    stages then smooth anyway.

    Each 1-D pass is one call of scipy's 1-D median filter on all lines at once: the lines (each
    padded by k cells of its own edge values, see ``pad_mode``) laid end to end in one 1-D array, so
    that a window centred on a line's own cells never reaches into the next line. Why: recent scipy
    (1.17 here) runs a 1-D median as a sliding-window selection in C, 3-4x faster on the 64 x 48
    observation patch than the selection network of whole-array minima and maxima it replaced
    (one NumPy call per compare-exchange); an older scipy takes its general rank filter, slower but
    the same values. A median only selects, so either is exact.
    """
    out = np.asarray(heights)
    k = int(half_width)
    if k == 0:
        return out.copy()
    for _ in range(2):
        # Pass 1 filters x, pass 2 y: each writes the filtered axis last (a transposed copy into the
        # padded buffer), so that two passes give the original layout back.
        lines = np.swapaxes(out, -1, -2)
        n = lines.shape[-1]
        padded = _pad_axis(lines, k, -1, pad_mode)  # a new C-contiguous array
        filtered = ndimage.median_filter(padded.reshape(-1), size=2 * k + 1, mode="nearest")
        out = filtered.reshape(padded.shape)[..., k : k + n]
    return out


def _pad_axis(a: np.ndarray, width: int, axis: int, mode: str) -> np.ndarray:
    """``np.pad`` of one axis by ``width`` on both sides in mode "edge" or "symmetric", ~10x cheaper.

    Why: ``np.pad`` costs ~60 us on a 64 x 48 patch, more than a whole median pass. The result is
    written into one buffer (a few us; concatenating repeated parts took twice as long).
    """
    if width == 0:
        return a
    a = np.asarray(a)
    axis = axis % a.ndim
    n = a.shape[axis]
    if mode not in ("edge", "symmetric") or (mode == "symmetric" and width > n):
        pad = [(0, 0)] * a.ndim
        pad[axis] = (width, width)
        return np.pad(a, pad, mode=mode)
    shape = list(a.shape)
    shape[axis] += 2 * width
    out = np.empty(shape, a.dtype)
    lead = (slice(None),) * axis
    out[lead + (slice(width, width + n),)] = a
    if mode == "edge":
        out[lead + (slice(0, width),)] = a[lead + (slice(0, 1),)]
        out[lead + (slice(width + n, None),)] = a[lead + (slice(n - 1, n),)]
    else:
        out[lead + (slice(0, width),)] = np.flip(a[lead + (slice(0, width),)], axis)
        out[lead + (slice(width + n, None),)] = np.flip(a[lead + (slice(n - width, n),)], axis)
    return out


# Crops --------------------------------------------------------------------------------------
def crop_points(
    base_xy: np.ndarray,
    yaw_rad: np.ndarray | float,
    shape: tuple[int, int] = PATCH_SHAPE,
    resolution_m: float = PATCH_RESOLUTION_M,
    x_min_m: float = PATCH_X_MIN_M,
    y_min_m: float | None = None,
) -> np.ndarray:
    """World xy (..., nx, ny, 2) of the cell centres of a base-frame patch.

    The patch covers x in [x_min, x_min + nx res) and y in [y_min, y_min + ny res); cell (i, j) is
    centred at (x_min + (i + 1/2) res, y_min + (j + 1/2) res), as ``crawler_gym.contract.PatchGrid``.
    ``y_min_m`` defaults to -ny res / 2 (a patch symmetric about the heading).
    """
    base_xy = np.asarray(base_xy, dtype=np.float64)
    yaw = np.asarray(yaw_rad, dtype=np.float64)
    nx, ny = shape
    if y_min_m is None:
        y_min_m = -ny * resolution_m / 2
    bx = x_min_m + resolution_m * (np.arange(nx) + 0.5)
    by = y_min_m + resolution_m * (np.arange(ny) + 0.5)
    c, s = np.cos(yaw)[..., None, None], np.sin(yaw)[..., None, None]
    wx = base_xy[..., 0, None, None] + c * bx[:, None] - s * by[None, :]
    wy = base_xy[..., 1, None, None] + s * bx[:, None] + c * by[None, :]
    return np.stack([wx, wy], axis=-1)


def robot_centred_crop(
    elevation_map: ElevationMap,
    base_xy: np.ndarray,
    yaw_rad: np.ndarray | float,
    shape: tuple[int, int] = PATCH_SHAPE,
    resolution_m: float = PATCH_RESOLUTION_M,
    x_min_m: float = PATCH_X_MIN_M,
    y_min_m: float | None = None,
) -> np.ndarray:
    """World terrain heights (..., nx, ny) float32 at the cell centres of a base-frame patch (eq. (1))."""
    return elevation_map.sample(crop_points(base_xy, yaw_rad, shape, resolution_m, x_min_m, y_min_m))


# GridMap ------------------------------------------------------------------------------------
@dataclass(eq=False)
class GridMap:
    """Layers of one patch on a regular grid (indices [i, j] along x, y), with bilinear look-ups.

    ``origin_xy_m`` is the (x, y) of cell [0, 0] in the patch's frame (the base frame for a
    robot-centred crop). Layers are computed on construction; gradients lazily.
    """

    elevation: np.ndarray
    origin_xy_m: tuple[float, float] = (0.0, 0.0)
    params: GridMapParams = GridMapParams()
    spec: RobotSpec = DEFAULT_SPEC
    check: bool = True
    layers: dict[str, np.ndarray] = field(init=False)
    _gradients: dict[str, tuple[np.ndarray, np.ndarray]] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        if self.check:
            self.params.validate(self.spec)
        elev = np.asarray(self.elevation, dtype=np.float64)
        if elev.ndim != 2 or min(elev.shape) < 2:
            raise ValueError(f"GridMap needs a (nx, ny) elevation with nx, ny >= 2, got {elev.shape}")
        self.layers = {
            "elevation": elev,
            "expansion": expansion_layer(elev, self.params.resolution_m, self.spec.pulley_radius_m),
            "smoothed": smoothed_layer(elev, self.params),
        }

    @classmethod
    def from_crop(
        cls,
        elevation_map: ElevationMap,
        base_xy: np.ndarray,
        yaw_rad: float,
        shape: tuple[int, int] = PATCH_SHAPE,
        params: GridMapParams = GridMapParams(),
        spec: RobotSpec = DEFAULT_SPEC,
        x_min_m: float = PATCH_X_MIN_M,
        y_min_m: float | None = None,
    ) -> GridMap:
        """Layers of the robot-centred crop of a world elevation map (coordinates in the base frame)."""
        res = params.resolution_m
        if y_min_m is None:
            y_min_m = -shape[1] * res / 2
        elev = robot_centred_crop(elevation_map, base_xy, yaw_rad, shape, res, x_min_m, y_min_m)
        return cls(elev, (x_min_m + res / 2, y_min_m + res / 2), params, spec)

    @classmethod
    def from_world(
        cls, elevation_map: ElevationMap, params: GridMapParams = GridMapParams(), spec: RobotSpec = DEFAULT_SPEC
    ) -> GridMap:
        """Layers of a whole level, resampled at ``params.resolution_m`` on world axes (for pictures, checks)."""
        xmin, xmax, ymin, ymax = elevation_map.extent_xy_m
        res = params.resolution_m
        xs = xmin + res * np.arange(int(np.floor((xmax - xmin) / res)) + 1)
        ys = ymin + res * np.arange(int(np.floor((ymax - ymin) / res)) + 1)
        pts = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
        return cls(elevation_map.sample(pts), (float(xmin), float(ymin)), params, spec)

    def _uv(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        xy = np.asarray(xy, dtype=np.float64)
        nx, ny = self.layers["elevation"].shape
        res = self.params.resolution_m
        u = np.clip((xy[..., 0] - self.origin_xy_m[0]) / res, 0.0, nx - 1.0)
        v = np.clip((xy[..., 1] - self.origin_xy_m[1]) / res, 0.0, ny - 1.0)
        i0 = np.minimum(u.astype(np.intp), nx - 2)
        j0 = np.minimum(v.astype(np.intp), ny - 2)
        return i0, j0, u - i0, v - j0

    def _bilinear(self, grid: np.ndarray, xy: np.ndarray) -> np.ndarray:
        i0, j0, fu, fv = self._uv(xy)
        g00, g10 = grid[i0, j0], grid[i0 + 1, j0]
        g01, g11 = grid[i0, j0 + 1], grid[i0 + 1, j0 + 1]
        return (g00 * (1 - fu) + g10 * fu) * (1 - fv) + (g01 * (1 - fu) + g11 * fu) * fv

    def layer(self, name: str) -> np.ndarray:
        try:
            return self.layers[name]
        except KeyError:
            raise ValueError(f"unknown grid-map layer {name!r}; allowed: {list(LAYERS)}") from None

    def height(self, layer: str, xy: np.ndarray) -> np.ndarray:
        """Bilinear height of ``layer`` at points (..., 2) in the patch frame (edge-clamped)."""
        return self._bilinear(self.layer(layer), xy)

    def gradient(self, layer: str, xy: np.ndarray) -> np.ndarray:
        """(dh/dx, dh/dy) (..., 2) of ``layer``: central differences, interpolated bilinearly."""
        if layer not in self._gradients:
            gx, gy = np.gradient(self.layer(layer), self.params.resolution_m)
            self._gradients[layer] = (gx, gy)
        gx, gy = self._gradients[layer]
        return np.stack([self._bilinear(gx, xy), self._bilinear(gy, xy)], axis=-1)
