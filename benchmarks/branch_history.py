"""Why N = 8192 and up cost twice N = 2048 per particle-step: branch history, not memory.

On one sheared state of beta = 0.5 crosses at phi = 0.72 (N = 65536, prepared as in
scaling.py), the force kernel of the step loop is timed per pair over parts of its list, on
1 thread:

  - a run of C consecutive work items of 1024 arm pairs each (~230 particles), repeated: the
    data of C items and the sequence of branch outcomes both grow with C;
  - the first 8 such items (~1800 particles, ~0.5 MB of arrays) in K copies at different
    addresses, visited in turn: the data grow with K, the branch outcomes stay the same
    sequence repeated.

If the cost per pair grows with C but not with K, the step is the branch predictor, which
learns the outcome sequence of the segment geometry (contact or not, end clamps) by heart for a
few thousand particles; in a run the state changes little between steps, so small systems
profit from that in production too. Both experiments also time the unbranched kernel that
large systems get (layout.KIND_LARGE): it should not care about C. Writes
results/branch_history.json.

    python benchmarks/branch_history.py [--N 65536]
"""

import argparse
import json
import os
import time

import numba
import numpy as np
from numba import njit

from sheargear.model import shapes
from sheargear.kernels.layout import KIND_GENERAL
from sheargear.kernels.contacts import branched_item
from sheargear.kernels.unbranched import N_GATHER, N_TERMS, unbranched_item, unbranched_rows
from sheargear.kernels.layout import ARM_BLOCK
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System

HERE = os.path.dirname(os.path.abspath(__file__))
ITEMS = 16  # work items of ARM_BLOCK arm pairs per chunk


@njit(error_model="numpy")
def forces_over_items(pos, world, pdata, lists, L, offset, pslot, b0, b1, large):
    """contacts.pair_forces over work items b0:b1 only (serial): the general kernel's items,
    or with large the unbranched ones (layout.KIND_LARGE)."""
    rows = unbranched_rows(world.shape[1])
    g = np.empty((N_GATHER, rows))
    terms = np.empty((N_TERMS, rows))
    if large:
        for blk in range(b0, b1):
            unbranched_item(blk, pos, world, pdata, lists, L, offset, pslot, g, terms)
    else:
        branched_item(b0, b1, pos, world, pdata, lists, L, offset, pslot, KIND_GENERAL)


def ns_per_pair(runs, blk_k, reps):
    """Best over 5 repetitions of visiting every (arrays, b0, b1) of runs reps times, for the
    general and the unbranched kernel (interleaved)."""
    best = [np.inf, np.inf]
    pairs = sum(int(blk_k[b1] - blk_k[b0]) for _, b0, b1 in runs) * reps
    for _ in range(5):
        for large in (False, True):
            t0 = time.perf_counter()
            for _ in range(reps):
                for arrays, b0, b1 in runs:
                    forces_over_items(*arrays, b0, b1, large)
            best[large] = min(best[large], (time.perf_counter() - t0) / pairs * 1e9)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--N", type=int, default=65536)
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    args = ap.parse_args()
    numba.set_num_threads(1)
    system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=args.N, phi=0.72)
    prep = Simulation(system, gamma_dot=5e-2, seed=1)
    prep.run(1000)
    sim = Simulation(system, gamma_dot=1e-4, pos=prep.pos, step=0)
    sim.run(20)
    lists, pslot = sim._lists, sim._slots[0].copy()
    blk_k, arm_start = lists[6], lists[4]
    n_items = -(-int(arm_start[lists[0][-1]]) // ARM_BLOCK)
    arrays = (sim.pos, sim.world, system.pdata, lists, system.L, sim.offset, pslot)
    # bytes per particle that a force evaluation touches: state, arms, per-particle table, and
    # per pair its j, arm range, reverse entry and slot, per arm pair its code
    n_pairs = int(lists[0][-1])
    per_particle = (sum(a.nbytes for a in (sim.pos, sim.world, system.pdata))
                    + n_pairs * (8 + 8 + 8 + 8 * pslot.shape[1])
                    + 8 * int(arm_start[n_pairs])) / args.N
    forces_over_items(*arrays, 0, 1, False)
    forces_over_items(*arrays, 0, 1, True)
    rows = {"N": args.N, "arm_pairs_per_item": ARM_BLOCK * ITEMS, "chunks": [], "copies": []}
    counts = [c for c in (1, 2, 4, 8, 16, 32, 64, 256) if c * ITEMS <= n_items]
    for c in counts + [n_items // ITEMS]:
        runs = [(arrays, q * ITEMS, (q + 1) * ITEMS) for q in range(c)]
        t, t_large = ns_per_pair(runs, blk_k, max(1, 2000 // c))
        particles = int(np.searchsorted(lists[0], blk_k[c * ITEMS]))
        rows["chunks"].append({"chunks": c, "particles": particles, "ns_per_pair": t,
                               "ns_per_pair_large": t_large})
        print(f"{c:5d} chunks (~{particles:6d} particles): {t:6.1f} ns per pair, unbranched "
              f"kernel {t_large:6.1f}", flush=True)
    base = 8 * ITEMS
    particles = int(np.searchsorted(lists[0], blk_k[base]))
    for K in (1, 4, 16):
        copies = []
        for _ in range(K):
            p = sim.pos.copy()
            copies.append(((p, sim.world.copy(), system.pdata.copy(),
                            tuple(a.copy() for a in lists), system.L, sim.offset,
                            pslot.copy()), 0, base))
        t, t_large = ns_per_pair(copies, blk_k, max(1, 250 // K))
        mb = K * particles * per_particle / 2**20
        rows["copies"].append({"copies": K, "particles": K * particles, "ns_per_pair": t,
                               "ns_per_pair_large": t_large, "approx_MB": mb})
        print(f"{K:5d} copies of 8 chunks (~{K * particles:6d} particles, ~{mb:.1f} MB): "
              f"{t:6.1f} ns per pair, unbranched kernel {t_large:6.1f}", flush=True)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "branch_history.json"), "w") as f:
        json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
