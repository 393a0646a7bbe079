"""Terrain: building a level and loading it into the simulator, and the two grid-map layers."""

from __future__ import annotations

import time

from crawler_gym.bench.timing import Row, progress, seconds_per_call

MIN_LEVELS = 3  # levels a family, however short the budget: the row reports their median


def build_and_load(seconds: float) -> list[Row]:
    """Per family, levels of the hardest difficulty (the most boxes) generated and loaded into one
    simulator until ``seconds`` are spent; medians over the levels."""
    import numpy as np

    from crawler_gym.sim import Simulation
    from crawler_gym.terrain import FAMILIES, generate_terrain

    rows = []
    with Simulation() as sim:
        for family in FAMILIES:
            with progress("terrain", family):
                build_ms, load_ms, boxes = [], [], []
                while len(build_ms) < MIN_LEVELS or sum(build_ms) + sum(load_ms) < seconds * 1e3:
                    t0 = time.perf_counter()
                    terrain = generate_terrain(family, level_seed=500 + len(build_ms), difficulty=1.0)
                    t1 = time.perf_counter()
                    sim.load_terrain(terrain.boxes, terrain.is_wall)
                    t2 = time.perf_counter()
                    build_ms.append((t1 - t0) * 1e3)
                    load_ms.append((t2 - t1) * 1e3)
                    boxes.append(len(terrain.boxes))
                total = float(np.median(np.add(build_ms, load_ms)))
                rows.append(
                    Row(
                        section="terrain",
                        case=family,
                        rate=1e3 / total,
                        unit="levels/s",
                        details={
                            "build_ms": float(np.median(build_ms)),
                            "build_max_ms": float(max(build_ms)),
                            "load_ms": float(np.median(load_ms)),
                            "build_and_load_ms": total,
                            "boxes": float(np.median(boxes)),
                            "levels": float(len(build_ms)),
                        },
                    )
                )
    return rows


def layers(seconds: float) -> list[Row]:
    """The expansion (h_F) and smoothed (h_R) layers of the observation patch and of a 2 x 2 m
    patch of random heights, per call."""
    import numpy as np

    from crawler_gym.robot import DEFAULT_SPEC
    from crawler_gym.terrain.gridmap import (
        PATCH_RESOLUTION_M,
        PATCH_SHAPE,
        GridMapParams,
        expansion_layer,
        smoothed_layer,
    )

    params = GridMapParams()
    rng = np.random.default_rng(0)
    rows = []
    for patch, shape in (("observation patch 64x48", PATCH_SHAPE), ("2x2 m patch 50x50", (50, 50))):
        heights = rng.uniform(0.0, 0.3, size=shape)
        for layer, function in (
            # heights bound as a default: each lambda is timed within its own iteration, but says so
            ("expansion", lambda h=heights: expansion_layer(h, PATCH_RESOLUTION_M, DEFAULT_SPEC.pulley_radius_m)),
            ("smoothed", lambda h=heights: smoothed_layer(h, params)),
        ):
            case = f"{layer} layer, {patch}"
            with progress("terrain", case):
                per_call_s = seconds_per_call(function, seconds)
            rows.append(
                Row(
                    section="terrain",
                    case=case,
                    rate=1.0 / per_call_s,
                    unit="calls/s",
                    details={"us_per_call": per_call_s * 1e6},
                )
            )
    return rows


def section(seconds: float) -> list[Row]:
    return build_and_load(seconds) + layers(seconds)
