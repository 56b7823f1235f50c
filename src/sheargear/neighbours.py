"""half Verlet lists of particle pairs, built from a Lees-Edwards cell list in O(N).

A pair (i < j) is listed when the bounding circles of the two particles (radius R_i, centred on
the centre of mass, so unchanged by rotation) come within the skin of each other. Arm-level
culling happens at force time on current positions, so the list stays valid as long as no pair
has closed its gap by the skin: see `needs_rebuild`.

Rows are sorted by j and the reverse index by i. Force sums then run over touching pairs in a
canonical order, and pairs that do not touch add exact zeros: results do not depend on when the
list was rebuilt or on the skin, only on the state (which is what makes resume bit-exact).

Capacity is fixed by the caller; a build that does not fit returns the count it needs and
writes nothing, and the caller grows the buffers and retries.
"""

import numpy as np
from numba import njit, prange

from ._jit import JIT, PJIT
from .box import minimum_image, sheared_row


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
    dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], L, offset)
    cut = R[i] + R[j] + skin
    return dx * dx + dy * dy < cut * cut


@njit(inline="always", **JIT)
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
def build(pos, R, skin, L, offset, nbr_start, nbr_j, rev_start, rev_k):
    """Build the half list into nbr_start (N+1,), nbr_j (cap,) and its reverse index.

    pos (N, >=2) [D] wrapped into the box; R (N,) [D] bounding radii. Returns the number of
    pairs, or minus that number when it exceeds the capacity len(nbr_j) (nothing written).
    """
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
        counts[i] = _scan(i, pos, R, skin, L, offset, nc, cell_start, members, empty, 0)
    total = 0
    for i in range(n):
        total += counts[i]
    if total > nbr_j.shape[0]:
        return -total
    nbr_start[0] = 0
    for i in range(n):
        nbr_start[i + 1] = nbr_start[i] + counts[i]
    for i in prange(n):
        b = nbr_start[i]
        _scan(i, pos, R, skin, L, offset, nc, cell_start, members, nbr_j, b)
        # insertion sort of the (short) row: canonical summation order
        for u in range(b + 1, nbr_start[i + 1]):
            v = nbr_j[u]
            w = u - 1
            while w >= b and nbr_j[w] > v:
                nbr_j[w + 1] = nbr_j[w]
                w -= 1
            nbr_j[w + 1] = v
    # reverse index: for each j, the slots k with nbr_j[k] == j, in increasing i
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
    return total


@njit(**JIT)
def brute_force_pairs(pos, R, skin, L, offset):
    """All pairs i < j within the list cut, by O(N^2) search: the reference for tests."""
    n = pos.shape[0]
    out = []
    for i in range(n):
        for j in range(i + 1, n):
            if _is_pair(i, j, pos, R, skin, L, offset):
                out.append((i, j))
    return out


@njit(inline="always", **JIT)
def needs_rebuild(max_u2, max_du2, strain_since, R_max, skin):
    """Can any pair have closed its gap by the skin since the list was built?

    u_i is particle i's displacement relative to the host flow (non-affine part) accumulated
    since the build. A pair's separation changes by u_j - u_i plus the affine part
    gamma_dot dt (y_j - y_i) per step; while the pair is within contact reach, |y_j - y_i|
    stays below 2 R_max + 2 max|u|. So the gap can close by at most
        2 max|u| + strain_since (2 R_max + 4 max|u|),
    whatever the Lees-Edwards offset did (the image of a particle moves with the host flow too).
    Rotation does not enter: bounding circles are centred on the centre of mass. The caller
    looks one step ahead: max_du2 is the largest squared non-affine displacement of the last
    step, added to max|u| as the bound on where the next step (and its predictor) can go, and
    strain_since already counts the coming step.
    """
    umax = np.sqrt(max_u2) + 2.0 * np.sqrt(max_du2)
    return 2.0 * umax + strain_since * (2.0 * R_max + 4.0 * umax) >= skin
