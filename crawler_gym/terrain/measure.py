"""Timings and checks of the terrain package: ``python -m crawler_gym.terrain.measure``.

* build: generate_terrain per family (median and max over levels, ms);
* layers: h_F and h_R (all grid-map layers) of a 2 x 2 m patch (50 x 50) and of the 64 x 48
  observation patch (ms per call, best of repeats);
* margin: how much the smoothed layer computed on the 64 x 48 observation patch differs from the
  same layer computed with ample terrain around it, where the controller evaluates it (body and
  flipper area, x in [-0.6, 0.8] m, |y| <= 0.35 m): the patch's edge clamping leaks in because the
  chain's support (about 1.3 m in x and 1.1 m in y, Gaussian cut at 2 sigma) is wider than the patch margin.
Timings on a shared machine are noisy; report them as such.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from crawler_gym.terrain.gridmap import (
    PATCH_RESOLUTION_M,
    PATCH_SHAPE,
    PATCH_X_MIN_M,
    GridMap,
    GridMapParams,
    expansion_layer,
    robot_centred_crop,
    smoothed_layer,
)
from crawler_gym.terrain.registry import families, generate_terrain


def build_times_ms(levels: int = 40) -> dict[str, dict[str, float]]:
    out = {}
    for fam in families():
        times = []
        for i in range(levels):
            t0 = time.perf_counter()
            generate_terrain(fam, level_seed=10_000 + i, difficulty=(i % 5) / 4)
            times.append((time.perf_counter() - t0) * 1e3)
        out[fam] = {"median_ms": float(np.median(times)), "max_ms": float(np.max(times))}
    return out


def _best_ms(fn, repeats: int = 200) -> float:
    fn()
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeats // 5):
            fn()
        best = min(best, (time.perf_counter() - t0) * 1e3 / (repeats // 5))
    return best


def layer_times_ms() -> dict[str, float]:
    rng = np.random.default_rng(0)
    params = GridMapParams()
    out = {}
    for name, shape in (("2x2m_50x50", (50, 50)), ("obs_64x48", PATCH_SHAPE)):
        h = rng.uniform(0.0, 0.3, size=shape)
        out[f"{name}_expansion"] = _best_ms(lambda: expansion_layer(h, 0.04, 0.082))
        out[f"{name}_smoothed"] = _best_ms(lambda: smoothed_layer(h, params))
        out[f"{name}_all_layers_GridMap"] = _best_ms(lambda: GridMap(h, params=params))
    return out


def patch_margin_error(levels_per_family: int = 10, poses_per_level: int = 6,
                       params: GridMapParams = GridMapParams()) -> dict[str, dict[str, float]]:
    """Max |h_R(patch) - h_R(ample)| (m) and slope difference (deg) over the evaluation region."""
    res = PATCH_RESOLUTION_M
    pad = 40  # cells added on each side: more than the chain's support
    big_shape = (PATCH_SHAPE[0] + 2 * pad, PATCH_SHAPE[1] + 2 * pad)
    y_min = -PATCH_SHAPE[1] * res / 2
    xs = PATCH_X_MIN_M + res * (np.arange(PATCH_SHAPE[0]) + 0.5)
    ys = y_min + res * (np.arange(PATCH_SHAPE[1]) + 0.5)
    region = (xs[:, None] >= -0.6) & (xs[:, None] <= 0.8) & (np.abs(ys[None, :]) <= 0.35)
    out = {}
    for fam in families():
        if fam == "mixed":
            continue
        dh, dslope = [], []
        for i in range(levels_per_family):
            t = generate_terrain(fam, level_seed=20_000 + i, difficulty=0.5 + 0.5 * (i % 2))
            rng = np.random.default_rng(i)
            for s in rng.uniform(0.0, 1.0, size=poses_per_level):
                k = min(int(s * (len(t.course_xy_m) - 1)), len(t.course_xy_m) - 2)
                a, b = t.course_xy_m[k], t.course_xy_m[k + 1]
                xy = a + (b - a) * ((s * (len(t.course_xy_m) - 1)) - k)
                yaw = math.atan2(b[1] - a[1], b[0] - a[0]) + rng.uniform(-0.3, 0.3)
                small = robot_centred_crop(t.elevation, xy, yaw, PATCH_SHAPE, res, PATCH_X_MIN_M, y_min)
                big = robot_centred_crop(t.elevation, xy, yaw, big_shape, res, PATCH_X_MIN_M - pad * res,
                                         y_min - pad * res)
                hr_small = smoothed_layer(small.astype(np.float64), params)
                hr_big = smoothed_layer(big.astype(np.float64), GridMapParams())[pad:-pad, pad:-pad]
                dh.append(float(np.abs(hr_small - hr_big)[region].max()))
                gs = np.stack(np.gradient(hr_small, res), -1)[region]
                gb = np.stack(np.gradient(hr_big, res), -1)[region]
                dslope.append(float(np.degrees(np.abs(np.arctan(gs) - np.arctan(gb))).max()))
        out[fam] = {"max_height_diff_m": max(dh), "median_height_diff_m": float(np.median(dh)),
                    "max_slope_diff_deg": max(dslope), "median_slope_diff_deg": float(np.median(dslope))}
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--what", nargs="+", default=["build", "layers", "margin"], choices=["build", "layers", "margin"])
    args = parser.parse_args()
    report = {}
    if "build" in args.what:
        report["build"] = build_times_ms()
    if "layers" in args.what:
        report["layers"] = layer_times_ms()
    if "margin" in args.what:
        for mode in ("nearest", "reflect"):
            report[f"margin_{mode}"] = patch_margin_error(params=GridMapParams(boundary=mode))
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
