"""The hull straddles low blocks between the tracks (issue 12, item 5), judged by driving over them."""

from __future__ import annotations

import numpy as np
import pytest

from crawler_gym.robot import DEFAULT_SPEC, RobotSpec
from crawler_gym.robot.spec import FIRST_HULL_SPEC
from crawler_gym.robot.urdf import BODY_LINK
from crawler_gym.sim import Simulation
from crawler_gym.sim.scenarios import CONTROL_DT_S

BLOCK_X_M = (1.0, 1.3)  # near and far face of the block
BLOCK_WIDTH_M = 0.15  # fits between the main tracks' collision capsules (0.196 m apart)


def _drive_over_block(spec: RobotSpec, height_m: float, seconds: float = 8.0) -> tuple[float, float]:
    """Drive straight at 0.3 m/s from x = 0 over a block centred between the tracks; returns the
    body centre's final x and the largest normal force the hull felt."""
    near, far = BLOCK_X_M
    block = [(near + far) / 2, 0.0, height_m / 2, (far - near) / 2, BLOCK_WIDTH_M / 2, height_m / 2, 0, 0, 0, 1]
    with Simulation(spec=spec) as sim:
        sim.load_terrain(np.array([block], dtype=float))
        sim.reset_robot((0.0, 0.0, None), 0.0)
        sim.set_drive(0.3, 0.0)
        hull_force = 0.0
        for _ in range(round(seconds / CONTROL_DT_S)):
            sim.step(round(CONTROL_DT_S / sim.physics_dt_s))
            force = sim.contact_forces_by_link().get(BODY_LINK)
            if force is not None:
                hull_force = max(hull_force, float(np.linalg.norm(force)))
        return float(sim.robot_state().position_m[0]), hull_force


@pytest.mark.slow  # three 8 s drives
@pytest.mark.parametrize("height_m", [0.05, 0.06, 0.07])
def test_blocks_between_the_tracks_are_straddled(height_m: float) -> None:
    x, hull_force = _drive_over_block(DEFAULT_SPEC, height_m)
    # the rear pulleys (0.307 m behind the centre) are past the block's far face
    assert x - DEFAULT_SPEC.track_length_m / 2 > BLOCK_X_M[1], f"stopped at x = {x:.2f} m"
    assert hull_force == 0.0, f"the hull touched the block with {hull_force:.0f} N"


@pytest.mark.slow  # one 8 s drive
def test_the_first_hull_stalls_against_the_same_block() -> None:
    """The scene tells the hulls apart: the 3 cm box stops at the 5 cm block's face."""
    x, hull_force = _drive_over_block(FIRST_HULL_SPEC, 0.05)
    assert x + FIRST_HULL_SPEC.body_length_m / 2 < BLOCK_X_M[0] + 0.02, f"reached x = {x:.2f} m"
    assert hull_force > 100.0, f"hull force {hull_force:.0f} N"


def test_hull_geometry_follows_the_spec() -> None:
    from crawler_gym.robot.urdf import hull_mesh

    spec = DEFAULT_SPEC
    mesh = hull_mesh(spec)
    assert mesh.is_watertight and mesh.is_convex
    r = spec.pulley_radius_m
    np.testing.assert_allclose(mesh.bounds[:, 2], [-r + spec.hull_clearance_m, r], atol=1e-12)
    # the 45 deg chamfers cut two right triangles of leg c off the prism
    c = spec.hull_nose_chamfer_m
    width = spec.body_width_m - 2 * spec.track_width_m
    full = spec.body_length_m * width * (2 * r - spec.hull_clearance_m)
    assert mesh.volume == pytest.approx(full - c * c * width, rel=1e-9)
