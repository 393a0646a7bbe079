"""The controller's contact model (skeleton and expansion layer) matches the simulated robot.

The paper's skeleton model (a line per flipper that must touch h_F, the terrain dilated by a ball of
radius r) stands for a capsule of radius r around that line; the URDF's flippers are such capsules.
If the two disagree the controller plans for a flipper that is not where the robot's is (the first
version checked the joint's plane, 5.2 cm outboard of the capsule's axis, and jammed flippers
against oblique step faces).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from crawler_gym.control.geometric import GeometricController, skeleton_joints_xy_m
from crawler_gym.robot.bullet_fields import CONTACT_LINK_A, CONTACT_NORMAL_FORCE, CONTACT_NORMAL_ON_B
from crawler_gym.robot.spec import DEFAULT_SPEC, FLIPPER_NAMES
from crawler_gym.robot.urdf import cached_urdf

NARROW = DEFAULT_SPEC.with_changes(flipper_width_m=0.04, pulley_radius_m=0.07)


def _urdf_flipper_axes(spec) -> list[tuple[float, float, float]]:
    """(joint x, capsule axis y in the body frame, capsule radius) of each flipper, read from the URDF."""
    root = ET.parse(cached_urdf(spec)).getroot()
    links = {link.get("name"): link for link in root.iter("link")}
    joints = {joint.find("child").get("link"): joint for joint in root.iter("joint")}
    out = []
    for name in FLIPPER_NAMES:
        link_name = f"flipper_{name}"
        joint_xyz = [float(v) for v in joints[link_name].find("origin").get("xyz").split()]
        collision = links[link_name].find("collision")
        local_y = float(collision.find("origin").get("xyz").split()[1])
        radius = float(collision.find("geometry/capsule").get("radius"))
        out.append((joint_xyz[0], joint_xyz[1] + local_y, radius))
    return out


@pytest.mark.parametrize("spec", [DEFAULT_SPEC, NARROW], ids=["default", "narrow"])
def test_skeleton_lies_on_the_flipper_capsule_axis(spec):
    axes = _urdf_flipper_axes(spec)
    skeleton = skeleton_joints_xy_m(spec, "collision")
    for (jx, axis_y, radius), (sx, sy) in zip(axes, skeleton):
        assert sx == pytest.approx(jx, abs=1e-6)
        assert sy == pytest.approx(axis_y, abs=1e-6)
        assert radius == pytest.approx(spec.pulley_radius_m, abs=1e-6)  # the expansion layer's radius
    assert GeometricController(spec=spec)._joints_xy == skeleton


def test_joint_plane_option_is_the_literal_eq5_plane():
    joints = skeleton_joints_xy_m(DEFAULT_SPEC, "joint")
    assert joints == tuple(tuple(map(float, xy)) for xy in DEFAULT_SPEC.flipper_joint_xy_m())
    inward = DEFAULT_SPEC.pulley_radius_m - DEFAULT_SPEC.flipper_width_m / 2
    collision = skeleton_joints_xy_m(DEFAULT_SPEC, "collision")
    for (_, yj), (_, yc) in zip(joints, collision):
        assert abs(yj) - abs(yc) == pytest.approx(inward, abs=1e-9)


def test_unknown_skeleton_plane_raises():
    with pytest.raises(ValueError, match="skeleton_plane"):
        GeometricController(skeleton_plane="centre")


@pytest.mark.slow  # two 10-20 s episodes
def test_expansion_margin_frees_the_stairs_dead_point():
    # Validation stairs level (0.14 m rise, 0.41 m run) on a smooth belt (no grousers, the load at
    # the pulleys: the belt this stall was found on; the default belt's grousers climb it, see
    # tests/robot/test_physics_edge_grip.py): with the paper's h_F (margin 0) the front flipper tips press
    # the next riser just below its nosing and the robot stalls there; with a one-cell margin h_F
    # sees the nosing and the flippers land on it (see GeometricController). On the observation's patch:
    # the dead point comes from its 4 cm cells; the level's map puts h_F on 2 cm cells and has none here.
    import gymnasium as gym

    import crawler_gym  # noqa: F401
    from crawler_gym.control import make_policy
    from crawler_gym.robot import DEFAULT_SPEC

    smooth_belt = DEFAULT_SPEC.with_changes(grouser_height_m=0.0, run_pressure_gyration_ratio=1.0)
    outcomes, front_normals_z = {}, {}
    for margin in (0.0, 1.0):
        env = gym.make("CrawlerStairs-v0", split="validation", difficulty=0.3, robot_spec=smooth_belt)
        policy = make_policy("geometric", env, expansion_margin_cells=margin, level_map=None)
        obs, info = env.reset(seed=0, options={"level_seed": 1073771927})
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs, deterministic=True)[0])
            done = terminated or truncated
        outcomes[margin] = (info["termination_reason"], round(info["progress"], 2))
        sim = env.unwrapped.sim
        front = set(sim.flipper_joint_indices[:2])  # FL, FR (a joint's child link has the joint's index)
        contacts = sim.client.getContactPoints(bodyA=sim.robot_id)
        front_normals_z[margin] = [
            c[CONTACT_NORMAL_ON_B][2] for c in contacts if c[CONTACT_LINK_A] in front and c[CONTACT_NORMAL_FORCE] > 1.0
        ]
        env.close()
    assert outcomes[0.0][0] == "stuck" and outcomes[0.0][1] < 0.5
    # Where it stalls, both front flipper tips press a riser face: loaded contacts, normals horizontal.
    assert len(front_normals_z[0.0]) >= 2 and all(abs(z) < 0.5 for z in front_normals_z[0.0])
    assert outcomes[1.0] == ("goal", 1.0)
