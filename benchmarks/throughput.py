"""Heun throughput of the paper's scenes at N = 512 in steady shear, 1 and 2 threads.

For each scene: shear a random state at gamma_dot = 1e-2 for 5000 steps (strain 1), then time
Heun steps at gamma_dot = 1e-4 (1 and 2 threads interleaved, best of the repetitions, since
the machine is shared). Also: the disk kernel against the general one, the force kernel of
the step loop against the one with the sampled observables, and the skin trade-off on
beta = 0.5 crosses at phi = 0.75.

What two cores give on this machine: for the target scene, separate processes, alternated
round by round, each timing its own steps over the same seconds: one 1-thread process alone,
two 1-thread processes at once (what a sweep with two workers runs), one 2-thread process.
Their ratios to the first show how much of the 2-thread shortfall is the machine's (two
independent copies of the work cannot run faster than it allows) and how much is the step's
own parallel overhead. Each timing also records the CPU time the hypervisor stole from this
virtual machine (/proc/stat "steal"), which makes a shared machine's slow hours visible.
Writes benchmarks/results/throughput.json and .md.

--quick: the target scene alone (beta = 0.5 crosses, N = 512, phi = 0.75 unless --phi), Heun
or with --integrator adaptive the default scheme (dt_max at the stability bound, default tol)
timed over the strain of --steps steps of dt_max, counting the steps it took and its force
evaluations (two per step and one per rejected try). Writes throughput_quick.json and .md.

    python benchmarks/throughput.py [--reps 5] [--steps 1000] [--rounds 3]
    python benchmarks/throughput.py --quick [--phi 0.75] [--skin 0.4] [--integrator adaptive]
"""

import argparse
import json
import os
import subprocess
import sys
import time

import numba
import numpy as np

from common import (BIDISPERSE, MONO, Steal, at_rate, best_times, machine, machine_line, parser,
                    prepared, sheared, table, windows, write_result)
from sheargear.kernels import contacts, layout
from sheargear.model import shapes
from sheargear.model.limits import stability_bound
from sheargear.model.simulation import DEFAULT_SKIN, Simulation
from sheargear.model.system import System

N = 512
SCENES = [
    ("cross beta=0.25", lambda: shapes.cross(4.0, beta=0.25), MONO, 0.78),
    ("cross beta=0.5", lambda: shapes.cross(4.0, beta=0.5), MONO, 0.72),
    ("cross beta=0.5", lambda: shapes.cross(4.0, beta=0.5), MONO, 0.75),
    ("cross beta=1", lambda: shapes.cross(4.0, beta=1.0), MONO, 0.67),
    ("rods alpha=4, D 1:1.4", lambda: shapes.rod(4.0), BIDISPERSE, 0.90),
    ("staple", lambda: shapes.staple(4.0), MONO, 0.60),
    ("disks, D 1:1.4", lambda: shapes.disk(), BIDISPERSE, 0.84),
]
TARGETS = {"1 thread": 3.5e6, "2 threads": 6.0e6, "speed-up": 1.7}


def target_system(phi=0.75):
    return System(shapes.cross(4.0, beta=0.5), MONO, N=N, phi=phi)


def rates(sims, steps, reps, threads=(1, 2)):
    """Best particle-steps/s of each sim (a dict) at each thread count, interleaved; the
    fraction of the timed steps that rebuilt the list; the steal percentage meanwhile."""
    b0 = {k: s.rebuilds for k, s in sims.items()}
    steal = Steal()
    runs = {k: (lambda s=s: s.run(steps)) for k, s in sims.items()}
    best = best_times(runs, reps, threads, warm=False, steal=steal)
    done = reps * len(threads) * steps
    rebuilt = {k: (s.rebuilds - b0[k]) / done for k, s in sims.items()}
    return ({kt: steps * N / t for kt, t in best.items()}, rebuilt, steal.percent)


def worker(threads, start_at, reps, steps, prep_steps):
    """One process of the two-core comparison: the target scene, sheared, then reps timings
    of steps Heun steps from the wall-clock time start_at on. Prints one JSON line."""
    numba.set_num_threads(threads)
    sim = sheared(target_system(), prep_steps=prep_steps, warm_steps=50 + steps)
    while time.time() < start_at:
        time.sleep(0.001)
    with Steal() as steal:
        rates = [steps * N / time_steps(sim, steps) for _ in range(reps)]
    print(json.dumps({"rates": rates, "steal_percent": steal.percent}))


def time_steps(sim, steps):
    t0 = time.perf_counter()
    sim.run(steps)
    return time.perf_counter() - t0


# the process layouts of the two-core comparison: numba threads of each process
LAYOUTS = {"one process, 1 thread": (1,), "two processes, 1 thread each": (1, 1),
           "one process, 2 threads": (2,)}


def two_cores(rounds, reps, steps, prep_steps):
    """Median particle-steps/s of each layout (summed over its processes), alternated round by
    round; every process starts timing at the same moment (after its preparation)."""
    rates = {k: [] for k in LAYOUTS}
    steal = {k: [] for k in LAYOUTS}
    for _ in range(rounds):
        for name, arrangement in LAYOUTS.items():
            start_at = time.time() + 15.0  # preparation and kernel load take a few seconds
            procs = [subprocess.Popen(
                [sys.executable, os.path.abspath(__file__), "--worker", str(t), str(start_at),
                 str(reps), str(steps), str(prep_steps)], stdout=subprocess.PIPE, text=True)
                for t in arrangement]
            outs = [json.loads(p.communicate()[0].strip().splitlines()[-1]) for p in procs]
            if any(p.returncode for p in procs):
                raise RuntimeError(f"a worker of {name!r} failed")
            rates[name].append(sum(float(np.median(o["rates"])) for o in outs))
            steal[name].append(max(o["steal_percent"] for o in outs))
    alone = float(np.median(rates["one process, 1 thread"]))
    return [{"layout": name, "processes": len(arr), "threads_each": arr[0],
             "particle_steps_per_s": float(np.median(rates[name])),
             "per_round": rates[name], "over_one_thread": float(np.median(rates[name])) / alone,
             "steal_percent": float(np.nanmax(steal[name]))} for name, arr in LAYOUTS.items()]


def kernel_rates(sim, calls, reps):
    """Force evaluations/s of contacts.pair_forces and of contacts.pair_extras on one state."""
    pslot, pext = np.zeros_like(sim._slots[0]), np.zeros_like(sim._slots[1])
    args = (sim.pos, sim.world, sim.system.pdata, sim._lists, sim.system.L, sim.offset, pslot)
    kernels = {"forces": lambda: contacts.pair_forces(*args, sim._kind),
               "extras": lambda: contacts.pair_extras(*args, pext)}
    runs = {k: (lambda f=f: [f() for _ in range(calls)]) for k, f in kernels.items()}
    best = {kt: calls / t for kt, t in best_times(runs, reps).items()}
    return {"scene": "cross beta=0.5", "phi": 0.75, "pairs": int(sim._lists[0][-1]),
            **{f"{k}_evals_per_s_{t}": v for (k, t), v in best.items()},
            "gain_1": best["forces", 1] / best["extras", 1],
            "gain_2": best["forces", 2] / best["extras", 2]}


def scenes(prep_steps, steps, reps):
    rows = []
    for name, shape, mixture, phi in SCENES:
        sim = sheared(System(shape(), mixture, N=N, phi=phi), prep_steps=prep_steps)
        best, reb, stolen = rates({"x": sim}, steps, reps)
        r1, r2 = best["x", 1], best["x", 2]
        rows.append({"scene": name, "phi": phi, "N": N, "kernel": ["general", "disk"][sim._kind],
                     "particle_steps_per_s_1": r1, "particle_steps_per_s_2": r2,
                     "force_evals_per_s_1": 2 * r1 / N, "force_evals_per_s_2": 2 * r2 / N,
                     "speedup_2": r2 / r1, "rebuild_fraction": reb["x"], "steal_percent": stolen})
        print(f"{name:24s} phi={phi:.2f}  1 thr {r1:.3g}  2 thr {r2:.3g}  x{r2 / r1:.2f}  "
              f"rebuilds {100 * reb['x']:.2f} %  steal {stolen:.1f} %", flush=True)
    return rows


def disk_kernel(prep_steps, steps, reps):
    """The disk kernel against the general one: same scene, same state, same run."""
    system = System(shapes.disk(), BIDISPERSE, N=N, phi=0.84)
    spec = sheared(system, prep_steps=prep_steps)
    gen = Simulation(system, gamma_dot=1e-4, pos=spec.pos, step=spec.step_count)
    gen._kind = layout.KIND_GENERAL
    gen.run(50)
    best, _, _ = rates({"disk": spec, "general": gen}, steps, reps)
    r = {"scene": "disks, D 1:1.4", "phi": 0.84, "specialised": "disk",
         "gain_1": best["disk", 1] / best["general", 1],
         "gain_2": best["disk", 2] / best["general", 2],
         "specialised_1": best["disk", 1], "general_1": best["general", 1]}
    print(f"disk kernel gain: x{r['gain_1']:.2f} (1 thread), x{r['gain_2']:.2f} (2 threads)",
          flush=True)
    return [r]


def skin_rows(prep_steps, steps, reps):
    """More pairs per force evaluation against more rebuilds (1 thread)."""
    system = target_system()
    base = sheared(system, prep_steps=prep_steps)
    sims = {sk: at_rate(system, base.pos, 1e-4, step=base.step_count, skin=sk)
            for sk in (0.2, 0.3, 0.4, 0.6, 0.8)}
    best, reb, _ = rates(sims, steps, reps, threads=(1,))
    rows = [{"skin": sk, "pairs": int(s._lists[0][-1]), "particle_steps_per_s_1": best[sk, 1],
             "rebuild_fraction": reb[sk]} for sk, s in sims.items()]
    for r in rows:
        print(f"skin {r['skin']:.1f}: {r['pairs']} pairs, {r['particle_steps_per_s_1']:.3g}, "
              f"rebuilds {100 * r['rebuild_fraction']:.2f} %", flush=True)
    return rows


def study(args):
    prep_steps, steps, reps = 5000, args.steps or 1000, args.reps or 5
    rows = scenes(prep_steps, steps, reps)
    special = disk_kernel(prep_steps, steps, reps)
    # observables only on sampled steps: the step loop's force kernel against the kernel that
    # also accumulates energy, stress and contact counts (what every step would cost otherwise)
    extras = kernel_rates(sheared(target_system(), prep_steps=prep_steps), max(steps, 2000), reps)
    print(f"forces only vs with extras: x{extras['gain_1']:.2f} (1 thread), "
          f"x{extras['gain_2']:.2f} (2 threads)", flush=True)
    skins = skin_rows(prep_steps, steps, reps)
    rounds = 3 if args.rounds is None else args.rounds
    cores = two_cores(rounds, 2 * reps, steps, prep_steps) if rounds > 0 else []
    for r in cores:
        print(f"{r['layout']:30s} {r['particle_steps_per_s']:.3g}  x{r['over_one_thread']:.2f}  "
              f"steal up to {r['steal_percent']:.1f} %", flush=True)
    result = {"machine": machine(), "steps": steps, "reps": reps, "prep_steps": prep_steps,
              "default_skin": DEFAULT_SKIN, "targets": TARGETS, "scenes": rows,
              "specialisations": special, "extras": extras, "skin": skins,
              "two_cores": {"rounds": rounds, "reps": 2 * reps, "layouts": cores}}
    write_result("throughput", result, markdown(result), args.out)


def quick(args):
    steps, reps = args.steps or 1000, args.reps or 7
    system = target_system(args.phi)
    kw, clock = {}, steps  # clock units per window
    if args.integrator == "adaptive":
        kw = dict(integrator="adaptive", dt=stability_bound(system.shape, integrator="adaptive"))
        clock = steps * layout.TICKS
    sim = at_rate(system, prepared(system), 1e-4, clock // 5, skin=args.skin, **kw)

    def window():
        n0, f0 = sim.steps_taken, sim.force_evaluations
        sim.run(clock)
        return sim.steps_taken - n0, sim.force_evaluations - f0

    b0, s0 = sim.rebuilds, sim.steps_taken
    timings = windows({"target": window}, reps)
    rows = []
    for t in (1, 2):
        # every window covers the same strain; the adaptive scheme's steps per window vary a
        # little, so the best window is the one with the shortest time per step
        wall, (n, evals) = min(timings["target", t], key=lambda w: w[0] / w[1][0])
        rows.append({"threads": t, "steps_per_s": n / wall, "particle_steps_per_s": n * N / wall,
                     "force_evals_per_s": evals / wall})
    result = {"machine": machine(), "phi": args.phi, "integrator": args.integrator,
              "skin": sim.skin, "steps": steps, "reps": reps, "rows": rows,
              "rebuild_fraction": (sim.rebuilds - b0) / (sim.steps_taken - s0),
              "speedup_2": rows[1]["particle_steps_per_s"] / rows[0]["particle_steps_per_s"]}
    text = quick_markdown(result)
    print(text, end="")
    write_result("throughput_quick", result, text, args.out)


def main():
    ap = parser(__doc__)
    ap.add_argument("--quick", action="store_true", help="the target scene alone, 1 and 2 threads")
    ap.add_argument("--reps", type=int, default=None,
                    help="interleaved repetitions, best kept (default 5; --quick 7)")
    ap.add_argument("--steps", type=int, default=None, help="steps per repetition (1000)")
    ap.add_argument("--rounds", type=int, default=None,
                    help="rounds of the two-core comparison (0: skip it; default 3)")
    ap.add_argument("--phi", type=float, default=0.75, help="--quick: the packing fraction")
    ap.add_argument("--skin", type=float, default=None, help="--quick: [D]; default the engine's")
    ap.add_argument("--integrator", choices=("heun", "adaptive"), default="heun",
                    help="--quick: the scheme")
    ap.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)  # a process of two_cores
    args = ap.parse_args()
    if args.worker:
        t, start_at, reps, steps, prep = args.worker
        worker(int(t), float(start_at), int(reps), int(steps), int(prep))
    elif args.quick:
        quick(args)
    else:
        study(args)


def quick_markdown(res):
    lines = [f"# Throughput of the target scene (beta = 0.5 crosses, N = {N}, "
             f"phi = {res['phi']:.2f}, {res['integrator']})", "", machine_line(res["machine"]),
             f"Best of {res['reps']} interleaved windows of {res['steps']} steps' strain; "
             f"skin {res['skin']} D.", ""]
    lines += table(["threads", f"{res['integrator']} steps/s", "particle-steps/s",
                    "force evaluations/s"],
                   [[r["threads"], f"{r['steps_per_s']:.0f}", f"{r['particle_steps_per_s']:.3g}",
                     f"{r['force_evals_per_s']:.0f}"] for r in res["rows"]])
    lines += ["", f"2/1: {res['speedup_2']:.2f}; steps rebuilding the list: "
              f"{100 * res['rebuild_fraction']:.2f} %.", ""]
    return "\n".join(lines)


def markdown(res):
    t = res["targets"]
    lines = [
        "# Heun throughput, N = 512, steady shear", "",
        machine_line(res["machine"]) + f" Best of {res['reps']} interleaved repetitions of "
        f"{res['steps']} steps, after {res['prep_steps']} steps at gamma_dot = 1e-2; timed at "
        "gamma_dot = 1e-4. A force evaluation is half a Heun step. CPU stolen: the share of the "
        "machine's CPU time that the hypervisor gave to other guests while the row was timed "
        "(/proc/stat); an idle machine has 0.", "",
        f"Regenerate: `python benchmarks/throughput.py --reps {res['reps']} --steps "
        f"{res['steps']}`.", ""]
    lines += table(["scene", "phi", "kernel", "particle-steps/s, 1 thread", "2 threads", "2/1",
                    "force evals/s, 1 thread", "2 threads", "steps rebuilding the list",
                    "CPU stolen"],
                   [[r["scene"], f"{r['phi']:.2f}", r["kernel"],
                     f"{r['particle_steps_per_s_1']:.3g}", f"{r['particle_steps_per_s_2']:.3g}",
                     f"{r['speedup_2']:.2f}", f"{r['force_evals_per_s_1']:.0f}",
                     f"{r['force_evals_per_s_2']:.0f}", f"{100 * r['rebuild_fraction']:.2f} %",
                     f"{r.get('steal_percent', float('nan')):.1f} %"] for r in res["scenes"]])
    targets = (f"Targets (beta = 0.5, phi = 0.75): >= {t['1 thread']:.3g} (1 thread), "
               f">= {t['2 threads']:.3g} (2 threads), 2/1 >= {t['speed-up']}.")
    for r in res["scenes"]:
        if r["scene"] == "cross beta=0.5" and r["phi"] == 0.75:
            got = [(r["particle_steps_per_s_1"], t["1 thread"], "1 thread"),
                   (r["particle_steps_per_s_2"], t["2 threads"], "2 threads"),
                   (r["speedup_2"], t["speed-up"], "2/1")]
            targets += " This run: " + ", ".join(
                f"{v:.3g} ({'met' if v >= goal else 'not met'})" for v, goal, _ in got) + "."
    lines += ["", targets, ""]
    tc = res.get("two_cores") or {}
    if tc.get("layouts"):
        lines += ["## What two cores give (beta = 0.5 crosses, phi = 0.75, N = 512)", "",
                  f"Separate processes, each timing {tc['reps']} x {res['steps']} steps over the "
                  f"same seconds; median per process, summed; the median over {tc['rounds']} "
                  "alternated rounds. Two 1-thread processes are two independent copies of "
                  "the work: the most two cores of this machine give, and what a sweep with "
                  "two workers gets.", ""]
        lines += table(["layout", "particle-steps/s", "over one 1-thread process",
                        "CPU stolen (worst round)"],
                       [[r["layout"], f"{r['particle_steps_per_s']:.3g}",
                         f"{r['over_one_thread']:.2f}", f"{r['steal_percent']:.1f} %"]
                        for r in tc["layouts"]])
        lines.append("")
    e = res["extras"]
    lines += ["## Specialised paths (same scene, same run)", "",
              f"The disk kernel against the general one; the step loop's force kernel (forces "
              f"and torques) against the one that also sums energy, stress and contact counts "
              f"per pair, which only sampled steps use ({e['scene']}, phi = {e['phi']:.2f}, "
              f"{e['pairs']} listed pairs).", ""]
    rows = [[f"{r['specialised']} kernel, {r['scene']}, phi = {r['phi']:.2f}",
             "particle-steps/s", f"{r['specialised_1']:.3g}", f"{r['general_1']:.3g}",
             f"{r['gain_1']:.2f}", f"{r['gain_2']:.2f}"] for r in res["specialisations"]]
    rows.append(["forces only, without the sampled observables", "force evaluations/s",
                 f"{e['forces_evals_per_s_1']:.0f}", f"{e['extras_evals_per_s_1']:.0f}",
                 f"{e['gain_1']:.2f}", f"{e['gain_2']:.2f}"])
    lines += table(["path", "unit", "specialised, 1 thread", "general, 1 thread", "gain, 1 thread",
                    "gain, 2 threads"], rows)
    lines += ["", "A one-arm rod kernel without the arm loops measures 0.99x on the rods "
              "scene: not used.", "",
              f"## Skin (beta = 0.5 crosses, phi = 0.75, 1 thread; default {res['default_skin']} "
              "D)", ""]
    lines += table(["skin [D]", "listed pairs", "particle-steps/s", "steps rebuilding"],
                   [[f"{r['skin']:.1f}", r["pairs"], f"{r['particle_steps_per_s_1']:.3g}",
                     f"{100 * r['rebuild_fraction']:.2f} %"] for r in res["skin"]])
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
