"""the adaptive integrator: an embedded Heun-Euler pair with local error control.

Each step is a Heun step (the paper's scheme, the same kernels as dynamics.advance); the
difference between its Euler and Heun results, dt |v(r~) - v(r)| / 2, estimates the local error
of the Euler solution, in D for displacements and, times the particle's bounding radius R_i,
for rotations. A step whose error norm (kernels.norms: the largest over particles by default,
the root mean square, or a percentile) exceeds tol [D] is rejected and retried shorter; an
accepted one sets the next step from (tol / err)^(1/2) (first-order estimate), growing at most
2x per step and never beyond dt_max, the stability-bounded largest step.

Time is counted in integer ticks, so that strain = ticks x gamma_dot x tick exactly and the
Lees-Edwards offset comes from an integer counter as in the fixed-step schemes; steps are whole
numbers of ticks, at most max_ticks (dt_max / tick; TICKS when the tick is dt_max / TICKS).

The stability limit (`measured`). With measured == 0 every step is at most max_ticks, set by
the caller from the a-priori bound dt_max (limits.stability_bound). With measured == 1 the
spectral radius rho of the velocity Jacobian is measured along the run (kernels.spectral: a few
nonlinear power iterations on force differences at the state) and each step is at most
HEUN_SPAN / rho, with rho the estimate times SAFETY_RHO (kernels.rkc's rule, kept on its grid
and capped by the a-priori rho_bound): Heun's amplification 1 - z + z^2/2 has modulus <= 1 for
0 <= z <= 2. rho is refreshed every REFRESH accepted steps and after a rejected step whose
length that limit set (once per state), and not estimated while steps are short enough for
the a-priori bound. The
controller's state is then the RKC controller's word (kernels.rkc.pack: next step, rho's grid
point, steps since the estimate), so a checkpoint continues bit for bit.

Two ways to advance (`exact`): exactly by n ticks, the last step clipped to land on the end
(what a state at a requested time needs), or only by whole steps of the controller's own
choosing, stopping before the step that would pass the end. The second leaves the sequence of
steps independent of where calls end: `Simulation` advances its trajectory that way and reaches
a requested time by an exact branch from it, which the next call discards (simulation.py).
"""

import numpy as np
from numba import njit, prange

from .arms import orient_turned
from .box import box_strain
from .contacts import gather, pair_forces
from .disks import (
    SWEEP_ERROR,
    SWEEP_PREDICT,
    correct_disks,
    error_disks,
    predict_disks,
    repredict_disks,
    sweep_disks,
)
from .dynamics import (
    ensure_list,
    first_non_finite,
    stage_correct,
    stage_predict,
    velocity,
)
from .jit import JIT, PJIT
from .layout import ADAPTIVE, I_BAD, KIND_DISK, KIND_LARGE, OK, OVERFLOW, P_R, UNSTABLE
from .norms import error_norm, euler_heun_error
from .rkc import SAFETY_RHO, n_of, pack, rho_of, unpack
from .spectral import spectral_radius

# The norm of the per-particle errors that the controller holds at tol (kernels.norms): the
# largest (every particle's local error below tol; the default, the one
# benchmarks/studies/speed_vs_error.py validates on every scene), the root mean square (the
# usual norm of ODE solvers) or a percentile. In dense nematic rods the max norm keeps steps
# short (a torque that jumps as two rods pass through parallel makes one particle's
# Euler-Heun difference O(dt), not O(dt^2), somewhere in the system at nearly every step); rms
# there runs at the stability bound (docs/performance.md).
SAFETY = 0.9
GROW_MAX = 2.0
SHRINK_MIN = 0.2
# actl (4,) int64 carried between calls: [ticks per step now (with measured: the RKC word),
# force evaluations, rejected steps, accepted steps]; actl[0] is the controller's state, part
# of the integrator's state (checkpointed with it)
ERR = 3               # column of the error in the (N, 4) scratch of _stage_error
HEUN_SPAN = 2.0       # Heun's real-axis stability interval, |1 - z + z^2/2| <= 1 for 0 <= z <= 2
# accepted steps between two estimates of rho (at most 255, the word's field): an estimate
# costs 4-12 force evaluations, 1-5 % of 200 steps (docs/performance.md, "Each scheme's bias":
# adaptive:stability=measured against adaptive:dt=0.66, the same cap unmeasured)
REFRESH = 200


@njit(inline="always", **JIT)
def _controller(word, measured):
    """(next step [ticks], rho's grid point, accepted steps since rho was estimated) from the
    controller state: ticks alone, or with measured the RKC word."""
    if measured:
        k, n, since, _ = unpack(word)
        return k, n, since
    return word, 0, 0


@njit(inline="always", **JIT)
def _stable_ticks(rho, tick, max_ticks):
    """The longest step [ticks] that keeps h rho within HEUN_SPAN, in [1, max_ticks]: a
    radius of 0 (no contact, no shear) or too small to matter gives max_ticks."""
    x = HEUN_SPAN / (rho * tick) if rho > 0.0 else np.inf
    return max(1, int(x)) if x < max_ticks else max_ticks


@njit(**PJIT)
def _stage_error(pred, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, dt, vel,
                 trig, err):
    """err (N, 4): the velocities v2, w2 at the predictor (for the corrector) and
    err_i = dt/2 max(|v2 - v1|, R_i |w2 - w1|), the Euler-Heun difference of particle i."""
    for i in prange(pred.shape[0]):
        fx, fy, tau = gather(i, pslot, nbr_start, rev_start, rev_k)
        vx, vy, w = velocity(i, pred, pdata, fx, fy, tau, gamma_dot, L, trig[i, 2], trig[i, 3])
        err[i, 0] = vx
        err[i, 1] = vy
        err[i, 2] = w
        err[i, ERR] = euler_heun_error(vx, vy, w, vel[i, 0], vel[i, 1], vel[i, 2], pdata[i, P_R],
                                       dt)


@njit(inline="always", **JIT)
def _advance_adaptive(pos, world, body, pdata, n_arms, lists, slots, work, err, ints, actl,
                      L, gamma_dot, tick, tol, skin, step, n_ticks, max_ticks, exact, kind,
                      norm, threads, rw, measured, rho_bound):
    """Advance by adaptive Heun-Euler steps of at most max_ticks ticks (module docstring):
    by exactly n_ticks ticks (exact != 0), or by the controller's whole steps as far as they
    fit in n_ticks (exact == 0).

    Arrays as in dynamics.advance; err (N, 4) scratch (_stage_error); actl (4,) the controller
    state; norm: layout.norm_code of the error norm (err's column ERR is reordered by a
    percentile); threads: as in dynamics.advance; measured: 1 to limit steps by the measured
    spectral radius (module docstring), with rw a kernels.rkc.RkcWork of N rows for its
    scratch and rho_bound [1/t0] the a-priori bound; 0 (rw may be empty): max_ticks only.
    Returns (status, ticks done).
    """
    nbr_start, rev_start, rev_k = lists.nbr_start, lists.rev_start, lists.rev_k
    pslot = slots.pslot
    vel, pred, world_pred, u, motion, trig, turns, force = work
    R_max = pdata[:, P_R].max()
    # disks: no angles' cos and sin, no arms, no torques, stages of their own (kernels.disks);
    # on one thread, each stage in one pass with its forces
    disk = kind == KIND_DISK
    serial = disk and threads == 1 and measured == 0
    if serial:
        force[:] = 0.0   # (sweep_disks leaves it zero; this call does not rely on others)
    spt = gamma_dot * tick
    done = 0
    # the last step as the controller would take it again (the list's look-ahead scales by it)
    k_ctl, n, since = _controller(actl[0], measured)
    k_last = min(k_ctl, max_ticks)
    if measured and since < REFRESH:
        k_last = min(k_last, _stable_ticks(rho_of(n, rho_bound), tick, max_ticks))
    have_v1 = False
    while done < n_ticks:
        now = step + done
        k_ctl, n, since = _controller(actl[0], measured)
        k = min(k_ctl, max_ticks)
        capped = False    # the measured limit set this step's length
        if measured and since < REFRESH:
            k_stable = _stable_ticks(rho_of(n, rho_bound), tick, max_ticks)
            if k > k_stable:
                k, capped = k_stable, True
        if k > n_ticks - done:
            if exact == 0:
                break
            k = n_ticks - done
            capped = False
        k = max(k, 1)
        offset = box_strain(now, spt) * L
        if not have_v1:
            if not ensure_list(pos, world, body, pdata, n_arms, lists, u, motion, ints, L,
                               offset, skin, now, spt, R_max, k, k / max(k_last, 1)):
                return OVERFLOW, done
            if not serial:
                pair_forces(pos, world, pdata, lists, L, offset, pslot, kind)
            actl[1] += 1
        dt = k * tick
        offset_new = box_strain(now + k, spt) * L
        # stage 1 velocities come from the state's forces: recomputed only after an accepted step
        if not have_v1:
            if serial:
                sweep_disks(np.int64(SWEEP_PREDICT), pos, pdata, lists, L, offset, force,
                            gamma_dot, dt, offset_new, pos, vel, pred, u, motion, turns, err)
            elif disk:
                predict_disks(pos, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L,
                              dt, vel, pred)
            else:
                stage_predict(pos, pdata, body, n_arms, pslot, nbr_start, rev_start, rev_k,
                              gamma_dot, L, dt, vel, pred, world_pred, trig)
            have_v1 = True
        elif disk:
            repredict_disks(pos, dt, vel, pred)
        else:
            _repredict(pos, body, n_arms, dt, vel, pred, world_pred, trig)
        # an estimate is due; a step that the a-priori bound keeps stable needs none (it stays
        # due). vel is F(pos); the iteration overwrites the forces and world_pred: predict again
        if measured and since >= REFRESH and k * tick * rho_bound > HEUN_SPAN:
            rho, evals = spectral_radius(pos, world_pred, body, pdata, n_arms, lists, pslot, L,
                                         gamma_dot, offset, trig, vel, rw.ev, rw.fs, rw.yb,
                                         kind)
            actl[1] += evals
            n, since = n_of(SAFETY_RHO * rho, rho_bound), 0
            actl[0] = pack(k_ctl, n, since, 0)
            k_stable = _stable_ticks(rho_of(n, rho_bound), tick, max_ticks)
            if k > k_stable:
                k, capped = k_stable, True
            dt = k * tick
            offset_new = box_strain(now + k, spt) * L
            if disk:
                repredict_disks(pos, dt, vel, pred)
            else:
                _repredict(pos, body, n_arms, dt, vel, pred, world_pred, trig)
        actl[1] += 1
        if serial:
            sweep_disks(np.int64(SWEEP_ERROR), pred, pdata, lists, L, offset_new, force,
                        gamma_dot, dt, offset_new, pos, vel, pred, u, motion, turns, err)
        else:
            pair_forces(pred, world_pred, pdata, lists, L, offset_new, pslot, kind)
            if disk:
                error_disks(pred, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, dt,
                            vel, err)
            else:
                _stage_error(pred, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L,
                             dt, vel, trig, err)
        e = error_norm(err[:, ERR], tol, norm)
        if not np.isfinite(e):
            ints[I_BAD] = first_non_finite(pred)
            return UNSTABLE, done
        if e > 1.0 and k > 1:
            actl[2] += 1
            fac = max(SHRINK_MIN, SAFETY / np.sqrt(e))
            if measured:   # rho again if it set the step, unless it was estimated at this state
                actl[0] = pack(max(1, int(k * fac)), n, REFRESH if capped and since > 0
                               else since, 0)
            else:
                actl[0] = max(1, int(k * fac))
            continue
        if disk:
            correct_disks(pos, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L, dt,
                          offset_new, vel, pred, u, motion, turns, np.int64(ADAPTIVE), err)
        else:
            stage_correct(pos, pdata, body, n_arms, pslot, nbr_start, rev_start, rev_k,
                          gamma_dot, L, dt, offset_new, vel, pred, world, u, motion, trig,
                          turns, np.int64(ADAPTIVE), err)
        done += k
        actl[3] += 1
        have_v1 = False
        k_last = k
        fac = GROW_MAX if e == 0.0 else min(GROW_MAX, max(SHRINK_MIN, SAFETY / np.sqrt(e)))
        # a step clipped to land on an event or to the measured bound does not steer the
        # controller's step
        if k == k_ctl:
            k_ctl = min(max_ticks, max(1, int(k * fac)))
        actl[0] = pack(k_ctl, n, min(since + 1, REFRESH), 0) if measured else k_ctl
    bad = first_non_finite(pos)
    if bad >= 0:
        ints[I_BAD] = bad
        return UNSTABLE, done
    return OK, done


@njit(**JIT)
def advance_adaptive(pos, world, body, pdata, n_arms, lists, slots, work, err, ints, actl,
                     L, gamma_dot, tick, tol, skin, step, n_ticks, max_ticks, exact, kind,
                     norm, threads, rw, measured, rho_bound):
    """_advance_adaptive with a branched pair kernel (kind: KIND_GENERAL or KIND_DISK)."""
    return _advance_adaptive(pos, world, body, pdata, n_arms, lists, slots, work, err, ints,
                             actl, L, gamma_dot, tick, tol, skin, step, n_ticks, max_ticks,
                             exact, kind, norm, threads, rw, measured, rho_bound)


@njit(**JIT)
def advance_adaptive_large(pos, world, body, pdata, n_arms, lists, slots, work, err, ints,
                           actl, L, gamma_dot, tick, tol, skin, step, n_ticks, max_ticks, exact,
                           norm, rw, measured, rho_bound):
    """_advance_adaptive with the large-system kernel (KIND_LARGE; dynamics.advance_large)."""
    return _advance_adaptive(pos, world, body, pdata, n_arms, lists, slots, work, err, ints,
                             actl, L, gamma_dot, tick, tol, skin, step, n_ticks, max_ticks,
                             exact, KIND_LARGE, norm, 0, rw, measured, rho_bound)


@njit(**PJIT)
def _repredict(pos, body, n_arms, dt, vel, pred, world_pred, trig):
    """The predictor r + dt v(r) again, for a shorter retry of a rejected step."""
    for i in prange(pos.shape[0]):
        pred[i, 0] = pos[i, 0] + dt * vel[i, 0]
        pred[i, 1] = pos[i, 1] + dt * vel[i, 1]
        pred[i, 2] = pos[i, 2] + dt * vel[i, 2]
        orient_turned(body[i], n_arms[i], pos[i, 2], dt * vel[i, 2], trig[i], 2, world_pred[i])
