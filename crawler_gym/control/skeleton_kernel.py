"""The flipper-angle search of eq. (5) as one compiled loop (numba): the hot path of every predict.

For each observation and flipper, candidate angles are tried from the top of the joint range down;
at each, the skeleton's points (distances s from r to L_F along the flipper) are placed by the
body's target pose and compared with bilinear h_F. The first candidate whose lowest clearance is at
or below the tolerance is the largest touching one, and the search stops there.

Why compiled: in NumPy the same search is ~20 array calls over all 4 x S x A points (4,368 at the
defaults) whatever the answer; here it is one call that stops at the answer (``crawler-gym bench
--sections control`` times a predict).
Why it gives the NumPy search's angles: each point's look-up is the same arithmetic in the same
order (``tests/control/test_skeleton_kernel.py`` checks it against a plain NumPy version), and a
largest touching candidate does not depend on the order the candidates are tried in.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def largest_touching_angles(
    h_f: np.ndarray,
    frames: np.ndarray,
    s_cos: np.ndarray,
    s_sin: np.ndarray,
    angles: np.ndarray,
    tol: float,
    clamp: bool,
    interpolate: bool,
    lowest: float,
    out_angles: np.ndarray,
    out_found: np.ndarray,
) -> None:
    """Write each flipper's largest touching angle into ``out_angles`` (n, 4) and ``out_found`` (n, 4).

    ``h_f`` (n or 1, H, W): the layer in grid units (one for all observations when its first dim is 1);
    ``frames`` (n, 3, 4, 3): per observation, for u, v (grid units) and z (m) and each flipper, the
    joint, e1 and e2 terms (a point is joint + s cos(theta) e1 + s sin(theta) e2); ``s_cos``,
    ``s_sin`` (S, A): s cos(theta) and s sin(theta) of every skeleton point and candidate (ascending
    ``angles``, (A,)). ``clamp``: edge-clamp the points (they may leave a level's map); otherwise
    they must lie inside. ``interpolate``: move the angle to where the clearance crosses zero on the
    way to the next candidate. No candidate touching: ``lowest``, and found is False.
    """
    n = frames.shape[0]
    rows, width = h_f.shape[1], h_f.shape[2]
    u_max, v_max = rows - 1.0 - 1e-9, width - 1.0 - 1e-9
    points, count = s_cos.shape
    for i in range(n):
        layer = h_f[i if h_f.shape[0] > 1 else 0]
        for f in range(4):
            u0, u1, u2 = frames[i, 0, f, 0], frames[i, 0, f, 1], frames[i, 0, f, 2]
            v0, v1, v2 = frames[i, 1, f, 0], frames[i, 1, f, 1], frames[i, 1, f, 2]
            z0, z1, z2 = frames[i, 2, f, 0], frames[i, 2, f, 1], frames[i, 2, f, 2]
            top = -1
            above = 0.0  # the clearance of the candidate above the current one
            lowest_clearance = 0.0
            for a in range(count - 1, -1, -1):
                m = np.inf
                for k in range(points):
                    c, s = s_cos[k, a], s_sin[k, a]
                    u = u0 + u1 * c + u2 * s
                    v = v0 + v1 * c + v2 * s
                    if clamp:
                        u = min(max(u, 0.0), u_max)
                        v = min(max(v, 0.0), v_max)
                    r, q = int(u), int(v)  # truncation = floor: u, v >= 0
                    fu, fv = u - r, v - q
                    h00, h01 = layer[r, q], layer[r, q + 1]
                    h10, h11 = layer[r + 1, q], layer[r + 1, q + 1]
                    near = h00 + (h01 - h00) * fv
                    far = h10 + (h11 - h10) * fv
                    clearance = (z0 + z1 * c + z2 * s) - (near + (far - near) * fu)
                    if clearance < m:
                        m = clearance
                if m <= tol:
                    top, lowest_clearance = a, m
                    break
                above = m
            if top < 0:
                out_angles[i, f], out_found[i, f] = lowest, False
                continue
            angle = angles[top]
            if interpolate and top + 1 < count:
                frac = min(max(-lowest_clearance / max(above - lowest_clearance, 1e-12), 0.0), 1.0)
                angle = angle + frac * (angles[top + 1] - angle)
            out_angles[i, f], out_found[i, f] = angle, True
