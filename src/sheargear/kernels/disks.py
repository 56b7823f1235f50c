"""the disk stages of the step loops (KIND_DISK): Eqs. (13)-(14) where no angle enters the motion.

A disk's one arm is a point at its centre, so its arms do not move with theta, its drag term
is exactly f(theta) = 1/2 (c2 = s2 = 0: model.mass), and a contact force passes through both
centres: no torque. theta only accumulates dt w with w = -gamma_dot / 2 exactly, and the list
criterion ignores it (rho_i = R_i - D_i/2 = 0, neighbours.needs_rebuild). These stages skip
the cos and sin of theta, the arm table and the torques, and leave world and trig as they
are (a disk's arms are zero whatever theta, and f does not read trig). The forces are the
general kernel's to round-off (pair.disk_pair; tests/test_disks.py).

Arrays as in dynamics (Work); no stage writes a row that another particle's iteration reads.

On one thread the pair forces and the stage that uses them are one pass (`sweep_disks`):
rows of the half list run in increasing i, so when row i is done every pair of particle i is
(its own row's, and those of rows k < i, where it is the j), and i can move at once: no later
row reads it. Each pair's force is added to both disks as its row goes (Newton's third law:
-F into j's accumulator in Work.force), so a disk's force is the sum over the rows before its
own, in increasing row, then over its own row. The parallel passes sum each disk's slots in
that order (gather_disk), so both give the same bits at any thread count.
"""

import numpy as np
from numba import njit, prange

from .box import settle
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
    P_D,
    P_MOBT,
    P_R,
)
from .norms import euler_heun_error
from .pair import disk_pair


@njit(inline="always", **JIT)
def velocity_disk(y, mobt, fx, fy, gamma_dot, L):
    """Eqs. (13)-(14) of a disk at height y [D] (dynamics.velocity): f(theta) = 1/2 and no
    torque, so w = -gamma_dot / 2."""
    vx = gamma_dot * (y - 0.5 * L) + fx * mobt
    vy = fy * mobt
    return vx, vy, -gamma_dot * 0.5


@njit(inline="always", **JIT)
def gather_disk(i, pslot, nbr_start, rev_start, rev_k):
    """Eq. (2): the force on disk i from its slots, in the one-thread pass's order (module
    docstring): the slots where i is the j, in increasing row, then its own row's."""
    fx = 0.0
    fy = 0.0
    for q in range(rev_start[i], rev_start[i + 1]):
        k = rev_k[q]
        fx -= pslot[k, 0]
        fy -= pslot[k, 1]
    for k in range(nbr_start[i], nbr_start[i + 1]):
        fx += pslot[k, 0]
        fy += pslot[k, 1]
    return fx, fy


@njit(inline="always", **JIT)
def track_disk(i, dx, dy, dt, gamma_dot, L, y, u, m_since2, m_disp, who):
    """dynamics.track_motion of a disk at height y before the step, its rotation terms
    (rho |phi|, rho = 0) left out: u[:, 2], the rotation since the build, is not kept.

    track_motion's maxima are of w^2 = sqrt(x)^2 for x = |u|^2 (since the build) and x = d^2
    (this step). Rounded sqrt and products are monotone, so the largest sqrt(x)^2 is
    sqrt(max x)^2, the same number: here the block keeps max x (m_since2, and m_disp, which
    the runaway check keeps anyway), and `block_motion` takes the roots once per block, not
    twice per particle. Returns (m_since2, m_disp, who).
    """
    ddx = dx - gamma_dot * dt * (y - 0.5 * L)
    ux = u[i, 0] + ddx
    uy = u[i, 1] + dy
    u[i, 0] = ux
    u[i, 1] = uy
    m_since2 = max(m_since2, ux * ux + uy * uy)
    d2 = ddx * ddx + dy * dy
    if d2 > m_disp:
        m_disp = d2
        who = i
    return m_since2, m_disp, who


@njit(inline="always", **JIT)
def block_motion(motion, blk, m_since2, m_disp, who, bad):
    """The block's row of motion (dynamics.stage_correct) from track_disk's maxima."""
    w = np.sqrt(m_since2)
    motion[blk, M_SINCE] = w * w
    w = np.sqrt(m_disp)
    motion[blk, M_STEP] = w * w
    motion[blk, M_DISP] = m_disp
    motion[blk, M_WHO] = who
    motion[blk, M_BAD] = bad


@njit(inline="always", **JIT)
def settle_disks(i0, i1, L, offset_new, pos, turns):
    """dynamics.place without the arms for disks i0:i1, each at its unwrapped place after the
    step (shift_disk): wrapped once. Returns 1.0 if a coordinate is not finite, else 0.0."""
    bad = 0.0
    for i in range(i0, i1):
        xw, yw, thw, n_turn, finite = settle(pos[i, 0], pos[i, 1], pos[i, 2], L, offset_new)
        if n_turn != 0.0:
            turns[i] += np.int64(n_turn)
        pos[i, 0] = xw
        pos[i, 1] = yw
        pos[i, 2] = thw
        if not finite:
            bad = 1.0
    return bad


@njit(**PJIT)
def predict_disks(pos, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, dt, vel, pred):
    """dynamics.stage_predict for disks: vel (N, 3) at the state, pred = pos + dt vel."""
    for i in prange(pos.shape[0]):
        fx, fy = gather_disk(i, pslot, nbr_start, rev_start, rev_k)
        vx, vy, w = velocity_disk(pos[i, 1], pdata[i, P_MOBT], fx, fy, gamma_dot, L)
        vel[i, 0] = vx
        vel[i, 1] = vy
        vel[i, 2] = w
        pred[i, 0] = pos[i, 0] + dt * vx
        pred[i, 1] = pos[i, 1] + dt * vy
        pred[i, 2] = pos[i, 2] + dt * w


@njit(**PJIT)
def error_disks(pred, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, dt, vel, err):
    """adaptive._stage_error for disks: err (N, 4), the velocities at the predictor and each
    disk's Euler-Heun difference (norms.euler_heun_error)."""
    for i in prange(pred.shape[0]):
        fx, fy = gather_disk(i, pslot, nbr_start, rev_start, rev_k)
        vx, vy, w = velocity_disk(pred[i, 1], pdata[i, P_MOBT], fx, fy, gamma_dot, L)
        err[i, 0] = vx
        err[i, 1] = vy
        err[i, 2] = w
        err[i, 3] = euler_heun_error(vx, vy, w, vel[i, 0], vel[i, 1], vel[i, 2], pdata[i, P_R],
                                     dt)


@njit(**PJIT)
def repredict_disks(pos, dt, vel, pred):
    """adaptive._repredict for disks: the predictor again, for a shorter retry."""
    for i in prange(pos.shape[0]):
        pred[i, 0] = pos[i, 0] + dt * vel[i, 0]
        pred[i, 1] = pos[i, 1] + dt * vel[i, 1]
        pred[i, 2] = pos[i, 2] + dt * vel[i, 2]


# A block's disks move in two loops: each is shifted as its velocity is known (shift_disk),
# then the block is wrapped (settle_disks), the same numbers as wrapping each at once.
# Wrapping each disk through box.settle inside the loop that computes the velocities made
# that loop 1.8x slower (the one-thread pass, N = 1024 at phi = 0.80: 43 against 24 us per
# Euler step), although settle's rare branch is all that it adds; in a loop of its own the
# wrap of 1024 disks costs ~1.6 us.


@njit(inline="always", **JIT)
def shift_disk(i, dx, dy, dth, dt, gamma_dot, L, pos, u, m_since2, m_disp, who):
    """Disk i moved by (dx, dy, dth): its motion into its block's maxima (track_disk), and
    its unwrapped place into pos (settle_disks wraps it). Returns (m_since2, m_disp, who)."""
    m_since2, m_disp, who = track_disk(i, dx, dy, dt, gamma_dot, L, pos[i, 1], u, m_since2,
                                       m_disp, who)
    pos[i, 0] += dx
    pos[i, 1] += dy
    pos[i, 2] += dth
    return m_since2, m_disp, who


@njit(**PJIT)
def correct_disks(pos, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, dt,
                  offset_new, vel, pred, u, motion, turns, integrator, v2):
    """dynamics.stage_correct for disks (EULER, HEUN or ADAPTIVE, the same arguments less the
    arms and trig): the step, the wrap, and the per-block motion maxima of the list criterion
    and the runaway check (track_disk, block_motion)."""
    n = pos.shape[0]
    heun = integrator == HEUN
    given = integrator == ADAPTIVE
    for blk in prange(motion.shape[0]):
        m_since2 = 0.0
        m_disp = 0.0
        who = blk * MOTION_BLOCK
        i0, i1 = blk * MOTION_BLOCK, min(n, (blk + 1) * MOTION_BLOCK)
        for i in range(i0, i1):
            if given:
                dx = 0.5 * dt * (vel[i, 0] + v2[i, 0])
                dy = 0.5 * dt * (vel[i, 1] + v2[i, 1])
                dth = 0.5 * dt * (vel[i, 2] + v2[i, 2])
            elif heun:
                fx, fy = gather_disk(i, pslot, nbr_start, rev_start, rev_k)
                vx, vy, w = velocity_disk(pred[i, 1], pdata[i, P_MOBT], fx, fy, gamma_dot, L)
                dx = 0.5 * dt * (vel[i, 0] + vx)
                dy = 0.5 * dt * (vel[i, 1] + vy)
                dth = 0.5 * dt * (vel[i, 2] + w)
            else:
                fx, fy = gather_disk(i, pslot, nbr_start, rev_start, rev_k)
                vx, vy, w = velocity_disk(pos[i, 1], pdata[i, P_MOBT], fx, fy, gamma_dot, L)
                vel[i, 0] = vx
                vel[i, 1] = vy
                vel[i, 2] = w
                dx = dt * vx
                dy = dt * vy
                dth = dt * w
            m_since2, m_disp, who = shift_disk(i, dx, dy, dth, dt, gamma_dot, L, pos, u,
                                               m_since2, m_disp, who)
        bad = settle_disks(i0, i1, L, offset_new, pos, turns)
        block_motion(motion, blk, m_since2, m_disp, who, bad)


# what sweep_disks does with each particle's velocities (src: the positions of its forces)
SWEEP_EULER = 0     # src = pos: the Euler step (correct_disks, EULER)
SWEEP_PREDICT = 1   # src = pos: vel and the predictor pred (predict_disks)
SWEEP_HEUN = 2      # src = pred: Heun's corrector from vel (correct_disks, HEUN)
SWEEP_ERROR = 3     # src = pred: the adaptive scheme's err (adaptive._stage_error)


@njit(**JIT)
def sweep_disks(mode, src, pdata, lists, L, offset, force, gamma_dot, dt, offset_new, pos, vel,
                pred, u, motion, turns, err):
    """One thread: the pair forces at src (box offset) and, particle by particle as its
    forces complete (module docstring), the stage of mode (SWEEP_*; offset_new: the wrap's).

    force (N, 2): each disk's accumulator of the forces from the rows before its own; zero on
    entry, and zero again on return (each disk's is read and cleared when its row starts).
    No slot is written. motion is written in SWEEP_EULER and SWEEP_HEUN only.
    """
    nbr_start, nbr_j = lists.nbr_start, lists.nbr_j
    n = src.shape[0]
    half_L = 0.5 * L
    moves = mode == SWEEP_EULER or mode == SWEEP_HEUN
    for blk in range(motion.shape[0]):
        m_since2 = 0.0
        m_disp = 0.0
        who = blk * MOTION_BLOCK
        i0, i1 = blk * MOTION_BLOCK, min(n, (blk + 1) * MOTION_BLOCK)
        for i in range(i0, i1):
            xi, yi, Di = src[i, 0], src[i, 1], pdata[i, P_D]
            fx = force[i, 0]
            fy = force[i, 1]
            force[i, 0] = 0.0
            force[i, 1] = 0.0
            for k in range(nbr_start[i], nbr_start[i + 1]):
                j = nbr_j[k]
                touch, px, py = disk_pair(xi, yi, Di, j, src, pdata, L, half_L, offset)
                # a pair out of contact would add +0.0 (its slot in gather_disk), which
                # changes no sum: each starts at +0.0, and never becomes -0.0 on the way
                # (round to nearest), so it is skipped
                if touch:
                    fx += px
                    fy += py
                    force[j, 0] -= px
                    force[j, 1] -= py
            vx, vy, w = velocity_disk(yi, pdata[i, P_MOBT], fx, fy, gamma_dot, L)
            if mode == SWEEP_PREDICT:
                vel[i, 0] = vx
                vel[i, 1] = vy
                vel[i, 2] = w
                pred[i, 0] = xi + dt * vx
                pred[i, 1] = yi + dt * vy
                pred[i, 2] = src[i, 2] + dt * w
                continue
            if mode == SWEEP_ERROR:
                # adaptive._stage_error
                err[i, 0] = vx
                err[i, 1] = vy
                err[i, 2] = w
                err[i, 3] = euler_heun_error(vx, vy, w, vel[i, 0], vel[i, 1], vel[i, 2],
                                             pdata[i, P_R], dt)
                continue
            if mode == SWEEP_EULER:
                vel[i, 0] = vx
                vel[i, 1] = vy
                vel[i, 2] = w
                dx = dt * vx
                dy = dt * vy
                dth = dt * w
            else:
                dx = 0.5 * dt * (vel[i, 0] + vx)
                dy = 0.5 * dt * (vel[i, 1] + vy)
                dth = 0.5 * dt * (vel[i, 2] + w)
            m_since2, m_disp, who = shift_disk(i, dx, dy, dth, dt, gamma_dot, L, pos, u,
                                               m_since2, m_disp, who)
        if moves:
            # the block's disks are complete, and no later row reads them (module docstring)
            bad = settle_disks(i0, i1, L, offset_new, pos, turns)
            block_motion(motion, blk, m_since2, m_disp, who, bad)
