"""GeometricController against analytic cases, on hand-built observations (no simulator).

Frames: the heightmap is terrain height minus body-centre height on PATCH_GRID's cell centres; the
body centre lies on the pulley-axis line, r above the ground when the robot rests on its tracks.
Angles: PyBullet roll/pitch (+pitch = nose down, +roll = left side up); flipper 0 = level, + = tip up.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from crawler_gym.contract import PATCH_GRID, PROPRIO_SIZE
from crawler_gym.control.geometric import (
    GeometricController,
    next_pose,
    roll_pitch_from_gradient,
    rotation_matrix,
)
from crawler_gym.robot.spec import DEFAULT_SPEC
from tests.control.observations import patch_observation as make_obs

R = DEFAULT_SPEC.pulley_radius_m
L_F = DEFAULT_SPEC.flipper_length_m
JOINT_X = DEFAULT_SPEC.body_length_m / 2
X, Y = np.moveaxis(PATCH_GRID.cell_centres_base(), -1, 0)
RES = PATCH_GRID.resolution_m


def flat(offset_m=0.0):
    """Flat ground with the body centre at pulley height (+ offset_m above it)."""
    return np.full(PATCH_GRID.shape, -R - offset_m)


def step_heights(height_m, edge_x_m):
    """A step up of ``height_m`` whose face is at ``edge_x_m`` (cells with centre >= edge are high)."""
    return np.where(X >= edge_x_m - 1e-9, height_m, 0.0) - R


def exact_step_expansion(height_m, edge_x_m):
    """h_F of step_heights by hand: the pulley centre on the ground (0), on the top (height - r + r), or on
    the corner (edge, height - r): a quarter circle of radius r before the face."""
    corner_z = height_m - R
    dx = edge_x_m - X
    on_corner = np.where(np.abs(dx) <= R, corner_z + np.sqrt(np.maximum(R**2 - dx**2, 0.0)), -np.inf)
    top = np.where(X >= edge_x_m - 1e-9, height_m, -np.inf)
    return np.maximum.reduce([np.zeros_like(X), on_corner, top])


def tangent_angle_rad(joint_xz, corner_xz):
    """Elevation angle of the line from the joint that is tangent (from above) to the circle of radius r
    around the corner: the skeleton just touching the expanded edge."""
    dx, dz = corner_xz[0] - joint_xz[0], corner_xz[1] - joint_xz[1]
    return math.atan2(dz, dx) + math.asin(R / math.hypot(dx, dz))


@pytest.fixture(scope="module")
def ctl():
    return GeometricController()


# Building blocks -------------------------------------------------------------------------------------
def test_rotation_matches_pybullet_euler_convention():
    rpy = (0.2, -0.3, 0.7)
    expected = np.array(p.getMatrixFromQuaternion(p.getQuaternionFromEuler(rpy))).reshape(3, 3)
    np.testing.assert_allclose(np.array(rotation_matrix(rpy[2], rpy[1], rpy[0])), expected, atol=1e-12)
    # +pitch tips the nose (body x) down, +roll lifts the left side (body y)
    r = np.array(rotation_matrix(0.0, 0.1, 0.0))
    assert r[2, 0] < 0
    r = np.array(rotation_matrix(0.0, 0.0, 0.1))
    assert r[2, 1] > 0


@pytest.mark.parametrize("gf, gl", [(0.0, math.tan(math.radians(20))), (0.3, 0.0), (0.4, -0.25)])
def test_roll_pitch_put_body_z_on_the_plane_normal(gf, gl):
    roll, pitch = roll_pitch_from_gradient(gf, gl)
    z_axis = np.array(rotation_matrix(0.0, pitch, roll))[:, 2]
    normal = np.array([-gf, -gl, 1.0]) / math.sqrt(1 + gf**2 + gl**2)
    np.testing.assert_allclose(z_axis, normal, atol=1e-12)


def test_next_pose_is_eq4_and_straight_at_zero_yaw_rate():
    v, dt = 0.4, 0.3
    assert next_pose(v, 0.0, dt) == pytest.approx((v * dt, 0.0, 0.0), abs=1e-15)
    omega = 0.8
    x, y, yaw = next_pose(v, omega, dt)
    radius = v / omega
    assert (x, y, yaw) == pytest.approx(
        (radius * math.sin(omega * dt), radius * (1 - math.cos(omega * dt)), omega * dt), rel=1e-12
    )
    # continuous through omega = 0 (no 0/0)
    assert next_pose(v, 1e-12, dt)[:2] == pytest.approx((v * dt, 0.0), abs=1e-12)
    assert next_pose(v, -omega, dt)[1] == pytest.approx(-y)


# Flat ground --------------------------------------------------------------------------------------
@pytest.mark.parametrize("v, omega", [(0.0, 0.0), (0.3, 0.0), (0.4, 0.8)])
def test_flat_ground_flippers_level_and_body_level(ctl, v, omega):
    """Body centre r above flat ground: h_F = -r + r = 0 everywhere, the target body height is h_R + r = 0,
    and a skeleton point at distance s >= r and angle theta is at s sin(theta): above h_F for every
    theta > 0, on it at theta = 0. So the largest touching angle is 0 for all four flippers."""
    plan = ctl.plan(make_obs(flat(), v, omega))
    np.testing.assert_allclose(plan.flipper_angles_rad, 0.0, atol=1e-6)
    assert plan.contact_found.all()
    assert abs(plan.target_z_m) < 1e-6
    assert abs(plan.target_roll_rad) < 1e-9 and abs(plan.target_pitch_rad) < 1e-9


def test_flat_ground_body_height_offset_is_followed(ctl):
    """The target height comes from the terrain, not the current body height: a body 2 cm too high
    gets a target 2 cm down, and the flippers still settle level at the target pose."""
    plan = ctl.plan(make_obs(flat(offset_m=0.02), 0.3))
    assert plan.target_z_m == pytest.approx(-0.02, abs=1e-6)
    np.testing.assert_allclose(plan.flipper_angles_rad, 0.0, atol=1e-6)


# A step ahead ---------------------------------------------------------------------------------------
EDGE_X = float(X[np.searchsorted(X[:, 0], JOINT_X + 0.235), 0])  # a cell centre about 0.24 m ahead of the joints
STEP_H = 0.2

# Tolerance of the hand-computed angle (derived, not tuned): h_F is known only at cell centres and
# interpolated bilinearly, which lies below the quarter circle by at most res^2 / (8 r) = 2.4 mm; the
# skeleton is sampled every <= 2 cm, missing a tangent circle by at most (1 cm)^2 / (2 r) = 0.6 mm; the
# contact tolerance adds 1 mm. At the ~0.26 m moment arm, 4 mm is 0.9 deg; the candidate grid
# (2 deg, interpolated) adds up to 0.5 deg. Hence 1.5 deg.
STEP_TOL_DEG = 1.5


def test_step_ahead_front_flippers_touch_expanded_edge_analytic_layers(ctl):
    """Analytic layers: a flat h_R (body target level at its current pose) and the exact h_F of the step."""
    h_f = exact_step_expansion(STEP_H, EDGE_X)[None]
    h_r = flat()[None]
    plan = ctl.plan_from_layers(h_f, h_r, np.zeros((1, 2))).single()
    expected = tangent_angle_rad((JOINT_X, 0.0), (EDGE_X, STEP_H - R))
    front = np.degrees(plan.flipper_angles_rad[:2])
    assert front == pytest.approx([math.degrees(expected)] * 2, abs=STEP_TOL_DEG)
    assert front[0] == pytest.approx(front[1], abs=1e-9)  # left = right on a head-on step
    np.testing.assert_allclose(plan.flipper_angles_rad[2:], 0.0, atol=1e-6)  # rear: flat behind, unchanged


def test_expansion_layer_of_the_step_matches_the_hand_computed_one(ctl):
    h_f, _ = ctl.layers(step_heights(STEP_H, EDGE_X))
    np.testing.assert_allclose(h_f, exact_step_expansion(STEP_H, EDGE_X), atol=1e-6)


def test_step_ahead_full_pipeline_front_flippers_rise_to_the_edge(ctl):
    """Real layers: h_R rises and pitches the target nose-up before the step. The front angle must still
    be the tangent to the expanded edge seen from the front joint at that target pose."""
    plan = ctl.plan(make_obs(step_heights(STEP_H, EDGE_X), v_mps=0.0))
    pitch = float(plan.target_pitch_rad)
    assert pitch < -math.radians(1)  # nose up towards the step
    # front joint at the target pose (no roll, no yaw); a body-frame flipper angle theta points at
    # theta - pitch in the base frame
    joint = (JOINT_X * math.cos(pitch), float(plan.target_z_m) - JOINT_X * math.sin(pitch))
    expected_deg = math.degrees(tangent_angle_rad(joint, (EDGE_X, STEP_H - R)) + pitch)
    front = np.degrees(plan.flipper_angles_rad[:2])
    assert front == pytest.approx([expected_deg] * 2, abs=STEP_TOL_DEG)
    assert (front > 5.0).all()  # raised from level (0 on flat ground) towards the step


def test_step_out_of_reach_leaves_front_flippers_level(ctl):
    """A step 0.6 m beyond the joints is farther than a flipper plus the pulley radius: nothing to touch."""
    h_f = exact_step_expansion(STEP_H, JOINT_X + 0.6)[None]
    plan = ctl.plan_from_layers(h_f, flat()[None], np.zeros((1, 2))).single()
    np.testing.assert_allclose(plan.flipper_angles_rad, 0.0, atol=1e-6)


def test_drop_beyond_reach_sends_flippers_to_the_range_minimum(ctl):
    """Terrain 1 m below everywhere except under the body: no candidate touches, so the flipper reaches down."""
    h_f = np.where(np.abs(X) < JOINT_X - 0.05, 0.0, -1.0)[None]
    plan = ctl.plan_from_layers(h_f, flat()[None], np.zeros((1, 2))).single()
    assert not plan.contact_found.any()
    np.testing.assert_allclose(plan.flipper_angles_rad, DEFAULT_SPEC.flipper_min_rad)


# Slopes -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("slope_deg", [10.0, 20.0, 30.0])
def test_side_slope_target_roll_equals_slope(ctl, slope_deg):
    a = math.radians(slope_deg)
    heights = Y * math.tan(a) - R / math.cos(a)  # rising to the left, body resting on it
    plan = ctl.plan(make_obs(heights, v_mps=0.3))
    assert math.degrees(plan.target_roll_rad) == pytest.approx(slope_deg, abs=1.0)
    assert abs(math.degrees(plan.target_pitch_rad)) < 1.0
    fl, fr, rl, rr = plan.flipper_angles_rad
    assert fl == pytest.approx(fr, abs=math.radians(1)) and rl == pytest.approx(rr, abs=math.radians(1))


def test_side_slope_roll_exact_with_a_planar_smoothed_layer(ctl):
    a = math.radians(25.0)
    h_r = (Y * math.tan(a) - R / math.cos(a))[None]
    plan = ctl.plan_from_layers(np.zeros_like(h_r), h_r, np.array([[0.3, 0.5]])).single()
    # turning: the gradient is rotated to the predicted heading, so roll is the slope's component across it
    yaw = plan.next_yaw_rad
    g_fwd, g_left = math.tan(a) * math.sin(yaw), math.tan(a) * math.cos(yaw)
    roll, pitch = roll_pitch_from_gradient(g_fwd, g_left)
    assert (plan.target_roll_rad, plan.target_pitch_rad) == pytest.approx((roll, pitch), abs=1e-9)
    assert plan.target_z_m == pytest.approx(
        float(np.interp(plan.next_xy_m[1], Y[0], h_r[0, 0])) + R / math.cos(a), abs=1e-9
    )


def test_level_roll_holds_the_target_roll_at_zero_and_keeps_the_rest(ctl):
    a = math.radians(25.0)
    h_r = (Y * math.tan(a) - R / math.cos(a))[None]
    command = np.array([[0.3, 0.5]])
    level = GeometricController(level_roll=True).plan_from_layers(np.zeros_like(h_r), h_r, command).single()
    follow = ctl.plan_from_layers(np.zeros_like(h_r), h_r, command).single()
    assert abs(follow.target_roll_rad) > math.radians(10.0) and level.target_roll_rad == 0.0
    assert (level.target_pitch_rad, level.target_z_m) == (follow.target_pitch_rad, follow.target_z_m)


def test_uphill_slope_pitches_nose_up(ctl):
    a = math.radians(15.0)
    plan = ctl.plan(make_obs(X * math.tan(a) - R / math.cos(a), v_mps=0.3))
    assert math.degrees(plan.target_pitch_rad) == pytest.approx(-15.0, abs=1.0)  # PyBullet: + = nose down


# Oblique step: left and right independent ------------------------------------------------------------
def test_oblique_step_front_flippers_differ(ctl):
    """Step face at 45 deg, nearer on the right: the right front flipper meets it higher than the left."""
    heights = np.where(X - Y >= JOINT_X + 0.25, 0.25, 0.0) - R
    plan = ctl.plan(make_obs(heights, v_mps=0.3))
    fl, fr = np.degrees(plan.flipper_angles_rad[:2])
    assert fr > fl + 10.0
    mirrored = ctl.plan(make_obs(np.where(X + Y >= JOINT_X + 0.25, 0.25, 0.0) - R, v_mps=0.3))
    np.testing.assert_allclose(mirrored.flipper_angles_rad[[1, 0, 3, 2]], plan.flipper_angles_rad, atol=1e-6)


# Batching -------------------------------------------------------------------------------------------------
def test_batch_equals_single_calls(ctl):
    rng = np.random.default_rng(3)
    obs = []
    for i in range(8):
        h = flat() + 0.02 * rng.standard_normal(PATCH_GRID.shape)
        if i % 2:
            h = np.maximum(h, step_heights(rng.uniform(0.05, 0.35), rng.uniform(0.3, 0.8)))
        obs.append(make_obs(h, rng.uniform(0, 0.6), rng.uniform(-1, 1), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)))
    batch = {k: np.stack([o[k] for o in obs]) for k in ("proprio", "heightmap")}
    plans = ctl.plan(batch)
    angles = ctl.flipper_angles_rad(batch)
    assert angles.shape == (8, 4)
    for i, o in enumerate(obs):
        single = ctl.plan(o)
        np.testing.assert_allclose(plans.flipper_angles_rad[i], single.flipper_angles_rad, atol=1e-12)
        np.testing.assert_allclose(angles[i], ctl.flipper_angles_rad(o), atol=1e-12)
        assert plans.target_z_m[i] == pytest.approx(single.target_z_m, abs=1e-12)
        assert plans.target_roll_rad[i] == pytest.approx(single.target_roll_rad, abs=1e-12)
    assert ctl.flipper_angles_rad(obs[0]).shape == (4,)


def test_coarse_grid_with_interpolation_agrees_with_a_fine_grid(ctl):
    """The default 2 deg candidates (interpolated) against 0.25 deg candidates on steps and slopes."""
    fine = GeometricController(angle_step_deg=0.25, interpolate=False)
    rng = np.random.default_rng(5)
    for _ in range(6):
        heights = np.maximum(flat(), step_heights(rng.uniform(0.05, 0.35), rng.uniform(0.35, 0.75)))
        obs = make_obs(heights, rng.uniform(0, 0.5))
        # 0.25 deg rounds down by < 0.25 deg; the interpolated coarse grid errs by < 0.5 deg off kinks
        assert ctl.flipper_angles_rad(obs) == pytest.approx(fine.flipper_angles_rad(obs), abs=math.radians(0.75))


def test_last_plan_is_kept_for_plotting(ctl):
    ctl.predict(make_obs(flat(), 0.3))
    assert ctl.last_plan is not None and ctl.last_plan.flipper_angles_rad.shape == (1, 4)


# Bad input -----------------------------------------------------------------------------------------------
def test_bad_observations_raise_clear_errors(ctl):
    with pytest.raises(ValueError, match="heightmap"):
        ctl.plan({"proprio": np.zeros(PROPRIO_SIZE), "heightmap": np.zeros((10, 10))})
    with pytest.raises(ValueError, match="proprio"):
        ctl.plan({"proprio": np.zeros(3), "heightmap": flat()})
    with pytest.raises(ValueError, match="keys"):
        ctl.plan(np.zeros(3))
    bad = make_obs(flat(), v_mps=float("nan"))
    with pytest.raises(ValueError, match="finite"):
        ctl.plan(bad)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"horizon_s": 1.0}, "horizon_s"),
        ({"angle_step_deg": 0.0}, "angle_step_deg"),
        ({"action_mode": "torque"}, "action_mode"),
        ({"control": "wheels"}, "control"),
        ({"contact_tol_m": -1.0}, "contact_tol_m"),
        ({"expansion_margin_cells": 3.0}, "expansion_margin_cells"),
        ({"expansion_margin_cells": float("nan")}, "expansion_margin_cells"),
    ],
)
def test_bad_constructor_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GeometricController(**kwargs)
