"""What 2 threads give a 512-particle Heun step on this machine, against what they can give.

The target is 2 threads >= 1.7x 1 thread at N = 512. A step there is ~75 us on 2 threads,
four parallel regions (two force evaluations, predictor, corrector), so each region is a
fork-join of 8-25 us. In one process, for --seconds, windows of each kind are alternated
(1 thread, then 2) and the 2/1 ratio is taken window by window, so slow spells of a shared
machine hit both members of a pair:

  step       500 Heun steps of the target scene (beta = 0.5 crosses, phi = 0.75, sheared);
  ceiling    a compute-only job, two independent dependency chains of ~10 ms, one fork-join:
             how much of a second core the machine gives at all;
  fork-join  the same compute cut into regions as long as the step's (a quarter of a
             1-thread step each), launched from compiled code: the ceiling for work of the
             step's grain, with no memory traffic and no imbalance.

Also the step's stages alone, each repeated on fixed arrays in a compiled loop (forces,
predictor, corrector): which part of the step loses the most. Reports, per kind, the median,
quartiles and best of the pairwise ratios and the share of windows at >= 1.7. Writes
benchmarks/results/two_threads.json and two_threads.md.

    python benchmarks/two_threads.py [--seconds 300]
"""

import time

import numba
import numpy as np
from numba import njit, prange

import common
from common import Steal, machine, machine_line, parser, sheared, table, write_result
from sheargear.kernels import contacts, dynamics, layout
from sheargear.model import shapes
from sheargear.model.system import Species, System

TARGET = 1.7


@njit(parallel=True, cache=True)
def _burn(n, out):
    # two independent chains of n multiply-adds: one per thread on 2 threads, one after the
    # other on 1; no memory traffic
    for c in prange(2):
        x = 1.0 + c
        for _ in range(n):
            x = x * 0.999999 + 1e-6
        out[c] = x


@njit(cache=True)
def _regions(reps, n, out):
    for _ in range(reps):
        _burn(n, out)


@njit(cache=True)
def _stage(which, reps, pos, world, pos_c, world_c, body, pdata, n_arms, lists, pslot, L,
           offset, gamma_dot, dt, vel, pred, world_pred, u, motion, trig, turns, kind):
    nbr_start, rev_start, rev_k = lists[0], lists[2], lists[3]
    for _ in range(reps):
        if which == 0:
            contacts.pair_forces(pos, world, pdata, lists, L, offset, pslot, kind)
        elif which == 1:
            dynamics.stage_predict(pos, pdata, body, n_arms, pslot, nbr_start, rev_start,
                                    rev_k, gamma_dot, L, dt, vel, pred, world_pred, trig)
        else:
            pos_c[:] = pos
            dynamics.stage_correct(pos_c, pdata, body, n_arms, pslot, nbr_start, rev_start,
                                    rev_k, gamma_dot, L, dt, offset, vel, pred, world_c, u,
                                    motion, trig, turns, np.int64(layout.HEUN), vel)


def timed(f, threads):
    """Seconds of one call of f on threads numba threads."""
    return common.timed(f, threads)[0]


def summary(t1, t2, unit_1):
    """Pairwise 2/1 speed-ups of matched windows (times t1, t2) and what they mean."""
    r = np.asarray(t1) / np.asarray(t2)
    q25, q50, q75 = np.quantile(r, [0.25, 0.5, 0.75])
    return {"windows": int(r.size), "median": float(q50), "q25": float(q25), "q75": float(q75),
            "best_over_best": float(min(t1) / min(t2)),
            "share_at_target": float(np.mean(r >= TARGET)),
            "one_thread_median": float(np.median(t1)) * unit_1}


def main():
    ap = parser(__doc__)
    ap.add_argument("--seconds", type=float, default=300.0,
                    help="time spent alternating windows (stages get a quarter more)")
    args = ap.parse_args()

    system = System(shapes.cross(4.0, beta=0.5), (Species(1.0, 1.0),), N=512, phi=0.75)
    sim = sheared(system, prep_steps=5000)
    steps = 500
    run = lambda: sim.run(steps)  # noqa: E731
    timed(run, 2), timed(run, 1)
    t_step = timed(run, 1) / steps

    out = np.zeros(2)
    _regions(2, 10, out)
    # chain length whose 1-thread region lasts a quarter of a step (two chains per region)
    t0 = time.perf_counter()
    _regions(200, 10000, out)
    per_iter = (time.perf_counter() - t0) / (200 * 2 * 10000)
    n_grain = max(100, int(t_step / 4 / 2 / per_iter))
    reps_grain = max(10, int(0.04 / (t_step / 4)))
    n_ceiling = int(0.01 / 2 / per_iter)
    kinds = {"step": run,
             "ceiling": lambda: _regions(1, n_ceiling, out),
             "fork-join": lambda: _regions(reps_grain, n_grain, out)}

    s, L, dt, gd = system, system.L, sim.dt, sim.gamma_dot
    pslot = sim._slots[0].copy()
    vel, pred, world_pred, u, motion, trig, turns, _force = (w.copy() for w in sim._work)
    pos, world = sim.pos.copy(), sim.world.copy()
    pos_c, world_c = pos.copy(), world.copy()
    reps_stage = 1000
    stage_args = (pos, world, pos_c, world_c, s.body, s.pdata, s.n_arms, sim._lists, pslot, L,
                  sim.offset, gd, dt, vel, pred, world_pred, u, motion, trig, turns,
                  np.int64(sim._kind))
    stages = {name: (lambda w=w: _stage(w, reps_stage, *stage_args))
              for w, name in enumerate(("forces", "predictor", "corrector"))}

    times = {k: ([], []) for k in list(kinds) + list(stages)}
    for f in list(kinds.values()) + list(stages.values()):
        timed(f, 1), timed(f, 2)
    steal = Steal()
    with steal:
        end = time.time() + args.seconds
        while time.time() < end:
            for k, f in kinds.items():
                times[k][0].append(timed(f, 1))
                times[k][1].append(timed(f, 2))
        end = time.time() + args.seconds / 4
        while time.time() < end:
            for k, f in stages.items():
                times[k][0].append(timed(f, 1))
                times[k][1].append(timed(f, 2))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)

    unit = {"step": 1e6 / steps, "ceiling": 1e3, "fork-join": 1e6 / reps_grain,
            **{k: 1e6 / reps_stage for k in stages}}
    rows = {k: summary(*times[k], unit[k]) for k in times}
    res = {"machine": machine(), "seconds": args.seconds, "target": TARGET,
           "steal_percent": steal.percent, "step_steps": steps,
           "fork_join_region_us_1": t_step / 4 * 1e6, "rows": rows}
    for k, r in rows.items():
        print(f"{k:10s} 2/1 median {r['median']:.2f} (q25 {r['q25']:.2f}, q75 {r['q75']:.2f}), "
              f"best/best {r['best_over_best']:.2f}, windows at >= {TARGET}: "
              f"{100 * r['share_at_target']:.0f} %", flush=True)
    write_result("two_threads", res, markdown(res), args.out)


LABELS = {"step": "Heun step (500 steps per window)",
          "ceiling": "compute only, one fork-join per ~10 ms (ms per window, 1 thread)",
          "fork-join": "compute only, in regions of a quarter step",
          "forces": "stage alone: force evaluation",
          "predictor": "stage alone: predictor",
          "corrector": "stage alone: corrector"}


def markdown(res):
    lines = ["# Two threads at N = 512 (beta = 0.5 crosses, phi = 0.75, sheared)", "",
             machine_line(res["machine"]) + f" One process, {res['seconds']:.0f} s of alternated "
             "1- and 2-thread windows; ratios taken window by window. CPU stolen by the "
             f"hypervisor meanwhile: {res['steal_percent']:.1f} %. A fork-join region of the "
             f"step lasts about {res['fork_join_region_us_1']:.0f} us on 1 thread. Step and "
             "fork-join: us per step / per region; stages: us per call.", "",
             f"Regenerate: `python benchmarks/two_threads.py --seconds {res['seconds']:.0f}`.",
             ""]
    rows = [[LABELS[k], f"{r['one_thread_median']:.1f} {'ms' if k == 'ceiling' else 'us'}",
             f"{r['median']:.2f}", f"{r['q25']:.2f}", f"{r['q75']:.2f}",
             f"{r['best_over_best']:.2f}", f"{100 * r['share_at_target']:.0f} % ({r['windows']})"]
            for k, r in res["rows"].items()]
    lines += table(["work", "1 thread, median", "2/1 median", "q25", "q75", "best / best",
                    f"windows at >= {res['target']}"], rows)
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
