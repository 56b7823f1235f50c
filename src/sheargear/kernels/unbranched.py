"""the pair kernel for large systems (KIND_LARGE): the work of every branch done with selects,
in passes over each work item of arm pairs, so that no outcome needs branch prediction
(docs/performance.md has the measurements that set LARGE_N).

Its forces equal the branched kernel's to round-off, not to the bit (another summation order
and closest-point arithmetic): the choice depends on N (or the config's pair_kernel), never
on the thread count, so runs stay bit-identical for any number of threads.
"""

import numpy as np
from numba import njit, prange

from .box import minimum_image_near
from .geometry import segment_closest_select, segment_closest_unbranched
from .jit import JIT, PJIT
from .layout import ARM_BITS, ARM_BLOCK, MAX_ARMS, P_D
from .neighbours import n_blocks
from .pair import R_MIN, contact_normal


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
def pair_forces_unbranched(pos, world, pdata, lists, L, offset, pslot):
    rows = unbranched_rows(world.shape[1])
    for blk in prange(n_blocks(lists.arm_start[lists.nbr_start[pos.shape[0]]])):
        # allocated once per thread: numba hoists the allocations out of the parallel loop
        g = np.empty((N_GATHER, rows))
        terms = np.empty((N_TERMS, rows))
        unbranched_item(blk, pos, world, pdata, lists, L, offset, pslot, g, terms)
