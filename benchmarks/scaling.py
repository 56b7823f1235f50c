"""Time per particle-step and memory per particle against N, beta = 0.5 crosses at phi = 0.72.

Each N runs in a fresh subprocess: the state is sheared to strain 1 (gamma_dot = 5e-2, 1000
steps), then Heun steps at gamma_dot = 1e-4 are timed on 1 and 2 threads with the pair kernel
that N gets (contacts.pair_kind), and with the other of the general and the large-system
kernel (interleaved, best of the repetitions; the machine is shared).

Memory: ru_maxrss of the subprocess minus that of the same script at N = 512, divided by the
extra particles. Peak RSS is what the machine must provide, and it counts every buffer
(numpy arrays, the kernels' temporaries, numba's allocations), where tracemalloc sees only
the Python heap and would miss numba's own allocations; the N = 512 process carries the same
fixed cost (interpreter, numba, LLVM, compiled code), so the difference is the N-dependent
part. No output buffers exist in this run.

    python benchmarks/scaling.py [--max-n 65536] [--reps 3]
"""

import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

CHILD = r"""
import json, resource, sys, time
import numba
from sheargear.kernels import contacts
from sheargear.model import shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System
from sheargear.kernels import layout
N, reps, time_it = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "1"
sys.path.insert(0, sys.argv[4])
from throughput import Steal
system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=N, phi=0.72)
prep = Simulation(system, gamma_dot=5e-2, seed=1)
prep.run(1000 if time_it else 2)
sim = Simulation(system, gamma_dot=1e-4, pos=prep.pos, step=0)
sim.run(20)
# every process loads both kernels' compiled code (each has its own entries), so that the
# memory baseline at N = 512 carries the same fixed cost as every measured N
default = sim._kind
for kind in (layout.KIND_GENERAL, layout.KIND_LARGE, default):
    sim._kind = kind
    sim.run(1)
out = {"N": N, "pairs": int(sim._lists[0][-1])}
if time_it:
    steps = max(50, int(1e7 / N))
    # the default kernel and the other of general / large, each on 1 and 2 threads
    other = layout.KIND_GENERAL if default == layout.KIND_LARGE else layout.KIND_LARGE
    runs = {1: (1, default), 2: (2, default), "other1": (1, other), "other2": (2, other)}
    best = dict.fromkeys(runs, 0.0)
    b0, done = sim.rebuilds, 0
    with Steal() as steal:
        for _ in range(reps):
            for key, (threads, kind) in runs.items():
                numba.set_num_threads(threads)
                sim._kind = kind
                t0 = time.perf_counter()
                sim.run(steps)
                best[key] = max(best[key], steps * N / (time.perf_counter() - t0))
                done += steps
    names = {layout.KIND_GENERAL: "general", layout.KIND_LARGE: "large"}
    out.update(steps=steps, s_per_particle_step_1=1 / best[1], s_per_particle_step_2=1 / best[2],
               rebuild_fraction=(sim.rebuilds - b0) / done, kernel=names[default],
               other_kernel=names[other], s_per_particle_step_1_other=1 / best["other1"],
               s_per_particle_step_2_other=1 / best["other2"], steal_percent=steal.percent)
out["maxrss_kb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps(out))
"""


def child(N, reps, time_it=True):
    res = subprocess.run([sys.executable, "-c", CHILD, str(N), str(reps), "1" if time_it else "0",
                          HERE], capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-n", type=int, default=65536)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    args = ap.parse_args()
    Ns = [n for n in (512, 2048, 4096, 8192, 32768, 65536, 131072) if n <= args.max_n]
    # the memory baseline: the same script at N = 512, without the timed run. Twice, keeping
    # the second: a first process may compile (LLVM alone adds ~100 MB of peak RSS), later
    # ones load the kernels from the cache like every measured N.
    child(512, 1, time_it=False)
    base = child(512, 1, time_it=False)["maxrss_kb"]
    rows = []
    for N in Ns:
        r = child(N, args.reps)
        r["bytes_per_particle"] = (r["maxrss_kb"] - base) * 1024 / (N - 512) if N > 512 else None
        r["speedup_2"] = r["s_per_particle_step_1"] / r["s_per_particle_step_2"]
        rows.append(r)
        bpp = r["bytes_per_particle"]
        print(f"N={N:6d}  {r['kernel']:7s} {1e9 * r['s_per_particle_step_1']:7.1f} ns (1 thr)  "
              f"{1e9 * r['s_per_particle_step_2']:7.1f} ns (2 thr)  x{r['speedup_2']:.2f}  "
              f"{'-' if bpp is None else f'{bpp:.0f} B'}/particle  {r['other_kernel']} kernel "
              f"{1e9 * r['s_per_particle_step_1_other']:7.1f} / "
              f"{1e9 * r['s_per_particle_step_2_other']:7.1f} ns (1 / 2 thr)  "
              f"steal {r['steal_percent']:.1f} %", flush=True)
    sys.path.insert(0, HERE)
    from throughput import machine
    result = {"machine": machine(), "phi": 0.72, "shape": "cross beta=0.5 alpha=4",
              "baseline_maxrss_kb": base, "rows": rows}
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "scaling.json"), "w") as f:
        json.dump(result, f, indent=1)
    m = result["machine"]
    lines = ["# Scaling with N, beta = 0.5 crosses, phi = 0.72", "",
             f"Machine: {m['cpu']}, {m['cores']} cores, numba {m['numba']}. Best of {args.reps} "
             "repetitions per thread count, in a fresh process per N. Memory: peak RSS minus "
             f"the N = 512 process ({base} kB), per extra particle. CPU stolen: the share of "
             "the machine's CPU time the hypervisor gave to other guests during the timings "
             "(/proc/stat).", "",
             "| N | listed pairs | kernel | ns / particle-step, 1 thread | 2 threads | 2/1 | "
             "steps rebuilding the list | bytes / particle | the other kernel, 1 / 2 threads | "
             "CPU stolen |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        bpp = r["bytes_per_particle"]
        lines.append(f"| {r['N']} | {r['pairs']} | {r['kernel']} | "
                     f"{1e9 * r['s_per_particle_step_1']:.1f} | "
                     f"{1e9 * r['s_per_particle_step_2']:.1f} | {r['speedup_2']:.2f} | "
                     f"{100 * r['rebuild_fraction']:.2f} % | {'-' if bpp is None else f'{bpp:.0f}'} | "
                     f"{r['other_kernel']}: {1e9 * r['s_per_particle_step_1_other']:.1f} / "
                     f"{1e9 * r['s_per_particle_step_2_other']:.1f} | "
                     f"{r.get('steal_percent', float('nan')):.1f} % |")
    by_n = {r["N"]: r for r in rows}
    if 2048 in by_n and max(by_n) > 2048:
        big = by_n[max(by_n)]
        lines += ["", f"N = {big['N']} vs 2048, 1 thread: "
                  f"{big['s_per_particle_step_1'] / by_n[2048]['s_per_particle_step_1']:.2f}x the "
                  "time per particle-step (target <= 1.3); target <= 2048 bytes per particle."]
    with open(os.path.join(args.out, "scaling.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
