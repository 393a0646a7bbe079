"""The geometric controller's outputs on recorded observations equal those of the implementation
before it was made faster (commit 8fa299f), to 1e-9.

``tests/data/geometric_reference.npz`` holds 39 observations recorded from the six envs (the
controller with a small random residual: the 20 with the widest spread of angles and 19 evenly
spaced over the rest) plus 4 synthetic patches (noise, ground far below, a wall, a reversing turn on
a side slope), and the plans that 8fa299f's controller made of them, one observation at a time, for
the default controller and four variants. ``tools/geometric_reference.py`` wrote it at 8fa299f.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from crawler_gym.control.geometric import GeometricController
from tests.paths import REPO_ROOT, TEST_DATA

DATA = np.load(TEST_DATA / "geometric_reference.npz")
# The recorder (tools/geometric_reference.py) names the controllers it recorded and their fields:
# the test checks exactly those, and that the file holds them.
_spec = importlib.util.spec_from_file_location("geometric_reference", REPO_ROOT / "tools" / "geometric_reference.py")
_recorder = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_recorder)
VARIANTS = _recorder.VARIANTS
FIELDS = tuple(f for f in _recorder.FIELDS if f != "contact_found")
assert {key.split("/")[0] for key in DATA.files if "/" in key} == {*VARIANTS, "layers"}  # and the grid-map layers


def test_the_recorded_observations_span_the_joint_range() -> None:
    angles = np.degrees(DATA["default/flipper_angles_rad"])
    assert len(angles) == 43
    assert angles.min() < -45 and angles.max() > 85  # down onto a drop, up against a riser


@pytest.mark.parametrize("variant", VARIANTS)
def test_plans_equal_the_old_implementations(variant: str) -> None:
    controller = GeometricController(**VARIANTS[variant])
    obs = [{"heightmap": h, "proprio": p} for h, p in zip(DATA["heightmap"], DATA["proprio"])]
    for batched in (False, True):
        if batched:
            plan = controller.plan({"heightmap": DATA["heightmap"], "proprio": DATA["proprio"]})
            got = {f: getattr(plan, f) for f in (*FIELDS, "contact_found")}
        else:
            plans = [controller.plan(o) for o in obs]
            got = {f: np.stack([getattr(p, f) for p in plans]) for f in (*FIELDS, "contact_found")}
        for field in FIELDS:
            np.testing.assert_allclose(got[field], DATA[f"{variant}/{field}"], rtol=0, atol=1e-9, err_msg=field)
        np.testing.assert_array_equal(got["contact_found"], DATA[f"{variant}/contact_found"])


def test_layers_equal_the_old_implementations() -> None:
    h_f, h_r = GeometricController().layers(DATA["heightmap"][[0, 39]])
    np.testing.assert_allclose(h_f, DATA["layers/h_f"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(h_r, DATA["layers/h_r"], rtol=0, atol=1e-12)
