"""Terrain in the simulator: loading time, and the elevation map agrees with Bullet's geometry."""

from __future__ import annotations

import numpy as np
import pytest

from crawler_gym.robot.bullet_fields import RAY_HIT_POSITION, RAY_OBJECT_ID
from crawler_gym.terrain import FAMILIES, generate_terrain

sim_module = pytest.importorskip("crawler_gym.sim")


@pytest.fixture(scope="module")
def sim():
    s = sim_module.Simulation()
    yield s
    s.close()


@pytest.mark.parametrize("family", [f for f in FAMILIES if f != "mixed"])
def test_elevation_matches_bullet_ray_casts(sim, family: str) -> None:
    """Vertical rays against the loaded boxes hit where the elevation map says (away from edges)."""
    terrain = generate_terrain(family, level_seed=77, difficulty=0.8)
    sim.load_terrain(terrain.boxes, terrain.is_wall)
    rng = np.random.default_rng(0)
    xmin, xmax, ymin, ymax = terrain.bounds_xy_m
    xy = np.stack([rng.uniform(xmin, xmax, 400), rng.uniform(ymin, ymax, 400)], axis=1)
    top = 10.0
    results = sim.client.rayTestBatch([[x, y, top] for x, y in xy], [[x, y, -1.0] for x, y in xy])
    hit_z = np.array([r[RAY_HIT_POSITION][2] if r[RAY_OBJECT_ID] >= 0 else 0.0 for r in results])
    on_robot = np.array([r[RAY_OBJECT_ID] == sim.robot_id for r in results])  # the robot stands at its last pose
    # Compare where the map is locally flat or planar (edges blur over a cell).
    emap = terrain.elevation
    res = emap.resolution_m
    around = np.stack([emap.sample(xy + d) for d in ([res, 0], [-res, 0], [0, res], [0, -res])])
    centre = emap.sample(xy)
    planar = (np.abs(around.mean(axis=0) - centre) < 1e-3) & ~on_robot
    assert planar.mean() > 0.7
    np.testing.assert_allclose(hit_z[planar], centre[planar], atol=2e-3)


def test_robot_rests_at_the_start(sim) -> None:
    """Placed on the start pose, the robot settles at the start ground height, touching no wall."""
    for family, overrides in (
        ("step", {"height_m": -0.3}),
        ("corridor", {"width_m": 0.7, "num_turns": 2}),
        ("stairs", {"direction": "down"}),
    ):
        terrain = generate_terrain(family, level_seed=3, overrides=overrides)
        sim.load_terrain(terrain.boxes, terrain.is_wall)
        z0 = terrain.start_ground_z_m + sim.spec.pulley_radius_m + 0.005
        sim.reset_robot((terrain.start_xy_m[0], terrain.start_xy_m[1], z0), terrain.start_yaw_rad)
        sim.step(60)
        state = sim.robot_state()
        assert state.position_m[2] == pytest.approx(terrain.start_ground_z_m + sim.spec.pulley_radius_m, abs=0.02)
        assert abs(state.roll_rad) < 0.02 and abs(state.pitch_rad) < 0.02
        assert sim.flipper_wall_contacts() == 0
