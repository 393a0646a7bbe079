"""The step's arithmetic on plain floats gives the NumPy formulas' numbers bit for bit: the action's
clip, the flipper targets, the reward terms and the goal test (the episodes' hashes stay the same)."""

from __future__ import annotations

import numpy as np
import pytest

from crawler_gym.envs.actions import ActionMapper
from crawler_gym.envs.reward import RewardWeights, reward_terms
from crawler_gym.robot.spec import DEFAULT_SPEC
from crawler_gym.terrain import generate_terrain

RNG = np.random.default_rng(0)


@pytest.mark.parametrize("mode", ["absolute", "delta", "residual"])
def test_flipper_targets_are_the_numpy_formulas(mode: str) -> None:
    mapper = ActionMapper(DEFAULT_SPEC, mode, "flippers", 0.05, 0.5)
    low, high = DEFAULT_SPEC.flipper_min_rad, DEFAULT_SPEC.flipper_max_rad
    half = 0.5 * (high - low)
    for _ in range(500):
        action = RNG.uniform(-1.5, 1.5, 4).astype(np.float32)
        previous, reference = RNG.uniform(low, high, 4), RNG.uniform(low - 0.5, high + 0.5, 4)
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        if mode == "absolute":
            expected = 0.5 * (high + low) + a * half
        elif mode == "delta":
            expected = previous + a * mapper.max_delta_rad
        else:
            expected = reference + 0.5 * half * a
        expected = np.clip(expected, low, high)
        values = mapper.clipped(action)
        assert np.array_equal(np.array(values), a) and np.array_equal(mapper.validate(action), a)
        got = mapper.flipper_target_values(values, previous.tolist(), reference.tolist())
        assert np.array(got).tobytes() == expected.tobytes()
        assert mapper.flipper_targets(a, previous, reference).tobytes() == expected.tobytes()


def test_an_action_is_checked_as_before() -> None:
    mapper = ActionMapper(DEFAULT_SPEC, "absolute", "flippers", 0.05)
    for action in ([0.1, 0.2, 0.3, 0.4], (1, 2, -3, 0), np.arange(4, dtype=np.int64), np.zeros(4, np.float16)):
        assert mapper.clipped(action) == np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0).tolist()
    with pytest.raises(ValueError, match=r"non-finite value np.float64\(nan\) at index 2"):
        mapper.clipped(np.array([0.0, 0.0, np.nan, 0.0], np.float32))
    with pytest.raises(ValueError, match=r"shape \(4,\), got \(5,\)"):
        mapper.clipped(np.zeros(5, np.float32))


def test_reward_terms_are_the_numpy_formulas() -> None:
    w = RewardWeights()
    for _ in range(500):
        omega, delta, previous = RNG.normal(0.0, 2.0, 3), RNG.normal(0.0, 0.1, 4), RNG.normal(0.0, 0.1, 4)
        kwargs = dict(delta_progress_m=0.01, roll_rad=0.5, pitch_rad=-0.7, max_delta_rad=0.09, new_wall_contacts=1)
        kwargs |= dict(reached_goal=False, tipped_over=True, dt_s=0.05)
        terms = reward_terms(
            w,
            angular_velocity=omega.tolist(),
            delta_targets_rad=delta.tolist(),
            previous_delta_targets_rad=previous.tolist(),
            **kwargs,
        )
        scale = 1.0 / 0.09**2
        assert terms["angular_speed"].hex() == (-w.angular_speed_weight * float(omega @ omega) * 0.05).hex()
        assert terms["flipper_effort"].hex() == (-w.effort_weight * float(delta @ delta) * scale * 0.05).hex()
        jerk = float(np.sum((delta - previous) ** 2))
        assert terms["flipper_jerk"].hex() == (-w.jerk_weight * jerk * scale * 0.05).hex()
        assert all(type(v) is float for v in terms.values() if not isinstance(v, int))


@pytest.mark.parametrize("family", ["step", "corridor"])
def test_the_goal_test_on_floats_is_the_array_test(family: str) -> None:
    terrain = generate_terrain(family, level_seed=1)
    goal = terrain.goal_xy_m
    points = RNG.normal(0.0, 1.0, (400, 2)) + goal
    outcomes = set()
    for x, y in points.tolist():
        segment = terrain.project_xy(x, y)[3]
        expected = bool(terrain.reached_goal(np.array([[x, y]]))[0])  # the vectorised path
        outcomes.add(expected)
        assert terrain.reached_goal_xy(x, y) is expected and terrain.reached_goal_xy(x, y, segment) is expected
        assert terrain.reached_goal(np.array([x, y])) is expected
        projection = terrain.project(np.array([[x, y]]))
        assert terrain.project_xy(x, y) == (
            float(projection.arc_length_m[0]),
            float(projection.heading_rad[0]),
            float(projection.lateral_m[0]),
            int(projection.segment[0]),
        )
    assert outcomes == {True, False}
