"""the spectral radius of the velocity Jacobian of Eqs. (13)-(14), by nonlinear power iteration.

The Jacobian is -M H plus O(gamma_dot) flow terms (limits.stability_bound), M H similar to a
positive semi-definite matrix: in the M^-1 inner product, sum A_i |v_xy|^2 + A_i I_i v_theta^2,
its elastic part is self-adjoint, so the growth |J v| / |v| in that norm is a lower bound of
rho that rises to it as v turns towards the top eigenvector. J v is a force difference,
(F(y + DELTA v) - F(y)) / DELTA: one force evaluation per iteration, no Jacobian stored.
"""

import numpy as np
from numba import njit, prange

from .arms import orient
from .contacts import gather, pair_forces
from .dynamics import velocity
from .jit import JIT, PJIT
from .layout import P_MOBR, P_MOBT, P_R

POWER_MIN = 4       # power iterations per estimate: at least, at most, and the relative change
POWER_MAX = 12      # between two iterations at which it stops
POWER_RTOL = 0.01
DELTA = 1e-6        # [D] largest displacement (or R_i x rotation) of the power iteration


@njit(**PJIT)
def shifted(pos, ev, delta, y, body, n_arms, world_s, trig):
    """y = pos + delta ev (N, 3) and its arms world_s (trig columns 2, 3): a state moved along
    ev, for the power iteration here and the first RKC stage."""
    for i in prange(pos.shape[0]):
        for q in range(3):
            y[i, q] = pos[i, q] + delta * ev[i, q]
        orient(body[i], n_arms[i], y[i, 2], trig[i], 2, world_s[i])


@njit(**PJIT)
def _difference(y, f0, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, trig, delta,
                jv):
    """jv = (F(y) - f0) / delta, F(y) from the forces in pslot."""
    for i in prange(y.shape[0]):
        fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
        v = velocity(i, y, pdata, fx, fy, tau, gamma_dot, L, trig[i, 2], trig[i, 3])
        for q in range(3):
            jv[i, q] = (v[q] - f0[i, q]) / delta


@njit(**JIT)
def _start_vector(pdata, ev):
    """A fixed pseudo-random start with components in [-1, 1] (rotations over R_i): every mode
    present, the same for every run."""
    h = np.uint64(0x9E3779B97F4A7C15)
    for i in range(ev.shape[0]):
        for q in range(3):
            h ^= h >> np.uint64(12)
            h ^= h << np.uint64(25)
            h ^= h >> np.uint64(27)
            x = float((h * np.uint64(0x2545F4914F6CDD1D)) >> np.uint64(11)) / 9007199254740992.0
            ev[i, q] = 2.0 * x - 1.0
        ev[i, 2] /= pdata[i, P_R]


@njit(**JIT)
def _normalise(pdata, v, out):
    """out = v / (largest displacement or R_i x rotation of v); the M^-1-weighted
    |v|^2 = sum A_i |v_xy|^2 + A_i I_i v_theta^2 before scaling (the norm in which -M H is
    self-adjoint), and the scale."""
    big = 0.0
    w2 = 0.0
    for i in range(v.shape[0]):
        big = max(big, abs(v[i, 0]), abs(v[i, 1]), pdata[i, P_R] * abs(v[i, 2]))
        w2 += (v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]) / pdata[i, P_MOBT] \
            + v[i, 2] * v[i, 2] / pdata[i, P_MOBR]
    if big > 0.0:
        for i in range(v.shape[0]):
            for q in range(3):
                out[i, q] = v[i, q] / big
    return w2, big


@njit(inline="always", **JIT)
def spectral_radius(pos, world_s, body, pdata, n_arms, lists, pslot, L, gamma_dot, offset,
                    trig, f0, ev, jv, y, kind):
    """Nonlinear power iteration on the velocity: v <- (F(pos + DELTA v) - F(pos)) / DELTA
    from a fixed start, the growth |J v| / |v| in the M^-1 norm, between POWER_MIN and
    POWER_MAX iterations (until it changes by less than POWER_RTOL).

    f0 (N, 3): F(pos); ev, jv, y (N, 3) scratch; world_s, trig[:, 2:4] overwritten. A lower
    bound of rho for the self-adjoint part. Returns (rho [1/t0], force evaluations).
    """
    nbr_start, rev_start, rev_k = lists.nbr_start, lists.rev_start, lists.rev_k
    _start_vector(pdata, ev)
    w2, big = _normalise(pdata, ev, ev)
    v2 = w2 / (big * big)
    rho = 0.0
    n = 0
    for it in range(POWER_MAX):
        shifted(pos, ev, DELTA, y, body, n_arms, world_s, trig)
        pair_forces(y, world_s, pdata, lists, L, offset, pslot, kind)
        _difference(y, f0, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, trig, DELTA,
                    jv)
        n += 1
        j2, big = _normalise(pdata, jv, ev)
        new = np.sqrt(j2 / v2)
        if big == 0.0 or not np.isfinite(new):
            return new if np.isfinite(new) else rho, n
        v2 = j2 / (big * big)
        done = it + 1 >= POWER_MIN and abs(new - rho) <= POWER_RTOL * new
        rho = new
        if done:
            break
    return rho, n
