"""the constants that say how kernel data is laid out: array columns, flags and codes.

Plain Python numbers, importing nothing, so that the configuration and the model can name
them without loading numba; the kernels read them as compile-time constants.
"""

# -- per-particle table pdata (N, N_PDATA) -------------------------------------------------
# D_i [D], R_i bounding radius [D], 1/A_i and 1/(I_i A_i) (translational and rotational
# mobilities, k_d = 1), c2, s2 (Eq. 11 for a body axis that need not be principal), A_i [D^2],
# I_i [D^2]
P_D, P_R, P_MOBT, P_MOBR, P_C2, P_S2, P_AREA, P_INERTIA = range(8)
N_PDATA = 8

# -- per-pair slots of the half neighbour list ---------------------------------------------
N_SLOT = 4   # F_x, F_y on i (the force on j is -F), torque on i, torque on j
N_EXT = 7    # energy, L^2 P_xx, P_xy, P_yx, P_yy, contacting arm pairs, of them side-to-side

# -- arms -------------------------------------------------------------------------------------
ARM_BITS = 8               # arm indices of a particle fit in ARM_BITS bits of an arm pair
MAX_ARMS = 1 << ARM_BITS   # arms per particle at most

# -- pair kernels (contacts.pair_kind) --------------------------------------------------------
KIND_GENERAL = 0   # any arms, branched
KIND_DISK = 1      # every particle one point-like arm at its centre
KIND_LARGE = 2     # any arms, no data-dependent branch (large systems)
LARGE_N = 4096     # from this N on, "auto" takes KIND_LARGE (docs/performance.md)
# config key pair_kernel: auto = by N, or the branched (general or disk) or the unbranched
# kernel whatever N
PAIR_KERNELS = ("auto", "branched", "unbranched")

# -- stepping schemes ------------------------------------------------------------------------
EULER = 0
HEUN = 1
ADAPTIVE = 2   # embedded Heun-Euler with error control (adaptive.advance_adaptive)
RKC = 3        # stabilised Runge-Kutta-Chebyshev with error control (rkc.advance_rkc)
INTEGRATORS = {"euler": EULER, "heun": HEUN, "adaptive": ADAPTIVE, "rkc": RKC}

# status codes of the step loops
OK = 0
OVERFLOW = 1   # neighbour-list capacity too small: grow and call again
UNSTABLE = 2   # a non-finite or runaway value: the state of the last good step is kept

# the adaptive scheme
TICKS = 4096               # ticks per largest step when the caller does not choose the tick
# the schemes whose steps a controller chooses, counted in ticks: ticks per largest step
# (rkc's largest step is hundreds of t0, its shortest ones below 0.1 t0: a finer clock)
TICKED = {"adaptive": TICKS, "rkc": 1 << 20}
# the RKC scheme (kernels.rkc): damping and the most stages of a step
RKC_DAMPING = 2.0 / 13.0   # the default eps of w0 = 1 + eps/s^2 (a run's rkc_damping)
# how the adaptive scheme keeps its steps stable: dt (at most the a-priori bound) caps them, or
# also the spectral radius measured along the run (kernels.adaptive), with dt a cap above it
STABILITY = ("bound", "measured")
DEFAULT_STABILITY = "bound"
RKC_DAMPING_MAX = 50.0     # the largest a run may take: beta(s) ~ 0.18 s^2 there
RKC_STAGES_MAX = 64
# from this damping on, w1 in closed form; below, by recurrence (kernels.rkc.chebyshev_w)
RKC_CLOSED_FORM = 0.1
# norms over particles of the per-particle errors held at tol (kernels.norms): the root mean
# square, the largest, or a percentile pQ: the smallest particle error that at least Q % of the
# particles do not exceed (np.percentile's method "inverted_cdf": an order statistic, exact)
NORM_RMS, NORM_MAX, NORM_PERCENTILE = 0, 1, 2
PERCENTILES = {"p90": 900, "p95": 950, "p99": 990}   # [per mille]
NORMS = {"rms": NORM_RMS, "max": NORM_MAX, **{p: NORM_PERCENTILE for p in PERCENTILES}}
DEFAULT_NORM = "max"


def norm_code(name, N):
    """The step loops' norm argument for the norm `name` (a key of NORMS) over N particles:
    NORM_RMS, NORM_MAX, or for a percentile NORM_PERCENTILE + r, r the 0-based rank of its
    order statistic among the N errors, ceil(N Q / 100) - 1 (in integers: exact)."""
    if name not in PERCENTILES:
        return NORMS[name]
    return NORM_PERCENTILE + max(0, -(-N * PERCENTILES[name] // 1000) - 1)


# [D] local error per step: with the max norm and dt_max at the stability bound, the loosest
# tolerance that kept every steady-state observable of every scene of the accuracy study
# within error bars of the paper's Heun (docs/performance.md)
DEFAULT_TOL = 3e-2

# -- the step loop's integer bookkeeping ints (N_INTS,) int64 ---------------------------------
I_PAIRS = 0        # pairs in the neighbour list; -1: build it at the next step
I_BUILD_STEP = 1   # the clock at the last build
I_REBUILDS = 2     # builds so far
I_NEED_PAIRS = 3   # after OVERFLOW: pairs the list needs
I_NEED_ARMS = 4    # after OVERFLOW: arm pairs the list needs
I_BAD = 5          # after UNSTABLE: the particle that went non-finite or ran away
N_INTS = 6

# -- neighbour lists --------------------------------------------------------------------------
# Arm pairs per parallel work item of the pair kernels (neighbours.py says why).
ARM_BLOCK = 64
DEFAULT_SKIN = 0.4   # [D] list skin (docs/performance.md has the trade-off)


def block_capacity(arm_capacity):
    """Length of the work-item table blk_k for arm_capacity arm pairs (blk_i: one less)."""
    return arm_capacity // ARM_BLOCK + 2


# -- the corrector's per-block motion maxima (dynamics.stage_correct) ------------------------
MOTION_BLOCK = 64   # particles per block
# motion (n_blocks, N_MOTION) columns: the largest w^2 since the build and of the last step
# alone (neighbours.needs_rebuild), the largest squared displacement of the last step
# relative to the host flow and its particle (the runaway check), and 1 if a coordinate went
# non-finite
M_SINCE, M_STEP, M_DISP, M_WHO, M_BAD = range(5)
N_MOTION = 5
