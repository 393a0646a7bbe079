"""Pictures of a level: top view with start, course and goal, its grid-map layers and a profile."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec  # noqa: E402
from crawler_gym.terrain.geometry import box_footprint_corners  # noqa: E402
from crawler_gym.terrain.gridmap import GridMap, GridMapParams  # noqa: E402
from crawler_gym.terrain.limits import footprint_m  # noqa: E402
from crawler_gym.terrain.terrain import Terrain  # noqa: E402


def _robot_outline(terrain: Terrain, spec: RobotSpec) -> np.ndarray:
    length, width = footprint_m(spec)
    c, s = math.cos(terrain.start_yaw_rad), math.sin(terrain.start_yaw_rad)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [length / 2, width / 2]
    return terrain.start_xy_m + local @ np.array([[c, s], [-s, c]])


def _mark_course(ax: plt.Axes, terrain: Terrain, spec: RobotSpec) -> None:
    course = terrain.course_xy_m
    ax.plot(course[:, 0], course[:, 1], "--", color="white", lw=1.2, label="course")
    ax.add_patch(Polygon(_robot_outline(terrain, spec), closed=True, fill=False, ec="lime", lw=1.5, label="start"))
    d = course[-1] - course[-2]
    d /= np.linalg.norm(d)
    n = np.array([-d[1], d[0]])
    g = np.stack([course[-1] - 1.0 * n, course[-1] + 1.0 * n])
    ax.plot(g[:, 0], g[:, 1], color="red", lw=2.0, label="goal line")
    xmin, xmax, ymin, ymax = terrain.bounds_xy_m
    ax.plot([xmin, xmax, xmax, xmin, xmin], [ymin, ymin, ymax, ymax, ymin], ":", color="orange", lw=1, label="bounds")


def _image(
    ax: plt.Axes, grid: np.ndarray, extent: tuple[float, float, float, float], title: str, vmin: float, vmax: float
) -> None:
    im = ax.imshow(grid, origin="lower", extent=extent, cmap="viridis", vmin=vmin, vmax=vmax, interpolation="nearest")
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    plt.colorbar(im, ax=ax, fraction=0.046, pad=0.02, label="m")


def draw_terrain(
    terrain: Terrain,
    path: str | Path,
    gridmap_params: GridMapParams = GridMapParams(),
    spec: RobotSpec = DEFAULT_SPEC,
) -> Path:
    """Write a PNG: top view (boxes, walls, start, course, goal), elevation, h_F, h_R, and a profile."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    emap = terrain.elevation
    ex = emap.extent_xy_m
    res = emap.resolution_m
    extent = (ex[0] - res / 2, ex[1] + res / 2, ex[2] - res / 2, ex[3] + res / 2)
    gm = GridMap.from_world(emap, gridmap_params, spec)
    gres = gridmap_params.resolution_m
    nx, ny = gm.layer("elevation").shape
    gx0, gy0 = gm.origin_xy_m
    gextent = (gx0 - gres / 2, gx0 + (nx - 0.5) * gres, gy0 - gres / 2, gy0 + (ny - 0.5) * gres)
    vmin = float(min(0.0, emap.heights_m.min()))
    vmax = float(max(gm.layer("expansion").max(), 0.1))

    fig = plt.figure(figsize=(13, 11))
    grid = fig.add_gridspec(3, 3, height_ratios=[1.3, 1.0, 0.7])
    top = fig.add_subplot(grid[0, :])
    _image(top, emap.heights_m, extent, "top view: elevation, boxes (walls red), start, course, goal", vmin, vmax)
    for k, corners in enumerate(box_footprint_corners(terrain.boxes)):
        top.add_patch(
            Polygon(_hull(corners), closed=True, fill=False, ec="red" if terrain.is_wall[k] else "black", lw=0.6)
        )
    _mark_course(top, terrain, spec)
    top.set_xlim(extent[0], extent[1])
    top.set_ylim(extent[2], extent[3])
    top.legend(loc="upper left", bbox_to_anchor=(1.12, 1.0), fontsize=7, framealpha=0.6)
    top.set_anchor("C")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    for col, (name, title) in enumerate(
        [
            ("elevation", f"elevation @ {gres} m"),
            ("expansion", "expansion h_F (pulley centre)"),
            ("smoothed", "smoothed h_R (body reference)"),
        ]
    ):
        ax = fig.add_subplot(grid[1, col])
        _image(ax, gm.layer(name).T, gextent, title, vmin, vmax)
        course = terrain.course_xy_m
        ax.plot(course[:, 0], course[:, 1], "--", color="white", lw=0.8)
        ax.set_xlim(terrain.bounds_xy_m[0], terrain.bounds_xy_m[1])
        ax.set_ylim(terrain.bounds_xy_m[2], terrain.bounds_xy_m[3])
    prof = fig.add_subplot(grid[2, :])
    s, pts = _course_samples(terrain.course_xy_m, 0.01)
    prof.plot(s, emap.sample(pts), color="black", lw=1.5, label="terrain")
    prof.plot(s, gm.height("expansion", pts), color="tab:blue", lw=1, label="h_F")
    prof.plot(s, gm.height("smoothed", pts), color="tab:orange", lw=1, label="h_R")
    prof.set_xlabel("arc length along the course [m]")
    prof.set_ylabel("height [m]")
    prof.set_aspect("equal", adjustable="datalim")
    prof.legend(fontsize=8)
    prof.grid(alpha=0.3)
    params = ", ".join(f"{k}={_fmt(v)}" for k, v in terrain.params.items())
    fig.suptitle(f"{terrain.family} (level_seed {terrain.level_seed}): {params}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise) of a few 2-D points (monotone chain)."""
    pts = np.unique(np.round(points, 9), axis=0)
    if len(pts) < 3:
        return pts
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[np.ndarray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[np.ndarray] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _course_samples(course: np.ndarray, step_m: float) -> tuple[np.ndarray, np.ndarray]:
    seg = np.diff(course, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    total = float(lengths.sum())
    s = np.arange(0.0, total + 1e-9, step_m)
    ends = np.cumsum(lengths)
    k = np.minimum(np.searchsorted(ends, s, side="right"), len(seg) - 1)
    start_s = ends[k] - lengths[k]
    pts = course[k] + seg[k] / lengths[k, None] * (s - start_s)[:, None]
    return s, pts
