"""pair histograms of snapshots in strips along a director (analysis.correlations uses them).

pos (N, 3) [D, D, rad] in the Lees-Edwards box of side L, offset [D]; all pairs, O(N^2).
"""

import numpy as np
from numba import njit

from .box import minimum_image
from .jit import JIT

# rows of the strip histograms: |x'| < ... and |y'| < width, |y'| ... and |x'| < width, |r|
ROW_X, ROW_Y, ROW_R = 0, 1, 2


@njit(inline="always", **JIT)
def add_pair(counts, cos_sums, row, k, ms, dth):
    """Add the ordered pairs i->j and j->i to bin k of a row (nothing if k < 0)."""
    if k >= 0:
        counts[row, k] += 2.0
        for q in range(ms.shape[0]):
            cos_sums[q, row, k] += 2.0 * np.cos(ms[q] * dth)


@njit(**JIT)
def strip_pairs(pos, L, offset, cth, sth, dr, width, ms, counts, cos_sums):
    """Accumulate one frame over all pairs i < j (each adds 2: the ordered pairs i->j, j->i).

    counts: (3, nbins) ordered pairs with |x'| in bin k and |y'| < width (row 0), |y'| in bin
    k and |x'| < width (row 1), |r| in bin k (row 2); cos_sums: (K, 3, nbins) the sums of
    cos(ms[q] (theta_j - theta_i)) over the same pairs. (x', y') = R(-theta_ref) (r_j - r_i).
    """
    n = pos.shape[0]
    nb = counts.shape[1]
    r_top = nb * dr
    for i in range(n - 1):
        for j in range(i + 1, n):
            dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], L, offset)
            xp = abs(cth * dx + sth * dy)
            yp = abs(-sth * dx + cth * dy)
            r = np.sqrt(dx * dx + dy * dy)
            kx = -1
            ky = -1
            kr = -1
            if yp < width and xp < r_top:
                kx = min(int(xp / dr), nb - 1)
            if xp < width and yp < r_top:
                ky = min(int(yp / dr), nb - 1)
            if r < r_top:
                kr = min(int(r / dr), nb - 1)
            if kx < 0 and ky < 0 and kr < 0:
                continue
            dth = pos[j, 2] - pos[i, 2]
            add_pair(counts, cos_sums, ROW_X, kx, ms, dth)
            add_pair(counts, cos_sums, ROW_Y, ky, ms, dth)
            add_pair(counts, cos_sums, ROW_R, kr, ms, dth)
