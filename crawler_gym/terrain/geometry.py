"""Box primitives: rows of (centre xyz, half-extents xyz, quaternion xyzw), world frame, metres."""

from __future__ import annotations

import math

import numpy as np

BOX_COLUMNS = 10


def quat_from_yaw_pitch(yaw_rad: float, pitch_rad: float = 0.0) -> np.ndarray:
    """Quaternion (xyzw) of R = Rz(yaw) @ Ry(pitch)."""
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    # q = qz(yaw) * qy(pitch)
    return np.array([-sy * sp, cy * sp, sy * cp, cy * cp], dtype=np.float64)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from quaternions (..., 4) xyzw."""
    q = np.asarray(q, dtype=np.float64)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    n = x * x + y * y + z * z + w * w
    s = 2.0 / n
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1 - s * (y * y + z * z)
    m[..., 0, 1] = s * (x * y - z * w)
    m[..., 0, 2] = s * (x * z + y * w)
    m[..., 1, 0] = s * (x * y + z * w)
    m[..., 1, 1] = 1 - s * (x * x + z * z)
    m[..., 1, 2] = s * (y * z - x * w)
    m[..., 2, 0] = s * (x * z - y * w)
    m[..., 2, 1] = s * (y * z + x * w)
    m[..., 2, 2] = 1 - s * (x * x + y * y)
    return m


def box_row(
    centre_xyz: tuple[float, float, float] | np.ndarray,
    half_xyz: tuple[float, float, float] | np.ndarray,
    yaw_rad: float = 0.0,
    pitch_rad: float = 0.0,
) -> np.ndarray:
    half = np.asarray(half_xyz, dtype=np.float64)
    if np.any(half <= 0):
        raise ValueError(f"box half-extents must be > 0, got {half}")
    return np.concatenate([np.asarray(centre_xyz, dtype=np.float64), half, quat_from_yaw_pitch(yaw_rad, pitch_rad)])


def rect_box(
    x0: float,
    x1: float,
    y0: float,
    y1: float,
    z0: float,
    z1: float,
    yaw_rad: float = 0.0,
    pivot_xy: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray:
    """A box spanning [x0,x1]x[y0,y1]x[z0,z1] in a frame rotated by yaw about ``pivot_xy``."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    lx, ly = (x0 + x1) / 2, (y0 + y1) / 2
    cx = pivot_xy[0] + c * lx - s * ly
    cy = pivot_xy[1] + s * lx + c * ly
    return box_row((cx, cy, (z0 + z1) / 2), ((x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2), yaw_rad)


def half_plane_box(
    edge_xy: tuple[float, float] | np.ndarray,
    normal_rad: float,
    z0: float,
    z1: float,
    cover_rect: tuple[float, float, float, float],
) -> np.ndarray:
    """The box {(p - edge) . n >= 0, z0 <= z <= z1} cut to cover ``cover_rect`` (xmin,xmax,ymin,ymax).

    ``n`` = (cos normal_rad, sin normal_rad). The box's face at the edge line is exact; its other
    faces lie at or beyond the rectangle, so inside the rectangle it looks like a half-plane.
    """
    xmin, xmax, ymin, ymax = cover_rect
    corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]]) - np.asarray(edge_xy)
    n = np.array([math.cos(normal_rad), math.sin(normal_rad)])
    t = np.array([-n[1], n[0]])
    depth = float(np.max(corners @ n))
    if depth <= 0:
        raise ValueError("half-plane box does not reach into the cover rectangle")
    along = corners @ t
    return rect_box(
        0.0,
        depth + 0.01,
        float(along.min()) - 0.01,
        float(along.max()) + 0.01,
        z0,
        z1,
        normal_rad,
        pivot_xy=(float(edge_xy[0]), float(edge_xy[1])),
    )


def box_top_z(boxes: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Highest z of each box's material on vertical lines through ``xy`` (M,2): (N, M), -inf if missed.

    A vertical line meets a convex box in one segment: in the box frame each coordinate is
    a_i + t b_i and must lie in [-e_i, e_i]; the top is the smallest upper bound on t.
    """
    boxes = np.atleast_2d(boxes)
    rot = quat_to_matrix(boxes[:, 6:10])  # (N,3,3), columns = box axes in world
    half = boxes[:, 3:6]
    p0 = np.zeros((xy.shape[0], 3))
    p0[:, :2] = xy
    rel = p0[None, :, :] - boxes[:, None, 0:3]  # (N,M,3)
    a = np.einsum("nji,nmj->nmi", rot, rel)  # R^T rel
    b = rot[:, 2, :]  # (N,3) = R^T e_z
    return _top_from_ab(a, b[:, None, :], half[:, None, :])


def _top_from_ab(a: np.ndarray, b: np.ndarray, e: np.ndarray) -> np.ndarray:
    eps = 1e-12
    safe_b = np.where(np.abs(b) < eps, 1.0, b)
    t1 = (-e - a) / safe_b
    t2 = (e - a) / safe_b
    lo = np.where(np.abs(b) < eps, np.where(np.abs(a) <= e, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(np.abs(b) < eps, np.where(np.abs(a) <= e, np.inf, -np.inf), np.maximum(t1, t2))
    top = hi.min(axis=-1)
    bottom = lo.max(axis=-1)
    return np.where(bottom <= top, top, -np.inf)


def box_footprint_corners(boxes: np.ndarray) -> np.ndarray:
    """The 8 corners of each box projected on xy: (N, 8, 2)."""
    boxes = np.atleast_2d(boxes)
    rot = quat_to_matrix(boxes[:, 6:10])
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)
    local = signs[None, :, :] * boxes[:, None, 3:6]
    world = np.einsum("nij,nkj->nki", rot, local) + boxes[:, None, 0:3]
    return world[..., :2]
