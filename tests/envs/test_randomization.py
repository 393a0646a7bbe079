"""Domain randomisation as an env kwarg: drawn from np_random at reset, recorded, reproducible,
validated, and off by default (issue 12, item 6)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import crawler_gym  # noqa: F401  (registers the envs)
from crawler_gym.envs.randomization import DEFAULT_RANGES, PARAMETERS
from crawler_gym.robot import DEFAULT_SPEC
from crawler_gym.robot.belt import BeltParams
from crawler_gym.robot.bullet_fields import DYNAMICS_LOCAL_INERTIAL_POSITION


def _episode(seed: int, steps: int = 20, **kwargs) -> tuple[dict | None, np.ndarray]:
    env = gym.make("CrawlerStep-v0", control="full", **kwargs)
    try:
        _, info = env.reset(seed=seed)
        record = info["robot_dynamics"]
        for _ in range(steps):
            _, _, _, _, step_info = env.step(np.array([0.3, 0.3, 0.0, 0.0, 1.0, 0.0], dtype=np.float32))
            assert step_info["robot_dynamics"] == record
        return record, np.array(step_info["base_position_m"])
    finally:
        env.close()


def test_off_by_default_the_robot_is_nominal() -> None:
    env = gym.make("CrawlerStep-v0")
    try:
        _, info = env.reset(seed=0)
        assert info["robot_dynamics"] is None
        sim = env.unwrapped.sim
        assert sim.spec == DEFAULT_SPEC and sim.belt_params == BeltParams()
    finally:
        env.close()


def test_draws_are_recorded_in_range_and_reproducible() -> None:
    record, position = _episode(7, domain_randomization="default")
    again, position_again = _episode(7, domain_randomization="default")
    assert record == again
    np.testing.assert_array_equal(position, position_again)  # same seed, same trajectory
    other, position_other = _episode(8, domain_randomization="default")
    assert other != record
    assert not np.array_equal(position, position_other)
    for name, (low, high) in DEFAULT_RANGES.items():
        assert low <= record[name] <= high, name


def test_the_draw_changes_the_simulated_robot() -> None:
    env = gym.make(
        "CrawlerStep-v0", domain_randomization={"friction_scale": (0.6, 0.7), "flipper_torque_scale": (0.5, 0.6)}
    )
    try:
        _, info = env.reset(seed=3)
        draw, sim = info["robot_dynamics"], env.unwrapped.sim
        assert sim.belt_params.static_friction == pytest.approx(
            DEFAULT_SPEC.belt_static_friction * draw["friction_scale"]
        )
        assert sim.spec.flipper_max_torque_nm == pytest.approx(60.0 * draw["flipper_torque_scale"])
        assert draw["body_mass_scale"] == 1.0  # not named: nominal
        _, info = env.reset(seed=4)
        assert info["robot_dynamics"]["friction_scale"] != draw["friction_scale"]  # a new draw each reset
    finally:
        env.close()


def test_centre_of_mass_draws_are_whole_millimetres_the_simulated_robot_carries() -> None:
    """Any offset inside the bounds is simulated exactly (the URDF's base inertial origin moves); the
    draws are quantised to 1 mm so that the cached URDFs stay few."""
    bounds = {
        name: (PARAMETERS[name].lowest, PARAMETERS[name].highest)
        for name in ("com_offset_x_m", "com_offset_y_m", "com_offset_z_m")
    }
    env = gym.make("CrawlerStep-v0", domain_randomization=bounds)
    try:
        for seed in range(3):
            _, info = env.reset(seed=seed)
            draw = info["robot_dynamics"]
            offset = tuple(draw[name] for name in bounds)
            for name, value in zip(bounds, offset):
                assert bounds[name][0] <= value <= bounds[name][1]
                assert value * 1000 == pytest.approx(round(value * 1000), abs=1e-9), name
            sim = env.unwrapped.sim
            assert sim.spec.com_offset_m == offset
            assert sim.spec.with_changes(com_offset_m=(0.0, 0.0, 0.0)) == DEFAULT_SPEC
            inertial_origin = sim.client.getDynamicsInfo(sim.robot_id, -1)[
                DYNAMICS_LOCAL_INERTIAL_POSITION
            ]  # the URDF's base
            np.testing.assert_allclose(inertial_origin, sim.spec.base_com_m(), atol=1e-9)
    finally:
        env.close()


@pytest.mark.parametrize(
    "config, message",
    [
        ("wet", "no named range set; allowed: ['default']"),
        ({"grip": (0.9, 1.0)}, "unknown domain_randomization parameter(s) ['grip']"),
        ({"friction_scale": (0.1, 1.0)}, "0.25 <= low <= high <= 1.5"),
        ({"body_mass_scale": (1.2, 1.1)}, "0.5 <= low <= high <= 2.0"),
        ({"flipper_torque_scale": (math.nan, 1.0)}, "(finite)"),
        ({"belt_speed_scale": 0.9}, "must be a pair (low, high), got 0.9"),
        ({"com_offset_x_m": (0.0102, 0.0108)}, "holds no multiple of 0.001 m"),
        ([("friction_scale", (0.9, 1.0))], "must be None, a name in ['default'] or a dict"),
    ],
)
def test_bad_ranges_raise_naming_the_value_and_what_is_allowed(config: object, message: str) -> None:
    with pytest.raises(ValueError) as error:
        gym.make("CrawlerStep-v0", domain_randomization=config)
    assert message in str(error.value)


def test_every_parameter_has_a_default_range_inside_its_bounds() -> None:
    assert set(DEFAULT_RANGES) == set(PARAMETERS)
    for name, (low, high) in DEFAULT_RANGES.items():
        assert PARAMETERS[name].lowest <= low <= PARAMETERS[name].nominal <= high <= PARAMETERS[name].highest, name
