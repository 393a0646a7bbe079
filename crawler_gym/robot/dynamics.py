"""RobotDynamics: one episode's physical parameters of the robot, as changes to the nominal one.

Domain randomisation (``crawler_gym.envs.randomization``) draws one per episode and hands it to
``Simulation.set_robot_dynamics``, which applies it at the next world build. What changes:

* belt friction: mu_k along and across the belt and mu_s, all scaled by ``friction_scale`` (they
  keep their order, so the stick / slip element stays consistent);
* motor limits: flipper torque and speed, belt force and speed, each scaled;
* the body's centre of mass, moved by ``com_offset_m`` (body frame): the episode's spec
  (:meth:`RobotDynamics.robot`) carries the offset in ``RobotSpec.com_offset_m`` and the world loads
  the URDF cached for that spec, whose base link (hull and battery packs) has its inertial origin
  moved so that the body's centre of mass is there. PyBullet cannot move a link's inertial frame
  at runtime; a URDF per offset costs nothing a physics substep (the robot keeps its links), only
  a URDF written once per distinct offset (the randomisation quantises its draws to 1 mm to keep
  that cache small) and loaded at the world build that the env's reset does anyway;
* masses (``changeDynamics`` after the load): the body's links (base, main tracks) scaled by
  ``body_mass_scale``, the flippers by ``flipper_mass_scale``, each link's inertia with its mass
  (same shape). A common scale leaves the body's centre of mass where the URDF puts it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from crawler_gym.robot.belt import BeltParams
from crawler_gym.robot.spec import RobotSpec
from crawler_gym.robot.urdf import FLIPPER_LINKS, body_inertials, flipper_inertial


@dataclass(frozen=True)
class RobotDynamics:
    """Scales (1 = nominal) and the body's centre-of-mass offset (m, body frame x forward, y left, z up)."""

    friction_scale: float = 1.0
    body_mass_scale: float = 1.0
    flipper_mass_scale: float = 1.0
    com_offset_m: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0))
    flipper_torque_scale: float = 1.0
    flipper_speed_scale: float = 1.0
    belt_force_scale: float = 1.0
    belt_speed_scale: float = 1.0

    def __post_init__(self) -> None:
        for name in (
            "friction_scale",
            "body_mass_scale",
            "flipper_mass_scale",
            "flipper_torque_scale",
            "flipper_speed_scale",
            "belt_force_scale",
            "belt_speed_scale",
        ):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"RobotDynamics.{name} must be a finite number > 0, got {value!r}")
        offset = tuple(float(v) for v in self.com_offset_m)
        if len(offset) != 3 or not all(math.isfinite(v) for v in offset):
            raise ValueError(f"RobotDynamics.com_offset_m must be 3 finite numbers (m), got {self.com_offset_m!r}")
        object.__setattr__(self, "com_offset_m", offset)

    def urdf_spec(self, spec: RobotSpec) -> RobotSpec:
        """The spec whose URDF this episode loads: ``spec`` with the centre of mass moved by
        ``com_offset_m`` (added to the spec's own offset); nothing else, so that the cached URDFs
        differ only by the offset."""
        moved = tuple(a + b for a, b in zip(spec.com_offset_m, self.com_offset_m))
        return spec if moved == spec.com_offset_m else spec.with_changes(com_offset_m=moved)

    def robot(self, spec: RobotSpec, belt: BeltParams, dt_s: float) -> tuple[RobotSpec, BeltParams]:
        """The spec and belt parameters with this episode's centre of mass, friction and motor limits.

        Raises ValueError when the scaled friction would make the explicit stick element unstable
        at ``dt_s`` (its stiffness grows with mu_s)."""
        nominal = belt.resolved(spec)
        s = self.friction_scale
        new_belt = BeltParams(
            **{
                **belt.__dict__,
                "friction": nominal.friction * s,
                "lateral_friction": nominal.lateral_friction * s,
                "static_friction": nominal.static_friction * s,
                "max_force_n": nominal.max_force_n * self.belt_force_scale,
            }
        )
        stability = new_belt.resolved(spec).stability_number(dt_s)
        if stability > 1.5:
            raise ValueError(
                f"friction_scale {s!r} makes mu_s {nominal.static_friction * s:.3g}: the explicit belt friction "
                f"would be unstable (stability number {stability:.2f} > 1.5 at dt {dt_s} s)"
            )
        new_spec = self.urdf_spec(spec).with_changes(
            flipper_max_torque_nm=spec.flipper_max_torque_nm * self.flipper_torque_scale,
            flipper_max_speed_radps=spec.flipper_max_speed_radps * self.flipper_speed_scale,
            belt_max_speed_mps=spec.belt_max_speed_mps * self.belt_speed_scale,
        )
        return new_spec, new_belt

    def link_masses_kg(self, spec: RobotSpec) -> dict[str, float]:
        """Every link's mass (kg) by URDF link name: the body's links scaled by ``body_mass_scale``,
        the flippers by ``flipper_mass_scale``."""
        result = {name: inertial.mass_kg * self.body_mass_scale for name, (inertial, _) in body_inertials(spec).items()}
        for link, direction in zip(FLIPPER_LINKS, spec.flipper_direction()):
            result[link] = flipper_inertial(spec, direction).mass_kg * self.flipper_mass_scale
        return result

    def apply_link_masses(self, client: object, robot_id: int, link_index: dict[str, int], spec: RobotSpec) -> None:
        """Give the loaded robot's links their masses and inertias (``changeDynamics``); nothing
        to do at nominal masses. ``spec`` is the one the URDF was written for."""
        if self.body_mass_scale == 1.0 and self.flipper_mass_scale == 1.0:
            return
        nominal = {name: inertial for name, (inertial, _) in body_inertials(spec).items()}
        nominal.update({link: flipper_inertial(spec, d) for link, d in zip(FLIPPER_LINKS, spec.flipper_direction())})
        for name, mass in self.link_masses_kg(spec).items():
            ratio = mass / nominal[name].mass_kg
            inertia = [ratio * i for i in nominal[name].inertia]
            client.changeDynamics(robot_id, link_index[name], mass=mass, localInertiaDiagonal=inertia)  # type: ignore[attr-defined]
