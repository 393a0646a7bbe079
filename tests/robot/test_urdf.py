"""The URDF writer: committed assets match DEFAULT_SPEC, and the URDF carries the spec's numbers."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import trimesh

from crawler_gym.robot import DEFAULT_SPEC, RobotSpec, write_urdf
from crawler_gym.robot.bullet_fields import (
    DYNAMICS_MASS,
    JOINT_INFO_MAX_FORCE,
    JOINT_INFO_MAX_VELOCITY,
    JOINT_INFO_NAME,
    JOINT_INFO_PARENT_FRAME_POSITION,
    JOINT_INFO_TYPE,
    LINK_WORLD_POSITION,
)
from crawler_gym.robot.urdf import (
    FLIPPER_JOINTS,
    FLIPPER_LINKS,
    MESH_DIR,
    URDF_NAME,
    body_com_offset_m,
    mesh_files,
    urdf_text,
)
from tests.paths import REPO_ROOT

ASSETS = REPO_ROOT / "assets"


def test_committed_assets_match_default_spec(tmp_path: Path) -> None:
    write_urdf(DEFAULT_SPEC, tmp_path / URDF_NAME)
    committed = (ASSETS / URDF_NAME).read_text()
    assert committed == (tmp_path / URDF_NAME).read_text(), (
        "assets/crawler.urdf drifted from RobotSpec: run `python -m crawler_gym.robot.urdf --out assets/`"
    )
    for name in mesh_files(DEFAULT_SPEC):
        fresh = trimesh.load(tmp_path / MESH_DIR / name, process=False)
        old = trimesh.load(ASSETS / MESH_DIR / name, process=False)
        assert old.vertices.shape == fresh.vertices.shape, name
        np.testing.assert_allclose(old.vertices, fresh.vertices, atol=1e-7, err_msg=name)
        np.testing.assert_array_equal(old.faces, fresh.faces, err_msg=name)


def _masses(text: str) -> dict[str, float]:
    root = ET.fromstring(text)
    return {link.get("name"): float(link.find("inertial/mass").get("value")) for link in root.iter("link")}


def test_masses_and_limits_come_from_the_spec() -> None:
    spec = DEFAULT_SPEC.with_changes(body_mass_kg=30.0, flipper_mass_kg=2.0, flipper_max_torque_nm=45.0)
    text = urdf_text(spec)
    masses = _masses(text)
    assert sum(masses.values()) == pytest.approx(spec.total_mass_kg, rel=1e-6)
    assert [masses[name] for name in FLIPPER_LINKS] == [2.0] * 4
    root = ET.fromstring(text)
    joints = {j.get("name"): j for j in root.iter("joint")}
    for name in FLIPPER_JOINTS:
        limit = joints[name].find("limit")
        assert float(limit.get("effort")) == 45.0
        assert float(limit.get("lower")) == pytest.approx(spec.flipper_min_rad, abs=1e-9)
        assert float(limit.get("upper")) == pytest.approx(spec.flipper_max_rad, abs=1e-9)


def test_body_centre_of_mass_is_offset_by_the_spec(tmp_path: Path) -> None:
    """The body's links together put the centre of mass com_height_offset_m above the axis line."""
    spec = DEFAULT_SPEC.with_changes(com_height_offset_m=0.05)
    root = ET.fromstring(urdf_text(spec))
    total = 0.0
    moment = 0.0
    for link in root.iter("link"):
        if link.get("name").startswith("flipper"):
            continue
        mass = float(link.find("inertial/mass").get("value"))
        z = float(link.find("inertial/origin").get("xyz").split()[2])
        total += mass
        moment += mass * z
    assert total == pytest.approx(spec.body_mass_kg)
    assert moment / total == pytest.approx(0.05, abs=1e-9)


def test_pybullet_loads_the_urdf_with_the_spec_geometry(tmp_path: Path) -> None:
    import pybullet as pb

    path = write_urdf(DEFAULT_SPEC, tmp_path / URDF_NAME)
    cid = pb.connect(pb.DIRECT)
    try:
        robot = pb.loadURDF(str(path), flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
        n_joints = pb.getNumJoints(robot, physicsClientId=cid)
        joints = {pb.getJointInfo(robot, j, physicsClientId=cid)[JOINT_INFO_NAME].decode(): j for j in range(n_joints)}
        total = pb.getDynamicsInfo(robot, -1, physicsClientId=cid)[DYNAMICS_MASS]
        for j in joints.values():
            total += pb.getDynamicsInfo(robot, j, physicsClientId=cid)[DYNAMICS_MASS]
        assert total == pytest.approx(DEFAULT_SPEC.total_mass_kg, rel=1e-6)
        for name, xy in zip(FLIPPER_JOINTS, DEFAULT_SPEC.flipper_joint_xy_m()):
            info = pb.getJointInfo(robot, joints[name], physicsClientId=cid)
            assert info[JOINT_INFO_TYPE] == pb.JOINT_REVOLUTE
            assert info[JOINT_INFO_PARENT_FRAME_POSITION][:2] == pytest.approx(
                xy
            )  # joint position in the parent (body) frame
            assert info[JOINT_INFO_MAX_FORCE] == pytest.approx(DEFAULT_SPEC.flipper_max_torque_nm)
            assert info[JOINT_INFO_MAX_VELOCITY] == pytest.approx(DEFAULT_SPEC.flipper_max_speed_radps)
        # flipper tips: at +angle every tip rises (eq. (5): z = L_F sin(theta))
        for name in FLIPPER_JOINTS:
            pb.resetJointState(robot, joints[name], 0.5, physicsClientId=cid)
        for name in FLIPPER_JOINTS:
            com = pb.getLinkState(robot, joints[name], physicsClientId=cid)[LINK_WORLD_POSITION]
            z_expected = DEFAULT_SPEC.flipper_length_m / 2 * math.sin(0.5)
            base_com, _ = pb.getBasePositionAndOrientation(robot, physicsClientId=cid)
            base_z = base_com[2] - body_com_offset_m(DEFAULT_SPEC)[2]
            assert com[2] - base_z == pytest.approx(z_expected, abs=1e-6), name
    finally:
        pb.disconnect(physicsClientId=cid)


def test_cli_writes_assets(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from crawler_gym.robot.urdf import main

    assert main(["--out", str(tmp_path)]) == 0
    assert (tmp_path / URDF_NAME).exists()
    assert all((tmp_path / MESH_DIR / name).exists() for name in mesh_files(DEFAULT_SPEC))


def test_visual_meshes_are_closed_stadiums() -> None:
    meshes = mesh_files(DEFAULT_SPEC)
    track = meshes["track.obj"]
    assert track.is_watertight
    r = DEFAULT_SPEC.pulley_radius_m
    expected = np.array([DEFAULT_SPEC.body_length_m + 2 * r, DEFAULT_SPEC.track_width_m, 2 * r])
    np.testing.assert_allclose(track.extents, expected, atol=1e-9)
    # a stadium's volume, up to the polygon's chords
    area = DEFAULT_SPEC.body_length_m * 2 * r + math.pi * r * r
    assert track.volume == pytest.approx(area * DEFAULT_SPEC.track_width_m, rel=0.01)


def test_a_different_spec_gives_a_different_urdf() -> None:
    assert urdf_text(DEFAULT_SPEC) != urdf_text(RobotSpec(flipper_length_m=0.3))


def test_com_offset_moves_the_body_centre_of_mass_by_the_base_inertial_origin() -> None:
    """RobotSpec.com_offset_m moves the body's centre of mass (base and tracks) by exactly the offset;
    only the base's inertial origin changes, and the spec survives a JSON round trip."""
    offset = (0.012, -0.007, 0.003)
    spec = DEFAULT_SPEC.with_changes(com_offset_m=offset)
    root = ET.fromstring(urdf_text(spec))
    total, moment = 0.0, np.zeros(3)
    joints = {j.find("child").get("link"): j for j in root.iter("joint")}
    for link in root.iter("link"):
        if link.get("name").startswith("flipper"):
            continue
        mass = float(link.find("inertial/mass").get("value"))
        at = np.array([float(v) for v in link.find("inertial/origin").get("xyz").split()])
        if link.get("name") in joints:
            at += [float(v) for v in joints[link.get("name")].find("origin").get("xyz").split()]
        total += mass
        moment += mass * at
    assert total == pytest.approx(spec.body_mass_kg)
    np.testing.assert_allclose(moment / total, np.add(offset, (0.0, 0.0, spec.com_height_offset_m)), atol=1e-9)
    assert body_com_offset_m(spec) == pytest.approx(spec.base_com_m())
    changed = [a != b for a, b in zip(urdf_text(spec).splitlines(), urdf_text(DEFAULT_SPEC).splitlines())]
    assert sum(changed) == 1  # the base's <origin xyz> of its inertial
    assert RobotSpec.from_dict({**spec.to_dict(), "com_offset_m": list(offset)}) == spec
    with pytest.raises(ValueError, match="com_offset_m must be 3 finite numbers"):
        DEFAULT_SPEC.with_changes(com_offset_m=(0.0, math.nan, 0.0))
