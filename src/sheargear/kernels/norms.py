"""the norms over particles of the per-particle local errors that the step controllers hold at tol.

err_i [D] is particle i's error estimate (its displacement error, or its rotation's error
times its bounding radius R_i: kernels.adaptive, kernels.rkc). The norm (layout.norm_code):
  NORM_RMS         sqrt(mean(err^2)), the usual norm of ODE solvers;
  NORM_MAX         max(err): every particle's error at most tol (the default);
  NORM_PERCENTILE + r   the order statistic of rank r (0-based), e.g. for p99 over N = 512
                   particles r = 506: the step is held to tol for all but the five particles
                   of largest error (a plastic event's few fastest particles no longer set
                   the step alone).
The percentile is an exact selection (Wirth's in-place variant of Hoare's quickselect; Wirth,
Algorithms + Data Structures = Programs, 1976, sec. 2.3.4): a value of err itself, chosen by
comparisons only, so it depends only on the values (not on the thread count or the order the
errors were written in) and equals np.percentile(err, Q, method="inverted_cdf") bit for bit.
It costs O(N) comparisons on average (O(N^2) at worst, as any quickselect), serial: about
1.5 us at N = 512, against about 0.5 us for the max and 100 us for one force evaluation
(benchmarks/studies/error_norms.py).
"""

import numpy as np
from numba import njit

from .jit import JIT
from .layout import NORM_MAX, NORM_PERCENTILE, NORM_RMS


@njit(inline="always", **JIT)
def euler_heun_error(vx, vy, w, v1x, v1y, w1, R, dt):
    """The local error of one particle's Euler step, dt/2 max(|v2 - v1|, R |w2 - w1|) [D]: the
    Euler-Heun difference of its displacement, and of its rotation times its bounding radius R."""
    ex = vx - v1x
    ey = vy - v1y
    et = R * abs(w - w1)
    return 0.5 * dt * max(np.sqrt(ex * ex + ey * ey), et)


@njit(**JIT)
def select(a, r):
    """The value of rank r (0-based: r = 0 the smallest) of a (n,), found in place: a is
    reordered so that a[:r] <= a[r] <= a[r + 1:] (its values kept)."""
    lo, hi = 0, a.shape[0] - 1
    while lo < hi:
        x = a[r]
        i, j = lo, hi
        while i <= j:
            while a[i] < x:
                i += 1
            while x < a[j]:
                j -= 1
            if i <= j:
                a[i], a[j] = a[j], a[i]
                i += 1
                j -= 1
        if j < r:
            lo = i
        if r < i:
            hi = j
    return a[r]


@njit(**JIT)
def error_norm(err, tol, norm):
    """The per-particle errors err (N,) [D] under the norm `norm` (module docstring), in units
    of tol. A percentile reorders err (values kept); a non-finite error gives a non-finite
    norm under every norm (the step loops' instability check)."""
    if norm == NORM_RMS:
        return np.sqrt(np.mean(err * err)) / tol
    top = err.max()
    if norm == NORM_MAX or not np.isfinite(top):
        return top / tol
    return select(err, norm - NORM_PERCENTILE) / tol
