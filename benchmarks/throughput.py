"""Heun throughput of the paper's scenes at N = 512 in steady shear, 1 and 2 threads.

For each scene: shear a random state at gamma_dot = 1e-2 for 5000 steps (strain 1), then time
Heun steps at gamma_dot = 1e-4 (compile excluded; 1 and 2 threads interleaved, best of the
repetitions, since the machine is shared). Also: the disk specialisation against the general
kernel, the force kernel of the step loop against the one with the sampled observables, and
the skin trade-off on beta = 0.5 crosses at phi = 0.75.

What two cores give on this machine: for the target scene, separate processes, alternated
round by round, each timing its own steps over the same seconds: one 1-thread process alone,
two 1-thread processes at once (what a sweep with two workers runs), one 2-thread process.
Their ratios to the first show how much of the 2-thread shortfall is the machine's (two
independent copies of the work cannot run faster than it allows) and how much is the step's
own parallel overhead. Each timing also records the CPU time the hypervisor stole from this
virtual machine (/proc/stat "steal"), which makes a shared machine's slow hours visible.
Writes benchmarks/results/throughput.json and throughput.md.

    python benchmarks/throughput.py [--quick] [--reps 5] [--steps 1000] [--rounds 3]
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import time

import numba
import numpy as np

from sheargear.kernels import contacts

from sheargear.model import shapes
from sheargear.model.simulation import DEFAULT_SKIN, Simulation
from sheargear.model.system import Species, System
from sheargear.kernels import layout

HERE = os.path.dirname(os.path.abspath(__file__))
MONO = (Species(1.0, 1.0),)
BIDISPERSE = (Species(1.0, 0.5), Species(1.4, 0.5))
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


def machine():
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        layer = numba.threading_layer()
    except ValueError:  # no parallel kernel has run in this process
        layer = "not initialised"
    return {"cpu": model, "cores": os.cpu_count(), "numba": numba.__version__,
            "numba_threads": numba.config.NUMBA_NUM_THREADS, "threading_layer": layer,
            "python": platform.python_version(),
            "load_average_1min": os.getloadavg()[0]}  # other users' work on a shared machine


def sheared(system, prep_steps, skin=None):
    """A state sheared to strain prep_steps * 2e-4, as a Simulation at gamma_dot = 1e-4."""
    prep = Simulation(system, gamma_dot=1e-2, seed=1, skin=skin)
    prep.run(prep_steps)
    sim = Simulation(system, gamma_dot=1e-4, pos=prep.pos, step=0, skin=skin)
    sim.run(50)  # compiled, list built
    return sim


def cpu_ticks():
    """(stolen, all) CPU ticks of this machine so far (/proc/stat), or None off Linux."""
    try:
        with open("/proc/stat") as f:
            ticks = [int(v) for v in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    # user nice system idle iowait irq softirq steal [guest guest_nice, already in user]
    return ticks[7] if len(ticks) > 7 else 0, sum(ticks[:8])


class Steal:
    """Percentage of the machine's CPU time stolen by the hypervisor over the timed spans."""

    def __init__(self):
        self.stolen = self.total = 0

    def __enter__(self):
        self._t0 = cpu_ticks()
        return self

    def __exit__(self, *exc):
        t1 = cpu_ticks()
        if self._t0 and t1:
            self.stolen += t1[0] - self._t0[0]
            self.total += t1[1] - self._t0[1]

    @property
    def percent(self):
        return 100.0 * self.stolen / self.total if self.total else float("nan")


def time_runs(sims, steps, reps, threads=(1, 2)):
    """Best particle-steps/s of each (label, sim) at each thread count, interleaved; the
    fraction of steps rebuilding the list; the steal percentage over the timings."""
    best = {(lab, t): 0.0 for lab, _ in sims for t in threads}
    rebuilt = {lab: [0, 0] for lab, _ in sims}
    steal = Steal()
    for _ in range(reps):
        for t in threads:
            numba.set_num_threads(t)
            for lab, sim in sims:
                b0 = sim.rebuilds
                with steal:
                    t0 = time.perf_counter()
                    sim.run(steps)
                    wall = time.perf_counter() - t0
                best[lab, t] = max(best[lab, t], steps * sim.system.N / wall)
                rebuilt[lab][0] += sim.rebuilds - b0
                rebuilt[lab][1] += steps
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return best, {lab: r / n for lab, (r, n) in rebuilt.items()}, steal.percent


def worker(threads, start_at, reps, steps, prep_steps):
    """One process of the two-core comparison: the target scene, sheared, then reps timings
    of steps Heun steps from the wall-clock time start_at on. Prints one JSON line."""
    numba.set_num_threads(threads)
    system = System(shapes.cross(4.0, beta=0.5), MONO, N=512, phi=0.75)
    sim = sheared(system, prep_steps)
    sim.run(steps)
    while time.time() < start_at:
        time.sleep(0.001)
    rates = []
    with Steal() as steal:
        for _ in range(reps):
            t0 = time.perf_counter()
            sim.run(steps)
            rates.append(steps * system.N / (time.perf_counter() - t0))
    print(json.dumps({"rates": rates, "steal_percent": steal.percent}))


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
                for t in layout]
            outs = [json.loads(p.communicate()[0].strip().splitlines()[-1]) for p in procs]
            if any(p.returncode for p in procs):
                raise RuntimeError(f"a worker of {name!r} failed")
            rates[name].append(sum(float(np.median(o["rates"])) for o in outs))
            steal[name].append(max(o["steal_percent"] for o in outs))
    alone = float(np.median(rates["one process, 1 thread"]))
    return [{"layout": name, "processes": len(layout), "threads_each": layout[0],
             "particle_steps_per_s": float(np.median(rates[name])),
             "per_round": rates[name], "over_one_thread": float(np.median(rates[name])) / alone,
             "steal_percent": float(np.nanmax(steal[name]))} for name, layout in LAYOUTS.items()]


def kernel_rates(sim, calls, reps):
    """Force evaluations/s of contacts.pair_forces and of contacts.pair_extras on one state."""
    s = sim.system
    nbr_start = sim._lists[0]
    pslot, pext = np.zeros_like(sim._slots[0]), np.zeros_like(sim._slots[1])
    args = (sim.pos, sim.world, s.pdata, sim._lists, s.L, sim.offset, pslot)
    kernels = {"forces": lambda: contacts.pair_forces(*args, sim._kind),
               "extras": lambda: contacts.pair_extras(*args, pext)}
    best = {(k, t): 0.0 for k in kernels for t in (1, 2)}
    for _ in range(reps):
        for t in (1, 2):
            numba.set_num_threads(t)
            for k, f in kernels.items():
                f()
                t0 = time.perf_counter()
                for _ in range(calls):
                    f()
                best[k, t] = max(best[k, t], calls / (time.perf_counter() - t0))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return {"scene": "cross beta=0.5", "phi": 0.75, "pairs": int(nbr_start[-1]),
            **{f"{k}_evals_per_s_{t}": v for (k, t), v in best.items()},
            "gain_1": best["forces", 1] / best["extras", 1],
            "gain_2": best["forces", 2] / best["extras", 2]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="short preparation and timing")
    ap.add_argument("--reps", type=int, default=None)
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--rounds", type=int, default=None,
                    help="rounds of the two-core comparison (0: skip it)")
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    ap.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)  # a process of two_cores
    args = ap.parse_args()
    if args.worker:
        t, start_at, reps, steps, prep = args.worker
        worker(int(t), float(start_at), int(reps), int(steps), int(prep))
        return
    prep_steps = 1000 if args.quick else 5000
    steps = args.steps or (200 if args.quick else 1000)
    reps = args.reps or (3 if args.quick else 5)
    N = 512
    rows = []
    for name, shape, mixture, phi in SCENES:
        system = System(shape(), mixture, N=N, phi=phi)
        sim = sheared(system, prep_steps)
        best, reb, stolen = time_runs([("x", sim)], steps, reps)
        r1, r2 = best["x", 1], best["x", 2]
        rows.append({"scene": name, "phi": phi, "N": N, "kernel": ["general", "disk"][sim._kind],
                     "particle_steps_per_s_1": r1, "particle_steps_per_s_2": r2,
                     "force_evals_per_s_1": 2 * r1 / N, "force_evals_per_s_2": 2 * r2 / N,
                     "speedup_2": r2 / r1, "rebuild_fraction": reb["x"], "steal_percent": stolen})
        print(f"{name:24s} phi={phi:.2f}  1 thr {r1:.3g}  2 thr {r2:.3g}  x{r2 / r1:.2f}  "
              f"rebuilds {100 * reb['x']:.2f} %  steal {stolen:.1f} %", flush=True)

    # specialisation: the disk kernel against the general one, same scene, same run
    system = System(shapes.disk(), BIDISPERSE, N=N, phi=0.84)
    spec = sheared(system, prep_steps)
    gen = Simulation(system, gamma_dot=1e-4, pos=spec.pos, step=spec.step_count)
    gen._kind = layout.KIND_GENERAL
    gen.run(50)
    best, _, _ = time_runs([("disk", spec), ("general", gen)], steps, reps)
    special = [{"scene": "disks, D 1:1.4", "phi": 0.84, "specialised": "disk",
                "gain_1": best["disk", 1] / best["general", 1],
                "gain_2": best["disk", 2] / best["general", 2],
                "specialised_1": best["disk", 1], "general_1": best["general", 1]}]
    for r in special:
        print(f"{r['specialised']} kernel gain on {r['scene']}: x{r['gain_1']:.2f} (1 thread), "
              f"x{r['gain_2']:.2f} (2 threads)", flush=True)

    # observables only on sampled steps: the step loop's force kernel against the kernel that
    # also accumulates energy, stress and contact counts (what every step would cost otherwise)
    system = System(shapes.cross(4.0, beta=0.5), MONO, N=N, phi=0.75)
    sim = sheared(system, prep_steps)
    extras = kernel_rates(sim, max(steps, 2000), reps)
    print(f"forces only vs with extras: x{extras['gain_1']:.2f} (1 thread), "
          f"x{extras['gain_2']:.2f} (2 threads)", flush=True)

    # skin trade-off: more pairs per force evaluation against more rebuilds
    system = System(shapes.cross(4.0, beta=0.5), MONO, N=N, phi=0.75)
    base = sheared(system, prep_steps)
    skins = [0.2, 0.3, 0.4, 0.6, 0.8]
    sims = []
    for sk in skins:
        s = Simulation(system, gamma_dot=1e-4, pos=base.pos, step=base.step_count, skin=sk)
        s.run(50)
        sims.append((sk, s))
    best, reb, _ = time_runs(sims, steps, reps, threads=(1,))
    skin_rows = [{"skin": sk, "pairs": int(s._lists[0][-1]), "particle_steps_per_s_1": best[sk, 1],
                  "rebuild_fraction": reb[sk]} for sk, s in sims]
    for r in skin_rows:
        print(f"skin {r['skin']:.1f}: {r['pairs']} pairs, {r['particle_steps_per_s_1']:.3g}, "
              f"rebuilds {100 * r['rebuild_fraction']:.2f} %", flush=True)

    # what two cores give: processes alternated round by round (module docstring)
    rounds = 3 if args.rounds is None else args.rounds
    cores = two_cores(rounds, 2 * reps, steps, prep_steps) if rounds > 0 else []
    for r in cores:
        print(f"{r['layout']:30s} {r['particle_steps_per_s']:.3g}  x{r['over_one_thread']:.2f}  "
              f"steal up to {r['steal_percent']:.1f} %", flush=True)

    # compile times come from their own fresh-process benchmark; quoted here when it has run
    try:
        with open(os.path.join(args.out, "compile_cache.json")) as f:
            compile_times = json.load(f)["summary"]
    except (OSError, ValueError, KeyError):
        compile_times = None
    result = {"machine": machine(), "quick": args.quick, "steps": steps, "reps": reps,
              "compile": compile_times,
              "prep_steps": prep_steps, "default_skin": DEFAULT_SKIN, "targets": TARGETS,
              "scenes": rows, "specialisations": special, "extras": extras, "skin": skin_rows,
              "two_cores": {"rounds": rounds, "reps": 2 * reps, "layouts": cores}}
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "throughput.json"), "w") as f:
        json.dump(result, f, indent=1)
    with open(os.path.join(args.out, "throughput.md"), "w") as f:
        f.write(markdown(result))


def markdown(res):
    m = res["machine"]
    lines = [
        "# Heun throughput, N = 512, steady shear",
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores, numba {m['numba']} ({m['threading_layer']}), "
        f"Python {m['python']}; 1-min load average {m.get('load_average_1min', float('nan')):.1f} "
        f"at the end (2 cores). Shared machine: best of {res['reps']} interleaved repetitions of "
        f"{res['steps']} steps, after {res['prep_steps']} steps at gamma_dot = 1e-2; timed at "
        "gamma_dot = 1e-4." + (" **Quick run.**" if res["quick"] else ""),
        "",
        "| scene | phi | kernel | particle-steps/s, 1 thread | 2 threads | 2/1 | "
        "force evals/s, 1 thread | 2 threads | steps rebuilding the list | CPU stolen |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in res["scenes"]:
        lines.append(f"| {r['scene']} | {r['phi']:.2f} | {r['kernel']} | "
                     f"{r['particle_steps_per_s_1']:.3g} | {r['particle_steps_per_s_2']:.3g} | "
                     f"{r['speedup_2']:.2f} | {r['force_evals_per_s_1']:.0f} | "
                     f"{r['force_evals_per_s_2']:.0f} | {100 * r['rebuild_fraction']:.2f} % | "
                     f"{r.get('steal_percent', float('nan')):.1f} % |")
    t = res["targets"]
    lines += ["", f"Targets (beta = 0.5, phi = 0.75): >= {t['1 thread']:.3g} (1 thread), "
              f">= {t['2 threads']:.3g} (2 threads), 2/1 >= {t['speed-up']}. CPU stolen: the "
              "share of the machine's CPU time that the hypervisor gave to other guests while "
              "the row was timed (/proc/stat); an idle machine has 0.", ""]
    tc = res.get("two_cores") or {}
    if tc.get("layouts"):
        lines += ["## What two cores give (beta = 0.5 crosses, phi = 0.75, N = 512)", "",
                  f"Separate processes, each timing {tc['reps']} x {res['steps']} steps over the "
                  f"same seconds; median per process, summed; the median over {tc['rounds']} "
                  "alternated rounds. Two 1-thread processes are two independent copies of "
                  "the work: the most two cores of this machine give, and what a sweep with "
                  "two workers gets.", "",
                  "| layout | particle-steps/s | over one 1-thread process | CPU stolen (worst "
                  "round) |", "|---|---|---|---|"]
        for r in tc["layouts"]:
            lines.append(f"| {r['layout']} | {r['particle_steps_per_s']:.3g} | "
                         f"{r['over_one_thread']:.2f} | {r['steal_percent']:.1f} % |")
        lines.append("")
    lines += ["## Specialised kernels (same scene, same run)", "",
              "| scene | kernel | specialised, 1 thread | general, 1 thread | gain, 1 thread | "
              "gain, 2 threads |", "|---|---|---|---|---|---|"]
    for r in res["specialisations"]:
        lines.append(f"| {r['scene']} | {r['specialised']} | {r['specialised_1']:.3g} | "
                     f"{r['general_1']:.3g} | {r['gain_1']:.2f} | {r['gain_2']:.2f} |")
    e = res["extras"]
    lines += ["", "A one-arm (rod) kernel was tried and dropped (0.99x on the rods scene).", "",
              "## Observables only on sampled steps (force evaluations/s, one state)", "",
              f"{e['scene']}, phi = {e['phi']:.2f}, {e['pairs']} listed pairs: the step loop's "
              "kernel (forces and torques) against the one that also sums energy, stress and "
              "contact counts per pair, which sampled steps use.", "",
              "| kernel | 1 thread | 2 threads |", "|---|---|---|",
              f"| forces only | {e['forces_evals_per_s_1']:.0f} | {e['forces_evals_per_s_2']:.0f} |",
              f"| with extras | {e['extras_evals_per_s_1']:.0f} | {e['extras_evals_per_s_2']:.0f} |",
              f"| gain | {e['gain_1']:.2f} | {e['gain_2']:.2f} |", "",
              "## Skin (beta = 0.5 crosses, phi = 0.75, 1 thread)", "",
              f"Default skin: {res['default_skin']} D.", "",
              "| skin [D] | listed pairs | particle-steps/s | steps rebuilding |", "|---|---|---|---|"]
    for r in res["skin"]:
        lines.append(f"| {r['skin']:.1f} | {r['pairs']} | {r['particle_steps_per_s_1']:.3g} | "
                     f"{100 * r['rebuild_fraction']:.2f} % |")
    c = res.get("compile")
    lines += ["", "## JIT compilation (benchmarks/compile_cache.py, fresh processes)", ""]
    if c:
        lines += ["| cold compile, every kernel a run uses | warm-cache start-up (import + tiny "
                  "run) | warm `sheargear run`, tiny config | cached / fresh code, 1 / 2 threads |",
                  "|---|---|---|---|",
                  f"| {c['cold_compile_s']:.1f} s | {c['warm_startup_s']:.2f} s | "
                  f"{c['cli_warm_s']:.2f} s | {c['cached_over_fresh_1']:.2f} / "
                  f"{c['cached_over_fresh_2']:.2f} |"]
    else:
        lines.append("Not measured yet: run `python benchmarks/compile_cache.py` first.")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
