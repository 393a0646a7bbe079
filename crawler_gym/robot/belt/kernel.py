"""The belt model's substep as one compiled pass (numba): query, per-contact force, apply.

``BeltModel.apply`` (``model.py``, whose docstring is the model's spec) calls ``belt_substep``
once a physics substep. The pass makes the PyBullet calls itself through the C API
(``cpython.py``): the contact query, one link-state query for the links in contact, then one
``applyExternalForce`` per contact. Everything between is the model's arithmetic over all
contacts of both belts, on preallocated arrays.

Why so: a substep's belt work is some 60 floating-point operations a contact on 4-12 contacts;
what cost was Python's handling of PyBullet's tuples and the interpreter around the arithmetic
(the traction guide, "Cost", has the measurements). A compiled pass that read arrays filled in
Python would still spend most of its time in that filling.

Same numbers as the plain-Python loop this replaced, bit for bit: every expression keeps its
operation order (numba, without fastmath, neither reorders nor fuses floating-point operations);
Python's ``x ** 2`` calls the C library's ``pow``, which is not always ``x * x`` (about 1 in
1,000 results differ in the last bit), so the pass calls ``math.pow`` with the exponent read
from ``params`` at run time, which compiles to the same ``pow`` (a literal 2 would be turned into
``x * x``); constants like the sine of 2 deg come from Python, computed by the same libm.

State between substeps (the sticking contacts' deflections, "anchors") lives in two halves of one
array: last substep's and this one's, swapped each substep. A contact finds its anchor among
the previous half's rows with the same (terrain body, belt link, terrain link) key: a scan of
4-12 rows, cheaper than any hash.

Layout: numba charges about 0.1 us for every array argument of a call from Python, so all the
arrays are blocks of two: ``ints`` (int64) and ``floats`` (float64). ``ints`` starts with a
header, (start, length) per block, written by ``workspace.py``; ``_ints`` and ``_floats`` cut a
block out. The block ids, slots and row widths are the constants below.

Changing the model: the physics is ``_inherit`` (which deflection a contact carries over),
``_contact_forces`` (stick / slip, edge grip, motor limit) and ``_yaw_mode_scale`` (a braked
robot's elements kept stable in yaw), in the model docstring's order; a new per-contact quantity
that must survive the substep goes into the anchor rows (ANCHOR_WIDTH), a new parameter into
F_PARAMS (written by ``BeltModel._write_params``). With ``NUMBA_DISABLE_JIT=1`` the
same source runs as plain Python, where a debugger can step through it; the compiled pass must
give the same trajectory bit for bit (``tests/robot/test_belt_kernel.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from crawler_gym.robot.belt.cpython import c_function, cached_njit

# The C API the pass uses (declared here, so that numba's cache, keyed by this file, sees them).
tuple_size = c_function("PyTuple_Size", "ssize", "object")
tuple_item = c_function("PyTuple_GetItem", "object", "object", "ssize")  # borrowed
float_value = c_function("PyFloat_AsDouble", "double", "object")
int_value = c_function("PyLong_AsLongLong", "longlong", "object")
call = c_function("PyObject_Call", "object", "object", "object", "object")  # (callable, args, kwargs or 0): new
new_tuple = c_function("PyTuple_New", "object", "ssize")
tuple_set = c_function("PyTuple_SetItem", "int", "object", "ssize", "object")  # steals the item
new_float = c_function("PyFloat_FromDouble", "object", "double")
new_int = c_function("PyLong_FromLongLong", "object", "longlong")
incref = c_function("Py_IncRef", "void", "object")
decref = c_function("Py_DecRef", "void", "object")
clear_error = c_function("PyErr_Clear", "void")


# Blocks (ids into the header at the start of ``ints``). int64 blocks:
I_SCALARS = 0  # the S_* slots
I_SIDE_OF = 1  # by robot link index + 1: the belt's side (0 left, 1 right), -1 for a link with no belt
I_BIT_OF = 2  # by robot link index + 1: the link's bit in the mask of links in contact (0: none)
I_STATE_ARGS = 3  # by mask: address of the args tuple of getLinkStates for the links it fetches
I_FETCHED = 4  # by mask, rows of FETCHED_WIDTH: count, then the links fetched (sorted)
I_DERIVED = 5  # by mask, rows of DERIVED_WIDTH: count, then (link, ref) pairs: rigid with ref
I_KEYS = 6  # (2, capacity, 3): each anchor's (terrain body, belt link, terrain link)
I_ON_EDGE = 7  # (capacity,): this substep's belt contact lies on a terrain edge
I_TAKEN = 8  # (capacity,): the previous substep's anchor was inherited this substep
I_PENDING = 9  # (capacity,): this substep's contact waits for its side's motor-limit scaling
# float64 blocks:
F_PARAMS = 10  # the P_* slots
F_RUN_CENTRES = 11  # by link: the capsule's straight-run centre along the link's x axis (m)
F_SHIFTS = 12  # by mask, rows of SHIFT_WIDTH: per derived link, its run centre minus its ref's
F_EDGES = 13  # by terrain box, rows of EDGE_WIDTH (see ``edge_rows``)
F_KINEMATICS = 14  # by link, rows of KIN_WIDTH: velocity field a (3), w (3), run axis (3), centre
F_CONTACTS = 15  # (capacity, CONTACT_WIDTH): this substep's belt contacts: point on the link, normal, N
F_ANCHORS = 16  # (2, capacity, ANCHOR_WIDTH): point, deflection (3), stuck (1.0 / 0.0)
F_PENDING_FORCES = 17  # (capacity, PENDING_WIDTH): force (3), its along-belt part (3), point (3), k
N_BLOCKS = 18

# I_SCALARS slots
S_TERRAIN = 0  # the terrain body (-2: none), whose box edges grip
S_BRAKED0 = 1
S_BRAKED1 = 2
S_ANCHORS = 3  # rows in the previous half of the anchors
S_PREVIOUS = 4  # which half (0 or 1) is the previous substep's
S_CAPACITY = 5  # rows of the per-contact blocks
S_NEEDED = 6  # set with GROW: the contacts the query returned
S_FAILED_LINK = 7  # set with FAILED_FORCE: the link whose force call failed
S_CONTACTS_CALL = 8  # addresses: pybullet.getContactPoints and its args tuple
S_CONTACTS_ARGS = 9
S_STATES_CALL = 10  # pybullet.getLinkStates
S_FORCE_CALL = 11  # pybullet.applyExternalForce and its fixed arguments: robot, frame, client
S_ROBOT = 12
S_FRAME = 13
S_CLIENT = 14
N_SCALARS = 15

# F_PARAMS slots
P_MU_LATERAL = 0
P_MU_ALONG_MINUS_LATERAL = 1
P_MU_STATIC = 2
P_EDGE_MU_STATIC = 3
P_EDGE_MU_KINETIC = 4
P_STIFFNESS_PER_N = 5
P_DAMPING_PER_N = 6
P_DT = 7
P_MATCH2 = 8  # contact_match_m squared
P_SIDE_CUTOFF = 9
P_SPEED0 = 10
P_SPEED1 = 11
P_RUN_PULL_IN = 12
P_MAX_FORCE = 13
P_TILT_START = 14
P_TILT_END = 15
P_TILT_SPAN = 16
P_GRIP_MARGIN = 17
P_TWO = 18  # 2.0 at run time: see the module docstring on pow
P_YAW_NUMBER_PER_M2 = 19  # a braked robot's yaw mode: its stability number per m^2 of load spread
P_STABILITY_LIMIT = 20  # params.STICK_STABILITY_LIMIT
P_YAW_SCALE = 21  # state, the pass's own: the elements' scale the last substep left (1: unscaled)
N_PARAMS = 22

FETCHED_WIDTH = 7  # count + up to 6 belt links
DERIVED_WIDTH = 13  # count + up to 6 (link, ref) pairs
SHIFT_WIDTH = 6
EDGE_WIDTH = 19
KIN_WIDTH = 10
CONTACT_WIDTH = 7
ANCHOR_WIDTH = 7
PENDING_WIDTH = 10

# belt_substep's result
DONE = 0
GROW = 1  # more contacts than the capacity: nothing was applied, grow and call again
FAILED_CONTACTS = 2  # a PyBullet call failed (its error cleared): call it from Python for the error
FAILED_STATES = 3
FAILED_FORCE = 4
BAD_RESULT = 5  # a PyBullet result is not shaped as PyBullet's documentation has it

# PyBullet's result fields (crawler_gym/robot/bullet_fields.py names them; numba folds these)
_CONTACT_FIELDS = 10  # up to the normal force
_BODY_B, _LINK_A, _LINK_B, _POSITION_ON_A, _POSITION_ON_B, _NORMAL_ON_B, _NORMAL_FORCE = 2, 3, 4, 5, 6, 7, 9
_STATE_FIELDS = 8
_POSITION, _ORIENTATION, _LINEAR_VELOCITY, _ANGULAR_VELOCITY = 0, 1, 6, 7


@njit(inline="always")
def _ints(ints, block):
    start = ints[2 * block]
    return ints[start : start + ints[2 * block + 1]]


@njit(inline="always")
def _floats(ints, floats, block):
    start = ints[2 * block]
    return floats[start : start + ints[2 * block + 1]]


@njit(inline="always")
def _item_float(tup, i):
    return float_value(tuple_item(tup, i))


@njit(inline="always")
def _item_int(tup, i):
    return int_value(tuple_item(tup, i))


@njit(inline="always")
def _triple(x, y, z):
    """A new tuple (x, y, z) of Python floats."""
    out = new_tuple(3)
    tuple_set(out, 0, new_float(x))
    tuple_set(out, 1, new_float(y))
    tuple_set(out, 2, new_float(z))
    return out


@cached_njit
def _apply_force(scalars, link, fx, fy, fz, px, py, pz):
    """applyExternalForce(robot, link, (fx, fy, fz), (px, py, pz), WORLD_FRAME, client); False if it failed."""
    args = new_tuple(6)
    for slot, field in ((0, S_ROBOT), (4, S_FRAME), (5, S_CLIENT)):
        incref(scalars[field])  # the tuple steals a reference; the model keeps its own
        tuple_set(args, slot, scalars[field])
    tuple_set(args, 1, new_int(link))
    tuple_set(args, 2, _triple(fx, fy, fz))
    tuple_set(args, 3, _triple(px, py, pz))
    result = call(scalars[S_FORCE_CALL], args, 0)
    decref(args)
    if result == 0:
        clear_error()
        return False
    decref(result)
    return True


@cached_njit
def _on_edge(edges, b, px, py, pz):
    """Whether a point on box ``b`` lies within the engagement distance of two of its faces (rows
    of ``edges``: ``edges.edge_rows``). Arrays are indexed element by element throughout: a row
    view (``edges[b]``) costs a reference count, an atomic operation, every time it is taken."""
    dx, dy, dz = px - edges[b, 0], py - edges[b, 1], pz - edges[b, 2]
    if edges[b, 3] != 0.0:  # rotated: the offset in the box's axes
        dx, dy, dz = (
            dx * edges[b, 4] + dy * edges[b, 5] + dz * edges[b, 6],
            dx * edges[b, 7] + dy * edges[b, 8] + dz * edges[b, 9],
            dx * edges[b, 10] + dy * edges[b, 11] + dz * edges[b, 12],
        )
    near = 0  # faces the point is near, counted as ints (numpy bools would add as "or")
    if dx > edges[b, 13] or dx < edges[b, 14]:
        near += 1
    if dy > edges[b, 15] or dy < edges[b, 16]:
        near += 1
    if dz > edges[b, 17] or dz < edges[b, 18]:
        near += 1
    return near >= 2


@cached_njit
def belt_substep(ints, floats):
    """Compute and apply one substep's belt forces; returns DONE or one of the codes above."""
    scalars = _ints(ints, I_SCALARS)
    contacts = call(scalars[S_CONTACTS_CALL], scalars[S_CONTACTS_ARGS], 0)
    if contacts == 0:
        clear_error()
        return FAILED_CONTACTS
    status = _substep(ints, floats, contacts)
    decref(contacts)
    return status


@cached_njit
def _substep(ints, floats, contacts):
    scalars = _ints(ints, I_SCALARS)
    params = _floats(ints, floats, F_PARAMS)
    n = tuple_size(contacts)
    capacity = scalars[S_CAPACITY]
    if n > capacity:
        scalars[S_NEEDED] = n
        return GROW
    current = 1 - scalars[S_PREVIOUS]
    keys = _ints(ints, I_KEYS).reshape((2, capacity, 3))[current]
    on_edge = _ints(ints, I_ON_EDGE)
    rows = _floats(ints, floats, F_CONTACTS).reshape((capacity, CONTACT_WIDTH))
    side_of = _ints(ints, I_SIDE_OF)
    bit_of = _ints(ints, I_BIT_OF)
    edges = _floats(ints, floats, F_EDGES).reshape((-1, EDGE_WIDTH))
    terrain = scalars[S_TERRAIN]
    mu_s, edge_static = params[P_MU_STATIC], params[P_EDGE_MU_STATIC]
    # One pass over Bullet's contacts: the belt links' ones (copied into rows), whether each lies on
    # a terrain edge, the links touching (as a bit mask) and per side the most along-belt friction
    # its contacts can give (mu_s N, the edge's mu_s on an edge), for the motor-limit test.
    # int64, not the literal 0: numba would compile the functions they are passed to once more
    count = np.int64(0)
    mask = np.int64(0)
    grip0 = grip1 = 0.0
    for i in range(n):
        c = tuple_item(contacts, i)
        if tuple_size(c) < _CONTACT_FIELDS:
            return BAD_RESULT
        link = _item_int(c, _LINK_A)
        side = side_of[link + 1]
        if side < 0:
            continue
        body = _item_int(c, _BODY_B)
        other = _item_int(c, _LINK_B)
        edge = False
        if body == terrain and 0 <= other < edges.shape[0]:
            on_b = tuple_item(c, _POSITION_ON_B)
            edge = _on_edge(edges, other, _item_float(on_b, 0), _item_float(on_b, 1), _item_float(on_b, 2))
        keys[count, 0], keys[count, 1], keys[count, 2] = body, link, other
        on_edge[count] = edge
        on_a = tuple_item(c, _POSITION_ON_A)
        normal = tuple_item(c, _NORMAL_ON_B)  # on the terrain, pointing into the robot
        for k in range(3):
            rows[count, k] = _item_float(on_a, k)
            rows[count, 3 + k] = _item_float(normal, k)
        rows[count, 6] = _item_float(c, _NORMAL_FORCE)
        mask |= bit_of[link + 1]
        if side:
            grip1 += (edge_static if edge else mu_s) * rows[count, 6]
        else:
            grip0 += (edge_static if edge else mu_s) * rows[count, 6]
        count += 1
    if count == 0:
        scalars[S_ANCHORS] = 0  # no contact: no deflection carries over, no yaw mode
        params[P_YAW_SCALE] = 1.0
        scalars[S_PREVIOUS] = current
        return DONE
    states = call(scalars[S_STATES_CALL], _ints(ints, I_STATE_ARGS)[mask], 0)
    if states == 0:
        clear_error()
        return FAILED_STATES
    ok, yx, yy, yz = _link_kinematics(ints, floats, states, mask)
    decref(states)
    if not ok:
        return BAD_RESULT
    return _contact_forces(ints, floats, count, grip0, grip1, yx, yy, yz)


@cached_njit
def _link_kinematics(ints, floats, states, mask):
    """Per link in contact: its velocity field v(p) = a + w x p (a = v_com - w x com) and its run
    axis r (the link's x axis) with the run centre's coordinate along it, into F_KINEMATICS.
    Returns (whether ``states`` was as expected, the body's y axis: every link's, as the flipper
    joints turn about y)."""
    fetched = _ints(ints, I_FETCHED).reshape((-1, FETCHED_WIDTH))[mask]
    yx = yy = yz = 0.0
    if tuple_size(states) != fetched[0]:
        return False, yx, yy, yz
    kin = _floats(ints, floats, F_KINEMATICS).reshape((-1, KIN_WIDTH))
    centres = _floats(ints, floats, F_RUN_CENTRES)
    for r in range(fetched[0]):
        link = fetched[1 + r]
        st = tuple_item(states, r)
        if tuple_size(st) < _STATE_FIELDS:
            return False, yx, yy, yz
        com = tuple_item(st, _POSITION)
        q = tuple_item(st, _ORIENTATION)
        v = tuple_item(st, _LINEAR_VELOCITY)
        w = tuple_item(st, _ANGULAR_VELOCITY)
        cx, cy, cz = _item_float(com, 0), _item_float(com, 1), _item_float(com, 2)
        vx, vy, vz = _item_float(v, 0), _item_float(v, 1), _item_float(v, 2)
        wx, wy, wz = _item_float(w, 0), _item_float(w, 1), _item_float(w, 2)
        qx, qy, qz, qw = _item_float(q, 0), _item_float(q, 1), _item_float(q, 2), _item_float(q, 3)
        rx = 1.0 - 2.0 * (qy * qy + qz * qz)
        ry = 2.0 * (qx * qy + qw * qz)
        rz = 2.0 * (qx * qz - qw * qy)
        kin[link, 0] = vx - wy * cz + wz * cy
        kin[link, 1] = vy - wz * cx + wx * cz
        kin[link, 2] = vz - wx * cy + wy * cx
        kin[link, 3], kin[link, 4], kin[link, 5] = wx, wy, wz
        kin[link, 6], kin[link, 7], kin[link, 8] = rx, ry, rz
        kin[link, 9] = cx * rx + cy * ry + cz * rz + centres[link]
        if r == 0:
            yx = 2.0 * (qx * qy - qw * qz)
            yy = 1.0 - 2.0 * (qx * qx + qz * qz)
            yz = 2.0 * (qy * qz + qw * qx)
    derived = _ints(ints, I_DERIVED).reshape((-1, DERIVED_WIDTH))[mask]
    shifts = _floats(ints, floats, F_SHIFTS).reshape((-1, SHIFT_WIDTH))[mask]
    for d in range(derived[0]):
        # rigid with `ref`: the same velocity field and run axis, its run centre shifted
        link, ref = derived[1 + 2 * d], derived[2 + 2 * d]
        for k in range(KIN_WIDTH - 1):  # (element by element: a slice assignment compiles slowly)
            kin[link, k] = kin[ref, k]
        kin[link, KIN_WIDTH - 1] = kin[ref, KIN_WIDTH - 1] + shifts[d]
    return True, yx, yy, yz


@cached_njit
def _inherit(keys_prev, anchors_prev, taken, n_prev, body, link, other, px, py, pz, match2):
    """The anchor of last substep (a row of ``anchors_prev``) whose deflection and stuck flag this
    contact takes, or -1 when its link had no contact on that terrain piece (see BeltModel)."""
    best = -1
    best_d2 = math.inf
    for j in range(n_prev):
        if keys_prev[j, 0] == body and keys_prev[j, 1] == link and keys_prev[j, 2] == other:
            ex = anchors_prev[j, 0] - px
            ey = anchors_prev[j, 1] - py
            ez = anchors_prev[j, 2] - pz
            d2 = ex * ex + ey * ey + ez * ez
            if d2 < best_d2:
                best = j
                best_d2 = d2
    # The same contact if the nearest is close enough and not taken (a link moves less than 8 mm a
    # substep); else Bullet moved the link's contact (capsule contacts hop between its pulley ends):
    # the nearest one's deflection carries over, as the patch of a rigid belt run deflects as a whole.
    # Only when the nearest is taken is there a second pass, for the closest free one in range.
    if best >= 0 and best_d2 < match2:
        if taken[best]:
            best_d2 = match2
            for j in range(n_prev):
                if keys_prev[j, 0] == body and keys_prev[j, 1] == link and keys_prev[j, 2] == other:
                    ex = anchors_prev[j, 0] - px
                    ey = anchors_prev[j, 1] - py
                    ez = anchors_prev[j, 2] - pz
                    d2 = ex * ex + ey * ey + ez * ez
                    if d2 < best_d2 and not taken[j]:
                        best = j
                        best_d2 = d2
        taken[best] = 1  # one contact inherits an anchor, not two
    return best


@cached_njit
def _yaw_mode_scale(p, load, load_x, load_y, load_z, load_2):
    """The scale of the next substep's elements for a braked robot's yaw mode (the model docstring):
    from the load's moments at the force points (sum N, sum N p, sum N |p|^2), its squared radius of
    gyration about its centre gives the mode's stability number; beyond the limit, scaled down to it."""
    if load > 0.0:  # (a braked robot's contacts with a load)
        spread2 = (load_2 - (load_x * load_x + load_y * load_y + load_z * load_z) / load) / load
        yaw_number = p[P_YAW_NUMBER_PER_M2] * spread2
        if yaw_number > p[P_STABILITY_LIMIT]:
            return p[P_STABILITY_LIMIT] / yaw_number
    return 1.0


@cached_njit
def _contact_forces(ints, floats, count, grip0, grip1, yx, yy, yz):
    """Every belt contact's force (stick / slip, edge grip, the motor limit), applied; the anchors
    and the yaw-mode scale for the next substep. The arithmetic, and its order, is the model
    docstring's, step by step."""
    scalars = _ints(ints, I_SCALARS)
    p = _floats(ints, floats, F_PARAMS)
    capacity = scalars[S_CAPACITY]
    previous = scalars[S_PREVIOUS]
    current = 1 - previous
    all_keys = _ints(ints, I_KEYS).reshape((2, capacity, 3))
    all_anchors = _floats(ints, floats, F_ANCHORS).reshape((2, capacity, ANCHOR_WIDTH))
    keys_prev, anchors_prev = all_keys[previous], all_anchors[previous]
    keys, anchors = all_keys[current], all_anchors[current]
    n_prev = scalars[S_ANCHORS]
    taken = _ints(ints, I_TAKEN)
    for j in range(n_prev):
        taken[j] = 0
    on_edge = _ints(ints, I_ON_EDGE)
    pending = _ints(ints, I_PENDING)
    rows = _floats(ints, floats, F_CONTACTS).reshape((capacity, CONTACT_WIDTH))
    kin = _floats(ints, floats, F_KINEMATICS).reshape((-1, KIN_WIDTH))
    held = _floats(ints, floats, F_PENDING_FORCES).reshape((capacity, PENDING_WIDTH))
    side_of = _ints(ints, I_SIDE_OF)
    mu_l, mu_d, mu_s = p[P_MU_LATERAL], p[P_MU_ALONG_MINUS_LATERAL], p[P_MU_STATIC]
    edge_static, edge_kinetic = p[P_EDGE_MU_STATIC], p[P_EDGE_MU_KINETIC]
    k_per_n, c_per_n, dt = p[P_STIFFNESS_PER_N], p[P_DAMPING_PER_N], p[P_DT]
    match2, cutoff = p[P_MATCH2], p[P_SIDE_CUTOFF]
    pull_in, limit, two = p[P_RUN_PULL_IN], p[P_MAX_FORCE], p[P_TWO]
    tilt_start, tilt_end, tilt_span = p[P_TILT_START], p[P_TILT_END], p[P_TILT_SPAN]
    # A braked robot's elements, scaled for their yaw mode by the last substep. A deflection is kept
    # as the force it carries (k_per_n N z): the slip builds it at the scaled rate, so a new scale
    # changes the stiffness, not the force.
    holding = scalars[S_BRAKED0] != 0 and scalars[S_BRAKED1] != 0
    if holding and p[P_YAW_SCALE] != 1.0:
        dt *= p[P_YAW_SCALE]
        c_per_n *= p[P_YAW_SCALE]
    load = load_x = load_y = load_z = load_2 = 0.0  # a braked robot's load moments, for the next one
    # When the friction available to a running side cannot reach its motor limit, forces go
    # straight out; otherwise they wait for the side's total (the motor-stall scaling). Either
    # way a side's forces are the same while it is below its limit: the test only picks the
    # path (the margin covers the rounding of the forces' own sums).
    direct0 = scalars[S_BRAKED0] != 0 or grip0 * p[P_GRIP_MARGIN] <= limit
    direct1 = scalars[S_BRAKED1] != 0 or grip1 * p[P_GRIP_MARGIN] <= limit
    side_abs0 = side_abs1 = 0.0
    for i in range(count):
        body, link, other = keys[i, 0], keys[i, 1], keys[i, 2]
        side = side_of[link + 1]
        edge = on_edge[i] != 0
        pending[i] = 0
        ax, ay, az = kin[link, 0], kin[link, 1], kin[link, 2]
        wx, wy, wz = kin[link, 3], kin[link, 4], kin[link, 5]
        rx, ry, rz, centre = kin[link, 6], kin[link, 7], kin[link, 8], kin[link, 9]
        px, py, pz = rows[i, 0], rows[i, 1], rows[i, 2]
        nx, ny, nz = rows[i, 3], rows[i, 4], rows[i, 5]
        normal = rows[i, 6]
        zx = zy = zz = 0.0
        stuck = True
        j = _inherit(keys_prev, anchors_prev, taken, n_prev, body, link, other, px, py, pz, match2)
        if j >= 0:
            zx, zy, zz = anchors_prev[j, 3], anchors_prev[j, 4], anchors_prev[j, 5]
            stuck = anchors_prev[j, 6] != 0.0
            zn = zx * nx + zy * ny + zz * nz  # keep it in this substep's contact plane
            zx, zy, zz = zx - zn * nx, zy - zn * ny, zz - zn * nz
        anchors[i, 0], anchors[i, 1], anchors[i, 2] = px, py, pz
        anchors[i, 3], anchors[i, 4], anchors[i, 5], anchors[i, 6] = zx, zy, zz, 1.0 if stuck else 0.0
        if normal <= 0.0:
            continue
        if pull_in != 0.0 and not edge:
            # A contact on a straight run (normal across the run's axis) stands for the run's
            # pressure: moved towards the run's centre, to the radius of gyration of the load
            # (faded out over 2-5 deg of tilt, where the contact is on a pulley's arc).
            tilt = nx * rx + ny * ry + nz * rz
            if -tilt_end < tilt < tilt_end:
                share = pull_in * (px * rx + py * ry + pz * rz - centre)
                if tilt > tilt_start or tilt < -tilt_start:
                    share *= (tilt_end - abs(tilt)) / tilt_span
                px -= share * rx
                py -= share * ry
                pz -= share * rz
        if holding:
            load += normal
            load_x += normal * px
            load_y += normal * py
            load_z += normal * pz
            load_2 += normal * (px * px + py * py + pz * pz)
        vx = ax + wy * pz - wz * py
        vy = ay + wz * px - wx * pz
        vz = az + wx * py - wy * px
        vn = vx * nx + vy * ny + vz * nz
        # belt direction t = y x (outward normal) = n x y; |t| = sin(angle to the axle)
        tx = ny * yz - nz * yy
        ty = nz * yx - nx * yz
        tz = nx * yy - ny * yx
        t_len = math.sqrt(tx * tx + ty * ty + tz * tz)
        k = (p[P_SPEED1] if side else p[P_SPEED0]) / (t_len if t_len > cutoff else cutoff)
        ux = vx - vn * nx + k * tx
        uy = vy - vn * ny + k * ty
        uz = vz - vn * nz + k * tz
        zx += ux * dt
        zy += uy * dt
        zz += uz * dt
        stiffness = k_per_n * normal
        damping = c_per_n * normal
        fx = stiffness * zx + damping * ux
        fy = stiffness * zy + damping * uy
        fz = stiffness * zz + damping * uz
        f2 = fx * fx + fy * fy + fz * fz
        if f2 < 1e-18:
            continue
        static = mu_s
        along2 = 0.0
        if edge and t_len > 1e-6:
            along2 = math.pow(fx * tx + fy * ty + fz * tz, two) / (t_len * t_len * f2)  # cos^2 to the belt
            static += (edge_static - mu_s) * along2
        if stuck and f2 <= math.pow(static * normal, two):
            anchors[i, 3], anchors[i, 4], anchors[i, 5] = zx, zy, zz
            fx, fy, fz = -fx, -fy, -fz
        else:
            # sliding: Coulomb's kinetic friction, mu_k by the force's direction to the belt
            f = math.sqrt(f2)
            mu_k = mu_l
            if edge:
                mu_k += (edge_kinetic - mu_l) * along2
            elif mu_d != 0.0 and t_len > 1e-6:
                ft = (fx * tx + fy * ty + fz * tz) / t_len
                mu_k += mu_d * ft * ft / f2
            kinetic = mu_k * normal
            if f <= kinetic:  # the slip stopped or reversed: it sticks again
                anchors[i, 3], anchors[i, 4], anchors[i, 5], anchors[i, 6] = zx, zy, zz, 1.0
                fx, fy, fz = -fx, -fy, -fz
            else:
                scale = kinetic / f
                fx, fy, fz = -scale * fx, -scale * fy, -scale * fz
                rest = -1.0 / stiffness  # the deflection that carries the kinetic force
                anchors[i, 3], anchors[i, 4], anchors[i, 5], anchors[i, 6] = rest * fx, rest * fy, rest * fz, 0.0
        if direct1 if side else direct0:
            if not _apply_force(scalars, link, fx, fy, fz, px, py, pz):
                scalars[S_FAILED_LINK] = link
                return FAILED_FORCE
            continue
        ft = 0.0
        if t_len > 1e-6:
            ft = (fx * tx + fy * ty + fz * tz) / t_len  # signed along-belt force
            if side:
                side_abs1 += ft if ft > 0.0 else -ft
            else:
                side_abs0 += ft if ft > 0.0 else -ft
            ft /= t_len
        pending[i] = 1
        held[i, 0], held[i, 1], held[i, 2] = fx, fy, fz
        held[i, 3], held[i, 4], held[i, 5] = ft * tx, ft * ty, ft * tz
        held[i, 6], held[i, 7], held[i, 8], held[i, 9] = px, py, pz, stiffness
    scalars[S_ANCHORS] = count
    scalars[S_PREVIOUS] = current
    p[P_YAW_SCALE] = _yaw_mode_scale(p, load, load_x, load_y, load_z, load_2)
    # the motor limit: a side whose along-belt forces sum beyond it stalls, all its belts alike
    cut0 = 0.0 if side_abs0 <= limit else 1.0 - limit / side_abs0
    cut1 = 0.0 if side_abs1 <= limit else 1.0 - limit / side_abs1
    for i in range(count):
        if not pending[i]:
            continue
        link = keys[i, 1]
        cut = cut1 if side_of[link + 1] else cut0
        fx, fy, fz, bx, by, bz = held[i, 0], held[i, 1], held[i, 2], held[i, 3], held[i, 4], held[i, 5]
        px, py, pz, stiffness = held[i, 6], held[i, 7], held[i, 8], held[i, 9]
        if cut > 0.0:
            # the motor stalls: the belt's part of the deflection follows the force it can give
            back = cut / stiffness
            anchors[i, 3] += back * bx
            anchors[i, 4] += back * by
            anchors[i, 5] += back * bz
            fx, fy, fz = fx - cut * bx, fy - cut * by, fz - cut * bz
        if not _apply_force(scalars, link, fx, fy, fz, px, py, pz):
            scalars[S_FAILED_LINK] = link
            return FAILED_FORCE
    return DONE
