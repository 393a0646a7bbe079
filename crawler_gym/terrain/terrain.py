"""Terrain: what a generator returns (collision boxes, elevation, start pose, course, bounds)."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from crawler_gym.terrain.elevation import ElevationMap


class CourseProjection(NamedTuple):
    """Where points lie relative to the course polyline (arrays shaped like the points' leading dims)."""

    arc_length_m: np.ndarray  # arc length of the closest course point from the start
    heading_rad: np.ndarray  # heading of the course segment holding that point
    lateral_m: np.ndarray  # signed distance to the course, positive to the left of its direction
    segment: np.ndarray  # index of that segment


@dataclass(frozen=True, eq=False)
class Terrain:
    """One level: static boxes on a ground plane at z = 0, its elevation map and its course.

    ``boxes`` (N, 10) float64 rows are centre xyz, half-extents xyz, quaternion xyzw (world frame,
    metres); ``is_wall`` (N,) marks corridor walls. ``course_xy_m`` (K, 2) runs from the start to
    the goal; the goal line passes through its last point, perpendicular to its last segment.
    """

    family: str
    params: dict[str, Any]
    boxes: np.ndarray
    is_wall: np.ndarray
    elevation: ElevationMap
    start_xy_m: np.ndarray
    start_yaw_rad: float
    start_ground_z_m: float
    course_xy_m: np.ndarray
    bounds_xy_m: tuple[float, float, float, float]
    level_seed: int
    difficulty: float | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    # Course geometry -------------------------------------------------------------------------
    @functools.cached_property
    def _segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Course segments: starts (S,2), unit directions (S,2), lengths (S,), arc length at starts (S,)."""
        pts = np.asarray(self.course_xy_m, dtype=np.float64)
        d = pts[1:] - pts[:-1]
        length = np.linalg.norm(d, axis=1)
        if np.any(length <= 0):
            raise ValueError("course_xy_m has repeated points")
        cum = np.concatenate([[0.0], np.cumsum(length)[:-1]])
        return pts[:-1], d / length[:, None], length, cum

    @property
    def course_length_m(self) -> float:
        _, _, length, cum = self._segments
        return float(cum[-1] + length[-1])

    @property
    def goal_xy_m(self) -> np.ndarray:
        return self.course_xy_m[-1]

    def project(self, xy: np.ndarray) -> CourseProjection:
        """Closest-point projection of points (..., 2) on the course polyline (vectorised)."""
        xy = np.asarray(xy, dtype=np.float64)
        if xy.shape == (2,):
            return self._project_point(float(xy[0]), float(xy[1]))
        a, u, seg_len, cum = self._segments
        rel = xy[..., None, :] - a  # (...,S,2)
        t = np.clip(rel[..., 0] * u[:, 0] + rel[..., 1] * u[:, 1], 0.0, seg_len)
        dx = rel[..., 0] - t * u[:, 0]
        dy = rel[..., 1] - t * u[:, 1]
        seg = np.argmin(dx * dx + dy * dy, axis=-1)
        take = lambda arr: np.take_along_axis(arr, seg[..., None], axis=-1)[..., 0]  # noqa: E731
        s = cum[seg] + take(t)
        heading = np.arctan2(u[seg, 1], u[seg, 0])
        lateral = take(rel[..., 1] * u[:, 0] - rel[..., 0] * u[:, 1])  # positive = left
        return CourseProjection(s, heading, lateral, seg)

    @functools.cached_property
    def _segment_tuples(self) -> list[tuple[float, float, float, float, float, float]]:
        a, u, seg_len, cum = self._segments
        return [(*map(float, a[i]), *map(float, u[i]), float(seg_len[i]), float(cum[i])) for i in range(len(a))]

    def _project_point(self, x: float, y: float) -> CourseProjection:
        s, heading, lateral, seg = self.project_xy(x, y)
        return CourseProjection(np.float64(s), np.float64(heading), np.float64(lateral), np.int64(seg))

    def project_xy(self, x: float, y: float) -> tuple[float, float, float, int]:
        """:meth:`project` for one point in plain Python, as (arc length, heading, lateral offset,
        segment) floats and an int: the env calls it every step, and for a few segments
        per-element NumPy calls cost ten times the arithmetic."""
        best = None
        for i, (ax, ay, ux, uy, length, cum) in enumerate(self._segment_tuples):
            rx, ry = x - ax, y - ay
            t = min(max(rx * ux + ry * uy, 0.0), length)
            dx, dy = rx - t * ux, ry - t * uy
            d2 = dx * dx + dy * dy
            if best is None or d2 < best[0]:  # first minimum wins, as np.argmin
                best = (d2, i, cum + t, math.atan2(uy, ux), ry * ux - rx * uy)
        _, seg, s, heading, lateral = best
        return s, heading, lateral, seg

    def point_at(self, arc_length_m: float) -> tuple[float, float]:
        """The course point at ``arc_length_m`` from the start; beyond the goal the last segment goes on."""
        segments = self._segment_tuples
        for ax, ay, ux, uy, length, cum in segments:  # noqa: B007  (the segment found is used after the loop)
            if arc_length_m <= cum + length:
                break
        t = max(arc_length_m - cum, 0.0)
        return ax + t * ux, ay + t * uy

    def progress(self, xy: np.ndarray) -> float | np.ndarray:
        """Arc length of the projection on the course over its total length, in [0, 1]."""
        p = self.project(xy)
        out = np.clip(p.arc_length_m / self.course_length_m, 0.0, 1.0)
        return float(out) if out.ndim == 0 else out

    def reached_goal(self, xy: np.ndarray) -> bool | np.ndarray:
        """True once the point is past the goal line while nearest to the last course segment."""
        xy = np.asarray(xy, dtype=np.float64)
        if xy.shape == (2,):
            return self.reached_goal_xy(float(xy[0]), float(xy[1]))
        u = self._segments[1][-1]
        beyond = (xy - self.course_xy_m[-1]) @ u >= 0.0
        if len(self.course_xy_m) == 2:
            out = beyond
        else:
            out = beyond & (self.project(xy).segment == len(self.course_xy_m) - 2)
        return bool(out) if np.ndim(out) == 0 else out

    def reached_goal_xy(self, x: float, y: float, segment: int | None = None) -> bool:
        """:meth:`reached_goal` for one point in plain Python; ``segment``: its projection's
        (:meth:`project_xy`), when the caller has it already."""
        gx, gy, ux, uy = self._goal_line
        if not (x - gx) * ux + (y - gy) * uy >= 0.0:
            return False
        if len(self.course_xy_m) == 2:
            return True
        if segment is None:
            segment = self.project_xy(x, y)[3]
        return segment == len(self.course_xy_m) - 2

    @functools.cached_property
    def _goal_line(self) -> tuple[float, float, float, float]:
        """The goal point and the last segment's direction (the goal line's normal)."""
        gx, gy = (float(v) for v in np.asarray(self.course_xy_m[-1], dtype=np.float64))
        ux, uy = (float(v) for v in self._segments[1][-1])
        return gx, gy, ux, uy

    def course_heading(self, xy: np.ndarray, lookahead_m: float = 0.0) -> float | np.ndarray:
        """Heading (rad) of the course at the projection of ``xy``, optionally ``lookahead_m`` further on."""
        p = self.project(xy)
        if lookahead_m == 0.0:
            h = p.heading_rad
        else:
            h = self._heading_at(p.arc_length_m + lookahead_m)
        return float(h) if np.ndim(h) == 0 else h

    def lateral_offset_m(self, xy: np.ndarray) -> float | np.ndarray:
        """Signed distance of ``xy`` from the course (positive = left of the course direction)."""
        lat = self.project(xy).lateral_m
        return float(lat) if np.ndim(lat) == 0 else lat

    def _heading_at(self, s: np.ndarray) -> np.ndarray:
        _, u, length, cum = self._segments
        seg = np.minimum(np.searchsorted(cum + length, np.asarray(s), side="right"), len(u) - 1)
        return np.arctan2(u[seg, 1], u[seg, 0])

    def in_bounds(self, xy: np.ndarray) -> bool | np.ndarray:
        xy = np.asarray(xy, dtype=np.float64)
        xmin, xmax, ymin, ymax = self.bounds_xy_m
        out = (xy[..., 0] >= xmin) & (xy[..., 0] <= xmax) & (xy[..., 1] >= ymin) & (xy[..., 1] <= ymax)
        return bool(out) if np.ndim(out) == 0 else out

    # Info ------------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary (no arrays beyond the course)."""
        out: dict[str, Any] = {
            "family": self.family,
            "params": dict(self.params),
            "level_seed": int(self.level_seed),
            "difficulty": self.difficulty,
            "start_xy_m": [float(v) for v in self.start_xy_m],
            "start_yaw_rad": float(self.start_yaw_rad),
            "start_ground_z_m": float(self.start_ground_z_m),
            "course_xy_m": [[float(a), float(b)] for a, b in self.course_xy_m],
            "course_length_m": self.course_length_m,
            "bounds_xy_m": [float(v) for v in self.bounds_xy_m],
            "num_boxes": int(len(self.boxes)),
        }
        out.update(self.meta)
        return out

    def __repr__(self) -> str:
        return (
            f"Terrain(family={self.family!r}, level_seed={self.level_seed}, params={self.params}, "
            f"boxes={len(self.boxes)}, course_length_m={self.course_length_m:.2f})"
        )


def yaw_matrix(yaw_rad: float) -> np.ndarray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s], [s, c]])
