"""overdamped equations of motion, Eqs. (13)-(14), and the fixed-step integrators.

One call advances many steps with no Python in the loop. A step is, in this order:
  1. if the neighbour list may have missed a pair (`neighbours.needs_rebuild`), rebuild it;
  2. pair forces at the state, box offset at step n;
  3. gather per particle, velocities from Eqs. (13)-(14); for Heun, the predictor state
     r~ = r + dt v(r) with its arms (not wrapped: a wrap between the two stages would make the
     host-flow velocity jump by gamma_dot L);
  4. Heun only: pair forces at the predictor, box offset at step n + 1, and the corrector
     r' = r + dt/2 [v(r) + v(r~)];
  5. wrap once into the box with the offset of step n + 1, advance the step counter (Euler
     does 3 and 5 in one pass over the particles).
Disks take stages of their own (kernels.disks: no angles' cos and sin, no arms, no torques),
and on one thread each force evaluation and the stage that uses it are one pass.
Each particle writes only its own rows, and each gathers its forces in a fixed order, so the
result is bit-identical for any number of threads.
"""

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .arms import orient, orient_turned
from .box import box_strain, settle
from .contacts import gather, pair_extras, pair_forces, sum_extras
from .disks import (
    SWEEP_EULER,
    SWEEP_HEUN,
    SWEEP_PREDICT,
    correct_disks,
    predict_disks,
    sweep_disks,
)
from .jit import JIT, PJIT
from .layout import (
    ADAPTIVE,
    HEUN,
    I_BAD,
    I_BUILD_STEP,
    I_NEED_ARMS,
    I_NEED_PAIRS,
    I_PAIRS,
    I_REBUILDS,
    KIND_DISK,
    KIND_LARGE,
    M_BAD,
    M_DISP,
    M_SINCE,
    M_STEP,
    M_WHO,
    MOTION_BLOCK,
    N_MOTION,
    OK,
    OVERFLOW,
    P_C2,
    P_D,
    P_MOBR,
    P_MOBT,
    P_R,
    P_S2,
    UNSTABLE,
)
from .neighbours import build, needs_rebuild


@njit(inline="always", **JIT)
def drag_f(cth, sth, c2, s2):
    """Eq. (11), for a body axis that need not be principal: f = [1 - c2 cos 2t + s2 sin 2t]/2.

    Takes cos t and sin t, which the arms need anyway: cos 2t = c^2 - s^2, sin 2t = 2 s c
    (within an ulp or two of libm's cos 2t, sin 2t) saves two of the four transcendental
    calls per particle and stage, which cost as much as a third of a step.
    """
    return 0.5 * (1.0 - c2 * (cth * cth - sth * sth) + s2 * (2.0 * sth * cth))


@njit(inline="always", **JIT)
def velocity(i, pos, pdata, fx, fy, tau, gamma_dot, L, cth, sth):
    """Eqs. (13)-(14) with k_d = 1: host flow gamma_dot (y - L/2) plus elastic mobility.

    cth, sth: cos and sin of pos[i, 2].
    """
    vx = gamma_dot * (pos[i, 1] - 0.5 * L) + fx * pdata[i, P_MOBT]
    vy = fy * pdata[i, P_MOBT]
    w = -gamma_dot * drag_f(cth, sth, pdata[i, P_C2], pdata[i, P_S2]) + tau * pdata[i, P_MOBR]
    return vx, vy, w


@njit(**PJIT)
def stage_predict(pos, pdata, body, n_arms, pslot, nbr_start, rev_start, rev_k,
                   gamma_dot, L, dt, vel, pred, world_pred, trig):
    for i in prange(pos.shape[0]):
        fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
        vx, vy, w = velocity(i, pos, pdata, fx, fy, tau, gamma_dot, L, trig[i, 0], trig[i, 1])
        vel[i, 0] = vx
        vel[i, 1] = vy
        vel[i, 2] = w
        pred[i, 0] = pos[i, 0] + dt * vx
        pred[i, 1] = pos[i, 1] + dt * vy
        pred[i, 2] = pos[i, 2] + dt * w
        orient_turned(body[i], n_arms[i], pos[i, 2], dt * w, trig[i], 2, world_pred[i])


# Particles per block of the corrector's motion maxima. The rebuild test and the runaway and
# finiteness checks need maxima over all particles at every step; as a serial pass after the
# corrector they cost ~2.5 us of a 70 us step on 2 threads. Each block of the corrector's
# parallel loop keeps its own maxima instead (exact whatever the partition, so determinism
# holds), and the serial part reads one row per block.


def motion_blocks(n):
    """The motion array for n particles."""
    return np.zeros(((n + MOTION_BLOCK - 1) // MOTION_BLOCK, N_MOTION))


class Work(NamedTuple):
    """The step loop's scratch and bookkeeping arrays (float64 unless said), N particles of
    at most A arms."""

    vel: np.ndarray         # (N, 3) [D/t0, D/t0, 1/t0] velocities at the state
    pred: np.ndarray        # (N, 3) [D, D, rad] the predictor state (not wrapped)
    world_pred: np.ndarray  # (N, A, 4) [D] its arms
    u: np.ndarray           # (N, 3) [D, D, rad] motion relative to the host flow since the
                            # list build (neighbours.needs_rebuild)
    motion: np.ndarray      # (n_blocks, N_MOTION) the corrector's per-block maxima
    trig: np.ndarray        # (N, 4) cos, sin of theta at the state and at the predictor
    turns: np.ndarray       # (N,) int64 whole turns the wrap of theta into [-pi, pi) removed:
                            # theta + 2 pi turns is the unwrapped angle
    force: np.ndarray       # (N, 2) [k_e/D] the one-thread disk pass's force accumulators
                            # (disks.sweep_disks), zero between its calls


def make_work(N, A):
    """Work for N particles of at most A arms (motion_blocks(N) blocks)."""
    return Work(np.zeros((N, 3)), np.zeros((N, 3)), np.zeros((N, A, 4)), np.zeros((N, 3)),
                motion_blocks(N), np.zeros((N, 4)), np.zeros(N, np.int64), np.zeros((N, 2)))


@njit(inline="always", **JIT)
def track_motion(i, dx, dy, dth, dt, gamma_dot, L, pos, pdata, u, m_since, m_step, m_disp,
                 who):
    """Particle i's step (dx, dy, dth) relative to the host flow, for the neighbour-list
    criterion (needs_rebuild): its displacement and rotation since the build (u, updated),
    and the block's running maxima of those (m_since), of this step alone (m_step), and of
    the step's squared displacement (m_disp, by particle who). pos is the state before the
    step. Returns (m_since, m_step, m_disp, who)."""
    ddx = dx - gamma_dot * dt * (pos[i, 1] - 0.5 * L)
    ux = u[i, 0] + ddx
    uy = u[i, 1] + dy
    phi = u[i, 2] + dth
    u[i, 0] = ux
    u[i, 1] = uy
    u[i, 2] = phi
    rho = pdata[i, P_R] - 0.5 * pdata[i, P_D]  # spine extent: disks ignore rotation
    w = np.sqrt(ux * ux + uy * uy) + rho * abs(phi)
    m_since = max(m_since, w * w)
    d2 = ddx * ddx + dy * dy
    w = np.sqrt(d2) + rho * abs(dth)
    m_step = max(m_step, w * w)
    if d2 > m_disp:
        m_disp = d2
        who = i
    return m_since, m_step, m_disp, who


@njit(inline="always", **JIT)
def place(i, x, y, th, L, offset_new, pos, body, n_arms, trig, world, turns):
    """Particle i at the unwrapped (x, y, th): wrapped once into the box (offset_new), theta
    into [-pi, pi) with the turns removed counted in turns[i] (cos/sin stay accurate over any
    number of turns, the net rotation exact), its arms oriented. Returns (whether a coordinate
    was wrapped, whether all three are finite)."""
    xw, yw, thw, n_turn, finite = settle(x, y, th, L, offset_new)
    if n_turn != 0.0:
        turns[i] += np.int64(n_turn)
    pos[i, 0] = xw
    pos[i, 1] = yw
    pos[i, 2] = thw
    orient(body[i], n_arms[i], thw, trig[i], 0, world[i])
    wrapped = xw != x or yw != y or n_turn != 0.0
    return wrapped, finite


@njit(**PJIT)
def stage_correct(pos, pdata, body, n_arms, pslot, nbr_start, rev_start, rev_k,
                   gamma_dot, L, dt, offset_new, vel, pred, world, u, motion, trig, turns,
                   integrator, v2):
    # integrator (an int64 from every caller: see ensure_list): EULER; HEUN, whose velocities
    # at the predictor come from the forces in pslot; or ADAPTIVE, the same step with those
    # velocities already in v2[:, :3] (adaptive._stage_error needs them first; gathering
    # them again took 5 of the corrector's 25 us at N = 512, ~4 % of an adaptive step).
    # v2 is read only for ADAPTIVE. EULER gathers the forces at the state here too, and
    # writes its velocities into vel: one pass over the particles instead of two (the
    # velocities of a particle need only its own row of pos and trig, read before place()
    # moves it).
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
            if heun or given:
                if given:
                    vx, vy, w = v2[i, 0], v2[i, 1], v2[i, 2]
                else:
                    fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
                    vx, vy, w = velocity(i, pred, pdata, fx, fy, tau, gamma_dot, L, trig[i, 2],
                                         trig[i, 3])
                dx = 0.5 * dt * (vel[i, 0] + vx)
                dy = 0.5 * dt * (vel[i, 1] + vy)
                dth = 0.5 * dt * (vel[i, 2] + w)
            else:
                fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
                vx, vy, w = velocity(i, pos, pdata, fx, fy, tau, gamma_dot, L, trig[i, 0],
                                     trig[i, 1])
                vel[i, 0] = vx
                vel[i, 1] = vy
                vel[i, 2] = w
                dx = dt * vx
                dy = dt * vy
                dth = dt * w
            m_since, m_step, m_disp, who = track_motion(i, dx, dy, dth, dt, gamma_dot, L, pos,
                                                        pdata, u, m_since, m_step, m_disp, who)
            _, finite = place(i, pos[i, 0] + dx, pos[i, 1] + dy, pos[i, 2] + dth, L,
                              offset_new, pos, body, n_arms, trig, world, turns)
            if not finite:
                bad = 1.0
        motion[blk, M_SINCE] = m_since
        motion[blk, M_STEP] = m_step
        motion[blk, M_DISP] = m_disp
        motion[blk, M_WHO] = who
        motion[blk, M_BAD] = bad


@njit(**PJIT)
def stage_euler(pos, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, vel, trig):
    for i in prange(pos.shape[0]):
        fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
        vx, vy, w = velocity(i, pos, pdata, fx, fy, tau, gamma_dot, L, trig[i, 0], trig[i, 1])
        vel[i, 0] = vx
        vel[i, 1] = vy
        vel[i, 2] = w


@njit(**JIT)
def first_non_finite(pos):
    for i in range(pos.shape[0]):
        for c in range(3):
            if not np.isfinite(pos[i, c]):
                return i
    return -1


# A step that moves a particle (relative to the host flow) by more than this fraction of the
# smallest width has left the regime where a harmonic contact force is resolved: the step is
# far beyond the stability bound, even if every number is still finite.
RUNAWAY = 0.5


@njit(**JIT)
def check(pos, motion, lim2):
    """A particle that went non-finite or moved by more than sqrt(lim2) relative to the host
    flow in the last step (the largest such), or -1."""
    for b in range(motion.shape[0]):
        if motion[b, M_BAD] != 0.0:
            return first_non_finite(pos)
    worst = -1
    top = lim2
    for b in range(motion.shape[0]):
        if motion[b, M_DISP] > top:
            top = motion[b, M_DISP]
            worst = int(motion[b, M_WHO])
    return worst


@njit(inline="always", **JIT)
def _column_max(a, c):
    m = a[0, c]
    for r in range(1, a.shape[0]):
        m = max(m, a[r, c])
    return m


# Constants passed to a compiled function from compiled code are typed as literals (1 is
# Literal[int](1)), each a compiled copy of its own beside the int64 one that run-time values
# get: ensure_list and stage_correct were compiled twice, ~5 s of the cold start. Callers pass
# np.int64(...) instead, an int64 like any run-time value.


@njit(**JIT)
def ensure_list(pos, world, body, pdata, n_arms, lists, u, motion, ints, L, offset, skin, step,
                strain_per_step, R_max, ahead, grow):
    """Rebuild the neighbour lists at this step if they may miss an arm pair; False on overflow.

    Looks ahead over the coming step (ahead clock units; its predictor and the step itself must
    stay within the skin too), whose motion is bounded by grow^2 times the last one's.
    R_max [D]: the largest bounding radius.
    """
    if ints[I_PAIRS] >= 0 and not needs_rebuild(_column_max(motion, M_SINCE),
                                          grow * grow * _column_max(motion, M_STEP),
                                          (step + ahead - ints[I_BUILD_STEP]) * abs(strain_per_step),
                                          R_max, skin):
        return True
    pairs, arm_pairs, fits = build(pos, world, body, n_arms, pdata[:, P_D].copy(),
                                   pdata[:, P_R].copy(), skin, L, offset, lists)
    if not fits:
        ints[I_PAIRS] = -1
        ints[I_NEED_PAIRS] = pairs
        ints[I_NEED_ARMS] = arm_pairs
        return False
    ints[I_PAIRS] = pairs
    ints[I_BUILD_STEP] = step
    ints[I_REBUILDS] += 1
    u[:] = 0.0
    motion[:, M_SINCE] = 0.0
    return True


@njit(inline="always", **JIT)
def _step_stages(pos, world, body, pdata, n_arms, lists, pslot, vel, pred, world_pred, u, motion,
                 trig, turns, L, gamma_dot, dt, offset, offset_new, integrator, kind):
    """Steps 2-5 of a step (module docstring) in parallel passes (disks: kernels.disks)."""
    nbr_start, rev_start, rev_k = lists.nbr_start, lists.rev_start, lists.rev_k
    disk = kind == KIND_DISK
    pair_forces(pos, world, pdata, lists, L, offset, pslot, kind)
    if integrator == HEUN:
        if disk:
            predict_disks(pos, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, dt,
                          vel, pred)
        else:
            stage_predict(pos, pdata, body, n_arms, pslot, nbr_start, rev_start, rev_k,
                          gamma_dot, L, dt, vel, pred, world_pred, trig)
        pair_forces(pred, world_pred, pdata, lists, L, offset_new, pslot, kind)
    if disk:
        correct_disks(pos, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, dt,
                      offset_new, vel, pred, u, motion, turns, integrator, vel)
    else:
        stage_correct(pos, pdata, body, n_arms, pslot, nbr_start, rev_start, rev_k,
                      gamma_dot, L, dt, offset_new, vel, pred, world, u, motion, trig, turns,
                      integrator, vel)


@njit(inline="always", **JIT)
def _advance(pos, world, body, pdata, n_arms, lists, slots, work, ints,
             L, gamma_dot, dt, skin, integrator, step, n_steps, check_every, kind, threads):
    """Advance the state by up to n_steps steps (the step order is in the module docstring).

    pos (N, 3) [D, D, rad] x, y, theta, updated in place; world (N, A, 4) its arms.
    lists: a neighbours.NeighbourLists; slots: a contacts.Slots.
    work: a Work; trig holds cos, sin of theta at the state (kept in step with pos by the
    caller: `arms.update_world`) and at the predictor.
    ints (5,) int64 bookkeeping, updated in place: [n_pairs (-1: build at the next step),
    build_step, rebuilds, pairs needed on OVERFLOW or the bad particle on UNSTABLE, arm pairs
    needed on OVERFLOW].
    kind: the pair kernel, a contacts.KIND_* flag (contacts.pair_kind).
    threads: numba's thread count (numba.get_num_threads(), which compiled code cannot call
    and still be cached); on one thread, disks fuse their passes (disks.sweep_disks).
    Returns (status, steps done). Stops early on OVERFLOW (grow lists, call again) and on
    UNSTABLE (a non-finite coordinate, or a step moving a particle by more than RUNAWAY D_min
    relative to the host flow; ints[I_BAD] names the particle, and the caller falls back on its
    last good copy of the state).
    """
    pslot = slots.pslot
    vel, pred, world_pred, u, motion, trig, turns, force = work
    strain_per_step = gamma_dot * dt
    heun = integrator == HEUN
    # disks skip their angles' cos and sin and their arms (kernels.disks), and on one thread
    # do their forces and each stage in one pass (disks.sweep_disks)
    serial = kind == KIND_DISK and threads == 1
    if serial:
        force[:] = 0.0   # (sweep_disks leaves it zero; this call does not rely on others)
    R_max = pdata[:, P_R].max()
    lim2 = (RUNAWAY * pdata[:, P_D].min()) ** 2
    for s in range(n_steps):
        n_now = step + s
        offset = box_strain(n_now, strain_per_step) * L
        if not ensure_list(pos, world, body, pdata, n_arms, lists, u, motion, ints, L, offset,
                           skin, n_now, strain_per_step, R_max, np.int64(1), 1.0):
            return OVERFLOW, s
        offset_new = box_strain(n_now + 1, strain_per_step) * L
        if serial:
            if heun:
                sweep_disks(np.int64(SWEEP_PREDICT), pos, pdata, lists, L, offset, force,
                            gamma_dot, dt, offset_new, pos, vel, pred, u, motion, turns, vel)
                sweep_disks(np.int64(SWEEP_HEUN), pred, pdata, lists, L, offset_new, force,
                            gamma_dot, dt, offset_new, pos, vel, pred, u, motion, turns, vel)
            else:
                sweep_disks(np.int64(SWEEP_EULER), pos, pdata, lists, L, offset, force,
                            gamma_dot, dt, offset_new, pos, vel, pred, u, motion, turns, vel)
        else:
            _step_stages(pos, world, body, pdata, n_arms, lists, pslot, vel, pred, world_pred,
                         u, motion, trig, turns, L, gamma_dot, dt, offset, offset_new,
                         integrator, kind)
        if check_every > 0 and (s + 1) % check_every == 0:
            bad = check(pos, motion, lim2)
            if bad >= 0:
                ints[I_BAD] = bad
                return UNSTABLE, s + 1
    return OK, n_steps


@njit(**JIT)
def advance(pos, world, body, pdata, n_arms, lists, slots, work, ints,
            L, gamma_dot, dt, skin, integrator, step, n_steps, check_every, kind, threads=0):
    """_advance with a branched pair kernel (kind: KIND_GENERAL or KIND_DISK)."""
    return _advance(pos, world, body, pdata, n_arms, lists, slots, work, ints, L, gamma_dot,
                    dt, skin, integrator, step, n_steps, check_every, kind, threads)


@njit(**JIT)
def advance_large(pos, world, body, pdata, n_arms, lists, slots, work, ints,
                  L, gamma_dot, dt, skin, integrator, step, n_steps, check_every):
    """_advance with the large-system kernel (KIND_LARGE), a separate entry so that runs of
    small systems never compile it (contacts.pair_forces)."""
    return _advance(pos, world, body, pdata, n_arms, lists, slots, work, ints, L, gamma_dot,
                    dt, skin, integrator, step, n_steps, check_every, KIND_LARGE, 0)


@njit(**JIT)
def measure(pos, world, pdata, lists, slots, L, gamma_dot, offset, forces, theta_dot, trig):
    """Forces and observables at the current state (sampled steps only, never in advance()).

    Fills forces (N, 3) [k_e/D, k_e] with F_x, F_y, tau and theta_dot (N,) [1/t0] with Eq. (14)
    at this state. Returns (7,): elastic energy [k_e], L^2 P_xx, P_xy, P_yx, P_yy of Eq. (24),
    contacting arm pairs, of which side-to-side.
    """
    nbr_start, rev_start, rev_k = lists.nbr_start, lists.rev_start, lists.rev_k
    pslot, pext = slots.pslot, slots.pext
    pair_extras(pos, world, pdata, lists, L, offset, pslot, pext)
    for i in range(pos.shape[0]):
        fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
        forces[i, 0] = fx
        forces[i, 1] = fy
        forces[i, 2] = tau
        theta_dot[i] = velocity(i, pos, pdata, fx, fy, tau, gamma_dot, L, trig[i, 0], trig[i, 1])[2]
    return sum_extras(pext, nbr_start[pos.shape[0]])
