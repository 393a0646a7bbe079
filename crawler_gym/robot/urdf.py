"""URDF writer: the crawler's links, joints, collision shapes and visual meshes from a RobotSpec.

``python -m crawler_gym.robot.urdf --out assets/`` regenerates ``assets/crawler.urdf`` and its
meshes; a test fails when the committed files drift from ``DEFAULT_SPEC``.

Links (body frame: x forward, y left, z up, origin on the pulley-axis line; see ``spec.py``)
------------------------------------------------------------------------------------------
* ``body`` (base): the hull between the tracks, a prism L_B long, W_B - 2 track_width wide, from
  z = -r + hull_clearance up to z = +r, its lower front and rear edges chamfered at 45 deg over
  ``hull_nose_chamfer_m`` (one convex collision mesh, ``hull.obj``, also its visual).
  Its inertial is the hull's and its two battery packs' together (half of ``battery_mass_kg``
  each at (+-``battery_x_m``, 0, 0)): the packs are no links of their own (two fixed links with no
  collision cost Bullet 3-4 us a physics substep, measured).
* ``track_left``, ``track_right`` (fixed joints): the main tracks, each a stadium of two pulleys of
  radius r whose axes are L_B apart, track_width wide. They are links of their own so that the belt
  model can tell them apart in contact reports and brake each side on its own.
* ``flipper_front_left`` ... (revolute joints about y at ``spec.flipper_joint_xy_m()``): stadiums of
  two pulleys of radius r, L_F apart, flipper_width wide, the first pulley coaxial with the joint.
  The front joints turn about -y and the rear about +y so that a positive angle raises every tip.

Collision shapes (chosen by measurement: the physics guide, "Collision shapes")
-------------------------------------------------------------------------------
Each belt link collides as one capsule of radius r along x over its pulley axes: the exact stadium
profile in the x-z plane, smooth over edges, and the cheapest shape in Bullet, with the fewest
contact points (a box and two cylinders a link, the true width, give about three times as many
and cost twice as much a substep, the belt-force loop included; convex-hull stadiums rock the body
in pitch as GJK hops between hull vertices).
The price is width: a capsule is 2 r = 0.164 m wide. The main tracks' capsules stay centred on the
track (their outer face at 0.262 m lies inside the flippers' 0.295 m). The flippers' capsules are
shifted inwards so that their outer face is the real flipper's outer face: the robot's full width,
corridor clearance and wall contacts are right, but a flipper's collision also covers the 0.10 m
inboard of it (over the main track, no self-collision), so a narrow obstacle there touches the
flipper rather than the track. A flipper's capsule also starts ``FLIPPER_JOINT_CLEARANCE_M`` out
from its joint, so that its joint-end pulley (coaxial with the main track's) does not duplicate the
main track's ground contacts.

Masses: the spec's track, battery and hull masses (``spec.py`` says why); the base's inertial origin
is placed so that the body's centre of mass (base and main tracks) lies ``com_height_offset_m``
above the body centre on the pulley-axis line, moved by ``com_offset_m`` (``RobotSpec.base_com_m``:
the base carries the whole offset, the tracks keep their places, so the base's origin moves
body_mass / base_mass = 22/16 times the offset). Inertias are those of solid boxes of each part's
outer dimensions (a battery pack: ``BATTERY_SIZE_M``); the base's is the hull's and the packs'
about their common centre of mass at zero offset, and an offset keeps it (the mass is rearranged,
not added). PyBullet puts the base's frame at its inertial origin: ``body_com_offset_m`` is what
``Simulation`` subtracts to report the body centre.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crawler_gym.robot.spec import DEFAULT_SPEC, FLIPPER_NAMES, RobotSpec

BODY_LINK = "body"
TRACK_LINKS: tuple[str, str] = ("track_left", "track_right")
FLIPPER_LINKS: tuple[str, ...] = tuple(f"flipper_{name}" for name in FLIPPER_NAMES)
FLIPPER_JOINTS: tuple[str, ...] = tuple(f"{name}_joint" for name in FLIPPER_NAMES)
# Side (0 left, 1 right) of each flipper in FLIPPER_NAMES order.
FLIPPER_SIDES: tuple[int, int, int, int] = (0, 1, 0, 1)
URDF_NAME = "crawler.urdf"
MESH_DIR = "meshes"
# The flipper's collision capsule starts this far out along the flipper: its joint-end pulley is
# coaxial with the main track's and would only duplicate those contacts (measured: 8 instead of 4
# contact points with raised flippers on flat ground); the tip is where the spec puts it.
FLIPPER_JOINT_CLEARANCE_M = 0.01
# A 2 kg Li-ion pack at about 2.5 kg/L (0.8 L), flat under the electronics.
BATTERY_SIZE_M = (0.10, 0.16, 0.05)
_STADIUM_SEGMENTS = 24  # per half circle of a visual mesh
_HULL_RGBA = "0.55 0.57 0.60 1"
_TRACK_RGBA = "0.12 0.12 0.12 1"
_FLIPPER_RGBA = "0.85 0.45 0.10 1"


@dataclass(frozen=True)
class LinkInertial:
    """Mass (kg), centre of mass in the link frame (m) and principal inertia (kg m^2)."""

    mass_kg: float
    com_m: tuple[float, float, float]
    inertia: tuple[float, float, float]


def _box_inertia(mass_kg: float, size_m: tuple[float, float, float]) -> tuple[float, float, float]:
    sx, sy, sz = size_m
    k = mass_kg / 12.0
    return (k * (sy**2 + sz**2), k * (sx**2 + sz**2), k * (sx**2 + sy**2))


def hull_size_m(spec: RobotSpec) -> tuple[float, float, float]:
    """Outer size (x, y, z) of the hull prism."""
    r = spec.pulley_radius_m
    return (spec.body_length_m, spec.body_width_m - 2 * spec.track_width_m, 2 * r - spec.hull_clearance_m)


def hull_profile_xz_m(spec: RobotSpec) -> tuple[tuple[float, float], ...]:
    """The hull's side outline in the body frame (x, z), counter-clockwise seen from -y: the belly,
    the 45 deg nose chamfer, the front face, the top, the rear face and the tail chamfer."""
    half = spec.body_length_m / 2
    bottom = -spec.pulley_radius_m + spec.hull_clearance_m
    top = spec.pulley_radius_m
    c = spec.hull_nose_chamfer_m
    points = (
        (-half + c, bottom),
        (half - c, bottom),
        (half, bottom + c),
        (half, top),
        (-half, top),
        (-half, bottom + c),
    )
    # A zero chamfer would repeat corners: keep each point once.
    return tuple(dict.fromkeys(points))


def _composite_inertia(
    parts: list[tuple[float, tuple[float, float, float], tuple[float, float, float]]],
    centre: tuple[float, float, float],
) -> tuple[float, float, float]:
    """Principal inertia about ``centre`` of parts (mass, centre, principal inertia along the body
    axes) whose products of inertia cancel (the parts are placed symmetrically in x and y)."""
    total = np.zeros(3)
    for mass, at, inertia in parts:
        dx, dy, dz = np.subtract(at, centre)
        total += np.add(inertia, mass * np.array([dy**2 + dz**2, dx**2 + dz**2, dx**2 + dy**2]))
    return (float(total[0]), float(total[1]), float(total[2]))


def body_inertials(spec: RobotSpec) -> dict[str, tuple[LinkInertial, tuple[float, float, float]]]:
    """The body's links (the base: hull with battery packs; the main tracks): each link's inertial
    and its frame's origin in the body frame."""
    r = spec.pulley_radius_m
    m_track, m_battery, m_hull = spec.track_mass_kg, spec.battery_mass_kg / 2, spec.hull_mass_kg
    # The hull's own centre of mass puts the body's at (0, 0, com_height_offset_m); the packs and
    # tracks sit at z = 0. The base's inertia is the hull's and the packs' about their centre of mass.
    com_z = spec.body_mass_kg * spec.com_height_offset_m / m_hull
    nominal = (0.0, 0.0, spec.body_mass_kg * spec.com_height_offset_m / spec.base_mass_kg)  # base_com_m at no offset
    parts = [(m_hull, (0.0, 0.0, com_z), _box_inertia(m_hull, hull_size_m(spec)))]
    parts += [
        (m_battery, (x, 0.0, 0.0), _box_inertia(m_battery, BATTERY_SIZE_M))
        for x in (spec.battery_x_m, -spec.battery_x_m)
    ]
    base = LinkInertial(spec.base_mass_kg, spec.base_com_m(), _composite_inertia(parts, nominal))
    track = LinkInertial(
        m_track, (0.0, 0.0, 0.0), _box_inertia(m_track, (spec.track_length_m, spec.track_width_m, 2 * r))
    )
    y = spec.track_centre_y_m
    return {
        BODY_LINK: (base, (0.0, 0.0, 0.0)),
        TRACK_LINKS[0]: (track, (0.0, y, 0.0)),
        TRACK_LINKS[1]: (track, (0.0, -y, 0.0)),
    }


def flipper_inertial(spec: RobotSpec, direction: int) -> LinkInertial:
    r = spec.pulley_radius_m
    size = (spec.flipper_length_m + 2 * r, spec.flipper_width_m, 2 * r)
    com = (direction * spec.flipper_length_m / 2, 0.0, 0.0)
    return LinkInertial(spec.flipper_mass_kg, com, _box_inertia(spec.flipper_mass_kg, size))


def body_com_offset_m(spec: RobotSpec) -> tuple[float, float, float]:
    """The base link's inertial origin in the body frame: PyBullet reports (and resets) the base's
    position there, ``Simulation`` converts it to the body centre. Moves with ``com_offset_m``."""
    return body_inertials(spec)[BODY_LINK][0].com_m


def stadium_mesh(length_m: float, radius_m: float, width_m: float, segments: int = _STADIUM_SEGMENTS):
    """A closed stadium prism centred at the origin: pulley axes at x = +-length/2 along y."""
    import trimesh

    half = length_m / 2
    # Outline in the x-z plane, counter-clockwise seen from +y... built explicitly (no qhull) so
    # that the mesh is bit-identical on every machine.
    angles_front = np.linspace(-math.pi / 2, math.pi / 2, segments + 1)
    angles_rear = np.linspace(math.pi / 2, 3 * math.pi / 2, segments + 1)
    outline = np.concatenate(
        [
            np.stack([half + radius_m * np.cos(angles_front), radius_m * np.sin(angles_front)], axis=1),
            np.stack([-half + radius_m * np.cos(angles_rear), radius_m * np.sin(angles_rear)], axis=1),
        ]
    )
    n = len(outline)
    y0, y1 = -width_m / 2, width_m / 2
    vertices = np.concatenate(
        [
            np.stack([outline[:, 0], np.full(n, y0), outline[:, 1]], axis=1),
            np.stack([outline[:, 0], np.full(n, y1), outline[:, 1]], axis=1),
            [[0.0, y0, 0.0], [0.0, y1, 0.0]],
        ]
    )
    c0, c1 = 2 * n, 2 * n + 1
    faces = []
    for i in range(n):
        j = (i + 1) % n
        faces.append([i, j, n + j])
        faces.append([i, n + j, n + i])
        faces.append([c0, j, i])
        faces.append([c1, n + i, n + j])
    mesh = trimesh.Trimesh(vertices=vertices, faces=np.asarray(faces), process=False)
    mesh.fix_normals()
    return mesh


def hull_mesh(spec: RobotSpec):
    """The hull prism: ``hull_profile_xz_m`` extruded across the hull's width, faces built
    explicitly (no qhull) like the stadiums'."""
    import trimesh

    outline = np.asarray(hull_profile_xz_m(spec))
    n = len(outline)
    half_y = hull_size_m(spec)[1] / 2
    vertices = np.concatenate(
        [
            np.stack([outline[:, 0], np.full(n, -half_y), outline[:, 1]], axis=1),
            np.stack([outline[:, 0], np.full(n, half_y), outline[:, 1]], axis=1),
        ]
    )
    faces = []
    for i in range(n):
        j = (i + 1) % n
        faces += [[i, j, n + j], [i, n + j, n + i]]
    for i in range(1, n - 1):  # the convex outline's two caps as fans
        faces += [[0, i + 1, i], [n, n + i, n + i + 1]]
    mesh = trimesh.Trimesh(vertices=vertices, faces=np.asarray(faces), process=False)
    mesh.fix_normals()
    return mesh


def _fmt(*values: float) -> str:
    return " ".join(f"{v:.10g}" if abs(v) > 1e-12 else "0" for v in values)


def _inertial_xml(inertial: LinkInertial) -> str:
    ixx, iyy, izz = inertial.inertia
    return (
        "    <inertial>\n"
        f'      <origin xyz="{_fmt(*inertial.com_m)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_fmt(inertial.mass_kg)}"/>\n'
        f'      <inertia ixx="{_fmt(ixx)}" ixy="0" ixz="0" iyy="{_fmt(iyy)}" iyz="0" izz="{_fmt(izz)}"/>\n'
        "    </inertial>\n"
    )


def _capsule_collision_xml(x_centre_m: float, y_centre_m: float, length_m: float, radius_m: float) -> str:
    # URDF capsules lie along z; pitch by 90 degrees to lay them along x.
    return (
        "    <collision>\n"
        f'      <origin xyz="{_fmt(x_centre_m, y_centre_m, 0)}" rpy="{_fmt(0, math.pi / 2, 0)}"/>\n'
        f'      <geometry><capsule radius="{_fmt(radius_m)}" length="{_fmt(length_m)}"/></geometry>\n'
        "    </collision>\n"
    )


def flipper_collision_y_m(spec: RobotSpec, side: int) -> float:
    """Lateral offset (link frame) of a flipper's collision capsule: shifted inwards so that its
    outer face is the real flipper's outer face (side 0 left, 1 right)."""
    inward = spec.pulley_radius_m - spec.flipper_width_m / 2
    return -inward if side == 0 else inward


def _visual_xml(mesh_file: str, x_centre_m: float, rgba: str, name: str) -> str:
    return (
        "    <visual>\n"
        f'      <origin xyz="{_fmt(x_centre_m, 0, 0)}" rpy="0 0 0"/>\n'
        f'      <geometry><mesh filename="{MESH_DIR}/{mesh_file}" scale="1 1 1"/></geometry>\n'
        f'      <material name="{name}"><color rgba="{rgba}"/></material>\n'
        "    </visual>\n"
    )


def _hull_collision_xml(spec: RobotSpec) -> str:
    # Without a chamfer the hull is a box: Bullet's exact box shape, cheaper than a convex mesh.
    if spec.hull_nose_chamfer_m == 0:
        origin, geometry = (0, 0, spec.hull_clearance_m / 2), f'<box size="{_fmt(*hull_size_m(spec))}"/>'
    else:
        origin, geometry = (0, 0, 0), f'<mesh filename="{MESH_DIR}/hull.obj" scale="1 1 1"/>'
    return (
        "    <collision>\n"
        f'      <origin xyz="{_fmt(*origin)}" rpy="0 0 0"/>\n'
        f"      <geometry>{geometry}</geometry>\n"
        "    </collision>\n"
    )


def _contact_xml(friction: float) -> str:
    return f'    <contact><lateral_friction value="{_fmt(friction)}"/></contact>\n'


def mesh_files(spec: RobotSpec) -> dict[str, object]:
    """The visual meshes by file name (trimesh objects)."""
    r = spec.pulley_radius_m
    return {
        "hull.obj": hull_mesh(spec),
        "track.obj": stadium_mesh(spec.body_length_m, r, spec.track_width_m),
        "flipper.obj": stadium_mesh(spec.flipper_length_m, r, spec.flipper_width_m),
    }


def urdf_text(spec: RobotSpec = DEFAULT_SPEC) -> str:
    """The URDF document for ``spec`` (meshes referenced relative to it under ``meshes/``)."""
    r = spec.pulley_radius_m
    body = body_inertials(spec)
    parts = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by crawler_gym.robot.urdf from RobotSpec; do not edit by hand. -->\n",
        '<robot name="crawler">\n',
        f'  <link name="{BODY_LINK}">\n',
        _inertial_xml(body[BODY_LINK][0]),
        _visual_xml("hull.obj", 0.0, _HULL_RGBA, "hull"),
        _hull_collision_xml(spec),
        _contact_xml(spec.lateral_friction),
        "  </link>\n",
    ]
    for name in TRACK_LINKS:
        track, origin = body[name]
        parts += [
            f'  <link name="{name}">\n',
            _inertial_xml(track),
            _visual_xml("track.obj", 0.0, _TRACK_RGBA, "track"),
            _capsule_collision_xml(0.0, 0.0, spec.body_length_m, r),
            _contact_xml(spec.belt_friction),
            "  </link>\n",
            f'  <joint name="{name}_joint" type="fixed">\n',
            f'    <parent link="{BODY_LINK}"/>\n    <child link="{name}"/>\n',
            f'    <origin xyz="{_fmt(*origin)}" rpy="0 0 0"/>\n',
            "  </joint>\n",
        ]
    for (x, y), direction, side, link, joint in zip(
        spec.flipper_joint_xy_m(), spec.flipper_direction(), FLIPPER_SIDES, FLIPPER_LINKS, FLIPPER_JOINTS
    ):
        x_centre = direction * spec.flipper_length_m / 2
        parts += [
            f'  <link name="{link}">\n',
            _inertial_xml(flipper_inertial(spec, direction)),
            _visual_xml("flipper.obj", x_centre, _FLIPPER_RGBA, "flipper"),
            _capsule_collision_xml(
                direction * (spec.flipper_length_m + FLIPPER_JOINT_CLEARANCE_M) / 2,
                flipper_collision_y_m(spec, side),
                spec.flipper_length_m - FLIPPER_JOINT_CLEARANCE_M,
                r,
            ),
            _contact_xml(spec.belt_friction),
            "  </link>\n",
            f'  <joint name="{joint}" type="revolute">\n',
            f'    <parent link="{BODY_LINK}"/>\n    <child link="{link}"/>\n',
            f'    <origin xyz="{_fmt(x, y, 0)}" rpy="0 0 0"/>\n',
            # Front flippers turn about -y, rear about +y: a positive angle raises every tip.
            f'    <axis xyz="0 {-direction} 0"/>\n',
            f'    <limit lower="{_fmt(spec.flipper_min_rad)}" upper="{_fmt(spec.flipper_max_rad)}" '
            f'effort="{_fmt(spec.flipper_max_torque_nm)}" velocity="{_fmt(spec.flipper_max_speed_radps)}"/>\n',
            "  </joint>\n",
        ]
    parts.append("</robot>\n")
    return "".join(parts)


def _write_atomic(path: Path, data: bytes) -> None:
    # Several processes may build the same cached URDF at once: write aside, then rename.
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_urdf(spec: RobotSpec, path: str | os.PathLike[str]) -> Path:
    """Write the URDF to ``path`` and its meshes to ``meshes/`` beside it; returns the URDF path."""
    urdf_path = Path(path)
    mesh_dir = urdf_path.parent / MESH_DIR
    mesh_dir.mkdir(parents=True, exist_ok=True)
    for name, mesh in mesh_files(spec).items():
        _write_atomic(mesh_dir / name, mesh.export(file_type="obj").encode())
    _write_atomic(urdf_path, urdf_text(spec).encode())
    return urdf_path


def cached_urdf(spec: RobotSpec) -> Path:
    """A URDF for ``spec`` in a per-user temporary cache (written once per distinct spec).

    Specs that differ only by ``com_offset_m`` (domain randomisation: one per drawn offset) share a
    folder and its meshes: each is one more URDF file there (about 6 kB, written in about 1 ms)."""
    import hashlib

    def key(text: str) -> str:
        # Keyed by the URDF text itself, so a change of the writer's code also makes a new entry.
        return hashlib.sha1((text + f"segments={_STADIUM_SEGMENTS}").encode()).hexdigest()[:16]

    centred = spec if spec.com_offset_m == (0.0, 0.0, 0.0) else spec.with_changes(com_offset_m=(0.0, 0.0, 0.0))
    centred_text = urdf_text(centred)
    folder = (
        Path(tempfile.gettempdir()) / f"crawler_gym_{os.getuid() if hasattr(os, 'getuid') else 0}" / key(centred_text)
    )
    centred_path = folder / URDF_NAME
    if not centred_path.exists():  # meshes are written before the URDF
        write_urdf(centred, centred_path)
    if centred is spec:
        return centred_path
    text = urdf_text(spec)
    urdf_path = folder / f"crawler_com_{key(text)}.urdf"
    if not urdf_path.exists():
        _write_atomic(urdf_path, text.encode())
    return urdf_path


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Regenerate the crawler URDF and meshes from DEFAULT_SPEC.")
    parser.add_argument("--out", default="assets", help="output folder (default: assets)")
    args = parser.parse_args(argv)
    path = write_urdf(DEFAULT_SPEC, Path(args.out) / URDF_NAME)
    print(f"wrote {path} and {path.parent / MESH_DIR}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
