"""closest points between spine segments, with explicit degenerate branches."""

import numpy as np
from numba import njit

from .jit import JIT

# sin^2 of the angle below which two spines count as exactly parallel. Near parallel, the generic
# formula loses ~1e-16/sin^2 of s to cancellation (a distance error ~1e-16 l/sin for spines of
# length l), while the parallel branch's middle-of-overlap choice is off by at most l sin. The
# two errors meet at sin = 1e-8, where both are ~1e-8 l: far below any force that matters.
PARALLEL_SIN2 = 1e-16

# Branch codes returned by segment_closest, for tests and for the side-to-side criterion.
BRANCH_GENERIC = 0
BRANCH_POINTS = 1        # both spines point-like (disks)
BRANCH_POINT_SEGMENT = 2  # one spine point-like
BRANCH_PARALLEL = 3      # exactly parallel (or collinear), projections overlap: middle of the overlap
BRANCH_PARALLEL_APART = 4  # exactly parallel, projections disjoint: nearest end points


@njit(inline="always", **JIT)
def _clamp01(s):
    if s < 0.0:
        return 0.0
    if s > 1.0:
        return 1.0
    return s


@njit(inline="always", **JIT)
def segment_closest(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y):
    """Closest points between the segments P(s) = p0 + s d1 and Q(t) = q0 + t d2, s, t in [0, 1].

    Returns (s, t, branch). Degenerate cases take explicit branches rather than relying on a
    0/0 that one platform's fmin happens to hide:
    - point-like spines (|d| = 0, disks) use the end point;
    - exactly parallel spines whose projections overlap return the middle of the overlap on P
      and its perpendicular foot on Q: the choice is symmetric under exchanging P and Q, and
      gives zero torque from a uniform side-to-side contact, the mean of the two one-sided
      limits of the (kinked) energy there;
    - parallel spines that do not overlap (collinear end to end) use the nearest end points.
    Crossing spines come out of the generic branch with coincident points (distance 0).
    """
    rx = p0x - q0x
    ry = p0y - q0y
    a = d1x * d1x + d1y * d1y
    e = d2x * d2x + d2y * d2y
    f = d2x * rx + d2y * ry
    if a == 0.0 and e == 0.0:
        return 0.0, 0.0, BRANCH_POINTS
    if a == 0.0:
        return 0.0, _clamp01(f / e), BRANCH_POINT_SEGMENT
    c = d1x * rx + d1y * ry
    if e == 0.0:
        return _clamp01(-c / a), 0.0, BRANCH_POINT_SEGMENT
    b = d1x * d2x + d1y * d2y
    cross = d1x * d2y - d1y * d2x
    denom = cross * cross  # = a e - b^2, without cancellation
    if denom <= PARALLEL_SIN2 * a * e:
        # Projections of q0 and q0 + d2 on P, in units of s.
        sa = -c / a
        sb = (b - c) / a
        lo = min(sa, sb)
        hi = max(sa, sb)
        if lo < 0.0:
            lo = 0.0
        if hi > 1.0:
            hi = 1.0
        if lo <= hi:
            s = 0.5 * (lo + hi)
            # foot of P(s) on Q
            t = _clamp01((b * s + f) / e)
            return s, t, BRANCH_PARALLEL
        # disjoint: the gap is between an end of P and an end of Q
        s = 0.0 if hi < 0.0 else 1.0
        t = _clamp01((b * s + f) / e)
        s = _clamp01((b * t - c) / a)
        return s, t, BRANCH_PARALLEL_APART
    s = _clamp01((b * f - c * e) / denom)
    t = (b * s + f) / e
    if t < 0.0:
        t = 0.0
        s = _clamp01(-c / a)
    elif t > 1.0:
        t = 1.0
        s = _clamp01((b - c) / a)
    return s, t, BRANCH_GENERIC


@njit(inline="always", **JIT)
def segment_closest_select(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y):
    """segment_closest's generic case with selects and no branch at all: returns (s, t, generic).

    The same closest points up to round-off: s from the unclamped solution, t = the clamped
    foot of P(s) on Q, then s = the clamped foot of Q(t) on P, every time (when t needs no
    clamp, that last foot is s again, to round-off). Selects (min, max) replace the clamp
    branches, whose outcomes the branch predictor cannot learn in a large system (see
    contacts.KIND_LARGE), and without any branch a loop over arm pairs compiles to SIMD code.
    generic is False where segment_closest takes a degenerate branch (point-like or parallel
    spines); s and t are then meaningless (possibly NaN) and the caller must use segment_closest.
    """
    rx = p0x - q0x
    ry = p0y - q0y
    a = d1x * d1x + d1y * d1y
    e = d2x * d2x + d2y * d2y
    cross = d1x * d2y - d1y * d2x
    denom = cross * cross
    # the reciprocals do not wait for the first division: only one division is on the chain
    inv_a = 1.0 / a
    inv_e = 1.0 / e
    f = d2x * rx + d2y * ry
    c = d1x * rx + d1y * ry
    b = d1x * d2x + d1y * d2y
    s = min(max((b * f - c * e) / denom, 0.0), 1.0)
    t = min(max((b * s + f) * inv_e, 0.0), 1.0)
    s = min(max((b * t - c) * inv_a, 0.0), 1.0)
    # bitwise, not `and`: a short-circuit would be a branch
    generic = (a != 0.0) & (e != 0.0) & (denom > PARALLEL_SIN2 * a * e)
    return s, t, generic


@njit(inline="always", **JIT)
def segment_closest_unbranched(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y):
    """segment_closest_select, with segment_closest's explicit branches for the degenerate
    cases (which a given scene takes always or never): returns (s, t)."""
    s, t, generic = segment_closest_select(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y)
    if not generic:
        s, t, _ = segment_closest(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y)
    return s, t


@njit(**JIT)
def segment_distance(p0, p1, q0, q1):
    """Shortest distance between segments p0-p1 and q0-q1 (each (2,) [D]); a test/analysis helper."""
    s, t, _ = segment_closest(p0[0], p0[1], p1[0] - p0[0], p1[1] - p0[1],
                              q0[0], q0[1], q1[0] - q0[0], q1[1] - q0[1])
    dx = p0[0] + s * (p1[0] - p0[0]) - q0[0] - t * (q1[0] - q0[0])
    dy = p0[1] + s * (p1[1] - p0[1]) - q0[1] - t * (q1[1] - q0[1])
    return np.sqrt(dx * dx + dy * dy)


@njit(inline="always", **JIT)
def arm_pair(ax, ay, hax, hay, bx, by, hbx, hby):
    """Closest points of arm a (midpoint a, half spine ha) and arm b, all relative to r_i.

    Returns (pix, piy, qjx, qjy, s, t, branch): the closest point on each spine.
    """
    p0x = ax - hax
    p0y = ay - hay
    q0x = bx - hbx
    q0y = by - hby
    d1x = 2.0 * hax
    d1y = 2.0 * hay
    d2x = 2.0 * hbx
    d2y = 2.0 * hby
    s, t, branch = segment_closest(p0x, p0y, d1x, d1y, q0x, q0y, d2x, d2y)
    return (p0x + s * d1x, p0y + s * d1y, q0x + t * d2x, q0y + t * d2y, s, t, branch)


# Relative margin of the culling tests (the separating-axis test below, the list cut in
# neighbours): a test rounds to ~1e-15 of the arm lengths, so with this margin it never drops an
# arm pair that the exact segment distance puts inside the cut.
SAT_MARGIN = 1e-10


@njit(inline="always", **JIT)
def arms_apart(mx, my, hax, hay, la, hbx, hby, lb, Dij):
    """Separating-axis test: is the spine distance of arms a and b surely >= Dij?

    m = midpoint of b minus midpoint of a; ha, hb the half spines (lengths la, lb). Along the
    normal of a, the spines' projections are |m x ha|/la apart minus |hb x ha|/la; if that
    gap (or the one along b's normal) reaches Dij, so does the distance. No division and no
    square root; point-like arms (la = 0) never pass the strict test.
    """
    cab = abs(hax * hby - hay * hbx)
    lim = Dij * (1.0 + SAT_MARGIN)
    if abs(mx * hay - my * hax) - cab > lim * la:
        return True
    return abs(mx * hby - my * hbx) - cab > lim * lb
