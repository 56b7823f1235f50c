"""one pair of particles, Eqs. (1)-(3) and (24): the contact of each arm pair, its force, torques,
energy and stress, into the pair's slot; and the specialised disk pair.

Units: D = 1 (the small particle), k_e = 1. Arms as in kernels.arms (world (N, A, 4) [D]);
pdata (N, N_PDATA) as in kernels.layout; slots as in kernels.contacts.
"""

import numpy as np
from numba import njit

from .box import minimum_image_near
from .geometry import arm_pair
from .jit import JIT
from .layout import ARM_BITS, MAX_ARMS, P_D

# Below this spine distance [D] the contact normal (p_i - p_j)/r is numerically undefined
# (crossing spines); the force then acts along the centre-of-mass separation instead, finite
# and symmetric in i and j.
R_MIN = 1e-9


@njit(inline="always", **JIT)
def _point_segment_dist2(px, py, q0x, q0y, dx, dy):
    e = dx * dx + dy * dy
    t = 0.0
    if e > 0.0:
        t = ((px - q0x) * dx + (py - q0y) * dy) / e
        t = min(max(t, 0.0), 1.0)
    ex = px - q0x - t * dx
    ey = py - q0y - t * dy
    return ex * ex + ey * ey


@njit(inline="always", **JIT)
def _flat_overlap_touches(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y, Dij):
    """Do both ends of P's stretch that projects onto Q lie within Dij of Q?"""
    a = d1x * d1x + d1y * d1y
    sa = ((q0x - p0x) * d1x + (q0y - p0y) * d1y) / a
    sb = ((q0x + d2x - p0x) * d1x + (q0y + d2y - p0y) * d1y) / a
    lo = max(min(sa, sb), 0.0)
    hi = min(max(sa, sb), 1.0)
    if (hi - lo) * np.sqrt(a) <= 1e-9:
        return False
    D2 = Dij * Dij
    if _point_segment_dist2(p0x + lo * d1x, p0y + lo * d1y, q0x, q0y, d2x, d2y) >= D2:
        return False
    return _point_segment_dist2(p0x + hi * d1x, p0y + hi * d1y, q0x, q0y, d2x, d2y) < D2


@njit(inline="always", **JIT)
def side_to_side(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y, Dij):
    """Section 5.1 side-to-side criterion for two arms in contact.

    Two spines touch side to side when their flat sides are in contact along the whole stretch
    where they face each other: the spines' projections onto each other overlap over a finite
    length, and both ends of that common stretch, seen from either spine, lie within D_ij of
    the other spine. Such a contact constrains the transverse motion and the relative rotation,
    so Z counts it twice. Point-like arms (disks) never touch side to side.
    """
    if d1x * d1x + d1y * d1y == 0.0 or d2x * d2x + d2y * d2y == 0.0:
        return False
    return (_flat_overlap_touches(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y, Dij)
            and _flat_overlap_touches(q0x, q0y, d2x, d2y, p0x, p0y, d1x, d1y, Dij))


@njit(inline="always", **JIT)
def contact_normal(ex, ey, r, dx, dy):
    """Unit normal into particle i: (p_i - p_j)/r, or -(r_j - r_i)/|.| for crossing spines."""
    if r > R_MIN:
        return ex / r, ey / r
    d = np.sqrt(dx * dx + dy * dy)
    if d > 0.0:
        return -dx / d, -dy / d
    return 1.0, 0.0


@njit(inline="always", **JIT)
def pair_interaction(i, j, pos, world, pdata, L, offset, arm_start, arm_ab, pslot, pext, k,
                     extras):
    """Eqs. (1)-(3) and (24) for the listed arm pairs of particles i and j (half-list slot k).

    The list (neighbours.build) holds only arm pairs that can touch, so there is no culling
    here: each one goes straight to the segment geometry. extras: a literal flag at every call
    site, so that the code it switches off compiles away.
    """
    dx, dy = minimum_image_near(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], L, 0.5 * L, offset)
    fx = 0.0
    fy = 0.0
    ti = 0.0
    tj = 0.0
    Dij = 0.5 * (pdata[i, P_D] + pdata[j, P_D])
    inv_D = 1.0 / Dij
    en = 0.0
    sxx = 0.0
    sxy = 0.0
    syx = 0.0
    syy = 0.0
    nc = 0.0
    ns = 0.0
    for c in range(arm_start[k], arm_start[k + 1]):
        a = arm_ab[c] >> ARM_BITS
        b = arm_ab[c] & (MAX_ARMS - 1)
        ax = world[i, a, 0]
        ay = world[i, a, 1]
        bx = dx + world[j, b, 0]
        by = dy + world[j, b, 1]
        hax = world[i, a, 2]
        hay = world[i, a, 3]
        hbx = world[j, b, 2]
        hby = world[j, b, 3]
        pix, piy, qjx, qjy, s, t, br = arm_pair(ax, ay, hax, hay, bx, by, hbx, hby)
        ex = pix - qjx
        ey = piy - qjy
        r2 = ex * ex + ey * ey
        if r2 >= Dij * Dij:
            continue
        r = np.sqrt(r2)
        nx, ny = contact_normal(ex, ey, r, dx, dy)
        overlap = 1.0 - r * inv_D
        fmag = inv_D * overlap
        Fx = fmag * nx
        Fy = fmag * ny
        # moment arms to the contact point midway between the spines; any point on the
        # line of action gives the same torque
        cx = 0.5 * (pix + qjx)
        cy = 0.5 * (piy + qjy)
        fx += Fx
        fy += Fy
        ti += cx * Fy - cy * Fx
        tj -= (cx - dx) * Fy - (cy - dy) * Fx
        if extras:
            en += 0.5 * overlap * overlap
            # -(s_i (x) F + s_j (x) (-F)) = -(r_j - r_i) (x) F
            sxx -= dx * Fx
            sxy -= dx * Fy
            syx -= dy * Fx
            syy -= dy * Fy
            nc += 1.0
            if side_to_side(ax - hax, ay - hay, 2.0 * hax, 2.0 * hay,
                            bx - hbx, by - hby, 2.0 * hbx, 2.0 * hby, Dij):
                ns += 1.0
    if extras:
        pext[k, 0] = en
        pext[k, 1] = sxx
        pext[k, 2] = sxy
        pext[k, 3] = syx
        pext[k, 4] = syy
        pext[k, 5] = nc
        pext[k, 6] = ns
    pslot[k, 0] = fx
    pslot[k, 1] = fy
    pslot[k, 2] = ti
    pslot[k, 3] = tj


@njit(inline="always", **JIT)
def disk_pair(xi, yi, Di, j, pos, pdata, L, half_L, offset):
    """Eq. (1) for two disks (KIND_DISK; no extras): particle i at (xi, yi) of width Di (its
    row's values, read once per row) and j; half_L = L / 2. Returns (touch, F_x, F_y), the
    force on i, (False, 0, 0) out of contact.

    pair_interaction's force with the closest points at the centres, F = -(D_ij - r) /
    (D_ij^2 r) (dx, dy), in one division: (1/D_ij)(1 - r/D_ij) along -(dx, dy)/r would take
    three. No torque: the force passes through both centres.
    """
    dx = pos[j, 0] - xi
    dy = pos[j, 1] - yi
    if abs(dy) < 1.5 * L and abs(dx) < L:
        # where minimum_image_near's loops turn at most once each (|offset| <= L/2): the
        # same shifts with one test each, as for every pair of wrapped positions
        if dy >= half_L:
            dy -= L
            dx -= offset
        elif dy < -half_L:
            dy += L
            dx += offset
        if dx >= half_L:
            dx -= L
        elif dx < -half_L:
            dx += L
    else:
        dx, dy = minimum_image_near(dx, dy, L, half_L, offset)
    Dij = 0.5 * (Di + pdata[j, P_D])
    D2 = Dij * Dij
    r2 = dx * dx + dy * dy
    if r2 < D2:
        r = np.sqrt(r2)
        if r > 0.0:
            c = (Dij - r) / (D2 * r)
            return True, -c * dx, -c * dy
        # coincident centres: contact_normal's fallback normal (1, 0), overlap 1
        return True, 1.0 / Dij, 0.0
    return False, 0.0, 0.0


@njit(inline="always", **JIT)
def disk_interaction(xi, yi, Di, j, pos, pdata, L, offset, pslot, k):
    """disk_pair into slot k (the torques zero)."""
    _, fx, fy = disk_pair(xi, yi, Di, j, pos, pdata, L, 0.5 * L, offset)
    pslot[k, 0] = fx
    pslot[k, 1] = fy
    pslot[k, 2] = 0.0
    pslot[k, 3] = 0.0
