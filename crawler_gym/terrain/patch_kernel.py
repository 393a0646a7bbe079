"""The observation's elevation patch as one compiled loop (numba): the env samples it every step.

A cell (i, j) of the patch lies at base-frame (xs[i], ys[j]); rotated by the yaw and moved to the
robot, its fractional map coordinates are ``u = (u0 + xs[i] * x_to_u) + ys[j] * y_to_u`` (along x)
and ``v = (v0 + xs[i] * x_to_v) + ys[j] * y_to_v`` (along y). Each height is the bilinear look-up of
:meth:`ElevationMap.sample_rotated_grid`, less the body's height, then clipped.

Why compiled: in NumPy the same patch is about 25 array calls over its 3,072 cells (the outer
sums, two clips, two casts, four gathers, the interpolation, the offset and the clip), each
allocating; here it is one call. Each row runs in two loops, the coordinates and then the
look-ups, because the first has no gathers and compiles to vector instructions (about twice as fast
as one loop doing both). Why it gives NumPy's heights bit for bit: every cell runs the same
operations in the same order and precision (float64 coordinates, float32 interpolation, NumPy's
clip with scalar bounds, which keeps a value equal to a bound: -0.0 at a 0.0 bound stays -0.0),
without fused multiply-adds
(``tests/terrain/test_patch_kernel.py`` compares it with the NumPy sampler).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy")
def sample_patch(
    heights: np.ndarray,
    u0: float,
    v0: float,
    x_to_u: float,
    y_to_u: float,
    x_to_v: float,
    y_to_v: float,
    xs: np.ndarray,
    ys: np.ndarray,
    offset: np.float32,
    clip: np.float32,
    raw: np.ndarray,
    clipped: np.ndarray,
) -> None:
    """Write the patch's heights less ``offset`` into ``raw`` and, clipped to +-``clip``, into ``clipped``.

    ``heights`` (H, W) float32: the map, row along y; ``u0`` ... ``y_to_v``: the patch's frame in map
    cells (see the module docstring; finite); ``xs`` (R,), ``ys`` (C,): the patch's base-frame cell
    centres; ``raw`` and ``clipped`` (R, C) float32. Look-ups outside the map take its nearest edge
    cell.
    """
    h, w = heights.shape
    cells = heights.ravel()
    u_max, v_max = w - 1.0, h - 1.0
    rows, columns = xs.shape[0], ys.shape[0]
    column_u, column_v = ys * y_to_u, ys * y_to_v
    corner = np.empty(columns, np.intp)  # flat index of each cell's lower-left map cell, one row
    fraction_u = np.empty(columns, np.float32)
    fraction_v = np.empty(columns, np.float32)
    low, high = -clip, clip
    for i in range(rows):
        u_row = u0 + xs[i] * x_to_u
        v_row = v0 + xs[i] * x_to_v
        for j in range(columns):
            u = u_row + column_u[j]
            v = v_row + column_v[j]
            u = 0.0 if 0.0 > u else u  # NumPy's clip (see the module docstring)
            u = u_max if u_max < u else u
            v = 0.0 if 0.0 > v else v
            v = v_max if v_max < v else v
            j0 = min(np.intp(u), w - 2)
            i0 = min(np.intp(v), h - 2)
            fraction_u[j] = np.float32(u - j0)
            fraction_v[j] = np.float32(v - i0)
            corner[j] = i0 * w + j0
        for j in range(columns):
            k, fu, fv = corner[j], fraction_u[j], fraction_v[j]
            h00, h01, h10, h11 = cells[k], cells[k + 1], cells[k + w], cells[k + w + 1]
            top = h00 + (h01 - h00) * fu
            bottom = h10 + (h11 - h10) * fu
            height = (top + (bottom - top) * fv) - offset
            raw[i, j] = height
            height = low if low > height else height
            clipped[i, j] = high if high < height else height
