"""the stepping engine: a system, its evolving state, and the buffers the kernels need.

This is the Python API for scripts:

    >>> from sheargear import shapes, System, Species, Simulation
    >>> system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=64, phi=0.6)
    >>> sim = Simulation(system, gamma_dot=1e-3, seed=1)
    >>> sim.run(1000)                 # Heun steps of dt = 0.02
    >>> sim.forces()                  # (N, 3): F_x, F_y, tau
    >>> sim.measure()["pressure"]

Units: D = 1, k_e = 1, t0 = D^2 k_d / k_e = 1 (k_d = 1).
"""

import numbers
from dataclasses import dataclass

import numba
import numpy as np

from sheargear.kernels import adaptive, dynamics, layout, rkc
from sheargear.kernels.arms import update_world
from sheargear.kernels.box import box_strain
from sheargear.kernels.contacts import Slots, contact_list, pair_kind
from sheargear.kernels.layout import (
    DEFAULT_SKIN,
    I_BAD,
    I_BUILD_STEP,
    I_NEED_ARMS,
    I_NEED_PAIRS,
    I_PAIRS,
    I_REBUILDS,
    KIND_LARGE,
    N_EXT,
    N_INTS,
    N_SLOT,
    RKC_DAMPING_MAX,
)
from sheargear.kernels.neighbours import make_lists

from .initial import random_state
from .limits import spectral_bound
from .probe import contacts_record


class BoxTooSmall(ValueError):
    """The box cannot hold a particle and its periodic image without ambiguity."""


class Unstable(RuntimeError):
    """A non-finite coordinate appeared; .step and .particle say where."""

    def __init__(self, step, strain, particle):
        super().__init__(f"the integration went unstable at step {step} (strain {strain:.6g}): "
                         f"particle {particle} got a non-finite coordinate or moved more than "
                         f"half a particle width in one step; lower dt")
        self.step, self.strain, self.particle = step, strain, particle


@dataclass(frozen=True)
class IntegratorState:
    """Everything that decides how a Simulation goes on: a checkpoint holds it.

    pos: (N, 3) [D, D, rad] the trajectory's state at clock `step`; shown_step: the clock of
    the state the simulation shows, >= step (the adaptive schemes reach a requested tick by a
    branch off their trajectory, Simulation.run); controller: the adaptive controller's next
    step [ticks], or the RKC controller's word (kernels.rkc: step, spectral radius, steps since
    its estimate, last error), 0 for fixed-step schemes; force_evaluations, rejected_steps,
    integration_steps: the counters (integration_steps -1: not known, from a checkpoint that
    did not store it; Simulation.steps_taken then counts from the resume).
    """

    pos: np.ndarray
    step: int
    shown_step: int
    controller: int
    force_evaluations: int
    rejected_steps: int
    turns: np.ndarray = None   # (N,) int64 whole turns of theta (Simulation.theta_unwrapped)
    integration_steps: int = -1


@dataclass(frozen=True)
class _Base:
    """The trajectory's state kept while the shown state is a branch (Simulation._branch)."""

    pos: np.ndarray
    turns: np.ndarray
    step: int
    controller: int
    u: np.ndarray
    motion: np.ndarray
    ints: np.ndarray
    rebuilds: int


def _damping(eps):
    """The RKC2 damping, a float in [0, layout.RKC_DAMPING_MAX] (None: layout.RKC_DAMPING)."""
    x = layout.RKC_DAMPING if eps is None else eps
    if isinstance(x, bool) or not isinstance(x, numbers.Real) or not 0 <= x <= RKC_DAMPING_MAX:
        raise ValueError(f"rkc_damping = {eps!r}: must be a number in [0, {RKC_DAMPING_MAX:g}]")
    return float(x)


def min_box_length(system):
    """Smallest L for which a particle cannot touch two images of another: 2 x 2 R_max."""
    return 4.0 * system.R_max


class Simulation:
    """A System stepped by Eqs. (13)-(14) under steady shear gamma_dot [1/t0]."""

    def __init__(self, system, gamma_dot, dt=0.02, integrator="heun", seed=None, pos=None,
                 step=0, skin=None, tol=None, error_norm=None, pair_kernel=None, tick=None,
                 state=None, rkc_damping=None, stability=None):
        """dt [t0] is the step, or for integrator="adaptive" or "rkc" the largest step, with
        time then counted in ticks (step counts and .dt are in ticks) of `tick` [t0] (default
        dt / layout.TICKED[integrator]); tol [D] is their local error tolerance (default
        layout.DEFAULT_TOL) and error_norm the norm over particles it applies to (a key of
        layout.NORMS: "rms", "max" (the default) or a percentile such as "p99"); pair_kernel
        one of layout.PAIR_KERNELS (default "auto": by N); rkc_damping the RKC2 damping eps
        of w0 = 1 + eps/s^2 (kernels.rkc), in [0, layout.RKC_DAMPING_MAX] (default
        layout.RKC_DAMPING), used by integrator="rkc" only; stability (adaptive only) "bound"
        (the default: dt caps every step, as it should be at most the a-priori stability bound)
        or "measured" (each step is also capped by the spectral radius measured along the run,
        kernels.adaptive, so dt may exceed the a-priori bound).
        The state is a random placement from seed, or pos at clock `step`, or an
        IntegratorState (from .state(), e.g. a checkpoint) to continue exactly where it was."""
        if system.L <= min_box_length(system):
            raise BoxTooSmall(f"box length L = {system.L:.4g} is not larger than twice the "
                              f"particle extent (4 R_max = {min_box_length(system):.4g})")
        self.system = system
        self.gamma_dot = float(gamma_dot)
        self.integrator = integrator
        self._code = layout.INTEGRATORS[integrator]
        # steps chosen by a controller, the clock in ticks: the adaptive and the RKC scheme
        self.adaptive = integrator in layout.TICKED
        self.dt_max = float(dt)
        if not self.adaptive:
            self.dt = self.dt_max
        elif tick is None:
            self.dt = self.dt_max / layout.TICKED[integrator]
        else:
            self.dt = float(tick)
            if not 0.0 < self.dt <= self.dt_max:
                raise ValueError(f"tick = {tick!r}: must be in (0, dt = {self.dt_max!r}]")
        # the adaptive scheme's largest step in ticks
        self.max_ticks = (layout.TICKED[integrator] if tick is None
                          else int(self.dt_max // self.dt)) if self.adaptive else 1
        self.tol = float(layout.DEFAULT_TOL if tol is None else tol)
        self.error_norm = layout.DEFAULT_NORM if error_norm is None else error_norm
        self._norm = layout.norm_code(self.error_norm, system.N)
        self.rkc_damping = _damping(rkc_damping)
        self.stability = layout.DEFAULT_STABILITY if stability is None else stability
        if self.stability not in layout.STABILITY:
            raise ValueError(f"stability = {stability!r}: must be one of "
                             + ", ".join(map(repr, layout.STABILITY)))
        # a setting of another scheme is refused, not ignored
        for name, value, only in (("rkc_damping", rkc_damping, "rkc"),
                                  ("stability", stability, "adaptive")):
            if value is not None and integrator != only:
                raise ValueError(f"{name} = {value!r}: only applies to integrator={only!r}, "
                                 f"not {integrator!r}")
        self._measured = int(self._code == layout.ADAPTIVE and self.stability == "measured")
        if self._measured and self.max_ticks >= 1 << rkc.K_BITS:
            raise ValueError(f"dt / tick = {self.max_ticks}: the measured stability limit keeps "
                             f"steps below {1 << rkc.K_BITS} ticks")
        # controller state: the adaptive scheme's ticks per step (start at dt_max / 16) or the
        # RKC controller's word (first step dt_max / 1024), force evaluations, rejected steps,
        # accepted RKC steps; fixed-step schemes count their force evaluations in [1]
        first = (rkc.initial_word(self.max_ticks >> 10) if self._code == layout.RKC
                 else int(rkc.pack(max(1, self.max_ticks // 16), 0, adaptive.REFRESH, 0))
                 if self._measured else max(1, self.max_ticks // 16))
        self._actl = np.array([first, 0, 0, 0], dtype=np.int64)
        # the a-priori spectral bound [1/t0], the cap of the RKC scheme's estimate
        self._rho_bound = spectral_bound(system.shape, system.mixture)
        # the trajectory's own state while the shown one is an exact branch off it (run)
        self._base = None
        free = 0.5 * system.L - 2.0 * system.R_max  # the list cut must stay below L/2
        self.skin = float(min(DEFAULT_SKIN if skin is None else skin, 0.999 * free))
        self.step_count = int(step)
        turns = None
        if state is not None:
            pos, turns = state.pos, state.turns
            self.step_count = int(state.step)
            if self.adaptive:
                self._actl[0] = int(state.controller)
        if pos is None:
            pos = random_state(system, 0 if seed is None else seed, self.box_strain)
        self.pos = np.ascontiguousarray(pos, dtype=np.float64).copy()
        N, A = system.body.shape[:2]
        self.world = np.zeros((N, A, 4))
        self._work = dynamics.make_work(N, A)
        if turns is not None:
            self._work.turns[:] = turns
        update_world(self.pos, system.body, system.n_arms, self.world, self._work.trig)
        self._ints = np.zeros(N_INTS, dtype=np.int64)   # kernels.layout I_*
        self._ints[I_PAIRS] = -1
        self._err = np.zeros((N, 4))  # adaptive._stage_error
        self._rw = rkc.make_rkc_work(N if self._code == layout.RKC or self._measured else 0)
        # the pair kernel: disks get a specialised path (same results), large systems the
        # unbranched one (same to round-off; layout.KIND_LARGE)
        self._kind = pair_kind(system.body, system.n_arms, pair_kernel or "auto")
        self._allocate(max(16, 4 * N), max(16, 8 * N))
        if state is not None:
            if state.shown_step > state.step:
                self.run(state.shown_step - state.step)
            self._actl[1] = state.force_evaluations
            self._actl[2] = state.rejected_steps
            if (self._code == layout.RKC or self._measured) and state.integration_steps >= 0:
                self._actl[3] = state.integration_steps

    # -- buffers ---------------------------------------------------------------------------
    def _allocate(self, capacity, arm_capacity):
        N = self.system.N
        self._lists = make_lists(N, capacity, arm_capacity)
        self._slots = Slots(np.zeros((capacity, N_SLOT)), np.zeros((capacity, N_EXT)))
        self._ints[I_PAIRS] = -1

    def _grow(self):
        self._allocate(int(1.5 * self._ints[I_NEED_PAIRS]) + 16,
                       int(1.5 * self._ints[I_NEED_ARMS]) + 16)

    # -- state -----------------------------------------------------------------------------
    @property
    def strain(self):
        """Total strain gamma = step x gamma_dot x dt, from the integer step counter."""
        return self.step_count * self.gamma_dot * self.dt

    @property
    def box_strain(self):
        """gamma mod 1, in [-1/2, 1/2): the Lees-Edwards offset is box_strain x L."""
        return float(box_strain(self.step_count, self.gamma_dot * self.dt))

    @property
    def offset(self):
        return self.box_strain * self.system.L

    @property
    def rebuilds(self):
        """Neighbour-list builds so far."""
        return int(self._ints[I_REBUILDS])

    @property
    def turns(self):
        """(N,) int64: whole turns removed from theta by its wrap into [-pi, pi)."""
        return self._work.turns

    @property
    def theta_unwrapped(self):
        """(N,) [rad] each particle's angle without wraps: theta + 2 pi turns. Its change over
        a stretch of run is the particle's net rotation, exactly."""
        return self.pos[:, 2] + 2.0 * np.pi * self._work.turns

    def set_positions(self, pos):
        """Replace the state (N, 3); the neighbour list is rebuilt at the next use, the turn
        counts restart at 0."""
        self._base = None
        self._work.turns[:] = 0
        self.pos[:] = pos
        update_world(self.pos, self.system.body, self.system.n_arms, self.world, self._work.trig)
        self._ints[I_PAIRS] = -1

    # -- stepping --------------------------------------------------------------------------
    def run(self, n_steps, check_every=0):
        """Advance the clock by n_steps steps (ticks for the adaptive scheme). check_every > 0
        checks for non-finite values that often (fixed-step schemes; the adaptive one checks
        every step).

        The trajectory does not depend on how a stretch of clock is cut into calls. The
        adaptive scheme advances its trajectory only by the steps its controller chooses; where
        a call ends between two of them, the state shown (pos, measure, ...) is reached by an
        exact branch, steps clipped to land on the requested tick, which the next call
        discards before it continues the trajectory. The branch costs a step or two per call.
        """
        if n_steps <= 0:
            return
        if not self.adaptive:
            self._steps(n_steps, check_every, True)
            return
        target = self.step_count + int(n_steps)
        self._rejoin()
        self._steps(target - self.step_count, check_every, False)
        if self.step_count < target:
            self._branch(target - self.step_count, check_every)

    def _steps(self, n_steps, check_every, exact):
        """Step loop calls until n_steps are done (exact) or the next adaptive step would pass
        them (not exact)."""
        done = 0
        while done < n_steps:
            status, k = self._advance(n_steps - done, check_every, exact)
            done += k
            self.step_count += k
            if not self.adaptive:
                self._actl[1] += k * (2 if self._code == layout.HEUN else 1)
            if status == layout.OVERFLOW:
                self._grow()
            elif status == layout.UNSTABLE:
                raise Unstable(self.step_count, self.strain, int(self._ints[I_BAD]))
            elif not exact:
                return

    def _branch(self, n_ticks, check_every):
        """Leave the trajectory (kept in _base) for an exact advance by n_ticks."""
        u, motion = self._work.u, self._work.motion
        self._base = _Base(self.pos.copy(), self._work.turns.copy(), self.step_count,
                           int(self._actl[0]), u.copy(), motion.copy(), self._ints[[I_PAIRS, I_BUILD_STEP]].copy(),
                           int(self._ints[I_REBUILDS]))
        self._steps(n_ticks, check_every, True)
        self._actl[0] = self._base.controller

    def _rejoin(self):
        """Back from a branch to the trajectory's state; the neighbour list stays valid if it
        was not rebuilt on the branch (its motion bookkeeping is restored), else it is
        rebuilt at the next use."""
        b = self._base
        if b is None:
            return
        self._base = None
        self.pos[:] = b.pos
        self._work.turns[:] = b.turns
        self.step_count = b.step
        self._actl[0] = b.controller
        update_world(self.pos, self.system.body, self.system.n_arms, self.world, self._work.trig)
        if int(self._ints[I_REBUILDS]) == b.rebuilds and self._ints[I_PAIRS] >= 0:
            self._work.u[:] = b.u
            self._work.motion[:] = b.motion
            self._ints[[I_PAIRS, I_BUILD_STEP]] = b.ints
        else:
            self._ints[I_PAIRS] = -1

    def state(self):
        """The IntegratorState from which Simulation(..., state=...) continues exactly as this
        one would (a checkpoint holds it)."""
        b = self._base
        return IntegratorState(
            pos=(self.pos if b is None else b.pos).copy(),
            step=self.step_count if b is None else b.step,
            shown_step=self.step_count,
            controller=int(self._actl[0]) if self.adaptive else 0,
            force_evaluations=self.force_evaluations, rejected_steps=self.rejected_steps,
            turns=(self._work.turns if b is None else b.turns).copy(),
            integration_steps=self.steps_taken)

    def _advance(self, n_steps, check_every, exact=True):
        """One call of the step loop this simulation uses: (status, steps done)."""
        s = self.system
        # the large-system kernel has entries of its own (contacts.pair_forces)
        large = self._kind == KIND_LARGE
        if self._code == layout.RKC:
            args = (self.pos, self.world, s.body, s.pdata, s.n_arms, self._lists,
                    self._slots, self._work, self._rw, self._ints, self._actl, s.L,
                    self.gamma_dot, self.dt, self.tol, self.skin, self.step_count, n_steps,
                    self.max_ticks, int(exact))
            eps = self.rkc_damping
            return (rkc.advance_rkc_large(*args, self._norm, self._rho_bound, eps) if large else
                    rkc.advance_rkc(*args, self._kind, self._norm, self._rho_bound, eps))
        if self.adaptive:
            args = (self.pos, self.world, s.body, s.pdata, s.n_arms, self._lists,
                    self._slots, self._work, self._err, self._ints, self._actl, s.L,
                    self.gamma_dot, self.dt, self.tol, self.skin, self.step_count, n_steps,
                    self.max_ticks, int(exact))
            spectral = (self._rw, self._measured, self._rho_bound)
            return (adaptive.advance_adaptive_large(*args, self._norm, *spectral) if large else
                    adaptive.advance_adaptive(*args, self._kind, self._norm,
                                              numba.get_num_threads(), *spectral))
        args = (self.pos, self.world, s.body, s.pdata, s.n_arms, self._lists, self._slots,
                self._work, self._ints, s.L, self.gamma_dot, self.dt, self.skin, self._code,
                self.step_count, n_steps, check_every)
        return (dynamics.advance_large(*args) if large else
                dynamics.advance(*args, self._kind, numba.get_num_threads()))

    def compile(self):
        """Compile (or load from the kernel cache) the step loop and the measurement kernels
        this simulation uses, without a step: a first run's minute of compilation then
        happens where the caller chooses (the run driver: before it writes anything, where
        Ctrl-C can still stop it at once). The state is unchanged; the neighbour list may be
        built, as the first step or measurement would build it."""
        self._advance(0, 0)
        self.measure()

    @property
    def force_evaluations(self):
        """Force evaluations so far (two per Heun step; rejected adaptive tries count, and the
        RKC scheme's spectral-radius estimates)."""
        return int(self._actl[1])

    @property
    def steps_taken(self):
        """Integration steps so far in this object: accepted adaptive steps (each costs two force
        evaluations, a rejected try one: force_evaluations = 2 steps + rejected_steps), or the
        fixed-step scheme's steps; accepted RKC steps (its stage counts vary, so they are
        counted, not derived, and a checkpoint carries the count; so are the adaptive scheme's
        under stability="measured", whose estimates cost force evaluations too). For adaptive
        runs step_count is the clock, in ticks."""
        if self._code == layout.RKC or self._measured:
            return int(self._actl[3])
        if self.adaptive:
            return (self.force_evaluations - self.rejected_steps) // 2
        return self.force_evaluations // (2 if self._code == layout.HEUN else 1)

    @property
    def rejected_steps(self):
        """Adaptive (and RKC) steps rejected and retried shorter."""
        return int(self._actl[2])

    def _ensure_list(self):
        s = self.system
        u, motion = self._work.u, self._work.motion
        while not dynamics.ensure_list(self.pos, self.world, s.body, s.pdata, s.n_arms,
                                       self._lists, u, motion, self._ints, s.L, self.offset,
                                       self.skin, self.step_count, self.gamma_dot * self.dt,
                                       s.R_max, 1, 1.0):
            self._grow()

    # -- measurements ----------------------------------------------------------------------
    def measure(self):
        """Forces and observables at the current state, as a dict (see dynamics.measure)."""
        s = self.system
        self._ensure_list()
        forces = np.empty((s.N, 3))
        theta_dot = np.empty(s.N)
        tot = dynamics.measure(self.pos, self.world, s.pdata, self._lists, self._slots, s.L,
                               self.gamma_dot, self.offset, forces, theta_dot, self._work.trig)
        L2 = s.L * s.L
        P = np.array([[tot[1], tot[2]], [tot[3], tot[4]]]) / L2
        return {
            "forces": forces,
            "theta_dot": theta_dot,
            "energy": float(tot[0]),
            "stress": P,
            "pressure": 0.5 * (P[0, 0] + P[1, 1]),
            "n_contacts": round(tot[5]),
            "n_side": round(tot[6]),
            "Z": 2.0 * (tot[5] + tot[6]) / s.N,
        }

    def forces(self):
        """(N, 3) [k_e/D, k_e]: elastic F_x, F_y and torque tau on every particle."""
        return self.measure()["forces"]

    def energy(self):
        """Elastic energy U = sum over contacts of (1 - r/D_ij)^2 / 2 [k_e]."""
        return self.measure()["energy"]

    def stress(self):
        """(2, 2) Eq. (24) pressure tensor P [k_e/D^2] (P_xx, P_xy; P_yx, P_yy)."""
        return self.measure()["stress"]

    def contacts(self):
        """Every contacting arm pair at the current state, as a Contacts record."""
        s = self.system
        self._ensure_list()
        nbr_start, nbr_j = self._lists.nbr_start, self._lists.nbr_j
        return contacts_record(*contact_list(self.pos, self.world, s.pdata, s.n_arms,
                                       nbr_start, nbr_j, s.L, self.offset))
