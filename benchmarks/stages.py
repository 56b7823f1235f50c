"""Where a Heun step's time goes, stage by stage, at a few N (1 thread).

On a sheared state of beta = 0.5 crosses at phi = 0.72 (prepared as in scaling.py), each
stage of the step loop is timed alone, repeated on the same arrays, in ns per particle:
the force kernel that N gets (contacts.pair_kind), the predictor and the corrector, and a
list build; the corrector also with the reverse slots read in sorted order (same count, the
access pattern of memory only), to tell random reads from streaming. A step has two force
evaluations, one predictor, one corrector, and a build on a fraction of the steps
(scaling.py reports that fraction). Prints a table; writes nothing.

    python benchmarks/stages.py [--N 2048 65536]
"""

import argparse
import time

import numba
import numpy as np

from sheargear.kernels import contacts, dynamics, neighbours

from sheargear.model import shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System
from sheargear.kernels import layout


def best_ns(f, N, reps=7):
    """Best over reps of the mean time of f per call, in ns per particle."""
    n = max(5, int(1e6 / N))
    best = np.inf
    for _ in range(reps):
        f()
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        best = min(best, (time.perf_counter() - t0) / n / N * 1e9)
    return best


def stages(N):
    system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=N, phi=0.72)
    prep = Simulation(system, gamma_dot=5e-2, seed=1)
    prep.run(1000)
    sim = Simulation(system, gamma_dot=1e-4, pos=prep.pos, step=0)
    sim.run(20)
    s, L, dt, gd = system, system.L, sim.dt, sim.gamma_dot
    lists = sim._lists
    nbr_start, _, rev_start, rev_k = lists[:4]
    n_pairs = nbr_start[-1]
    rev_sorted = rev_k.copy()
    rev_sorted[:n_pairs] = np.sort(rev_k[:n_pairs])
    pslot = sim._slots[0].copy()
    vel, pred, world_pred, u, motion, trig, turns = (w.copy() for w in sim._work)
    pos, world = sim.pos.copy(), sim.world.copy()
    pos_c, world_c = pos.copy(), world.copy()
    D, R = s.pdata[:, layout.P_D].copy(), s.pdata[:, layout.P_R].copy()
    built = tuple(a.copy() for a in lists)

    def forces():
        contacts.pair_forces(pos, world, s.pdata, lists, L, sim.offset, pslot, sim._kind)

    def predict():
        dynamics.stage_predict(pos, s.pdata, s.body, s.n_arms, pslot, nbr_start, rev_start,
                                rev_k, gd, L, dt, vel, pred, world_pred, trig)

    def correct(rk):
        pos_c[:] = pos
        dynamics.stage_correct(pos_c, s.pdata, s.body, s.n_arms, pslot, nbr_start, rev_start,
                                rk, gd, L, dt, sim.offset, vel, pred, world_c, u, motion, trig,
                                turns, layout.HEUN, vel)

    def build():
        neighbours.build(pos, world, s.body, s.n_arms, D, R, sim.skin, L, sim.offset, built)

    names = {layout.KIND_GENERAL: "general", layout.KIND_LARGE: "large"}
    return {"kernel": names.get(sim._kind, str(sim._kind)),
            "forces": best_ns(forces, N), "predict": best_ns(predict, N),
            "correct": best_ns(lambda: correct(rev_k), N),
            "correct_sorted_rev": best_ns(lambda: correct(rev_sorted), N),
            "build": best_ns(build, N, reps=3)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--N", type=int, nargs="+", default=[2048, 65536])
    args = ap.parse_args()
    numba.set_num_threads(1)
    print("| N | kernel | forces | predictor | corrector | corrector, sorted reverse reads | "
          "list build |  (ns per particle, 1 thread)")
    print("|---|---|---|---|---|---|---|")
    for N in args.N:
        r = stages(N)
        print(f"| {N} | {r['kernel']} | {r['forces']:.0f} | {r['predict']:.0f} | "
              f"{r['correct']:.0f} | {r['correct_sorted_rev']:.0f} | {r['build']:.0f} |",
              flush=True)


if __name__ == "__main__":
    main()
