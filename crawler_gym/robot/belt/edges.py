"""Terrain box edges, where the grousers grip (see ``RobotSpec.edge_grip_angle_rad``).

A contact lies on an edge when it is within ``RobotSpec.edge_engagement_m`` of two faces of its
terrain box; a face resting on the ground (z = 0) is no edge's side. The rows are built once per
terrain (``edge_rows``) so that the per-contact test (``kernel._on_edge``) is a few comparisons.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

EDGE_ROW_WIDTH = 19


def edge_rows(boxes: Sequence[Sequence[float]], engagement_m: float) -> np.ndarray:
    """One row per box (rows of ``boxes``: centre xyz, half-extents xyz, quaternion xyzw).

    A row holds the centre (3); 1.0 for a box that is rotated, 0.0 for one that is not (most
    terrain: the test then skips the projections); the box's x, y and z axes in the world (9);
    then per box axis the bounds of the offset along it beyond which a contact is near the high or
    the low face (6): the half-extent less the engagement distance, +-inf for a face that cannot
    be an edge's side.
    """
    inf = float("inf")
    rows = np.zeros((len(boxes), EDGE_ROW_WIDTH))
    for row, box in zip(rows, boxes):
        cx, cy, cz, hx, hy, hz, qx, qy, qz, qw = (float(v) for v in box)
        axes = (  # the box's x, y, z axes in the world
            (1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy + qw * qz), 2.0 * (qx * qz - qw * qy)),
            (2.0 * (qx * qy - qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz), 2.0 * (qy * qz + qw * qx)),
            (2.0 * (qx * qz + qw * qy), 2.0 * (qy * qz - qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy)),
        )
        # not rotated: the projections on the axes would be the offsets themselves, bit for bit
        rotated = axes != ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
        bounds = []
        for axis, half in zip(axes, (hx, hy, hz)):
            # a face is an edge's side unless it lies on the ground (outward normal down, at z 0)
            low_open = not (axis[2] > 0.99 and cz - half * axis[2] < 1e-3)
            high_open = not (axis[2] < -0.99 and cz + half * axis[2] < 1e-3)
            bounds += [half - engagement_m if high_open else inf, -(half - engagement_m) if low_open else -inf]
        row[:] = [cx, cy, cz, 1.0 if rotated else 0.0, *axes[0], *axes[1], *axes[2], *bounds]
    return rows
