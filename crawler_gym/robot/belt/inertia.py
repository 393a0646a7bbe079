"""The robot's weight and yaw inertia from Bullet's masses: what the belt model's braked yaw mode
is measured against (``model.py``, the traction guide's "A braked robot's yaw mode")."""

from __future__ import annotations

from crawler_gym.robot.belt.params import GRAVITY_MPS2
from crawler_gym.robot.bullet_fields import (
    DYNAMICS_LOCAL_INERTIA_DIAGONAL,
    DYNAMICS_MASS,
    LINK_WORLD_ORIENTATION,
    LINK_WORLD_POSITION,
)


def weight_and_yaw_inertia(pybullet: object, robot_id: int, cid: int) -> tuple[float, float]:
    """The robot's weight (N) and its moment of inertia (kg m^2) about the axis along the base's z
    through its centre of mass, from Bullet's masses and inertias in the pose it has (as built:
    flippers level, the flippers' largest share)."""
    links = range(pybullet.getNumJoints(robot_id, physicsClientId=cid))
    base_position, base_orientation = pybullet.getBasePositionAndOrientation(robot_id, physicsClientId=cid)
    frames = [(base_position, base_orientation)] + [
        (st[LINK_WORLD_POSITION], st[LINK_WORLD_ORIENTATION])
        for st in pybullet.getLinkStates(robot_id, links, computeForwardKinematics=1, physicsClientId=cid)
    ]
    dynamics = [pybullet.getDynamicsInfo(robot_id, link, physicsClientId=cid) for link in (-1, *links)]
    z_axis = pybullet.getMatrixFromQuaternion(base_orientation)[2::3]
    mass = sum(d[DYNAMICS_MASS] for d in dynamics)
    centre = [sum(d[DYNAMICS_MASS] * f[0][i] for d, f in zip(dynamics, frames)) / mass for i in range(3)]
    inertia = 0.0
    for d, (position, orientation) in zip(dynamics, frames):
        axes = pybullet.getMatrixFromQuaternion(orientation)  # row-major: column k is principal axis k
        own = sum(
            moment * sum(axes[3 * i + k] * z_axis[i] for i in range(3)) ** 2
            for k, moment in enumerate(d[DYNAMICS_LOCAL_INERTIA_DIAGONAL])
        )
        offset = [position[i] - centre[i] for i in range(3)]
        along = sum(o * z for o, z in zip(offset, z_axis))
        inertia += own + d[DYNAMICS_MASS] * (sum(o * o for o in offset) - along * along)
    return mass * GRAVITY_MPS2, inertia
