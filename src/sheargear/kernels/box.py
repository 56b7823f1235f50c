"""the square Lees-Edwards box: offsets, minimum images and wrapping.

Positions live in [0, L)^2. The host flow is v = gamma_dot (y - L/2) x_hat, the paper's Eq. (4)
up to a Galilean shift that keeps the mean flow zero. The image of the box above is displaced by
the offset delta = gamma L in x; since x is periodic, only gamma mod 1 matters, and we keep the
box strain in [-1/2, 1/2) so that the offset stays bounded over any total strain.
"""

import numpy as np
from numba import njit

from .jit import JIT


@njit(inline="always", **JIT)
def box_strain(step, strain_per_step):
    """Box strain gamma mod 1 in [-1/2, 1/2), from the integer step counter (never a running sum)."""
    g = step * strain_per_step
    return g - np.floor(g + 0.5)


@njit(inline="always", **JIT)
def minimum_image(dx, dy, L, offset):
    """Lees-Edwards minimum image of a separation (dx, dy) [D]; offset = box strain * L [D]."""
    ny = np.floor(dy / L + 0.5)
    dy -= ny * L
    dx -= ny * offset
    dx -= np.floor(dx / L + 0.5) * L
    return dx, dy


@njit(inline="always", **JIT)
def minimum_image_near(dx, dy, L, half_L, offset):
    """minimum_image for |dx|, |dy| of at most about 1.5 L (wrapped or predictor positions).

    Compares instead of dividing and flooring (the hot path of the pair forces). It picks the
    same image as minimum_image whenever the choice matters, |separation| < L/2 - 0 (any
    pair within the list cut): the shifts are the same exact multiples of L and offset.
    A runaway separation (a blown-up predictor, |d| > 2 L, or not finite) takes the floor
    path instead, where the loops below would never end.
    """
    if not (abs(dy) < 2.0 * L and abs(dx) < 3.0 * L):
        return minimum_image(dx, dy, L, offset)
    while dy >= half_L:
        dy -= L
        dx -= offset
    while dy < -half_L:
        dy += L
        dx += offset
    while dx >= half_L:
        dx -= L
    while dx < -half_L:
        dx += L
    return dx, dy


@njit(inline="always", **JIT)
def wrap(x, y, L, offset):
    """Bring a position back into [0, L)^2; crossing y = 0 or L shifts x by the offset
    (once per box crossed: a normal step crosses at most one)."""
    n = np.floor(y / L)
    if n != 0.0:
        yn = y - n * L
        # y / L rounded across an integer: y = L - ulp (stays), or y = -tiny whose y + L
        # rounds to L (it belongs to this row at y = 0, no image shift)
        if yn < 0.0:
            yn += L
            n -= 1.0
        elif yn >= L:
            yn -= L
            n += 1.0
        y = yn
        x -= n * offset
    x -= np.floor(x / L) * L
    if x >= L:  # floor leaves x == L for a tiny negative x
        x = 0.0
    return x, y


# settle's shortcut: 0 < x < L INNER gives x / L < 1 - 2^-51 after rounding, so floor(x / L) is
# 0 and wrap leaves x as it is; |th| < QUIET_TURN makes the turn count 0 and th - 0 = th.
INNER = 1.0 - 2.0 ** -50
QUIET_TURN = 3.1


@njit(inline="always", **JIT)
def settle(x, y, th, L, offset):
    """The unwrapped (x, y, th) of a particle after a step, wrapped once into the box (wrap)
    and theta into [-pi, pi): (x, y, th, n_turn, finite), n_turn the whole turns removed,
    finite whether all three are (the shortcut's comparisons are false for a NaN)."""
    inner = L * INNER
    if 0.0 < x < inner and 0.0 < y < inner and abs(th) < QUIET_TURN:
        # where nearly every particle is after a step: the wrap and the turn count would
        # return x, y, th unchanged, so their three divisions are skipped
        return x, y, th, 0.0, True
    xw, yw = wrap(x, y, L, offset)
    n_turn = np.floor(th / (2.0 * np.pi) + 0.5)
    thw = th - 2.0 * np.pi * n_turn
    return xw, yw, thw, n_turn, np.isfinite(xw) and np.isfinite(yw) and np.isfinite(thw)


@njit(inline="always", **JIT)
def sheared_row(cy, dcy, x, nc, L, offset):
    """Cell row cy + dcy (periodic in nc rows) and where to look in it for neighbours of x.

    Rows across the sheared boundary hold images displaced by -/+ offset in x, so the search
    there centres on x +/- offset. Returns (row, x in [0, L) to search around).
    """
    row = cy + dcy
    xs = x
    if row < 0:
        row += nc
        xs += offset
    elif row >= nc:
        row -= nc
        xs -= offset
    return row, xs - np.floor(xs / L) * L
