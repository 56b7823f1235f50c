"""the stabilised explicit integrator: second-order Runge-Kutta-Chebyshev (RKC2) with error control.

Why RKC2. The Jacobian of Eqs. (13)-(14) is -M H plus O(gamma_dot) flow terms, with M H
similar to a positive semi-definite matrix (limits.stability_bound): its spectrum is real and
dissipative, the case Chebyshev methods are built for. An s-stage RKC2 step (Sommeijer,
Shampine and Verwer, J. Comput. Appl. Math. 88, 315 (1997); Verwer, Sommeijer and Hundsdorfer,
J. Comput. Phys. 201, 61 (2004)) is stable for h rho <= beta(s) ~ 0.653 (s^2 - 1) with the
default damping eps = 2/13, so the force evaluations per unit time fall like 1/s where the
physics allows long steps. The damping is the caller's (w0 = 1 + eps/s^2, passed down as eps):
at 2/13 the stability polynomial keeps |R| near 0.95 on the stiff part [-beta, -0.1 beta] of
the interval, so stiff contact modes are hardly damped from step to step; at eps = 5 |R| <=
0.38 there (from 10 stages on) on an interval of beta(s) ~ 0.43 s^2. ROCK2 (Abdulle and
Medovikov, Numer. Math. 90, 1 (2001)) reaches ~0.81 s^2, 20 % more per stage, but its
coefficients are tabulated per stage count (orthogonal polynomials computed once, offline) and
its embedded estimate needs one more evaluation per step; RKC2's three-term recurrence is
closed-form at any s and its error estimate comes from the end values that the next step
reuses. RKC2 is the simpler one to keep exact and reproducible.

A step of h = k ticks from y_n (rkc.f's recurrence, F(Y) the velocities of Eqs. (13)-(14)):
    Y_0 = y_n, Y_1 = Y_0 + mu~_1 h F(Y_0),
    Y_j = (1 - mu_j - nu_j) Y_0 + mu_j Y_{j-1} + nu_j Y_{j-2} + mu~_j h F(Y_{j-1})
          + gamma~_j h F(Y_0),   j = 2..s,     y_{n+1} = Y_s.
Stage j sees the Lees-Edwards offset of its own time t_n + c_j h; the stages are not wrapped
(positions unwrapped from y_n, so the host-flow velocity never jumps), and y_{n+1} is wrapped
once. The error estimate is 0.8 (y_n - y_{n+1}) + 0.4 h (F(y_n) + F(y_{n+1})), per particle
as the adaptive scheme's (displacement, and rotation times the bounding radius R_i [D]), under
a norm of kernels.norms at tol [D]; F(y_{n+1}) is the next step's F(y_n) when no coordinate
wrapped and the neighbour list was not rebuilt (then the bits are the same: the forces depend
only on the state), so a step costs s force evaluations.

Stage count: the smallest s >= 2 with beta(s) = (1 + w_0)/w_1 >= h rho (where the Chebyshev
argument w0 + w1 h lambda reaches -1; the polynomial stays stable a little beyond, most with
few stages and strong damping), at most RKC_STAGES_MAX; the step is shortened where even that is
not enough. rho, the spectral radius, comes from a few nonlinear power iterations on force
differences at the state (kernels.spectral: each iteration one force evaluation), times
SAFETY_RHO, capped by the a-priori
bound 2 Z_MAX lambda_1 of limits.stability_bound (passed in as rho_bound). It is refreshed
every REFRESH accepted steps and after a rejected step (once per state: the same state gives
the same estimate), and skipped while steps are short enough for two stages at rho_bound
(then rho_bound sets the stage count: 2).

Steps are chosen by a PI controller (Gustafsson; Hairer and Wanner, Solving ODEs II, IV.2):
h_new = h PI_SAFETY err^-PI_ALPHA err_prev^PI_BETA, growth at most GROW_MAX, whose steady
state sits at err = PI_SAFETY^(1/(PI_ALPHA - PI_BETA)) = 0.35 tol; after a rejection
h SAFETY err^(-1/3). Time is counted in integer ticks with `exact` as in kernels.adaptive.
The controller's whole state (next step, rho, steps since the refresh, the last error) is
integers packed into one int64 word, actl[0]: a checkpoint that stores it continues bit for
bit (rho and the last error are kept on grids of 2^(1/64) and 2^(1/32); rho rounded up).
"""

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .arms import orient
from .box import box_strain
from .contacts import gather, pair_forces
from .dynamics import (
    ensure_list,
    first_non_finite,
    place,
    stage_euler,
    track_motion,
    velocity,
)
from .jit import JIT, PJIT
from .layout import (
    I_BAD,
    I_REBUILDS,
    KIND_LARGE,
    M_BAD,
    M_DISP,
    M_SINCE,
    M_STEP,
    M_WHO,
    MOTION_BLOCK,
    OK,
    OVERFLOW,
    P_R,
    RKC_CLOSED_FORM,
    RKC_STAGES_MAX,
    UNSTABLE,
)
from .norms import error_norm
from .spectral import shifted, spectral_radius

SAFETY = 0.8
GROW_MAX = 2.0
SHRINK_MIN = 0.2
PI_ALPHA = 0.7 / 3.0   # PI exponents for an error estimate of O(h^3)
PI_BETA = 0.4 / 3.0
PI_SAFETY = 0.9        # steady err/tol = PI_SAFETY^10: 0.35 (0.8 would give 0.11, 1.5x shorter steps)
SAFETY_RHO = 1.2    # on the power-iteration estimate (rkc.f takes 1.2 as well)
REFRESH = 25        # accepted steps between two estimates of rho

# the controller word actl[0]: bits 0-23 the next step [ticks], 24-35 n with
# rho = rho_bound 2^(-n/64), 36-43 accepted steps since rho was estimated (REFRESH: estimate
# before the next try), 44-55 m with err_prev = 2^((m - 2048)/32)
K_BITS, N_BITS, S_BITS, E_BITS = 24, 12, 8, 12
RHO_GRID = 64.0
ERR_GRID = 32.0
ERR_ZERO = 2048


@njit(**JIT)
def pack(k, n, since, m):
    """The controller word from its four fields (module docstring)."""
    return (np.int64(k) | (np.int64(n) << K_BITS) | (np.int64(since) << (K_BITS + N_BITS))
            | (np.int64(m) << (K_BITS + N_BITS + S_BITS)))


@njit(**JIT)
def unpack(word):
    """(k [ticks], n, since, m) from a controller word."""
    k = word & ((1 << K_BITS) - 1)
    n = (word >> K_BITS) & ((1 << N_BITS) - 1)
    since = (word >> (K_BITS + N_BITS)) & ((1 << S_BITS) - 1)
    m = (word >> (K_BITS + N_BITS + S_BITS)) & ((1 << E_BITS) - 1)
    return k, n, since, m


def initial_word(k):
    """A controller at its start: a first step of k ticks, rho to be estimated first."""
    return int(pack(max(1, min(int(k), (1 << K_BITS) - 1)), 0, REFRESH, ERR_ZERO))


@njit(inline="always", **JIT)
def rho_of(n, rho_bound):
    return rho_bound * 2.0 ** (-n / RHO_GRID)


@njit(inline="always", **JIT)
def n_of(rho, rho_bound):
    """The grid point at or above rho (<= rho_bound)."""
    if not rho > 0.0:
        return (1 << N_BITS) - 1
    n = int(np.floor(-RHO_GRID * np.log2(min(rho, rho_bound) / rho_bound)))
    return min(max(n, 0), (1 << N_BITS) - 1)


@njit(inline="always", **JIT)
def _m_of(err):
    m = int(np.rint(ERR_GRID * np.log2(max(err, 1e-30)))) + ERR_ZERO
    return min(max(m, 0), (1 << E_BITS) - 1)


@njit(inline="always", **JIT)
def _chebyshev_derivatives(s, w0):
    """(T_s'(w0), T_s''(w0)) by the three-term recurrence of coefficients: no cancellation at
    w0 near 1, where w0^2 - 1 loses its digits."""
    dzjm1, dzjm2, d2zjm1, d2zjm2 = 1.0, 0.0, 0.0, 0.0
    zjm1, zjm2 = w0, 1.0
    for _ in range(2, s + 1):
        zj = 2.0 * w0 * zjm1 - zjm2
        dzj = 2.0 * w0 * dzjm1 - dzjm2 + 2.0 * zjm1
        d2zj = 2.0 * w0 * d2zjm1 - d2zjm2 + 4.0 * dzjm1
        zjm2, zjm1 = zjm1, zj
        dzjm2, dzjm1 = dzjm1, dzj
        d2zjm2, d2zjm1 = d2zjm1, d2zj
    return dzjm1, d2zjm1


@njit(**JIT)
def chebyshev_w(s, eps):
    """(w0, w1) of an s-stage RKC2 with damping eps >= 0 (a run's default: layout.RKC_DAMPING):
    w0 = 1 + eps/s^2, w1 = T_s'(w0) / T_s''(w0). From eps >= RKC_CLOSED_FORM on in closed
    form (rkc.f's), below by the recurrence (the closed form divides by sqrt(w0^2 - 1), 0 at
    eps = 0); the two agree to 1e-13 where they meet."""
    w0 = 1.0 + eps / (s * s)
    if eps < RKC_CLOSED_FORM:
        d1, d2 = _chebyshev_derivatives(s, w0)
        return w0, d1 / d2
    t1 = w0 * w0 - 1.0
    t2 = np.sqrt(t1)
    arg = s * np.log(w0 + t2)
    w1 = np.sinh(arg) * t1 / (np.cosh(arg) * s * t2 - w0 * np.sinh(arg))
    return w0, w1


@njit(**JIT)
def stage_bound(s, eps):
    """beta(s) = (1 + w0)/w1: the real-axis stability interval [-beta, 0] of h lambda for s
    stages at damping eps, where w0 + w1 h lambda reaches -1 (|T_s| <= 1 on [-1, 1])."""
    w0, w1 = chebyshev_w(s, eps)
    return (1.0 + w0) / w1


@njit(**JIT)
def stages_for(h_rho, eps):
    """The smallest s in [2, RKC_STAGES_MAX] with stage_bound(s, eps) >= h_rho (the largest
    if none). The search counts up from a lower bound that holds at any eps >= 0: beta(s) <=
    (2/3)(s^2 - 1), its value at eps = 0 (tests/test_rkc.py), so no s below
    sqrt(1.5 h_rho + 1) reaches h_rho."""
    s = min(max(2, int(np.sqrt(1.5 * max(h_rho, 0.0) + 1.0))), RKC_STAGES_MAX)
    while s < RKC_STAGES_MAX and stage_bound(s, eps) < h_rho:
        s += 1
    return s


@njit(**JIT)
def coefficients(s, coef, eps):
    """coef (>= s + 1, 5): per stage j = 1..s at damping eps, mu_j, nu_j, mu~_j, gamma~_j and
    c_j (the stage time in units of h) of the recurrence in the module docstring (rkc.f,
    subroutine step)."""
    w0, w1 = chebyshev_w(s, eps)
    bjm1 = 1.0 / (4.0 * w0 * w0)
    bjm2 = bjm1
    coef[1, 0] = 0.0
    coef[1, 1] = 0.0
    coef[1, 2] = w1 * bjm1
    coef[1, 3] = 0.0
    coef[1, 4] = w1 * bjm1
    zjm1, zjm2, dzjm1, dzjm2, d2zjm1, d2zjm2 = w0, 1.0, 1.0, 0.0, 0.0, 0.0
    thjm1, thjm2 = coef[1, 4], 0.0
    for j in range(2, s + 1):
        zj = 2.0 * w0 * zjm1 - zjm2
        dzj = 2.0 * w0 * dzjm1 - dzjm2 + 2.0 * zjm1
        d2zj = 2.0 * w0 * d2zjm1 - d2zjm2 + 4.0 * dzjm1
        bj = d2zj / (dzj * dzj)
        ajm1 = 1.0 - zjm1 * bjm1
        mu = 2.0 * w0 * bj / bjm1
        nu = -bj / bjm2
        mus = mu * w1 / w0
        thj = mu * thjm1 + nu * thjm2 + mus * (1.0 - ajm1)
        coef[j, 0] = mu
        coef[j, 1] = nu
        coef[j, 2] = mus
        coef[j, 3] = -mus * ajm1
        coef[j, 4] = thj
        bjm2, bjm1 = bjm1, bj
        zjm2, zjm1 = zjm1, zj
        dzjm2, dzjm1 = dzjm1, dzj
        d2zjm2, d2zjm1 = d2zjm1, d2zj
        thjm2, thjm1 = thjm1, thj


class RkcWork(NamedTuple):
    """The RKC scheme's scratch, N particles (float64)."""

    f0: np.ndarray      # (N, 3) [D/t0, D/t0, 1/t0] velocities at the state
    fs: np.ndarray      # (N, 3) velocities at the end of the step
    ya: np.ndarray      # (N, 3) [D, D, rad] stage values, two in turn (not wrapped)
    yb: np.ndarray      # (N, 3)
    ev: np.ndarray      # (N, 3) the power iteration's vector
    err: np.ndarray     # (N,) [D] per-particle error estimate
    wraps: np.ndarray   # (n_blocks,) 1 where the end of a step wrapped a coordinate
    coef: np.ndarray    # (RKC_STAGES_MAX + 1, 5) the stage coefficients (coefficients)


def make_rkc_work(N):
    n_blocks = (N + MOTION_BLOCK - 1) // MOTION_BLOCK
    return RkcWork(np.zeros((N, 3)), np.zeros((N, 3)), np.zeros((N, 3)), np.zeros((N, 3)),
                   np.zeros((N, 3)), np.zeros(N), np.zeros(n_blocks),
                   np.zeros((RKC_STAGES_MAX + 1, 5)))


# -- stages -------------------------------------------------------------------------------------

@njit(**PJIT)
def _next_stage(pos, yprev, yprev2, out, f0, pdata, body, n_arms, pslot, nbr_start, rev_start,
                rev_k, gamma_dot, L, trig, world_s, mu, nu, hmus, hgam):
    """Y_j from Y_{j-1} (its forces in pslot, cos and sin of its angles in trig[:, 2:4]),
    Y_{j-2} and Y_0; out may be yprev2 (each row is read before it is written)."""
    w0 = 1.0 - mu - nu
    for i in prange(pos.shape[0]):
        fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
        v = velocity(i, yprev, pdata, fx, fy, tau, gamma_dot, L, trig[i, 2], trig[i, 3])
        for q in range(3):
            out[i, q] = (w0 * pos[i, q] + mu * yprev[i, q] + nu * yprev2[i, q] + hmus * v[q]
                         + hgam * f0[i, q])
        orient(body[i], n_arms[i], out[i, 2], trig[i], 2, world_s[i])


@njit(**PJIT)
def _end_error(pos, ys, f0, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, trig, h,
               fs, err):
    """fs = F(Y_s) and err_i = |0.8 (y_n - Y_s) + 0.4 h (F(y_n) + F(Y_s))| (R_i x rotation)."""
    for i in prange(pos.shape[0]):
        fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
        v = velocity(i, ys, pdata, fx, fy, tau, gamma_dot, L, trig[i, 2], trig[i, 3])
        for q in range(3):
            fs[i, q] = v[q]
        ex = 0.8 * (pos[i, 0] - ys[i, 0]) + 0.4 * h * (f0[i, 0] + v[0])
        ey = 0.8 * (pos[i, 1] - ys[i, 1]) + 0.4 * h * (f0[i, 1] + v[1])
        et = 0.8 * (pos[i, 2] - ys[i, 2]) + 0.4 * h * (f0[i, 2] + v[2])
        err[i] = max(np.sqrt(ex * ex + ey * ey), pdata[i, P_R] * abs(et))


@njit(**PJIT)
def _accept(pos, ys, pdata, body, n_arms, gamma_dot, L, dt, offset_new, world, u, motion, trig,
            turns, wraps):
    """y_{n+1} = Y_s wrapped once into the box, its arms, the motion bookkeeping of
    dynamics.stage_correct (neighbour list, finiteness), and per block whether a coordinate
    was wrapped."""
    n = pos.shape[0]
    for blk in prange(motion.shape[0]):
        m_since = 0.0
        m_step = 0.0
        m_disp = 0.0
        who = blk * MOTION_BLOCK
        bad = 0.0
        moved = 0.0
        for i in range(blk * MOTION_BLOCK, min(n, (blk + 1) * MOTION_BLOCK)):
            dx = ys[i, 0] - pos[i, 0]
            dy = ys[i, 1] - pos[i, 1]
            dth = ys[i, 2] - pos[i, 2]
            m_since, m_step, m_disp, who = track_motion(i, dx, dy, dth, dt, gamma_dot, L, pos,
                                                        pdata, u, m_since, m_step, m_disp, who)
            wrapped, finite = place(i, ys[i, 0], ys[i, 1], ys[i, 2], L, offset_new, pos, body,
                                    n_arms, trig, world, turns)
            if wrapped:
                moved = 1.0
            if not finite:
                bad = 1.0
        motion[blk, M_SINCE] = m_since
        motion[blk, M_STEP] = m_step
        motion[blk, M_DISP] = m_disp
        motion[blk, M_WHO] = who
        motion[blk, M_BAD] = bad
        wraps[blk] = moved


# -- the step loop ------------------------------------------------------------------------------

@njit(inline="always", **JIT)
def _stages(pos, body, pdata, n_arms, lists, pslot, rw, world_s, trig, L, gamma_dot, h, s,
            g0, dg, offset_new, kind, eps):
    """The s stages of one step from pos (velocities rw.f0) at damping eps, the last one's
    forces, F(Y_s) into rw.fs and the error estimate into rw.err. g0 + c dg: the box strain at
    stage time c (the last stage takes offset_new). Returns Y_s (rw.ya or rw.yb)."""
    nbr_start, rev_start, rev_k = lists.nbr_start, lists.rev_start, lists.rev_k
    coef = rw.coef
    coefficients(s, coef, eps)
    shifted(pos, rw.f0, h * coef[1, 2], rw.ya, body, n_arms, world_s, trig)   # y_1
    prev, prev2 = rw.ya, pos
    for j in range(2, s + 1):
        g = g0 + coef[j - 1, 4] * dg
        g -= np.floor(g + 0.5)
        pair_forces(prev, world_s, pdata, lists, L, g * L, pslot, kind)
        out = rw.yb if j % 2 == 0 else rw.ya
        _next_stage(pos, prev, prev2, out, rw.f0, pdata, body, n_arms, pslot, nbr_start,
                    rev_start, rev_k, gamma_dot, L, trig, world_s, coef[j, 0], coef[j, 1],
                    h * coef[j, 2], h * coef[j, 3])
        prev2 = prev
        prev = out
    pair_forces(prev, world_s, pdata, lists, L, offset_new, pslot, kind)
    _end_error(pos, prev, rw.f0, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, trig,
               h, rw.fs, rw.err)
    return prev


@njit(inline="always", **JIT)
def _velocities_at_state(pos, world, pdata, lists, pslot, L, gamma_dot, offset, f0, trig, kind):
    """f0 = F(y_n): the pair forces at the state, then Eqs. (13)-(14)."""
    pair_forces(pos, world, pdata, lists, L, offset, pslot, kind)
    stage_euler(pos, pdata, pslot, lists.nbr_start, lists.rev_start, lists.rev_k, gamma_dot, L,
                f0, trig)


@njit(inline="always", **JIT)
def _pi_step(k, e, m, max_ticks):
    """The PI controller after an accepted step of k ticks with error e [tol], the last
    error's grid point m: (next step [ticks], m of this error)."""
    e_prev = 2.0 ** ((m - ERR_ZERO) / ERR_GRID)
    ee = max(e, 1e-10)
    fac = PI_SAFETY * ee ** (-PI_ALPHA) * e_prev ** PI_BETA
    fac = min(GROW_MAX, max(SHRINK_MIN, fac))
    return min(max_ticks, max(1, int(k * fac))), _m_of(ee)


@njit(inline="always", **JIT)
def _advance_rkc(pos, world, body, pdata, n_arms, lists, slots, work, rw, ints, actl,
                 L, gamma_dot, tick, tol, skin, step, n_ticks, max_ticks, exact, kind, norm,
                 rho_bound, eps):
    """Advance by RKC2 steps of at most max_ticks ticks (module docstring): by exactly n_ticks
    ticks (exact != 0), or by the controller's whole steps as far as they fit (exact == 0).
    One loop in the order of a step, kept whole: each of its branches sets the controller word.

    Arrays as in adaptive.advance_adaptive; rw an RkcWork; actl (4,) int64: [controller word,
    force evaluations, rejected steps, accepted steps]; rho_bound [1/t0] the a-priori spectral
    bound; eps the damping (chebyshev_w). Returns (status, ticks done).
    """
    pslot = slots.pslot
    u, motion, trig, turns, world_s = work.u, work.motion, work.trig, work.turns, work.world_pred
    R_max = pdata[:, P_R].max()
    spt = gamma_dot * tick
    beta_max = stage_bound(RKC_STAGES_MAX, eps)
    beta_2 = stage_bound(2, eps)
    done = 0
    k_last = unpack(actl[0])[0]
    fresh = True      # a state not yet prepared: neighbour list, then F(y_n) unless reused
    have_f0 = False
    while done < n_ticks:
        now = step + done
        k_ctl, n, since, m = unpack(actl[0])
        offset = box_strain(now, spt) * L
        if fresh:
            built = ints[I_REBUILDS]
            if not ensure_list(pos, world, body, pdata, n_arms, lists, u, motion, ints, L,
                               offset, skin, now, spt, R_max, min(k_ctl, max_ticks),
                               min(k_ctl, max_ticks) / max(k_last, 1)):
                return OVERFLOW, done
            if ints[I_REBUILDS] != built:
                have_f0 = False
            fresh = False
        if not have_f0:
            _velocities_at_state(pos, world, pdata, lists, pslot, L, gamma_dot, offset, rw.f0,
                                 trig, kind)
            actl[1] += 1
            have_f0 = True
        k = min(k_ctl, max_ticks)
        # an estimate is due; a step that two stages keep stable even at the a-priori bound
        # needs none (it stays due): accuracy, not stability, limits such steps
        if since >= REFRESH and k * tick * rho_bound > beta_2:
            rho, evals = spectral_radius(pos, world_s, body, pdata, n_arms, lists, pslot, L,
                                         gamma_dot, offset, trig, rw.f0, rw.ev, rw.fs, rw.yb,
                                         kind)
            actl[1] += evals
            n, since = n_of(SAFETY_RHO * rho, rho_bound), 0
            actl[0] = pack(k_ctl, n, since, m)
        rho = rho_bound if since >= REFRESH else rho_of(n, rho_bound)
        if rho * k * tick > beta_max:
            k = max(1, int(beta_max / (rho * tick)))
        if k > n_ticks - done:
            if exact == 0:
                break
            k = n_ticks - done
        h = k * tick
        s = stages_for(h * rho, eps)
        ys = _stages(pos, body, pdata, n_arms, lists, pslot, rw, world_s, trig, L, gamma_dot,
                     h, s, box_strain(now, spt), k * spt, box_strain(now + k, spt) * L, kind,
                     eps)
        actl[1] += s
        e = error_norm(rw.err, tol, norm)
        if not np.isfinite(e):
            ints[I_BAD] = first_non_finite(ys)
            return UNSTABLE, done
        if e > 1.0 and k > 1:
            actl[2] += 1
            fac = max(SHRINK_MIN, SAFETY * e ** (-1.0 / 3.0))
            actl[0] = pack(max(1, int(k * fac)), n, REFRESH if since > 0 else 0, m)
            continue
        _accept(pos, ys, pdata, body, n_arms, gamma_dot, L, h, box_strain(now + k, spt) * L,
                world, u, motion, trig, turns, rw.wraps)
        actl[3] += 1
        done += k
        fresh = True
        have_f0 = rw.wraps.max() == 0.0
        if have_f0:
            rw.f0[:] = rw.fs
        k_last = k
        if k == k_ctl:   # a step shortened to land on the end does not steer the controller
            k_ctl, m = _pi_step(k, e, m, max_ticks)
        actl[0] = pack(k_ctl, n, min(since + 1, REFRESH), m)
    bad = first_non_finite(pos)
    if bad >= 0:
        ints[I_BAD] = bad
        return UNSTABLE, done
    return OK, done


@njit(**JIT)
def advance_rkc(pos, world, body, pdata, n_arms, lists, slots, work, rw, ints, actl, L,
                gamma_dot, tick, tol, skin, step, n_ticks, max_ticks, exact, kind, norm,
                rho_bound, eps):
    """_advance_rkc with a branched pair kernel (kind: KIND_GENERAL or KIND_DISK)."""
    return _advance_rkc(pos, world, body, pdata, n_arms, lists, slots, work, rw, ints, actl, L,
                        gamma_dot, tick, tol, skin, step, n_ticks, max_ticks, exact, kind, norm,
                        rho_bound, eps)


@njit(**JIT)
def advance_rkc_large(pos, world, body, pdata, n_arms, lists, slots, work, rw, ints, actl, L,
                      gamma_dot, tick, tol, skin, step, n_ticks, max_ticks, exact, norm,
                      rho_bound, eps):
    """_advance_rkc with the large-system kernel (KIND_LARGE; dynamics.advance_large)."""
    return _advance_rkc(pos, world, body, pdata, n_arms, lists, slots, work, rw, ints, actl, L,
                        gamma_dot, tick, tol, skin, step, n_ticks, max_ticks, exact,
                        KIND_LARGE, norm, rho_bound, eps)
