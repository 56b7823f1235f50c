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

from .box import minimum_image
from .geometry import arm_pair
from .jit import JIT, PJIT
from .layout import (
    KIND_DISK,
    KIND_GENERAL,
    KIND_LARGE,
    LARGE_N,
    N_EXT,
    P_D,
    P_R,
    PAIR_KERNELS,
)
from .neighbours import n_blocks
from .pair import contact_normal, disk_interaction, pair_interaction, side_to_side
from .unbranched import pair_forces_unbranched


class Slots(NamedTuple):
    """Per-pair results, one row per slot of the half neighbour list (module docstring)."""

    pslot: np.ndarray   # (cap, N_SLOT) forces and torques of the step loop
    pext: np.ndarray    # (cap, N_EXT) energy, stress and contact counts of a measurement


# Pair kernels, chosen once per system by `pair_kind` and passed down as an integer (a flag,
# not a closure over a dispatcher: one compiled kernel, a stable cache key). The disk kernel
# gives the general kernel's forces to round-off, in one division per contact, and no torques
# (pair.disk_pair; tests/test_specialisations.py, tests/test_disks.py). Large systems take the
# unbranched kernel (kernels.unbranched): the branch predictor learns the general kernel's
# outcomes by heart only up to ~2000 particles; the crossover LARGE_N and the specialisations
# that were not worth a compiled copy of their own are measured in docs/performance.md.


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


# The branched kernels' work items are calls from their parallel loop, not inlined into it:
# numba's parfor passes then see a small loop body instead of the whole contact arithmetic,
# 9-12 s off the cold compile (two alternated pairs of cold runs). A call per work item cost
# 3-5 % of a force evaluation at N = 512 (1 thread, three alternated pairs), a call per
# ITEMS_PER_CALL items nothing measurable, while N = 512 still has ~10 calls to share
# between threads. The same for pair_extras' loop gained nothing clear (four pairs), so that
# loop keeps pair_interaction inlined in its body.
ITEMS_PER_CALL = 4


@njit(**JIT)
def branched_item(blk, b1, pos, world, pdata, lists, L, offset, pslot, kind):
    """Work items blk:b1 of the branched kernels (general, disk): their pairs, one at a time."""
    nbr_start, nbr_j, arm_start, arm_ab, blk_k, blk_i = (lists.nbr_start, lists.nbr_j,
                                                          lists.arm_start, lists.arm_ab,
                                                          lists.blk_k, lists.blk_i)
    i = blk_i[blk]
    if kind == KIND_DISK:
        # row by row: the row's particle read once, no test of the row's end per pair
        # (1.13x on the disk kernel, N = 1024 at phi = 0.80, 1 thread)
        k = blk_k[blk]
        k_end = blk_k[b1]
        while k < k_end:
            row_end = min(nbr_start[i + 1], k_end)
            xi, yi, Di = pos[i, 0], pos[i, 1], pdata[i, P_D]
            for q in range(k, row_end):
                disk_interaction(xi, yi, Di, nbr_j[q], pos, pdata, L, offset, pslot, q)
            k = row_end
            i += 1
        return
    for k in range(blk_k[blk], blk_k[b1]):
        while k >= nbr_start[i + 1]:
            i += 1
        pair_interaction(i, nbr_j[k], pos, world, pdata, L, offset, arm_start, arm_ab,
                         pslot, pslot, k, False)


@njit(**PJIT)
def _pair_forces_branched(pos, world, pdata, lists, L, offset, pslot, kind):
    n_items = n_blocks(lists.arm_start[lists.nbr_start[pos.shape[0]]])
    for c in prange((n_items + ITEMS_PER_CALL - 1) // ITEMS_PER_CALL):
        # np.int64: one compiled copy of the items (neighbours._scan)
        b0 = np.int64(c) * ITEMS_PER_CALL
        branched_item(b0, min(b0 + ITEMS_PER_CALL, n_items), pos, world, pdata, lists, L, offset,
                      pslot, kind)


def pair_forces(pos, world, pdata, lists, L, offset, pslot, kind):
    """Forces and torques of every pair of the half neighbour list into its slot (the step loop).

    pos (N, 3), world (N, A, 4) [D]: the state and its arms; lists as in neighbours. kind: a
    KIND_* flag from pair_kind; the branched kernels (general, disk) call theirs with literal
    flags, so no flag is tested inside the arm loop (measured 1.12x on the general kernel
    against testing a run-time extras flag there); the unbranched kernel has a parallel loop
    of its own, so that no test of the kind enters the general kernel's loop.

    Called from Python, kind selects at run time. In compiled code (the overload below) the
    large-system kernel is chosen when the caller is compiled, and only if kind is the
    constant KIND_LARGE, by its global name (dynamics.advance_large; numba types an attribute
    contacts.KIND_LARGE as a plain integer): code that never runs the kernel never compiles
    it, ~7 s of a cold start. A run-time kind takes the branched kernels, which refuse
    KIND_LARGE rather than run it as the general kernel.
    """
    if kind == KIND_LARGE:
        pair_forces_unbranched(pos, world, pdata, lists, L, offset, pslot)
    else:
        _pair_forces_branched(pos, world, pdata, lists, L, offset, pslot, kind)


@overload(pair_forces, jit_options=JIT, prefer_literal=True)
def _pair_forces_compiled(pos, world, pdata, lists, L, offset, pslot, kind):
    if isinstance(kind, types.IntegerLiteral) and kind.literal_value == KIND_LARGE:
        def large(pos, world, pdata, lists, L, offset, pslot, kind):
            pair_forces_unbranched(pos, world, pdata, lists, L, offset, pslot)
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


@njit(**JIT)
def sum_extras(pext, n_pairs):
    """Totals over pair slots in list order: energy, L^2 P (xx, xy, yx, yy), contacts, side-to-side."""
    tot = np.zeros(N_EXT)
    for k in range(n_pairs):
        for c in range(N_EXT):
            tot[c] += pext[k, c]
    return tot


@njit(**JIT)
def contact_list(pos, world, pdata, n_arms, nbr_start, nbr_j, L, offset):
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
                    pix, piy, qjx, qjy, _, _, _ = arm_pair(ax, ay, hax, hay, bx, by, hbx, hby)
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
