"""Positions of the fields in PyBullet's result tuples, named as PyBullet's quickstart guide names them.

PyBullet returns plain tuples; reading them by these names says which field is meant. They are plain
ints (no IntEnum, no named tuple): the belt model reads contacts on every physics substep, where an
int index costs nothing more than a literal and a wrapper object per contact would. The module sits
in ``robot/`` (the belt model's floor) so that both it and ``sim/`` can read it without ``robot``
importing ``sim``.
"""

# getContactPoints / getClosestPoints: one tuple per contact point.
CONTACT_FLAG = 0
CONTACT_BODY_A = 1  # bodyUniqueIdA
CONTACT_BODY_B = 2  # bodyUniqueIdB
CONTACT_LINK_A = 3  # linkIndexA (-1: the base)
CONTACT_LINK_B = 4  # linkIndexB
CONTACT_POSITION_ON_A = 5  # positionOnA, world frame, m
CONTACT_POSITION_ON_B = 6  # positionOnB, world frame, m
CONTACT_NORMAL_ON_B = 7  # contactNormalOnB: unit vector from B towards A, world frame
CONTACT_DISTANCE = 8  # contactDistance, m (negative: penetration)
CONTACT_NORMAL_FORCE = 9  # normalForce of the last stepSimulation, N
CONTACT_LATERAL_FRICTION_1 = 10  # lateralFriction1, N
CONTACT_LATERAL_FRICTION_DIR_1 = 11
CONTACT_LATERAL_FRICTION_2 = 12
CONTACT_LATERAL_FRICTION_DIR_2 = 13
# (bodyUniqueIdB, linkIndexA, linkIndexB) as one slice: which pair of links a contact joins.
CONTACT_PAIR = slice(CONTACT_BODY_B, CONTACT_LINK_B + 1)

# getLinkState / getLinkStates (velocities only with computeLinkVelocity=1).
LINK_WORLD_POSITION = 0  # linkWorldPosition: the link's centre of mass, world frame, m
LINK_WORLD_ORIENTATION = 1  # linkWorldOrientation: quaternion xyzw of the centre-of-mass frame
LINK_LOCAL_INERTIAL_POSITION = 2  # localInertialFramePosition
LINK_LOCAL_INERTIAL_ORIENTATION = 3  # localInertialFrameOrientation
LINK_FRAME_WORLD_POSITION = 4  # worldLinkFramePosition: the URDF link frame, world frame, m
LINK_FRAME_WORLD_ORIENTATION = 5  # worldLinkFrameOrientation
LINK_WORLD_LINEAR_VELOCITY = 6  # worldLinkLinearVelocity: of the centre of mass, m/s
LINK_WORLD_ANGULAR_VELOCITY = 7  # worldLinkAngularVelocity, rad/s

# getJointState / getJointStates.
JOINT_POSITION = 0  # jointPosition, rad
JOINT_VELOCITY = 1  # jointVelocity, rad/s
JOINT_REACTION_FORCES = 2  # jointReactionForces (Fx, Fy, Fz, Mx, My, Mz)
JOINT_APPLIED_MOTOR_TORQUE = 3  # appliedJointMotorTorque, N m

# getJointInfo.
JOINT_INFO_INDEX = 0
JOINT_INFO_NAME = 1  # jointName, bytes
JOINT_INFO_TYPE = 2  # jointType: JOINT_REVOLUTE, JOINT_PRISMATIC, JOINT_FIXED, ...
JOINT_INFO_MAX_FORCE = 10  # jointMaxForce, N m for a revolute joint
JOINT_INFO_MAX_VELOCITY = 11  # jointMaxVelocity, rad/s for a revolute joint
JOINT_INFO_LINK_NAME = 12  # linkName of the joint's child link, bytes
JOINT_INFO_AXIS = 13  # jointAxis, child link frame
JOINT_INFO_PARENT_FRAME_POSITION = 14  # parentFramePos: the joint in the parent's centre-of-mass frame, m
JOINT_INFO_PARENT_INDEX = 16  # parentIndex (-1: the base)

# getDynamicsInfo.
DYNAMICS_MASS = 0  # kg
DYNAMICS_LATERAL_FRICTION = 1
DYNAMICS_LOCAL_INERTIA_DIAGONAL = 2  # kg m^2
DYNAMICS_LOCAL_INERTIAL_POSITION = 3  # the centre of mass in the link frame, m
DYNAMICS_LOCAL_INERTIAL_ORIENTATION = 4

# getCollisionShapeData: one tuple per collision shape of a link.
SHAPE_GEOMETRY_TYPE = 2  # GEOM_BOX, GEOM_CAPSULE, ...
SHAPE_DIMENSIONS = 3  # box: full extents; capsule and cylinder: (length, radius, -)
SHAPE_LOCAL_FRAME_POSITION = 5  # relative to the link's centre-of-mass frame, m
SHAPE_LOCAL_FRAME_ORIENTATION = 6

# rayTest / rayTestBatch: one tuple per ray.
RAY_OBJECT_ID = 0  # objectUniqueId (-1: no hit)
RAY_LINK_INDEX = 1
RAY_HIT_FRACTION = 2  # along the ray, in [0, 1]
RAY_HIT_POSITION = 3  # world frame, m
RAY_HIT_NORMAL = 4
