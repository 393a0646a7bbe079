"""Hand-built observations for the controller tests: a height patch and the proprioception a
controller reads (roll, pitch, flipper angles, the drive command), everything else zero."""

from __future__ import annotations

import numpy as np

from crawler_gym.contract import PROPRIO, PROPRIO_SIZE


def patch_observation(
    heights, v_mps=0.0, omega_radps=0.0, roll_rad=0.0, pitch_rad=0.0, flipper_angles_rad=(0, 0, 0, 0)
):
    proprio = np.zeros(PROPRIO_SIZE, dtype=np.float32)
    proprio[PROPRIO["roll"]] = roll_rad
    proprio[PROPRIO["pitch"]] = pitch_rad
    proprio[PROPRIO["flipper_angles"]] = flipper_angles_rad
    proprio[PROPRIO["command"]] = (v_mps, omega_radps)
    return {"proprio": proprio, "heightmap": np.asarray(heights, dtype=np.float32)}
