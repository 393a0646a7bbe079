"""The synced baseline's shortcut (layers of the centre column only) against the full computation."""

from __future__ import annotations

import numpy as np
import pytest

from crawler_gym.contract import PATCH_GRID, PROPRIO, PROPRIO_SIZE
from crawler_gym.control import GeometricController, SyncedPolicy
from crawler_gym.robot.spec import DEFAULT_SPEC

R = DEFAULT_SPEC.pulley_radius_m


def _obs(rng: np.random.Generator) -> dict[str, np.ndarray]:
    x, y = np.moveaxis(PATCH_GRID.cell_centres_base(), -1, 0)
    edge = rng.uniform(0.3, 0.8)
    heights = (
        np.where(x - rng.uniform(-1, 1) * y >= edge, rng.uniform(0.05, 0.35), 0.0)
        + 0.02 * rng.standard_normal(x.shape)
        - R
    )
    proprio = np.zeros(PROPRIO_SIZE, np.float32)
    proprio[PROPRIO["roll"]], proprio[PROPRIO["pitch"]] = rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)
    proprio[PROPRIO["command"]] = (rng.uniform(0.2, 0.4), rng.uniform(-0.8, 0.8))
    return {"proprio": proprio, "heightmap": heights.astype(np.float32)}


@pytest.mark.parametrize("seed", range(4))
def test_synced_equals_the_pipeline_on_the_uniform_centre_line(seed):
    """Reference: the geometric controller on the full map made of the centre line, yaw rate 0."""
    obs = _obs(np.random.default_rng(seed))
    synced = SyncedPolicy().plan(obs)
    columns = np.argsort(np.abs(PATCH_GRID.cell_centres_base()[0, :, 1]))[:2]
    centre = obs["heightmap"].astype(np.float64)[:, np.sort(columns)].mean(axis=1, keepdims=True)
    straight = dict(obs, heightmap=np.broadcast_to(centre, PATCH_GRID.shape).copy(), proprio=obs["proprio"].copy())
    straight["proprio"][PROPRIO["command"].start + 1] = 0.0
    full = GeometricController().plan(straight)
    np.testing.assert_allclose(synced.flipper_angles_rad, full.flipper_angles_rad, atol=1e-9)
    assert synced.target_z_m == pytest.approx(float(full.target_z_m), abs=1e-9)
    assert synced.target_pitch_rad == pytest.approx(float(full.target_pitch_rad), abs=1e-9)
    assert abs(float(synced.target_roll_rad)) < 1e-9  # a laterally uniform map has no roll
    fl, fr, rl, rr = synced.flipper_angles_rad
    assert fl == fr and rl == rr
