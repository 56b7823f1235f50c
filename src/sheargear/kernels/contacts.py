"""elastic contacts between spine segments: Eqs. (1)-(3) forces and torques, Eq. (24) stress.

Units: D = 1 (the small particle), k_e = 1. A particle's arms are stored per particle, already
scaled by its width D_i, so that one kernel serves every shape and size mixture:

    body:  (N, A, 5) [D]  arm midpoint (mx, my), half spine (hx, hy) in the body frame, |h|
    world: (N, A, 4) [D]  the same midpoint and half spine rotated by theta_i (relative to r_i)
    n_arms: (N,)          arms in use per particle (A is the largest count)
    pdata: (N, 8)         D_i, R_i (bounding radius), 1/A_i, 1/(I_i A_i), c2, s2, A_i, I_i

Pair results go to per-pair slots of the half neighbour list (neighbours: its pairs and, per
pair, the arm pairs that can touch), so that each particle can gather its own forces in a fixed
order (deterministic whatever the thread count):

    pslot: (capacity, 4)  F_x, F_y on i (the force on j is -F), torque on i, torque on j
    pext:  (capacity, 7)  only when extras: energy, P_xx, P_xy, P_yx, P_yy (times L^2),
                          contacting arm pairs, of which side-to-side
"""

from typing import NamedTuple

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

from .jit import JIT, PJIT
from .box import minimum_image, minimum_image_near
from .geometry import arm_pair, segment_closest_select, segment_closest_unbranched
from .layout import (ARM_BITS, KIND_DISK, KIND_GENERAL, KIND_LARGE, LARGE_N, MAX_ARMS, N_EXT,
                     P_D, P_R, PAIR_KERNELS)
from .layout import ARM_BLOCK
from .neighbours import n_blocks

class Slots(NamedTuple):
    """Per-pair results, one row per slot of the half neighbour list (module docstring)."""

    pslot: np.ndarray   # (cap, N_SLOT) forces and torques of the step loop
    pext: np.ndarray    # (cap, N_EXT) energy, stress and contact counts of a measurement


# Below this spine distance [D] the contact normal (p_i - p_j)/r is numerically undefined
# (crossing spines); the force then acts along the centre-of-mass separation instead, finite
# and symmetric in i and j.
R_MIN = 1e-9



@njit(inline="always", **JIT)
def arm_world(body, n, cth, sth, world):
    """Rotate the n body-frame arms (n, 5) by theta into world (n, 4)."""
    for a in range(n):
        mx = body[a, 0]
        my = body[a, 1]
        hx = body[a, 2]
        hy = body[a, 3]
        world[a, 0] = cth * mx - sth * my
        world[a, 1] = sth * mx + cth * my
        world[a, 2] = cth * hx - sth * hy
        world[a, 3] = sth * hx + cth * hy


@njit(inline="always", **JIT)
def orient(body, n, theta, trig, col, world):
    """Arms of one particle at angle theta into world (n, 4); cos, sin theta into trig[col:]."""
    c = np.cos(theta)
    sn = np.sin(theta)
    trig[col] = c
    trig[col + 1] = sn
    arm_world(body, n, c, sn, world)


# Below this |delta| [rad] `turned` uses Taylor series; their truncation errors (delta^11/11!,
# delta^12/12!) are < 1e-19 there, far below the rounding of the addition formula.
TURN_SERIES = 0.125
_I6, _I12, _I20, _I30, _I42, _I56, _I72, _I90 = (1.0 / n for n in (6, 12, 20, 30, 42, 56, 72, 90))


@njit(inline="always", **JIT)
def turned(c, sn, delta):
    """cos and sin of theta + delta, |delta| < TURN_SERIES, from c = cos theta, sn = sin theta.

    A predictor turns by a small delta from a state whose cos and sin are known: the addition
    formula with short series replaces two libm calls per particle (measured at N = 512: the
    predictor stage from 19.4 to 16.3 us, about 2 % of a Heun step).
    """
    d2 = delta * delta
    # products with the reciprocals, not quotients: without fastmath a division by a constant
    # stays a division, and nine of them in a chain cost as much as the libm calls
    sd = delta * (1.0 - d2 * _I6 * (1.0 - d2 * _I20 * (1.0 - d2 * _I42 * (1.0 - d2 * _I72))))
    cd = 1.0 - d2 * 0.5 * (1.0 - d2 * _I12 * (1.0 - d2 * _I30 * (1.0 - d2 * _I56 * (
        1.0 - d2 * _I90))))
    return c * cd - sn * sd, sn * cd + c * sd


@njit(inline="always", **JIT)
def orient_turned(body, n, theta, delta, trig, col, world):
    """orient at theta + delta, with cos, sin theta already in trig[0:2] (see `turned`).

    Large or non-finite delta (a runaway predictor) takes the libm path.
    """
    if abs(delta) < TURN_SERIES:
        c, sn = turned(trig[0], trig[1], delta)
        trig[col] = c
        trig[col + 1] = sn
        arm_world(body, n, c, sn, world)
    else:
        orient(body, n, theta + delta, trig, col, world)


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


# Pair kernels, chosen once per system by `pair_kind` and passed down as an integer (a flag,
# not a closure over a dispatcher: one compiled kernel, a stable cache key). The disk path does
# the general path's arithmetic on the terms that are not identically zero, in the same order,
# so it gives the same bits; tests/test_specialisations.py checks it.
# Tried and dropped, measured (benchmarks/throughput.py): a one-arm (rod) path without the arm
# loops (0.99x of the general path on bidisperse rods at phi = 0.9), and, once the arm-pair
# lists had removed the culling from the force loop, a path for arms centred on the particle
# (rods, crosses: no arm offsets loaded or added), 1.01-1.03x on 1 thread and 0.99-1.01x on 2,
# not worth a third compiled copy of the kernel.
# Large systems: no data-dependent branch (benchmarks/branch_history.py). The general kernel
# branches on whether an arm pair touches and on the spine-end clamps; in a run the state
# hardly changes from step to step, and the branch predictor learns those outcomes by heart
# for up to ~2000 particles (35-36 ns per pair on this machine), not beyond (86-90 ns). This
# kernel does the work of every branch, with selects, in passes over each work item: gather
# the arm pairs into a structure of arrays, their terms in a loop that LLVM turns into SIMD
# code (AVX-512 here), the rare degenerate or crossing ones again with branches, the pair
# sums. So it costs about the same at every N (benchmarks/scaling.py, whole Heun steps on
# this machine, against the general kernel: 0.82-0.97x at N = 512, even at 2048, 1.3-1.76x
# from 4096 on (1 thread); a machine with narrower vectors than this one's AVX-512 gains
# less).
# Its forces equal the general kernel's to round-off, not to the bit (another summation
# order and closest-point arithmetic): the choice depends on N (or the config's
# pair_kernel), never on the thread count, so runs stay bit-identical for any number of
# threads. The crossover depends on threads, since each thread's share of the list is what
# the predictor must learn. Below LARGE_N the general kernel stays: faster at N = 512, even
# at 2048, and its bits are those that small runs of earlier versions reproduce.




def pair_kind(body, n_arms, choice="auto"):
    """The pair kernel for these arm tables (body (N, A, 5), n_arms (N,)) and a PAIR_KERNELS
    choice: the cheapest by default."""
    if choice not in PAIR_KERNELS:
        raise ValueError(f"pair_kernel = {choice!r}: must be one of "
                         + ", ".join(map(repr, PAIR_KERNELS)))
    if choice == "unbranched" or (choice == "auto" and body.shape[0] >= LARGE_N):
        return KIND_LARGE
    if body.shape[0] > 0 and np.all(n_arms == 1) and np.all(body[:, 0, :5] == 0.0):
        return KIND_DISK
    return KIND_GENERAL


# KIND_LARGE's per-work-item scratch, arm pairs along the columns (structure of arrays, so
# that the arm-pair loop compiles to SIMD code): the gathered arm pairs ...
G_P0X, G_P0Y, G_D1X, G_D1Y, G_Q0X, G_Q0Y, G_D2X, G_D2Y, G_D, G_DX, G_DY = range(11)
N_GATHER = 11
# ... and their terms: F_x, F_y on i, torque on i, on j (without its sign), and 1.0 where the
# select arithmetic holds (not a degenerate spine pair, spines not crossing)
N_TERMS = 5
# pair sums of KIND_LARGE: up to this many arm pairs per pair (every rod or cross pair) take a
# fixed-length sum with selects, no loop whose trip count the predictor would have to guess
PAIR_SUM_FIXED = 4


@njit(inline="always", **JIT)
def unbranched_rows(A):
    """Columns of KIND_LARGE's scratch for particles of up to A arms: a work item's arm pairs
    (fewer than ARM_BLOCK plus one pair's A^2) and PAIR_SUM_FIXED - 1 of padding."""
    return ARM_BLOCK + A * A + PAIR_SUM_FIXED - 1


@njit(inline="always", **JIT)
def closest_terms(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y, s, t, Dij, dx, dy, crossing):
    """KIND_LARGE: force on i and torques on i and j (without its sign) of the arm pair whose
    closest points are at s, t; also the spine distance r.

    Not touching gives exact zeros times the would-be force (a 0/1 factor, not a branch).
    crossing, a literal: take contact_normal's branch for crossing spines (r <= R_MIN);
    without it there is no branch, and r <= R_MIN gives nonsense that the caller must redo.
    """
    pix = p0x + s * d1x
    piy = p0y + s * d1y
    qjx = q0x + t * d2x
    qjy = q0y + t * d2y
    ex = pix - qjx
    ey = piy - qjy
    r2 = ex * ex + ey * ey
    r = np.sqrt(r2)
    inv_D = 1.0 / Dij
    touching = np.float64(r2 < Dij * Dij)
    if crossing and not r > R_MIN:
        nx, ny = contact_normal(ex, ey, r, dx, dy)
        fmag = touching * inv_D * (1.0 - r * inv_D)
        Fx = fmag * nx
        Fy = fmag * ny
    else:
        # |F| = (1 - r/D)/D along (p_i - p_j)/r: one division for both components
        h = touching * inv_D * (1.0 - r * inv_D) / r
        Fx = h * ex
        Fy = h * ey
    cx = 0.5 * (pix + qjx)
    cy = 0.5 * (piy + qjy)
    return Fx, Fy, cx * Fy - cy * Fx, (cx - dx) * Fy - (cy - dy) * Fx, r


@njit(inline="always", **JIT)
def arm_gather(c, col, pos, world, pdata, L, offset, arm_ab, arm_k, pair_i, nbr_j, g):
    """KIND_LARGE: arm pair c's spines, relative to r_i, and D_ij into column col of g."""
    k = arm_k[c]
    i = pair_i[k]
    j = nbr_j[k]
    a = arm_ab[c] >> ARM_BITS
    b = arm_ab[c] & (MAX_ARMS - 1)
    dx, dy = minimum_image_near(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], L, 0.5 * L, offset)
    hax = world[i, a, 2]
    hay = world[i, a, 3]
    hbx = world[j, b, 2]
    hby = world[j, b, 3]
    g[G_P0X, col] = world[i, a, 0] - hax
    g[G_P0Y, col] = world[i, a, 1] - hay
    g[G_D1X, col] = 2.0 * hax
    g[G_D1Y, col] = 2.0 * hay
    g[G_Q0X, col] = dx + world[j, b, 0] - hbx
    g[G_Q0Y, col] = dy + world[j, b, 1] - hby
    g[G_D2X, col] = 2.0 * hbx
    g[G_D2Y, col] = 2.0 * hby
    g[G_D, col] = 0.5 * (pdata[i, P_D] + pdata[j, P_D])
    g[G_DX, col] = dx
    g[G_DY, col] = dy


@njit(inline="always", **JIT)
def arm_terms(g, m, terms):
    """KIND_LARGE: the terms of the gathered arm pairs 0:m, into terms[:, :m]; no branch.

    Not touching gives exact zeros times the would-be force (a 0/1 factor). terms[4, col] is
    0.0 where this arithmetic does not hold (degenerate spines, crossing spines: r <= R_MIN),
    and arm_terms_exact must redo the column. The loop is here, not in the caller: with one
    more level of inlining between the loop and the arithmetic, LLVM did not vectorise it
    (numba 0.68.1; 18 against 3.4 ns per arm pair on this machine's AVX-512).
    """
    # rows as contiguous 1-D views: the form in which this loop was checked to vectorise
    P0X, P0Y, D1X, D1Y = g[G_P0X], g[G_P0Y], g[G_D1X], g[G_D1Y]
    Q0X, Q0Y, D2X, D2Y = g[G_Q0X], g[G_Q0Y], g[G_D2X], g[G_D2Y]
    DD, DX, DY = g[G_D], g[G_DX], g[G_DY]
    T0, T1, T2, T3, OK = terms[0], terms[1], terms[2], terms[3], terms[4]
    for col in range(m):
        p0x = P0X[col]
        p0y = P0Y[col]
        d1x = D1X[col]
        d1y = D1Y[col]
        q0x = Q0X[col]
        q0y = Q0Y[col]
        d2x = D2X[col]
        d2y = D2Y[col]
        Dij = DD[col]
        s, t, generic = segment_closest_select(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y)
        Fx, Fy, ti, tj, r = closest_terms(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y, s, t, Dij,
                                          DX[col], DY[col], False)
        T0[col] = Fx
        T1[col] = Fy
        T2[col] = ti
        T3[col] = tj
        OK[col] = np.float64(generic & (r > R_MIN))


@njit(**JIT)
def arm_terms_exact(g, col, terms):
    """arm_terms with the explicit branches of the degenerate and the crossing cases.

    A call, not inlined: inlined into the parallel kernel, it kept LLVM from vectorising
    arm_terms there (numba 0.68.1: the whole work item ran 1.6x slower at N = 2048).
    """
    p0x = g[G_P0X, col]
    p0y = g[G_P0Y, col]
    d1x = g[G_D1X, col]
    d1y = g[G_D1Y, col]
    q0x = g[G_Q0X, col]
    q0y = g[G_Q0Y, col]
    d2x = g[G_D2X, col]
    d2y = g[G_D2Y, col]
    Dij = g[G_D, col]
    dx = g[G_DX, col]
    dy = g[G_DY, col]
    s, t = segment_closest_unbranched(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y)
    Fx, Fy, ti, tj, _ = closest_terms(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y, s, t, Dij, dx, dy,
                                      True)
    terms[0, col] = Fx
    terms[1, col] = Fy
    terms[2, col] = ti
    terms[3, col] = tj


@njit(inline="always", **JIT)
def pair_sum(c0, c1, terms, pslot, k):
    """pslot[k]: the sums of terms[:4, c0:c1] in order, the torque on j with its sign.

    terms needs PAIR_SUM_FIXED - 1 columns past the last arm pair: they are read (whatever they
    hold, even non-finite) and replaced by +0.0, which leaves a sum that starts at +0.0 as it is.
    """
    fx = 0.0
    fy = 0.0
    ti = 0.0
    tj = 0.0
    if c1 - c0 <= PAIR_SUM_FIXED:
        for c in range(c0, c0 + PAIR_SUM_FIXED):
            inside = c < c1
            x = terms[0, c]
            y = terms[1, c]
            u = terms[2, c]
            v = terms[3, c]
            fx += x if inside else 0.0
            fy += y if inside else 0.0
            ti += u if inside else 0.0
            tj -= v if inside else 0.0
    else:
        for c in range(c0, c1):
            fx += terms[0, c]
            fy += terms[1, c]
            ti += terms[2, c]
            tj -= terms[3, c]
    pslot[k, 0] = fx
    pslot[k, 1] = fy
    pslot[k, 2] = ti
    pslot[k, 3] = tj


@njit(inline="always", **JIT)
def disk_interaction(i, j, pos, pdata, L, offset, pslot, k):
    """pair_interaction for two point-like arms at the centres (KIND_DISK; no extras)."""
    dx, dy = minimum_image_near(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], L, 0.5 * L, offset)
    fx = 0.0
    fy = 0.0
    ti = 0.0
    tj = 0.0
    Dij = 0.5 * (pdata[i, P_D] + pdata[j, P_D])
    r2 = dx * dx + dy * dy
    if r2 < Dij * Dij:
        inv_D = 1.0 / Dij
        r = np.sqrt(r2)
        # the closest points are the centres: p_i = 0, q_j = (dx, dy)
        nx, ny = contact_normal(-dx, -dy, r, dx, dy)
        overlap = 1.0 - r * inv_D
        fmag = inv_D * overlap
        Fx = fmag * nx
        Fy = fmag * ny
        cx = 0.5 * dx
        cy = 0.5 * dy
        fx += Fx
        fy += Fy
        ti += cx * Fy - cy * Fx
        tj -= (cx - dx) * Fy - (cy - dy) * Fx
    pslot[k, 0] = fx
    pslot[k, 1] = fy
    pslot[k, 2] = ti
    pslot[k, 3] = tj


# The branched kernels' work items are calls from their parallel loop, not inlined into it:
# numba's parfor passes then see a small loop body instead of the whole contact arithmetic,
# 9-12 s off the cold compile (two alternated pairs of cold runs). A call per work item cost
# 3-5 % of a force evaluation at N = 512 (1 thread, three alternated pairs), a call per
# ITEMS_PER_CALL items nothing measurable, while N = 512 still has ~10 calls to share
# between threads. The same for pair_extras' loop gained nothing clear (four pairs), so that
# loop stays as it was.
ITEMS_PER_CALL = 4


@njit(**JIT)
def branched_item(blk, b1, pos, world, pdata, lists, L, offset, pslot, kind):
    """Work items blk:b1 of the branched kernels (general, disk): their pairs, one at a time."""
    nbr_start, nbr_j, arm_start, arm_ab, blk_k, blk_i = (lists.nbr_start, lists.nbr_j,
                                                          lists.arm_start, lists.arm_ab,
                                                          lists.blk_k, lists.blk_i)
    i = blk_i[blk]
    for k in range(blk_k[blk], blk_k[b1]):
        while k >= nbr_start[i + 1]:
            i += 1
        j = nbr_j[k]
        if kind == KIND_DISK:
            disk_interaction(i, j, pos, pdata, L, offset, pslot, k)
        else:
            pair_interaction(i, j, pos, world, pdata, L, offset, arm_start, arm_ab,
                             pslot, pslot, k, False)


@njit(inline="always", **JIT)
def unbranched_item(blk, pos, world, pdata, lists, L, offset, pslot, g, terms):
    """Work item blk of KIND_LARGE, in four passes over its arm pairs: gather them into g,
    their terms with SIMD arithmetic into terms, the rare degenerate or crossing ones again
    with branches, then the pairs' sums. g (N_GATHER, rows), terms (N_TERMS, rows): scratch
    of unbranched_rows(A) columns."""
    nbr_j, arm_start, arm_ab, blk_k, arm_k, pair_i = (lists.nbr_j, lists.arm_start,
                                                      lists.arm_ab, lists.blk_k, lists.arm_k,
                                                      lists.pair_i)
    k0 = blk_k[blk]
    k1 = blk_k[blk + 1]
    c0 = arm_start[k0]
    m = arm_start[k1] - c0
    for col in range(m):
        arm_gather(c0 + col, col, pos, world, pdata, L, offset, arm_ab, arm_k, pair_i, nbr_j, g)
    arm_terms(g, m, terms)
    for col in range(m):
        if terms[4, col] == 0.0:
            arm_terms_exact(g, col, terms)
    for k in range(k0, k1):
        pair_sum(arm_start[k] - c0, arm_start[k + 1] - c0, terms, pslot, k)


@njit(**PJIT)
def _pair_forces_branched(pos, world, pdata, lists, L, offset, pslot, kind):
    n_items = n_blocks(lists.arm_start[lists.nbr_start[pos.shape[0]]])
    for c in prange((n_items + ITEMS_PER_CALL - 1) // ITEMS_PER_CALL):
        # np.int64: one compiled copy of the items (neighbours._scan)
        b0 = np.int64(c) * ITEMS_PER_CALL
        branched_item(b0, min(b0 + ITEMS_PER_CALL, n_items), pos, world, pdata, lists, L, offset,
                      pslot, kind)


@njit(**PJIT)
def _pair_forces_unbranched(pos, world, pdata, lists, L, offset, pslot):
    rows = unbranched_rows(world.shape[1])
    for blk in prange(n_blocks(lists.arm_start[lists.nbr_start[pos.shape[0]]])):
        # allocated once per thread: numba hoists the allocations out of the parallel loop
        g = np.empty((N_GATHER, rows))
        terms = np.empty((N_TERMS, rows))
        unbranched_item(blk, pos, world, pdata, lists, L, offset, pslot, g, terms)


def pair_forces(pos, world, pdata, lists, L, offset, pslot, kind):
    """Forces and torques of every pair of the half neighbour list into its slot (the step loop).

    pos (N, 3), world (N, A, 4) [D]: the state and its arms; lists as in neighbours. kind: a
    KIND_* flag from pair_kind; the branched kernels (general, disk) call theirs with literal
    flags, so no flag is tested inside the arm loop (measured 1.12x on the general kernel
    against testing a run-time extras flag there); the unbranched kernel has a parallel loop
    of its own, so that the general kernel's code stays as it was.

    Called from Python, kind selects at run time. In compiled code (the overload below) the
    large-system kernel is chosen when the caller is compiled, and only if kind is the
    constant KIND_LARGE, by its global name (dynamics.advance_large; numba types an attribute
    contacts.KIND_LARGE as a plain integer): code that never runs the kernel never compiles
    it, ~7 s of a cold start. A run-time kind takes the branched kernels, which refuse
    KIND_LARGE rather than run it as the general kernel.
    """
    if kind == KIND_LARGE:
        _pair_forces_unbranched(pos, world, pdata, lists, L, offset, pslot)
    else:
        _pair_forces_branched(pos, world, pdata, lists, L, offset, pslot, kind)


@overload(pair_forces, jit_options=JIT, prefer_literal=True)
def _pair_forces_compiled(pos, world, pdata, lists, L, offset, pslot, kind):
    if isinstance(kind, types.IntegerLiteral) and kind.literal_value == KIND_LARGE:
        def large(pos, world, pdata, lists, L, offset, pslot, kind):
            _pair_forces_unbranched(pos, world, pdata, lists, L, offset, pslot)
        return large

    def branched(pos, world, pdata, lists, L, offset, pslot, kind):
        if kind == KIND_LARGE:
            raise ValueError("pair_forces: KIND_LARGE in compiled code must be a constant")
        _pair_forces_branched(pos, world, pdata, lists, L, offset, pslot, kind)
    return branched


@njit(**PJIT)
def pair_extras(pos, world, pdata, lists, L, offset, pslot, pext):
    """pair_forces plus, per slot, energy, stress and contact counts into pext (sampled steps)."""
    nbr_start, nbr_j, arm_start, arm_ab, blk_k, blk_i = (lists.nbr_start, lists.nbr_j,
                                                          lists.arm_start, lists.arm_ab,
                                                          lists.blk_k, lists.blk_i)
    for blk in prange(n_blocks(arm_start[nbr_start[pos.shape[0]]])):
        i = blk_i[blk]
        for k in range(blk_k[blk], blk_k[blk + 1]):
            while k >= nbr_start[i + 1]:
                i += 1
            pair_interaction(i, nbr_j[k], pos, world, pdata, L, offset, arm_start, arm_ab,
                             pslot, pext, k, True)


@njit(inline="always", **JIT)
def gather(i, pslot, nbr_start, rev_start, rev_k):
    """Eq. (2)-(3): total elastic force and torque on i, summed in a fixed order."""
    fx = 0.0
    fy = 0.0
    tau = 0.0
    for k in range(nbr_start[i], nbr_start[i + 1]):
        fx += pslot[k, 0]
        fy += pslot[k, 1]
        tau += pslot[k, 2]
    for q in range(rev_start[i], rev_start[i + 1]):
        k = rev_k[q]
        fx -= pslot[k, 0]
        fy -= pslot[k, 1]
        tau += pslot[k, 3]
    return fx, fy, tau


@njit(**PJIT)
def update_world(pos, body, n_arms, world, trig):
    """World-frame arms of every particle from its angle; trig (N, >=2) gets cos, sin theta."""
    for i in prange(pos.shape[0]):
        orient(body[i], n_arms[i], pos[i, 2], trig[i], 0, world[i])


@njit(**JIT)
def gather_all(pslot, nbr_start, rev_start, rev_k, out):
    """out (N, 3): F_x, F_y, tau on every particle."""
    for i in range(out.shape[0]):
        fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
        out[i, 0] = fx
        out[i, 1] = fy
        out[i, 2] = tau


@njit(**JIT)
def sum_extras(pext, n_pairs):
    """Totals over pair slots in list order: energy, L^2 P (xx, xy, yx, yy), contacts, side-to-side."""
    tot = np.zeros(N_EXT)
    for k in range(n_pairs):
        for c in range(N_EXT):
            tot[c] += pext[k, c]
    return tot


@njit(**JIT)
def contact_list(pos, world, body, pdata, n_arms, nbr_start, nbr_j, L, offset):
    """Every contacting arm pair, for analysis (serial; not on the hot path).

    Returns ints (M, 4): i, j, a, b and floats (M, 9): r, contact point relative to r_i (x, y),
    normal into i (x, y), force on i (x, y), separation r_j - r_i (x, y); and side (M,) bool.
    """
    n = pos.shape[0]
    cap = 16
    ints = np.empty((cap, 4), np.int64)
    flts = np.empty((cap, 9))
    side = np.empty(cap, np.bool_)
    m = 0
    for i in range(n):
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr_j[k]
            dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], L, offset)
            Rs = pdata[i, P_R] + pdata[j, P_R]
            if dx * dx + dy * dy >= Rs * Rs:
                continue
            Dij = 0.5 * (pdata[i, P_D] + pdata[j, P_D])
            for a in range(n_arms[i]):
                ax, ay, hax, hay = world[i, a, 0], world[i, a, 1], world[i, a, 2], world[i, a, 3]
                for b in range(n_arms[j]):
                    bx = dx + world[j, b, 0]
                    by = dy + world[j, b, 1]
                    hbx = world[j, b, 2]
                    hby = world[j, b, 3]
                    pix, piy, qjx, qjy, s, t, br = arm_pair(ax, ay, hax, hay, bx, by, hbx, hby)
                    ex = pix - qjx
                    ey = piy - qjy
                    r = np.sqrt(ex * ex + ey * ey)
                    if r >= Dij:
                        continue
                    nx, ny = contact_normal(ex, ey, r, dx, dy)
                    fmag = (1.0 - r / Dij) / Dij
                    if m == cap:
                        cap *= 2
                        ints2 = np.empty((cap, 4), np.int64)
                        flts2 = np.empty((cap, 9))
                        side2 = np.empty(cap, np.bool_)
                        ints2[:m] = ints[:m]
                        flts2[:m] = flts[:m]
                        side2[:m] = side[:m]
                        ints, flts, side = ints2, flts2, side2
                    ints[m, 0] = i
                    ints[m, 1] = j
                    ints[m, 2] = a
                    ints[m, 3] = b
                    flts[m, 0] = r
                    flts[m, 1] = 0.5 * (pix + qjx)
                    flts[m, 2] = 0.5 * (piy + qjy)
                    flts[m, 3] = nx
                    flts[m, 4] = ny
                    flts[m, 5] = fmag * nx
                    flts[m, 6] = fmag * ny
                    flts[m, 7] = dx
                    flts[m, 8] = dy
                    side[m] = side_to_side(ax - hax, ay - hay, 2.0 * hax, 2.0 * hay,
                                           bx - hbx, by - hby, 2.0 * hbx, 2.0 * hby, Dij)
                    m += 1
    return ints[:m].copy(), flts[:m].copy(), side[:m].copy()
