"""A traced episode of task (a) on the simulator: what Fig. 5 plots is what happened."""

from __future__ import annotations

import numpy as np
import pytest

from crawler_gym.robot.spec import DEFAULT_SPEC
from evaluate.paper_study.suite import STEP_HEIGHT_M
from evaluate.paper_study.trace import PARTS, trace_step_episode


@pytest.mark.slow
def test_head_on_step_trace_is_consistent():
    trace = trace_step_episode(0.0, 0)
    assert trace.success and trace.end_reason == "goal"
    n = trace.time_s.size
    assert trace.target_flipper_rad.shape == trace.flipper_rad.shape == (n, 4)
    np.testing.assert_allclose(np.diff(trace.time_s), 0.05)
    # head-on: the front flippers meet the step together (within two control steps), before the rear ones
    fl, fr, rl, rr = (trace.first_touch_s(p) for p in PARTS[:4])
    assert None not in (fl, fr, rl, rr)
    assert abs(fl - fr) <= 0.1 + 1e-9 and max(fl, fr) < min(rl, rr)
    # on top of the step at the end: level, body centre r above the 0.30 m top, target height reached
    assert trace.z_m[-1] == pytest.approx(STEP_HEIGHT_M + DEFAULT_SPEC.pulley_radius_m, abs=0.01)
    assert trace.target_z_m[-1] == pytest.approx(trace.z_m[-1], abs=0.01)
    assert abs(np.degrees(trace.roll_rad).max()) < 5.0
    # the measured flipper angles follow the targets within the joint speed limit (1 rad/s = 2.9 deg a step)
    lag = np.abs(trace.flipper_rad[1:] - trace.target_flipper_rad[:-1])
    assert np.median(lag) < np.radians(1.0)


def test_trace_rejects_angles_outside_the_sweep():
    with pytest.raises(ValueError, match="approach_deg"):
        trace_step_episode(47.0)
