"""Why the general kernel costs twice as much per pair in large systems: branch outcomes.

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
benchmarks/results/branch_predictor.json and .md.

    python benchmarks/branch_predictor.py [--N 65536]
"""

import numba
import numpy as np
from numba import njit

from common import best_times, machine, machine_line, parser, scaling_scene, table, write_result
from sheargear.kernels.contacts import branched_item
from sheargear.kernels.layout import ARM_BLOCK, KIND_GENERAL
from sheargear.kernels.unbranched import N_GATHER, N_TERMS, unbranched_item, unbranched_rows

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
    general and the unbranched kernel (interleaved): (general, unbranched) ns per pair."""
    pairs = sum(int(blk_k[b1] - blk_k[b0]) for _, b0, b1 in runs) * reps

    def visit(large):
        for _ in range(reps):
            for arrays, b0, b1 in runs:
                forces_over_items(*arrays, b0, b1, large)

    best = best_times({False: lambda: visit(False), True: lambda: visit(True)}, 5,
                      threads=(1,), warm=False)
    return best[False, 1] / pairs * 1e9, best[True, 1] / pairs * 1e9


def main():
    ap = parser(__doc__)
    ap.add_argument("--N", type=int, default=65536)
    args = ap.parse_args()
    numba.set_num_threads(1)
    sim = scaling_scene(args.N)
    system = sim.system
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
    rows = {"machine": machine(), "N": args.N, "arm_pairs_per_item": ARM_BLOCK * ITEMS,
            "chunks": [], "copies": []}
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
                            type(lists)(*(a.copy() for a in lists)), system.L, sim.offset,
                            pslot.copy()), 0, base))
        t, t_large = ns_per_pair(copies, blk_k, max(1, 250 // K))
        mb = K * particles * per_particle / 2**20
        rows["copies"].append({"copies": K, "particles": K * particles, "ns_per_pair": t,
                               "ns_per_pair_large": t_large, "approx_MB": mb})
        print(f"{K:5d} copies of 8 chunks (~{K * particles:6d} particles, ~{mb:.1f} MB): "
              f"{t:6.1f} ns per pair, unbranched kernel {t_large:6.1f}", flush=True)
    write_result("branch_predictor", rows, markdown(rows), args.out)


def plural(n, one, many):
    return f"{n} {one if n == 1 else many}"


def markdown(res):
    lines = ["# The general kernel per pair: branch outcomes, not memory (1 thread)", "",
             machine_line(res["machine"]) + f" One sheared state of N = {res['N']} beta = 0.5 "
             "crosses at phi = 0.72. Runs: C consecutive chunks of the pair list (each "
             f"{res['arm_pairs_per_item']} arm pairs), repeated; copies: the first 8 chunks in "
             "K copies at other addresses, visited in turn (the data grow, the branch outcomes "
             "repeat). Best of 5, ns per pair.", "",
             f"Regenerate: `python benchmarks/branch_predictor.py --N {res['N']}`.", ""]
    rows = [[plural(c["chunks"], "chunk", "chunks"), c["particles"], f"{c['ns_per_pair']:.1f}",
             f"{c['ns_per_pair_large']:.1f}"] for c in res["chunks"]]
    rows += [[plural(c["copies"], "copy", "copies") + f" of 8 chunks ({c['approx_MB']:.1f} MB)",
              c["particles"], f"{c['ns_per_pair']:.1f}", f"{c['ns_per_pair_large']:.1f}"]
             for c in res["copies"]]
    lines += table(["visited", "particles", "general kernel", "unbranched (large-system) kernel"],
                   rows)
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
