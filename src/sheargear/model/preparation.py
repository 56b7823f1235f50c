"""initial states at any phi: random placement, or placement at low phi and compression.

The paper (Sec. 3) starts every run from random positions and orientations in which no two
spines of different particles cross. Random sequential addition (`initial.random_state`)
gives that directly until it stalls (initial.PlacementError): measured at N = 64-1024, alpha
= 4, for staples at phi ~ 0.75-0.8, for crosses at 1.3 (beta = 1), 1.7-1.8 (0.5) and 2.1-2.4
(0.25); rods place up to phi = 4 and disks (point spines) at any phi. `prepare_state`, the
state a new run starts from, follows one rule:

1. phi0 not given: random placement at phi, the paper's rule; the state is then
   `initial.random_state(system, seed)`'s, bit for bit (Simulation(system, seed=seed)'s).
   Only if that stalls:
2. random placement without any overlap (spine distances at least D_ij: random_state with
   clearance 1) at phi0 = PHI0 = 0.3 (or the phi0 given), which every built-in shape reaches
   in <= 0.1 s at N = 1024; then `compress` to phi.

Everything draws from the seed alone, and the compression is the engine's own dynamics,
bit-identical for any thread count: a state is a function of (system, seed, phi0).

Compression: the box shrinks in steps, affinely about the origin (x, y times L_new / L_old,
angles kept), the last step onto the target System itself, so L = system.L exactly. After
each step the state relaxes by RELAX_STEPS Heun steps of Eqs. (13)-(14) at gamma_dot = 0
(FINAL_STEPS at the target), dt half limits.stability_bound. The same steps expand a state
into a larger box (a run started from another run's state at a lower phi: runs/start.py).

Why no spines cross:
- the affine step: spines of particles whose centres are r_ij apart move relative to each
  other by the rigid translation d r_ij (d = 1 - L_new / L_old), which changes their
  distance r by at most d |r_ij|, and a pair at distance r has |r_ij| <= reach + r (reach:
  twice the largest spine extent). A step d <= r_min / (2 (reach + r_min)), r_min the
  smallest spine distance of the state, keeps every spine distance above r_min / 2 along the
  whole map (the bound grows with r): no pair crosses, or crosses and uncrosses, during it.
  The step is otherwise at most STEP_MAX and grows by STEP_GROWTH after a success.
- the relaxation is checked: after the affine map and every CHUNK steps, over all contacting
  arm pairs with Lees-Edwards minimum images at box strain 0 (Simulation.contacts, which
  counts the same crossings as the O(N^2) brute force of the tests); a spine distance below
  initial.CROSS_TOL is a crossing. A crossing, or an unstable integration, undoes the whole
  step (state and box) and retries it with half the step, and once the step is below
  STEP_MIN, with the relaxation at half the arm width (next point). Between two checks a
  relaxation could in principle cross and uncross; the checked states never are crossed.
- the width: the force of Eq. (2) is at most 1/D_ij, reached as two spines meet, so a
  particle whose many deep contacts push harder drives its spines through another's, at any
  step size (measured: dense staples, Z ~ 12 arm contacts at phi = 0.63, also at dt = 0.02,
  and from random placement of staples at phi = 0.6). The relaxation then uses the same
  spines, areas and mobilities with arms of width w D_i (w = 1/2, 1/4, ... down to
  WIDTH_MIN; powers of two keep spines and L bit-identical), whose contacts only hold spines
  w D_ij apart. w never grows back. Disks, rods and crosses compress at w = 1 to phi = 0.95
  (N = 128-1024); staples go to w = 1/2 at phi ~ 0.62-0.66, 1/4 at ~ 0.77-0.81, 1/8 at
  ~ 0.86-0.88, 1/16 at ~ 0.92-0.95 (N = 128 and 1024, seeds 1, 2), and each further halving
  gains them ~ 0.01-0.02: the spines themselves then jam, as a network that cannot pass
  through itself, and no width helps. At N = 64 that stopped one compression of staples at
  phi = 0.955 (CompressionError); another reached 0.99.

What it leaves: no crossed spines, and the overlaps of a compressed soft packing. The largest
overlap 1 - r/D_ij (mean over contacts in brackets), seed 1: at phi = 0.95, N = 128, disks
0.13 (0.05), rods 0.44 (0.11), crosses beta = 0.25 / 0.5 / 1: 0.48 (0.15) / 0.65 (0.19) /
0.87 (0.26), staples 0.995 (0.70); at N = 512 crosses, phi = 0.85: 0.32 / 0.51 / 0.67; at N
= 1024 rods, 0.92: 0.43 (0.09); staples, 0.85: 0.95 (0.57). A random placement at the same
phi leaves spines down to CROSS_TOL apart (largest overlap 1.0, mean 0.45-0.5). Staples that
dense are past what the soft force can hold: from every uncrossed dense staple state tried,
the full-width dynamics crossed spines at once (this compression, N = 64 at phi = 0.9: 44
crossed arm pairs after 40 steps; N = 128 at 0.8 and 0.85: 23-57 after 200 sheared steps;
random placement at phi = 0.7, N = 512: 46 after 200 sheared steps). Rods and crosses did
not (N = 128, rods at 0.92 and crosses beta = 1 at 0.85, random or compressed: none in 1000
sheared steps).

Cost (1 thread, benchmarks/prepare_states.py, two runs on a shared 2-core machine): the
compression from PHI0 to phi = 0.85 of 512 crosses takes 0.7-1.0 s (26 box steps), to 0.92
of 1024 rods 1.2-1.4 s (28), to 0.85 of 1024 staples 3.7-6.5 s (57); for those staples
prepare_state first spends 11-13 s on the random placement at phi that stalls (pass phi0 to
skip it). Staples to 0.95 at N = 1024: ~12 s, 128 box steps.
"""

import dataclasses

import numpy as np

from sheargear.kernels.placement import CROSS_TOL
from sheargear.model.limits import stability_bound

from .initial import PlacementError, random_state, spatial_order
from .simulation import Simulation, Unstable
from .system import Species, System

# Packing fraction of the non-overlapping start: every built-in shape places there within
# 0.1 s at N = 1024 (random sequential addition with clearance 1 stalls at 0.40 for staples,
# 0.45-0.55 for the others).
PHI0 = 0.3
# If placement at phi0 stalls after placing n of N: retry at PHI0_RETRY x phi0 x n / N.
PHI0_RETRY = 0.85
STEP_MAX = 0.02      # largest relative box step 1 - L_new / L_old
STEP_MIN = 1e-3      # below this a crossing halves the width instead of the step
STEP_GROWTH = 1.5    # after an accepted step
RELAX_STEPS = 200    # Heun steps after each box step
FINAL_STEPS = 1000   # at the target box
CHUNK = 50           # steps between crossing checks
DT_FRACTION = 0.5    # of limits.stability_bound (that bound assumes <= 6 contacts per particle)
WIDTH_MIN = 1.0 / 1024.0
MAX_STEPS = 2000     # box steps, accepted or not (staples to 0.95: ~160 at N = 128)


class CompressionError(PlacementError):
    """The compression could not reach phi without crossing spines.

    phi0: where it started; reached: the packing fraction of the last accepted state;
    ``reason`` is one line for the run driver's message (as PlacementError's).
    """

    def __init__(self, phi, phi0, reached, why):
        self.phi, self.phi0, self.reached = phi, phi0, reached
        self.reason = f"compression from phi = {phi0:.4g} stopped at phi = {reached:.4g}: {why}"
        ValueError.__init__(self, f"phi = {phi:g}: {self.reason}; lower phi")


def spine_gap(sim):
    """(r_min [D], n_crossed) at sim's state: the smallest spine distance over the arm pairs in
    contact (r < D_ij of sim's system; inf if none is), and how many are crossed (r < CROSS_TOL).
    Pairs over Lees-Edwards minimum images at sim's box strain."""
    c = sim.contacts()
    if len(c) == 0:
        return np.inf, 0
    return float(c.r.min()), int((c.r < CROSS_TOL).sum())


def _thinned(system, w):
    """system with arms of width w D_i around the same spines, with the same areas and
    moments of inertia (so the same mobilities), L and phi. w a power of two: the spine table
    and L are then bit-identical (scaling by 2^k is exact)."""
    sh = system.shape
    thin = dataclasses.replace(sh, name=f"{sh.name} (width {w:g})", arms=sh.arms / w,
                               area=sh.area / w**2, inertia=sh.inertia / w**2,
                               delta_inertia=sh.delta_inertia / w**2, radius=sh.radius / w,
                               area_env=sh.area_env / w**2)
    mixture = tuple(Species(w * m.D, m.fraction) for m in system.mixture)
    return System(thin, mixture, N=system.N, phi=system.phi)


def rescale(pos, L_old, L_new):
    """(N, 3) [D, D, rad]: positions mapped affinely from [0, L_old)^2 into [0, L_new)^2
    about the origin, angles unchanged."""
    out = pos.copy()
    xy = pos[:, :2] * (L_new / L_old)
    xy[xy >= L_new] -= L_new  # x just below L_old can round up to L_new: its image at 0
    out[:, :2] = xy
    return out


def _relax(system, pos, w, n_steps):
    """Relax pos (N, 3) in system at arm width w [D_i] for n_steps Heun steps at
    gamma_dot = 0, checking for crossed spines at the start and every CHUNK steps. Returns
    (state, r_min [D]), or None if spines crossed or the integration went unstable; r_min
    bounds every spine distance from below (pairs not in contact at width w are at least
    w D_min apart)."""
    relaxing = system if w == 1.0 else _thinned(system, w)
    dt = DT_FRACTION * stability_bound(relaxing.shape, relaxing.mixture)
    sim = Simulation(relaxing, gamma_dot=0.0, dt=dt, pos=pos)
    done = 0
    try:
        while True:
            gap, crossed = spine_gap(sim)
            if crossed:
                return None
            if done == n_steps:
                break
            sim.run(min(CHUNK, n_steps - done))
            done = min(done + CHUNK, n_steps)
    except Unstable:
        return None
    return sim.pos.copy(), min(gap, w * float(system.D.min()))


def compress(system, pos, L, log=None, order=True):
    """Compress a state pos (N, 3) [D, D, rad] in a box of length L [D] (no crossed spines)
    to system's box, relaxing after each step (module docstring); for L < system.L the same
    steps expand it (the affine bound on spine distances holds for either sign). Returns
    (N, 3) positions in [0, system.L)^2, spatially ordered (initial.spatial_order) if order,
    else numbered as pos, and a dict: "steps" (box steps tried), "rejected", "width" (the
    last relaxation's arm width w [D_i]) and "L" [D], the box length reached (system.L).

    log, if given, is called with one line per box step. Raises CompressionError if a step
    crosses spines even at WIDTH_MIN, or after MAX_STEPS box steps.
    """
    shape, mixture, N = system.shape, system.mixture, system.N
    total_area = float(system.areas.sum())
    reach = 2.0 * float((system.pdata[:, 1] - 0.5 * system.D).max())
    shrink = L > system.L   # else the box grows
    phi0 = total_area / L**2
    # the smallest spine distance of the start: a relaxation of zero steps measures it
    first = _relax(System(shape, mixture, N=N, phi=phi0), pos, 1.0, 0)
    if first is None:
        raise ValueError("compress: the starting state has crossed spines")
    r_min = first[1]
    w, step = 1.0, STEP_MAX
    stats = {"steps": 0, "rejected": 0}
    while L != system.L:
        if stats["steps"] >= MAX_STEPS:
            raise CompressionError(system.phi, phi0, total_area / L**2,
                                   f"{MAX_STEPS} box steps (smallest spine distance "
                                   f"{r_min:.2g} D)")
        stats["steps"] += 1
        d = min(step, 0.5 * r_min / (reach + r_min))
        L_next = L * (1.0 - d) if shrink else L * (1.0 + d)
        if (L_next <= system.L) if shrink else (L_next >= system.L):
            target = system  # exactly the requested box
        else:
            target = System(shape, mixture, N=N, phi=total_area / L_next**2)
        n = FINAL_STEPS if target is system else RELAX_STEPS
        done = _relax(target, rescale(pos, L, target.L), w, n)
        if log is not None:
            log(f"phi = {total_area / target.L**2:.4f}  step {d:.3g}  width {w:g}  "
                + ("crossed: retry" if done is None else f"r_min {done[1]:.3g}"))
        if done is None:
            stats["rejected"] += 1
            if d > STEP_MIN:
                step = 0.5 * d
            elif w > WIDTH_MIN:
                w *= 0.5
            else:
                raise CompressionError(system.phi, phi0, total_area / L**2,
                                       f"spines cross in the relaxation even with arms of "
                                       f"width {w:g} D")
            continue
        pos, r_min = done
        L = target.L
        step = min(STEP_GROWTH * d, STEP_MAX)
    stats["width"], stats["L"] = w, L
    if not order:
        return pos, stats
    return pos[spatial_order(pos, system.D, 2.0 * system.R_max)], stats


def prepare_state(system, seed, phi0=None, log=None):
    """(N, 3) [D, D, rad] initial state of system at its phi: positions in [0, L)^2, angles,
    no two spines crossed over Lees-Edwards images at box strain 0.

    phi0 None: random placement at phi if it succeeds, else compression from PHI0 (module
    docstring). phi0 given: always compress, from a non-overlapping placement at phi0 (at most
    phi; lowered if it cannot be placed): a relaxed state rather than the paper's random one.
    Raises CompressionError (an initial.PlacementError) if phi cannot be reached.
    """
    if phi0 is None:
        try:
            return random_state(system, seed)
        except PlacementError:
            phi0 = PHI0
    phi0 = min(float(phi0), system.phi)
    while True:
        start = System(system.shape, system.mixture, N=system.N, phi=phi0)
        try:
            pos = random_state(start, seed, clearance=1.0)
            break
        except PlacementError as e:
            phi0 *= PHI0_RETRY * e.placed / system.N
    if start.L == system.L:
        return pos
    return compress(system, pos, start.L, log=log)[0]
