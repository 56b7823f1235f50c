"""the limits a system and a scheme set: the stable step, the strain per step, the smallest box
and N, the memory a run needs.

Pure Python and numpy (no numba): the configuration checks a file against these before anything
is compiled. Units: D = 1, k_e = 1, t0 = D^2 k_d / k_e = 1.
"""

import math
import os

import numpy as np

from sheargear.kernels.layout import (
    DEFAULT_SKIN,
    INTEGRATORS,
    MOTION_BLOCK,
    N_EXT,
    N_MOTION,
    N_PDATA,
    N_SLOT,
    RKC_CLOSED_FORM,
    RKC_DAMPING,
    RKC_STAGES_MAX,
    block_capacity,
)

from .shapes import Shape
from .system import DEFAULT_MIXTURE, box_length, species_counts

# Up to this N the total particle area is summed particle by particle, like system.System.
EXACT_SUM_LIMIT = 1_000_000

# Strain per step gamma_dot*dt allowed at most, for accuracy (see strain_step_bound).
STRAIN_STEP_MAX = 0.05

# Neighbour-list capacities a Simulation starts from (Simulation._allocate(4 N, 8 N)): listed
# particle pairs and arm pairs per particle, and the smallest capacity.
LIST_PAIRS = 4
LIST_ARM_PAIRS = 8
LIST_MIN = 16

# Contacts per particle assumed by the dt bound (see stability_bound).
Z_MAX = 6


def rkc_stage_bound(s: int, eps: float = RKC_DAMPING) -> float:
    """β(s) = (1 + w₀)/w₁, the real-axis stability interval of an s-stage RKC2 step with
    damping eps >= 0 (w₀ = 1 + eps/s², w₁ = T_s'(w₀)/T_s''(w₀); ≈ (2/3)(s² − 1)(1 − 2 eps/15)
    for small eps, (2/3)(s² − 1) at eps = 0): the bound that kernels.rkc.stage_bound computes
    in compiled code, with its arithmetic (w₁ in closed form from eps = RKC_CLOSED_FORM on,
    below by the recurrence of T_j', T_j'')."""
    w0 = 1.0 + eps / (s * s)
    if eps < RKC_CLOSED_FORM:
        z1, z2, d1, d2, dd1, dd2 = w0, 1.0, 1.0, 0.0, 0.0, 0.0
        for _ in range(2, s + 1):
            z1, z2, d1, d2, dd1, dd2 = (2.0 * w0 * z1 - z2, z1, 2.0 * w0 * d1 - d2 + 2.0 * z1,
                                        d1, 2.0 * w0 * dd1 - dd2 + 4.0 * d1, dd1)
        return (1.0 + w0) / (d1 / dd1)
    t1 = w0 * w0 - 1.0
    t2 = math.sqrt(t1)
    arg = s * math.log(w0 + t2)
    w1 = math.sinh(arg) * t1 / (math.cosh(arg) * s * t2 - w0 * math.sinh(arg))
    return (1.0 + w0) / w1


# Real-axis stability interval [-c, 0] of hλ for each integrator: |R(-x)| <= 1 for x in
# [0, c], with R the amplification factor (Euler 1 + z, Heun 1 + z + z²/2: both c = 2; RKC2
# with its largest stage count at the default damping: its largest step stable at the
# a-priori λ_max, while its steps are chosen per step from the measured spectral radius,
# kernels.rkc; another damping's is rkc_stage_bound(RKC_STAGES_MAX, eps): stability_bound).
REAL_AXIS_LIMIT = {"euler": 2.0, "heun": 2.0, "rkc": rkc_stage_bound(RKC_STAGES_MAX)}
# An integrator added to INTEGRATORS without an entry above gets 2, the smallest
# interval of the explicit Runge-Kutta methods of order <= 4 (2, 2, 2.51, 2.79), which is
# conservative for any of them.
DEFAULT_REAL_AXIS_LIMIT = 2.0
# With stability: measured (the adaptive scheme) the spectral radius measured along the run
# keeps each step stable (kernels.adaptive) and dt is a cap above the a-priori bound: by
# default MEASURED_DT times it, the longest steps whose observables are checked against the
# paper's scheme (docs/performance.md), at most MEASURED_DT_MAX times (the measured radii of
# the paper's scenes lie 2.5-3x below the bound).
MEASURED_DT = 2.0
MEASURED_DT_MAX = 4.0


def stability_bound(shape: Shape, mixture=DEFAULT_MIXTURE, integrator: str = "heun",
                    rkc_damping: float | None = None) -> float:
    """Largest stable step dt_max [t0] of the explicit integrator for the stiffest contact.

    dt_max = c / λ_max,  λ_max = 2 Z_MAX λ₁,  λ₁ = (1 + ρ²/I) / (𝒜 D_min⁴),

    i.e. dt_max = c 𝒜 D_min⁴ / (2 Z_MAX (1 + ρ²/I)), with 𝒜, I [D²] and ρ = shape.radius [D]
    of the unit-width shape, D_min the smallest width of the mixture, and c the integrator's
    real-axis stability interval (REAL_AXIS_LIMIT: 2 for Euler and Heun; for RKC2 its
    largest stage count's at the damping rkc_damping, None for RKC_DAMPING).

    Derivation. Linearise the elastic part of Eqs. (13)-(14), dq/dt = -M ∇U, about a state
    with small overlaps; q_i = (x_i, y_i, θ_i), M = diag(1/𝒜_i, 1/𝒜_i, 1/(𝒜_i I_i)) (k_d = 1).
    A contact c between i and j at spine distance r has U_c = (1 - r/D_ij)²/2, i.e. a linear
    force δ/D_ij² in the overlap δ = D_ij - r: stiffness k_c = 1/D_ij². By the envelope
    theorem ∂r/∂q_i = g_ci = (n, p_i × n), with n the contact normal and p_i the closest spine
    point relative to r_i (the contact point differs from p_i along n, so the moment arm is
    |p_i × n| <= |p_i| <= ρ D_i). Dropping the curvature part of the Hessian (relative size
    δ/r ≪ 1), the Jacobian is -M H with H = Σ_c k_c g_c g_cᵀ; its eigenvalues are those of
    S = M^½ H M^½ >= 0, and for any v,
        vᵀ S v = Σ_c (a_ci·v_i + a_cj·v_j)² <= 2 Σ_c (|a_ci|² |v_i|² + |a_cj|² |v_j|²),
    with |a_ci|² = k_c g_ciᵀ M_i g_ci = (1 + s²/I_i) / (𝒜_i D_ij²). With 𝒜_i = D_i² 𝒜,
    I_i = D_i² I, s <= ρ D_i and D_i, D_ij >= D_min, every |a_ci|² <= λ₁, the relaxation rate
    of the smallest particle against a wall at the worst moment arm (a free pair relaxes at
    2 λ₁). Hence vᵀ S v <= 2 λ₁ Σ_i z_i |v_i|² <= 2 Z_MAX λ₁ |v|² for particles with at most
    Z_MAX contacts: the graph-Laplacian bound λ <= 2 d_max. The host flow adds rates of order
    γ̇ ≪ λ₁ and is left out. Euler's amplification factor 1 - hλ and Heun's
    1 - hλ + (hλ)²/2 have modulus <= 1 exactly for 0 <= hλ <= 2, so dt < 2 / λ_max.

    Z_MAX = 6 is the isostatic contact number 2 d_f of particles that rotate (Sec. 5.1,
    Z_iso = 6) and the most contacts a disk can have with equal disks. A particle can have a
    few more for a while (a rod flanked along its length), but the rule is conservative
    elsewhere: every contact is taken at the worst moment arm ρ, and the factor 2 is reached
    only by modes in anti-phase across every contact. For the paper's scenes (D_min = 1) it
    gives dt_max = 0.131 (disks), 0.266 (rods α = 4), 0.288, 0.332, 0.509 (crosses α = 4,
    β = 0.25, 0.5, 1) and 0.739 (staples α = 4): 6.5 to 37 times the paper's dt = 0.02.

    Args:
        shape: the unit-width particle (shapes.Shape).
        mixture: iterable of system.Species; only the smallest D matters (λ ∝ 1/D⁴).
        integrator: a key of INTEGRATORS.
        rkc_damping: the RKC2 damping eps (rkc only; None: RKC_DAMPING).
    Returns:
        dt_max [t0].
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator = {integrator!r}: must be one of "
                         + ", ".join(map(repr, INTEGRATORS)))
    if integrator == "rkc" and rkc_damping is not None:
        c = rkc_stage_bound(RKC_STAGES_MAX, float(rkc_damping))
    else:
        c = REAL_AXIS_LIMIT.get(integrator, DEFAULT_REAL_AXIS_LIMIT)
    return c / spectral_bound(shape, mixture)


def spectral_bound(shape: Shape, mixture=DEFAULT_MIXTURE) -> float:
    """λ_max = 2 Z_MAX λ₁ [1/t0], the a-priori bound on the spectral radius of the elastic
    Jacobian that stability_bound derives (the cap of the RKC scheme's measured estimate)."""
    D_min = min(float(m.D) for m in mixture)
    lam1 = (1.0 + shape.radius**2 / shape.inertia) / (shape.area * D_min**4)
    return 2.0 * Z_MAX * lam1


def strain_step_bound(shape: Shape, mixture=DEFAULT_MIXTURE, skin=None) -> float:
    """Largest strain per step gamma_dot*dt: min(STRAIN_STEP_MAX, skin / (4 R_max)).

    Two limits, with Δγ = γ̇ dt the strain of one step (for the adaptive scheme, of its
    largest step dt_max):

    Accuracy. An isolated particle obeys Eq. (14) with τ_el = 0, dθ/dγ = -f(θ): one step
    turns it by Δγ f(θ) <= Δγ (1 + C)/2 rad. Heun's local error is O(Δγ³), and over a turn it
    makes the rotation rate -⟨θ̇⟩/γ̇ of Eq. (21) come out low by less than 0.044 Δγ²
    relative (the period of the Heun map, computed for C in [0, 0.99]: at most 0.043 Δγ², at
    C ≈ 0.87): 1.1e-4 at Δγ = 0.05, where a step turns a particle by 2.9° at most; 1.8e-3 at
    0.2; up to 4 % at 1; and at Δγ = 20 a run of β = 0.5 crosses reported 0.50 for Eq. (21)'s
    0.389. STRAIN_STEP_MAX = 0.05 keeps this error near 1e-4, below the statistical errors of
    the paper's rotation rates; the paper's runs (γ̇ <= 1e-4, dt = 0.02) take Δγ <= 2e-6.

    Neighbour list. While two particles can touch, |y_j - y_i| < 2 R_max, so one step's
    affine flow closes the gap between their arms by at most Δγ 2 R_max (the Lees-Edwards
    offset moves an image with the same host flow: neighbours.needs_rebuild), and their
    rotations, of order Δγ per step, by up to 2 ρ Δγ more (ρ < R_max the spine's reach): less
    than 4 R_max Δγ in all. The lists are rebuilt when the coming step could close the skin,
    but a list built just before a step misses the arm pairs that this one step brings from
    beyond the skin into contact; Δγ <= skin / (4 R_max) excludes that. R_max = D_max
    (shape.radius + 1/2) is the largest bounding radius of the mixture and skin the config's
    (None: simulation.DEFAULT_SKIN); Simulation lowers the skin further in boxes close to
    4 R_max, which this bound does not follow. At the default skin 0.4: 0.04 for crosses and
    rods α = 4 (R_max = 2.5), 0.027 for staples α = 4 (R_max = 3.70), 0.05 for disks.

    Returns:
        Δγ_max [strain per step].
    """
    skin = DEFAULT_SKIN if skin is None else float(skin)
    R_max = 0.25 * min_box(shape, mixture)
    return min(STRAIN_STEP_MAX, skin / (4.0 * R_max))


def memory_estimate(N: int, n_arms: int, integrator: str = "adaptive") -> int:
    """Bytes [B] of the arrays a run of N particles of n_arms arms holds (Python int).

    The Simulation and its System, as Simulation allocates them (8-byte words, A = n_arms):
    per particle pos 3, arms in the world frame 4A (and 4A at the predictor), velocities,
    predictor state and displacement 3 each, cos/sin 4, the adaptive error 4, width 1, body
    frame 5A, arm count 1, per-particle data N_PDATA; per-block motion maxima; the neighbour
    lists at their starting capacities, LIST_PAIRS pairs and LIST_ARM_PAIRS arm pairs per
    particle (row starts 2 per particle, 4 words per pair, 2 per arm pair, work items), and
    the per-pair slots (N_SLOT + N_EXT words per pair). Plus what a list build and a
    measurement hold for a moment: 6 words per particle and 4 per candidate pair (taken as
    LIST_PAIRS per particle), and forces and θ̇, 4 per particle. Lists of dense packings grow
    past the starting capacities (to 1.5 times their need); tests/test_config.py compares the
    estimate with the arrays of dense states. The interpreter, the compiled kernels and the
    HDF5 library add a fixed amount that does not grow with N and is left out (a run of 16
    crosses peaks at 220 MB resident). The rkc integrator adds its scratch (kernels.rkc.RkcWork):
    16 words per particle, one per motion block and its stage coefficients.
    """
    N, A = int(N), int(n_arms)
    pairs = max(LIST_MIN, LIST_PAIRS * N)
    arm_pairs = max(LIST_MIN, LIST_ARM_PAIRS * N)
    n_blk = block_capacity(arm_pairs)
    state = N * (3 + 4 * A + 3 + 3 + 4 * A + 3 + 4 + 4 + 1 + 5 * A + 1 + N_PDATA)
    motion = N_MOTION * (-(-N // MOTION_BLOCK))
    lists = 2 * (N + 1) + 4 * pairs + 2 * arm_pairs + 2 * n_blk
    slots = (N_SLOT + N_EXT) * pairs
    passing = 6 * N + 4 * LIST_PAIRS * N + 4 * N
    scratch = (16 * N + -(-N // MOTION_BLOCK) + 5 * (RKC_STAGES_MAX + 1)
               if integrator == "rkc" else 0)
    return 8 * (state + motion + lists + slots + passing + scratch)


def physical_memory():
    """Physical memory of this machine [B] (Python int), or None when it cannot be read:
    os.sysconf's page count times page size, else /proc/meminfo's MemTotal."""
    try:
        total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        if total > 0:
            return int(total)
    except (AttributeError, ValueError, OSError):
        pass
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) * 1024   # the file counts kB
    except (OSError, ValueError, IndexError):
        pass
    return None


def bytes_text(n: int) -> str:
    """'1.13 PiB' for a count of bytes (binary prefixes), for any size of integer."""
    for k, unit in enumerate(("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB")):
        if n < 1024 ** (k + 1):
            return f"{n / 1024 ** k:.3g} {unit}"
    return "more than 1 ZiB"


def total_area(shape: Shape, mixture, N: int) -> float:
    """Σ_i 𝒜_i [D²] with the counts and the arithmetic of system.System, so that L agrees to
    the last bit; above EXACT_SUM_LIMIT particles from the counts instead (no O(N) memory;
    such boxes are far from the 4 R_max threshold, and L then agrees to round-off)."""
    counts = species_counts(N, mixture)
    if N > EXACT_SUM_LIMIT:
        return float(sum(int(c) * (m.D**2 * shape.area) for c, m in zip(counts, mixture)))
    D = np.repeat([m.D for m in mixture], counts).astype(np.float64)
    return float((D**2 * shape.area).sum())


def min_box(shape: Shape, mixture) -> float:
    """4 R_max [D] for the largest species of the mixture (simulation.min_box_length).

    The largest species counts even if rounding leaves it no particle at some N, so that "N
    passes" is a property of the mixture, not of the rounding.
    """
    D_max = max(float(m.D) for m in mixture)
    return 4.0 * (D_max * (shape.radius + 0.5))


def box_fits(shape, mixture, N, phi) -> bool:
    return box_length(total_area(shape, mixture, N), phi) > min_box(shape, mixture)


def min_particles(shape: Shape, mixture, phi: float) -> int:
    """Smallest N from which on every N' >= N gives a box larger than 4 R_max at this phi.

    Estimate N₀ = floor(φ (4 R_max)² / ā) + 1 with ā the mean particle area from the
    fractions. The counts of species_counts differ from f_s N by less than 1, so the total
    area is within 𝒜 Σ_s D_s² of N ā; every N outside that window around N₀ passes or fails
    for certain, and the window (a few N) is checked one by one.
    """
    fractions = np.array([m.fraction for m in mixture], dtype=float)
    D2 = np.array([m.D for m in mixture], dtype=float) ** 2
    mean_area = float((fractions * D2).sum()) * shape.area
    need = phi * min_box(shape, mixture) ** 2
    slack = float(D2.sum()) * shape.area
    lo = max(1, math.floor((need - slack) / mean_area) - 2)
    hi = math.ceil((need + slack) / mean_area) + 2
    for N in range(hi, lo - 1, -1):
        if not box_fits(shape, mixture, N, phi):
            return N + 1
    return lo
