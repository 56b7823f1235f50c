"""random sequential placement without crossing spines (model.initial drives it).

pos (N, 3) [D, D, rad]; world (N, A, 4) [D] arms relative to the centre (arms.arm_world);
a cell list of side >= reach (head (nc^2,), nxt (N,) linked lists of placed particles).
"""

import numpy as np
from numba import njit

from .box import minimum_image, sheared_row
from .arms import arm_world
from .geometry import segment_closest
from .jit import JIT

# Closer than this [D], two spines count as crossing.
CROSS_TOL = 1e-6
# A particle that needs more random candidates than this stops the placement.
TRIALS_PER_PARTICLE = 20000


@njit(**JIT)
def crosses(i, pos, world, n_arms, D, clearance, L, offset, nc, head, nxt, reach):
    """Does particle i's spine come closer than CROSS_TOL + clearance D_ij to any already
    placed particle's (in the cells around it)? clearance = 0: do the spines cross?"""
    w = L / nc
    cy = int(pos[i, 1] / w) % nc
    span = 1 if nc >= 3 else 0
    for dcy in range(-span, span + 1):
        ncy, xs = sheared_row(cy, dcy, pos[i, 0], nc, L, offset)
        cx = int(xs / w) % nc
        for dcx in range(-span, span + 1):
            c = (cx + dcx) % nc + nc * ncy
            j = head[c]
            while j >= 0:
                dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], L, offset)
                if dx * dx + dy * dy < reach * reach:
                    lim = CROSS_TOL + clearance * 0.5 * (D[i] + D[j])
                    for a in range(n_arms[i]):
                        ax = world[i, a, 0] - world[i, a, 2]
                        ay = world[i, a, 1] - world[i, a, 3]
                        for b in range(n_arms[j]):
                            bx = dx + world[j, b, 0] - world[j, b, 2]
                            by = dy + world[j, b, 1] - world[j, b, 3]
                            s, t, br = segment_closest(ax, ay, 2 * world[i, a, 2], 2 * world[i, a, 3],
                                                       bx, by, 2 * world[j, b, 2], 2 * world[j, b, 3])
                            ex = ax + 2 * s * world[i, a, 2] - bx - 2 * t * world[j, b, 2]
                            ey = ay + 2 * s * world[i, a, 3] - by - 2 * t * world[j, b, 3]
                            if ex * ex + ey * ey < lim * lim:
                                return True
                j = nxt[j]
    return False


@njit(**JIT)
def place(candidates, used, placed, pos, world, body, n_arms, D, clearance, L, offset, nc, head,
           nxt, reach):
    """Place particles from `placed` on, consuming candidates (M, 3) of uniform [0, 1)^3.

    Returns (placed, used). A particle that takes more than TRIALS_PER_PARTICLE candidates
    stops the placement (placed < N), which the caller reports.
    """
    n = pos.shape[0]
    w = L / nc
    tries = 0
    while placed < n and used < candidates.shape[0]:
        i = placed
        pos[i, 0] = candidates[used, 0] * L
        pos[i, 1] = candidates[used, 1] * L
        pos[i, 2] = (2.0 * candidates[used, 2] - 1.0) * np.pi
        used += 1
        tries += 1
        arm_world(body[i], n_arms[i], np.cos(pos[i, 2]), np.sin(pos[i, 2]), world[i])
        if crosses(i, pos, world, n_arms, D, clearance, L, offset, nc, head, nxt, reach):
            if tries >= TRIALS_PER_PARTICLE:
                return placed, used
            continue
        c = int(pos[i, 0] / w) % nc + nc * (int(pos[i, 1] / w) % nc)
        nxt[i] = head[c]
        head[c] = i
        placed += 1
        tries = 0
    return placed, used
