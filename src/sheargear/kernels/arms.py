"""a particle's arms in the world frame: rotation of the body-frame table by theta.

body (N, A, 5) [D]: arm midpoint (mx, my), half spine (hx, hy), |h| in the body frame, scaled
by D_i; world (N, A, 4) [D]: midpoint and half spine rotated by theta_i, relative to r_i;
trig (N, 4): cos, sin of theta at the state (columns 0, 1) and at a predictor (2, 3).
"""

import numpy as np
from numba import njit, prange

from .jit import JIT, PJIT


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


@njit(**PJIT)
def update_world(pos, body, n_arms, world, trig):
    """World-frame arms of every particle from its angle; trig (N, >=2) gets cos, sin theta."""
    for i in prange(pos.shape[0]):
        orient(body[i], n_arms[i], pos[i, 2], trig[i], 0, world[i])
