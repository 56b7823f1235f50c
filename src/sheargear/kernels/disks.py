"""the disk stages of the step loops (KIND_DISK): Eqs. (13)-(14) where no angle enters the motion.

A disk's one arm is a point at its centre, so its arms do not move with theta, and its drag
term is exactly f(theta) = 1/2 (c2 = s2 = 0: model.mass): theta only accumulates dt w with
w = -gamma_dot / 2 + tau / (I_i A_i), and the list criterion ignores it (rho_i = R_i - D_i/2 =
0, neighbours.needs_rebuild). These stages do the general stages' arithmetic (dynamics) on
what is left, in the same order, so x, y and theta come out the same bits; they skip the
cos and sin of theta and the arm table, and leave world and trig as they are (a disk's arms
are zero whatever theta, and f does not read trig).

Arrays as in dynamics (Work); no stage writes a row that another particle's iteration reads.
"""

import numpy as np
from numba import njit, prange

from .box import wrap
from .contacts import gather
from .jit import JIT, PJIT
from .layout import (
    ADAPTIVE,
    HEUN,
    M_BAD,
    M_DISP,
    M_SINCE,
    M_STEP,
    M_WHO,
    MOTION_BLOCK,
    P_MOBR,
    P_MOBT,
)

# as dynamics.place: inside the box by this fraction of L and |theta| below QUIET_TURN, the
# wrap would leave x, y, theta as they are
INNER = 1.0 - 2.0 ** -50
QUIET_TURN = 3.1


@njit(inline="always", **JIT)
def velocity_disk(y, mobt, mobr, fx, fy, tau, gamma_dot, L):
    """Eqs. (13)-(14) of a disk at height y [D], f(theta) = 1/2 (dynamics.velocity)."""
    vx = gamma_dot * (y - 0.5 * L) + fx * mobt
    vy = fy * mobt
    w = -gamma_dot * 0.5 + tau * mobr
    return vx, vy, w


@njit(inline="always", **JIT)
def place_disk(i, x, y, th, L, offset_new, pos, turns):
    """dynamics.place without the arms: particle i at the unwrapped (x, y, th), wrapped once.
    Returns whether all three are finite."""
    inner = L * INNER
    if 0.0 < x < inner and 0.0 < y < inner and abs(th) < QUIET_TURN:
        pos[i, 0] = x
        pos[i, 1] = y
        pos[i, 2] = th
        return True
    xw, yw = wrap(x, y, L, offset_new)
    n_turn = np.floor(th / (2.0 * np.pi) + 0.5)
    thw = th - 2.0 * np.pi * n_turn
    turns[i] += np.int64(n_turn)
    pos[i, 0] = xw
    pos[i, 1] = yw
    pos[i, 2] = thw
    return np.isfinite(xw) and np.isfinite(yw) and np.isfinite(thw)


@njit(**PJIT)
def predict_disks(pos, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, dt, vel, pred):
    """dynamics.stage_predict for disks: vel (N, 3) at the state, pred = pos + dt vel."""
    for i in prange(pos.shape[0]):
        fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
        vx, vy, w = velocity_disk(pos[i, 1], pdata[i, P_MOBT], pdata[i, P_MOBR], fx, fy, tau,
                                  gamma_dot, L)
        vel[i, 0] = vx
        vel[i, 1] = vy
        vel[i, 2] = w
        pred[i, 0] = pos[i, 0] + dt * vx
        pred[i, 1] = pos[i, 1] + dt * vy
        pred[i, 2] = pos[i, 2] + dt * w


@njit(**PJIT)
def repredict_disks(pos, dt, vel, pred):
    """adaptive._repredict for disks: the predictor again, for a shorter retry."""
    for i in prange(pos.shape[0]):
        pred[i, 0] = pos[i, 0] + dt * vel[i, 0]
        pred[i, 1] = pos[i, 1] + dt * vel[i, 1]
        pred[i, 2] = pos[i, 2] + dt * vel[i, 2]


@njit(**PJIT)
def correct_disks(pos, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, dt,
                  offset_new, vel, pred, u, motion, turns, integrator, v2):
    """dynamics.stage_correct for disks (EULER, HEUN or ADAPTIVE, the same arguments less the
    arms and trig): the step, the wrap, and the per-block motion maxima of the list criterion
    and the runaway check (dynamics.track_motion with rho = 0; u[:, 2], the rotation since the
    build, is not kept: the criterion multiplies it by rho)."""
    n = pos.shape[0]
    heun = integrator == HEUN
    given = integrator == ADAPTIVE
    for blk in prange(motion.shape[0]):
        m_since = 0.0
        m_step = 0.0
        m_disp = 0.0
        who = blk * MOTION_BLOCK
        bad = 0.0
        for i in range(blk * MOTION_BLOCK, min(n, (blk + 1) * MOTION_BLOCK)):
            if given:
                dx = 0.5 * dt * (vel[i, 0] + v2[i, 0])
                dy = 0.5 * dt * (vel[i, 1] + v2[i, 1])
                dth = 0.5 * dt * (vel[i, 2] + v2[i, 2])
            elif heun:
                fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
                vx, vy, w = velocity_disk(pred[i, 1], pdata[i, P_MOBT], pdata[i, P_MOBR], fx,
                                          fy, tau, gamma_dot, L)
                dx = 0.5 * dt * (vel[i, 0] + vx)
                dy = 0.5 * dt * (vel[i, 1] + vy)
                dth = 0.5 * dt * (vel[i, 2] + w)
            else:
                fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
                vx, vy, w = velocity_disk(pos[i, 1], pdata[i, P_MOBT], pdata[i, P_MOBR], fx,
                                          fy, tau, gamma_dot, L)
                vel[i, 0] = vx
                vel[i, 1] = vy
                vel[i, 2] = w
                dx = dt * vx
                dy = dt * vy
                dth = dt * w
            x = pos[i, 0]
            y = pos[i, 1]
            # dynamics.track_motion, its rotation terms rho |phi| = 0 left out
            ddx = dx - gamma_dot * dt * (y - 0.5 * L)
            ux = u[i, 0] + ddx
            uy = u[i, 1] + dy
            u[i, 0] = ux
            u[i, 1] = uy
            w_since = np.sqrt(ux * ux + uy * uy)
            m_since = max(m_since, w_since * w_since)
            d2 = ddx * ddx + dy * dy
            w_step = np.sqrt(d2)
            m_step = max(m_step, w_step * w_step)
            if d2 > m_disp:
                m_disp = d2
                who = i
            if not place_disk(i, x + dx, y + dy, pos[i, 2] + dth, L, offset_new, pos, turns):
                bad = 1.0
        motion[blk, M_SINCE] = m_since
        motion[blk, M_STEP] = m_step
        motion[blk, M_DISP] = m_disp
        motion[blk, M_WHO] = who
        motion[blk, M_BAD] = bad
