"""half Verlet lists of particle pairs and of their arm pairs, built from a Lees-Edwards cell
list in O(N).

Two stages. A cell list finds the pairs (i < j) whose bounding circles (radius R_i, centred on
the centre of mass) come within the skin of each other; of those, a pair is listed when one of
its arm pairs (a of i, b of j) has spines closer than D_ij + skin, and those arm pairs are listed
with it. The force loop then visits only arm pairs that can touch before the next build, with no
culling tests of its own: in a dense cross packing (beta = 0.5, phi = 0.75) 43 % of the
bounding-circle pairs are listed, and 2005 arm pairs instead of the 8400 that the bounding
circles let through (skin 0.2 D). The lists stay valid as long as no arm point has closed its
gap by the skin, translation and rotation counted: see `needs_rebuild`.

Rows are sorted by j, arm pairs of a pair by (a, b), and the reverse index by i. Force sums then
run over touching arm pairs in a canonical order, and listed pairs that do not touch add exact
zeros: results do not depend on when the lists were built or on the skin, only on the state
(which is what makes resume bit-exact).

    nbr_start (N+1,), nbr_j (cap,)     pairs i < j: the j of row i at nbr_start[i]:nbr_start[i+1]
    rev_start (N+1,), rev_k (cap,)     for each j, the slots k with nbr_j[k] == j, in increasing i
    arm_start (cap+1,), arm_ab (capa,)  arm pairs of slot k at arm_start[k]:arm_start[k+1], each
                                       a << ARM_BITS | b
    blk_k (capb,), blk_i (capb-1,)     work item b of the pair kernels (ARM_BLOCK): slots
                                       blk_k[b]:blk_k[b+1], the first of them in row blk_i[b]
    arm_k (capa,), pair_i (cap,)       the slot k of arm pair c, the row i of slot k

Capacities are fixed by the caller; a build that does not fit returns the counts it needs and
writes nothing, and the caller grows the buffers and retries.
"""

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .box import minimum_image_near, sheared_row
from .geometry import SAT_MARGIN, arm_pair, arms_apart
from .jit import JIT, PJIT
from .layout import ARM_BITS, ARM_BLOCK, block_capacity

# Work items of ARM_BLOCK arm pairs (kernels.layout). Rows of the half list hold j > i, so
# their lengths fall with i: a static prange over rows gave thread 0 ~3/4 of the pairs. Work
# items of a fixed number of arm pairs (the unit of work; pairs hold 1 to 4 of them in a cross
# packing) balance the load; a pair belongs to the item in which its first arm pair falls. The
# items are tabulated with the lists (blk_k, blk_i), so that a kernel finds its slots without
# a binary search over the whole list (~10 % of a force evaluation at N = 65536), and the
# partition depends only on the lists, never on the thread count.



class NeighbourLists(NamedTuple):
    """The lists of one build (int64 arrays; module docstring), N particles, capacities cap
    (pairs), capa (arm pairs), capb (work items)."""

    nbr_start: np.ndarray   # (N+1,)
    nbr_j: np.ndarray       # (cap,)
    rev_start: np.ndarray   # (N+1,)
    rev_k: np.ndarray       # (cap,)
    arm_start: np.ndarray   # (cap+1,)
    arm_ab: np.ndarray      # (capa,)
    blk_k: np.ndarray       # (capb,)
    blk_i: np.ndarray       # (capb-1,)
    arm_k: np.ndarray       # (capa,)
    pair_i: np.ndarray      # (cap,)


def make_lists(N, capacity, arm_capacity):
    """Empty NeighbourLists for N particles with room for `capacity` pairs and
    `arm_capacity` arm pairs."""
    n_blk = block_capacity(arm_capacity)
    return NeighbourLists(np.zeros(N + 1, np.int64), np.zeros(capacity, np.int64),
                          np.zeros(N + 1, np.int64), np.zeros(capacity, np.int64),
                          np.zeros(capacity + 1, np.int64), np.zeros(arm_capacity, np.int64),
                          np.zeros(n_blk, np.int64), np.zeros(n_blk - 1, np.int64),
                          np.zeros(arm_capacity, np.int64), np.zeros(capacity, np.int64))


@njit(inline="always", **JIT)
def _cell_index(x, w, nc):
    # clamped both ways: a position is in [0, L) by construction, but never index out of range
    c = int(x / w) if x > 0.0 else 0
    if c >= nc:
        c = nc - 1
    return c


@njit(**JIT)
def _bin(pos, L, nc):
    """Counting sort of particles into nc x nc cells: (cell_start (nc^2 + 1,), members (N,))."""
    n = pos.shape[0]
    w = L / nc
    cell = np.empty(n, np.int64)
    counts = np.zeros(nc * nc + 1, np.int64)
    for i in range(n):
        c = _cell_index(pos[i, 0], w, nc) + nc * _cell_index(pos[i, 1], w, nc)
        cell[i] = c
        counts[c + 1] += 1
    for c in range(nc * nc):
        counts[c + 1] += counts[c]
    fill = counts[:-1].copy()
    members = np.empty(n, np.int64)
    for i in range(n):
        members[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return counts, members


@njit(inline="always", **JIT)
def _is_pair(i, j, pos, R, skin, L, offset):
    # positions are wrapped: the comparing image, not the dividing one (same image for any
    # pair within reach)
    dx, dy = minimum_image_near(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], L, 0.5 * L, offset)
    cut = R[i] + R[j] + skin
    return dx * dx + dy * dy < cut * cut


# _scan and _arm_pairs are called twice each per build (count, then fill) and are not inlined:
# a build is rare (well under 1 % of steps), and one compiled copy of each instead of two
# keeps the cold compile within its budget. Their callers pass np.int64(...) for a loop index
# and for constants, so that the calls compile once: numba types a prange index as int64 in
# the host function and as uint64 in the parallel body, and a constant as a literal, each
# another compiled copy (dynamics.ensure_list).
@njit(**JIT)
def _scan(i, pos, R, skin, L, offset, nc, cell_start, members, out, base):
    """Visit the partners j > i of i; write them at out[base:] when out is not None-like (size 0)."""
    count = 0
    if nc < 3:
        for j in range(i + 1, pos.shape[0]):
            if _is_pair(i, j, pos, R, skin, L, offset):
                if out.shape[0] > 0:
                    out[base + count] = j
                count += 1
        return count
    w = L / nc
    cy = _cell_index(pos[i, 1], w, nc)
    for dcy in range(-1, 2):
        ncy, xs = sheared_row(cy, dcy, pos[i, 0], nc, L, offset)
        cx = _cell_index(xs, w, nc)
        for dcx in range(-1, 2):
            ncx = cx + dcx
            if ncx < 0:
                ncx += nc
            elif ncx >= nc:
                ncx -= nc
            c = ncx + nc * ncy
            for q in range(cell_start[c], cell_start[c + 1]):
                j = members[q]
                if j > i and _is_pair(i, j, pos, R, skin, L, offset):
                    if out.shape[0] > 0:
                        out[base + count] = j
                    count += 1
    return count


@njit(**PJIT)
def _circle_pairs(pos, R, skin, L, offset):
    """Pairs i < j whose bounding circles come within skin: (start (N+1,), j (M,)), rows sorted."""
    n = pos.shape[0]
    r_list = 2.0 * R.max() + skin
    nc = int(L / r_list)
    if nc >= 3:
        cell_start, members = _bin(pos, L, nc)
    else:
        cell_start = np.zeros(1, np.int64)
        members = np.zeros(1, np.int64)
    counts = np.empty(n, np.int64)
    empty = np.empty(0, np.int64)
    for i in prange(n):
        counts[i] = _scan(np.int64(i), pos, R, skin, L, offset, nc, cell_start, members, empty,
                          np.int64(0))
    start = np.empty(n + 1, np.int64)
    start[0] = 0
    for i in range(n):
        start[i + 1] = start[i] + counts[i]
    nbr = np.empty(start[n], np.int64)
    for i in prange(n):
        b = start[i]
        _scan(np.int64(i), pos, R, skin, L, offset, nc, cell_start, members, nbr, b)
        # insertion sort of the (short) row: canonical summation order
        for u in range(b + 1, start[i + 1]):
            v = nbr[u]
            w = u - 1
            while w >= b and nbr[w] > v:
                nbr[w + 1] = nbr[w]
                w -= 1
            nbr[w + 1] = v
    return start, nbr


@njit(**JIT)
def _arm_pairs(i, j, pos, world, body, n_arms, D, skin, L, offset, out, base):
    """Arm pairs (a, b) of i and j whose spines are closer than D_ij + skin, in (a, b) order.

    Writes them at out[base:] unless out has size 0; returns their number and, when
    A^2 <= MASK_BITS (A = world.shape[1]), the mask with bit a A + b set for each of them
    (_unmask). The cut is widened by SAT_MARGIN, so that an arm pair at the cut is kept,
    never lost to round-off.
    """
    dx, dy = minimum_image_near(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], L, 0.5 * L, offset)
    cut = 0.5 * (D[i] + D[j]) + skin
    lim = cut * (1.0 + SAT_MARGIN)
    count = 0
    mask = np.uint64(0)
    A = world.shape[1]
    for a in range(n_arms[i]):
        ax = world[i, a, 0]
        ay = world[i, a, 1]
        hax = world[i, a, 2]
        hay = world[i, a, 3]
        ra = body[i, a, 4]
        for b in range(n_arms[j]):
            bx = dx + world[j, b, 0]
            by = dy + world[j, b, 1]
            hbx = world[j, b, 2]
            hby = world[j, b, 3]
            rb = body[j, b, 4]
            mx = bx - ax
            my = by - ay
            reach = ra + rb + lim
            if mx * mx + my * my >= reach * reach:
                continue
            if arms_apart(mx, my, hax, hay, ra, hbx, hby, rb, cut):
                continue
            pix, piy, qjx, qjy, _s, _t, _br = arm_pair(ax, ay, hax, hay, bx, by, hbx, hby)
            ex = pix - qjx
            ey = piy - qjy
            if ex * ex + ey * ey >= lim * lim:
                continue
            if out.shape[0] > 0:
                out[base + count] = (a << ARM_BITS) | b
            if A * A <= MASK_BITS:
                mask |= np.uint64(1) << np.uint64(a * A + b)
            count += 1
    return count, mask


# The list build finds each candidate pair's arm pairs twice: to count them (where the pair's
# arm pairs go depends on every earlier pair's count), then to write them. For particles of up
# to 8 arms the first pass keeps them as a bit mask per candidate pair (8 B), and the second
# decodes it instead of repeating the geometry (~0.35 of a 1.3 us build per particle).
MASK_BITS = 64


@njit(inline="always", **JIT)
def _unmask(mask, n_a, n_b, A, out, base):
    """Write the arm pairs of an _arm_pairs mask at out[base:], in (a, b) order."""
    c = base
    for a in range(n_a):
        for b in range(n_b):
            if (mask >> np.uint64(a * A + b)) & np.uint64(1):
                out[c] = (a << ARM_BITS) | b
                c += 1


@njit(inline="always", **JIT)
def n_blocks(n_arm_pairs):
    """Work items of the pair kernels for n_arm_pairs listed arm pairs."""
    return (n_arm_pairs + ARM_BLOCK - 1) // ARM_BLOCK


@njit(**JIT)
def _work_items(n, arm_start, nbr_start, total, n_blk, blk_k, blk_i):
    """The work items of lists built for n particles (module docstring): item b starts at the
    first slot whose first arm pair is at or beyond b ARM_BLOCK, in row blk_i[b];
    blk_k[n_blk] = total, the number of listed pairs."""
    k = 0
    i = 0
    for b in range(n_blk):
        while k < total and arm_start[k] < b * ARM_BLOCK:
            k += 1
        while i < n and k >= nbr_start[i + 1]:
            i += 1
        blk_k[b] = k
        blk_i[b] = i
    blk_k[n_blk] = total


@njit(**JIT)
def _reverse_index(n, nbr_start, nbr_j, total, rev_start, rev_k):
    """The reverse index of lists built for n particles, total listed pairs: for each j, the
    slots k with nbr_j[k] == j at rev_k[rev_start[j]:rev_start[j + 1]], in increasing i."""
    for i in range(n + 1):
        rev_start[i] = 0
    for k in range(total):
        rev_start[nbr_j[k] + 1] += 1
    for i in range(n):
        rev_start[i + 1] += rev_start[i]
    fill = rev_start[:-1].copy()
    for i in range(n):
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr_j[k]
            rev_k[fill[j]] = k
            fill[j] += 1


@njit(**PJIT)
def build(pos, world, body, n_arms, D, R, skin, L, offset, lists):
    """Build the pair and arm-pair lists (module docstring) into lists, in place.

    pos (N, >=2) [D] wrapped into the box; world (N, A, 4) [D] its arms (arms.arm_world);
    body (N, A, 5) [D]; n_arms (N,); D (N,) [D] widths; R (N,) [D] bounding radii;
    lists: a NeighbourLists. Returns (pairs, arm pairs, fits): when fits is False, the counts exceed the
    capacities (len(nbr_j), len(arm_ab); blk_k, blk_i sized by block_capacity; arm_k and pair_i
    as arm_ab and nbr_j) and nothing was written.
    """
    nbr_start, nbr_j, rev_start, rev_k, arm_start, arm_ab, blk_k, blk_i, arm_k, pair_i = lists
    n = pos.shape[0]
    c_start, c_j = _circle_pairs(pos, R, skin, L, offset)
    m = c_start[n]
    A = world.shape[1]
    masked = A * A <= MASK_BITS
    c_arms = np.empty(m, np.int64)
    c_mask = np.empty(m if masked else 0, np.uint64)
    empty = np.empty(0, np.int64)
    for i in prange(n):
        for q in range(c_start[i], c_start[i + 1]):
            count, mask = _arm_pairs(np.int64(i), c_j[q], pos, world, body, n_arms, D, skin, L,
                                     offset, empty, np.int64(0))
            c_arms[q] = count
            if masked:
                c_mask[q] = mask
    total = 0
    total_arms = 0
    for q in range(m):
        if c_arms[q] > 0:
            total += 1
            total_arms += c_arms[q]
    n_blk = n_blocks(total_arms)
    if total > nbr_j.shape[0] or total + 1 > arm_start.shape[0] or \
            total_arms > arm_ab.shape[0] or n_blk + 1 > blk_k.shape[0]:
        return total, total_arms, False
    # compaction in list order: slot k of each listed pair and where its arm pairs go
    slot = np.empty(m, np.int64)
    k = 0
    arm_start[0] = 0
    nbr_start[0] = 0
    for i in range(n):
        for q in range(c_start[i], c_start[i + 1]):
            if c_arms[q] > 0:
                slot[q] = k
                nbr_j[k] = c_j[q]
                arm_start[k + 1] = arm_start[k] + c_arms[q]
                k += 1
        nbr_start[i + 1] = k
    for i in prange(n):
        for q in range(c_start[i], c_start[i + 1]):
            if c_arms[q] > 0:
                if masked:
                    _unmask(c_mask[q], n_arms[i], n_arms[c_j[q]], A, arm_ab,
                            arm_start[slot[q]])
                else:
                    _arm_pairs(np.int64(i), c_j[q], pos, world, body, n_arms, D, skin, L,
                               offset, arm_ab, arm_start[slot[q]])
        for k in range(nbr_start[i], nbr_start[i + 1]):
            pair_i[k] = i
            for c in range(arm_start[k], arm_start[k + 1]):
                arm_k[c] = k
    _work_items(np.int64(n), arm_start, nbr_start, np.int64(total), np.int64(n_blk), blk_k, blk_i)
    _reverse_index(np.int64(n), nbr_start, nbr_j, np.int64(total), rev_start, rev_k)
    return total, total_arms, True


@njit(inline="always", **JIT)
def needs_rebuild(max_w2, max_dw2, strain_since, R_max, skin):
    """Can any arm pair have closed its gap by the skin since the lists were built?

    Particle i's motion since the build, relative to the host flow, is its non-affine
    displacement u_i plus its rotation phi_i; no point of its spines has moved by more than
    w_i = |u_i| + rho_i |phi_i| (a chord is shorter than its arc; rho_i = R_i - D_i/2, the
    largest distance of a spine point from the centre). max_w2 is the largest w_i^2. A pair's
    separation changes by that on both sides plus the affine part gamma_dot dt (y_j - y_i) per
    step; while the pair is within contact reach, |y_j - y_i| stays below 2 R_max + 2 max w.
    So a gap between arm points can close by at most
        2 max w + strain_since (2 R_max + 4 max w),
    whatever the Lees-Edwards offset did (the image of a particle moves with the host flow too).
    The caller looks one step ahead: max_dw2 is the largest squared w of the last step alone,
    added to max w as the bound on where the next step (and its predictor) can go, and
    strain_since already counts the coming step.
    """
    wmax = np.sqrt(max_w2) + 2.0 * np.sqrt(max_dw2)
    return 2.0 * wmax + strain_since * (2.0 * R_max + 4.0 * wmax) >= skin
