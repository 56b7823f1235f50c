"""Where a Heun step's time goes, stage by stage, at a few N (1 thread).

On a sheared state of beta = 0.5 crosses at phi = 0.72 (prepared as in scaling.py), each
stage of the step loop is timed alone, repeated on the same arrays, in ns per particle:
the force kernel that N gets (contacts.pair_kind), the predictor and the corrector, and a
list build; the corrector also with the reverse slots read in sorted order (same count, the
access pattern of memory only), to tell random reads from streaming. A step has two force
evaluations, one predictor, one corrector, and a build on a fraction of the steps
(scaling.py reports that fraction). Writes benchmarks/results/stages.json and .md.

    python benchmarks/stages.py [--N 2048 65536]
"""


import numba
import numpy as np

from common import best_times, machine, machine_line, parser, scaling_scene, table, write_result
from sheargear.kernels import contacts, dynamics, layout, neighbours

KERNELS = {layout.KIND_GENERAL: "general", layout.KIND_LARGE: "large"}
STAGES = {"forces": "forces", "predict": "predictor", "correct": "corrector",
          "correct_sorted_rev": "corrector, sorted reverse reads", "build": "list build"}


def stage_calls(sim):
    """{stage: a function running it once on copies of sim's arrays}."""
    s, L, dt, gd = sim.system, sim.system.L, sim.dt, sim.gamma_dot
    lists = sim._lists
    nbr_start, _, rev_start, rev_k = lists[:4]
    n_pairs = nbr_start[-1]
    rev_sorted = rev_k.copy()
    rev_sorted[:n_pairs] = np.sort(rev_k[:n_pairs])
    pslot = sim._slots[0].copy()
    vel, pred, world_pred, u, motion, trig, turns, _force = (w.copy() for w in sim._work)
    pos, world = sim.pos.copy(), sim.world.copy()
    pos_c, world_c = pos.copy(), world.copy()
    D, R = s.pdata[:, layout.P_D].copy(), s.pdata[:, layout.P_R].copy()
    built = type(lists)(*(a.copy() for a in lists))

    def correct(rk):
        pos_c[:] = pos
        dynamics.stage_correct(pos_c, s.pdata, s.body, s.n_arms, pslot, nbr_start, rev_start,
                               rk, gd, L, dt, sim.offset, vel, pred, world_c, u, motion, trig,
                               turns, layout.HEUN, vel)

    return {
        "forces": lambda: contacts.pair_forces(pos, world, s.pdata, lists, L, sim.offset, pslot,
                                               sim._kind),
        "predict": lambda: dynamics.stage_predict(pos, s.pdata, s.body, s.n_arms, pslot,
                                                  nbr_start, rev_start, rev_k, gd, L, dt, vel,
                                                  pred, world_pred, trig),
        "correct": lambda: correct(rev_k),
        "correct_sorted_rev": lambda: correct(rev_sorted),
        "build": lambda: neighbours.build(pos, world, s.body, s.n_arms, D, R, sim.skin, L,
                                          sim.offset, built)}


def stages(N):
    """ns per particle of each stage at N: the best of 7 rounds (3 for the build), each a
    mean over max(5, 1e6 / N) calls."""
    sim = scaling_scene(N)
    calls = stage_calls(sim)
    n = max(5, int(1e6 / N))
    loops = {k: (lambda f=f: [f() for _ in range(n)]) for k, f in calls.items()}
    build = loops.pop("build")
    best = best_times(loops, 7, threads=(1,))
    best.update(best_times({"build": build}, 3, threads=(1,)))
    return {"N": N, "kernel": KERNELS.get(sim._kind, str(sim._kind)),
            **{k: best[k, 1] / n / N * 1e9 for k in STAGES}}


def main():
    ap = parser(__doc__)
    ap.add_argument("--N", type=int, nargs="+", default=[2048, 65536])
    args = ap.parse_args()
    numba.set_num_threads(1)
    rows = []
    for N in args.N:
        rows.append(stages(N))
        print(" ".join(f"{k} {v:.0f}" if isinstance(v, float) else f"{k} {v}"
                       for k, v in rows[-1].items()), flush=True)
    result = {"machine": machine(), "threads": 1, "rows": rows}
    write_result("stages", result, markdown(result), args.out)


def markdown(res):
    ns = " ".join(str(r["N"]) for r in res["rows"])
    lines = ["# A Heun step's stages alone (beta = 0.5 crosses, phi = 0.72, 1 thread)", "",
             machine_line(res["machine"]) + " Each stage repeated on the same arrays of a "
             "sheared state, best of the repetitions, in ns per particle. A step is two force "
             "evaluations, one predictor, one corrector, and a list build on the fraction of "
             "steps that benchmarks/scaling.py reports.", "",
             f"Regenerate: `python benchmarks/stages.py --N {ns}`.", ""]
    lines += table(["N", "kernel"] + list(STAGES.values()),
                   [[r["N"], r["kernel"]] + ["-" if r.get(k) is None else f"{r[k]:.0f}"
                                             for k in STAGES] for r in res["rows"]])
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
