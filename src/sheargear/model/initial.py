"""random initial states in which no two spines of different particles cross.

As in the paper: random positions and orientations, with the one constraint that spines of
different particles do not cross (overlaps of the soft bodies are allowed and relax away).
Random sequential addition; candidates come from numpy's PCG64 seeded by the user's seed, so a
state is reproducible from the seed alone. The placed particles are then numbered in spatial
order (`spatial_order`), which the force loop's memory access depends on.
"""

import numpy as np

from sheargear.kernels.placement import TRIALS_PER_PARTICLE, place


class PlacementError(ValueError):
    """phi too high for random placement without crossing spines.

    ``reason`` says how far the placement got ("50 of 64 placed after 1281024 random trials").
    """

    def __init__(self, phi, placed, N, trials):
        self.phi, self.placed, self.N, self.trials = phi, placed, N, trials
        self.reason = f"{placed} of {N} placed after {trials} random trials"
        super().__init__(f"phi = {phi:g}: could only place {placed} of {N} particles without "
                         f"crossing spines after {trials} random trials; lower phi")


def random_state(system, seed, box_strain=0.0, clearance=0.0):
    """(N, 3) [D, D, rad] positions in [0, L)^2 and angles in [-pi, pi), spines not crossing
    (also across the Lees-Edwards boundary at the given box strain).

    clearance > 0 keeps the spines of particles i and j at least clearance x D_ij apart:
    1 places particles that do not overlap at all (preparation.prepare_state compresses such
    a state). The default 0 is the paper's rule: only crossing spines are excluded.
    """
    N, L = system.N, system.L
    body, n_arms = system.body, system.n_arms
    spine_reach = 2.0 * float((system.pdata[:, 1] - 0.5 * system.D).max())
    # centres farther apart than this have spines farther apart than clearance D_ij
    reach = spine_reach + clearance * float(system.D.max())
    rng = np.random.Generator(np.random.PCG64(seed))
    if reach == 0.0:  # point-like spines (disks) cannot cross
        pos = rng.random((N, 3))
        pos[:, :2] *= L
        pos[:, 2] = (2.0 * pos[:, 2] - 1.0) * np.pi
        return pos[spatial_order(pos, system.D, 2.0 * system.R_max)]
    nc = int(L / reach)
    if nc < 3:  # one cell: every placed particle is checked
        nc = 1
    head = -np.ones(nc * nc, np.int64)
    nxt = -np.ones(N, np.int64)
    pos = np.zeros((N, 3))
    world = np.zeros((N, body.shape[1], 4))
    placed, batch = 0, max(4 * N, 1024)
    budget = TRIALS_PER_PARTICLE * N
    spent = 0
    while placed < N:
        candidates = rng.random((batch, 3))
        placed, used = place(candidates, 0, placed, pos, world, body, n_arms, system.D,
                              float(clearance), L, box_strain * L, nc, head, nxt, reach)
        spent += used
        if placed < N and (used < len(candidates) or spent > budget):
            raise PlacementError(system.phi, placed, N, spent)
    return pos[spatial_order(pos, system.D, 2.0 * system.R_max)]


def spatial_order(pos, D, band):
    """A permutation that numbers particles by horizontal band of height `band`, then by x,
    within each run of equal width D (particles of one species are interchangeable).

    Neighbours then sit close in memory, and stay so under shear: the flow slides whole bands
    along x, and only the slow non-affine motion moves particles between bands. Measured 1.45x
    on the Heun step at N = 16384 (benchmarks/scaling.py); nothing at N = 512, where every
    array fits in the L2 cache.
    """
    key = np.floor(pos[:, 1] / band)
    order = np.arange(len(pos))
    starts = np.flatnonzero(np.r_[True, D[1:] != D[:-1], True])
    for a, b in zip(starts[:-1], starts[1:]):
        order[a:b] = a + np.lexsort((pos[a:b, 0], key[a:b]))
    return order
