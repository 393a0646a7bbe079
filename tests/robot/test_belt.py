"""Belt parameters and skid-steer mixing."""

from __future__ import annotations

import math

import pytest

from crawler_gym.robot import DEFAULT_SPEC, BeltParams, skid_steer


def test_skid_steer_is_the_no_slip_kinematics() -> None:
    half_gauge = DEFAULT_SPEC.skid_track_gauge_m / 2
    left, right = skid_steer(0.2, 0.5, DEFAULT_SPEC)
    assert left == pytest.approx(0.2 - 0.5 * half_gauge)
    assert right == pytest.approx(0.2 + 0.5 * half_gauge)
    # inverse: v = mean, omega = difference / gauge
    assert (left + right) / 2 == pytest.approx(0.2)
    assert (right - left) / DEFAULT_SPEC.skid_track_gauge_m == pytest.approx(0.5)


def test_skid_steer_scales_both_belts_to_keep_the_turn_radius() -> None:
    vmax = DEFAULT_SPEC.belt_max_speed_mps
    left, right = skid_steer(0.6, 2.0, DEFAULT_SPEC)
    assert max(abs(left), abs(right)) == pytest.approx(vmax)
    # radius v / omega of the command is kept
    v = (left + right) / 2
    omega = (right - left) / DEFAULT_SPEC.skid_track_gauge_m
    assert v / omega == pytest.approx(0.6 / 2.0)
    assert skid_steer(-5.0, 0.0, DEFAULT_SPEC) == pytest.approx((-vmax, -vmax))


def test_skid_steer_rejects_non_finite_commands() -> None:
    with pytest.raises(ValueError, match="finite"):
        skid_steer(math.nan, 0.0, DEFAULT_SPEC)


def test_belt_params_take_spec_defaults_and_overrides() -> None:
    resolved = BeltParams().resolved(DEFAULT_SPEC)
    assert resolved.friction == DEFAULT_SPEC.belt_friction
    assert resolved.lateral_friction == DEFAULT_SPEC.lateral_friction
    assert resolved.max_force_n == DEFAULT_SPEC.belt_max_force_n
    custom = BeltParams(friction=0.5, max_force_n=90.0).resolved(DEFAULT_SPEC)
    assert (custom.friction, custom.max_force_n) == (0.5, 90.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"friction": -0.1}, "friction"),
        ({"max_force_n": math.inf}, "max_force_n"),
        ({"stick_deflection_m": 0.0}, "stick_deflection_m"),
        ({"side_contact_cutoff": 0.0}, "side_contact_cutoff"),
        ({"brake_speed_threshold_mps": -1.0}, "brake_speed_threshold_mps"),
    ],
)
def test_belt_params_reject_bad_values(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        BeltParams(**kwargs)


def test_static_friction_below_kinetic_is_refused() -> None:
    with pytest.raises(ValueError, match="static friction 0.5 must be >= the kinetic"):
        BeltParams(static_friction=0.5).resolved(DEFAULT_SPEC)


def test_yaw_inertia_from_bullet_is_the_urdf_parts_composed() -> None:
    """The braked yaw mode's inertia (crawler_gym/robot/belt/inertia.py): the robot as built, flippers
    level, about the vertical through its centre of mass, equals its URDF parts composed by hand."""
    import pybullet

    from crawler_gym.robot.belt.inertia import weight_and_yaw_inertia
    from crawler_gym.robot.urdf import body_inertials, cached_urdf, flipper_inertial

    spec = DEFAULT_SPEC
    expected = sum(
        part.inertia[2] + part.mass_kg * ((origin[0] + part.com_m[0]) ** 2 + (origin[1] + part.com_m[1]) ** 2)
        for part, origin in body_inertials(spec).values()
    )
    for (x, y), direction in zip(spec.flipper_joint_xy_m(), spec.flipper_direction()):
        flipper = flipper_inertial(spec, direction)
        expected += flipper.inertia[2] + flipper.mass_kg * ((x + flipper.com_m[0]) ** 2 + y**2)
    cid = pybullet.connect(pybullet.DIRECT)
    try:
        robot = pybullet.loadURDF(
            str(cached_urdf(spec)), flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid
        )
        weight, inertia = weight_and_yaw_inertia(pybullet, robot, cid)
    finally:
        pybullet.disconnect(cid)
    assert weight == pytest.approx((spec.body_mass_kg + 4 * spec.flipper_mass_kg) * 9.81)
    assert inertia == pytest.approx(expected, rel=1e-9)
    assert inertia == pytest.approx(2.0751, abs=1e-4)
