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
part. No output buffers exist in this run. Writes benchmarks/results/scaling.json and .md.

    python benchmarks/scaling.py [--max-n 65536] [--reps 3]
"""

import argparse
import json
import os
import resource
import subprocess
import sys

from common import (Steal, best_times, machine, machine_line, parser, scaling_scene, table,
                    write_result)
from sheargear.kernels import layout

NS = (512, 2048, 4096, 8192, 32768, 65536, 131072)
KERNELS = {layout.KIND_GENERAL: "general", layout.KIND_LARGE: "large"}


def child(N, reps, time_it):
    """One N in this process: prints one JSON line (pairs, timings, peak RSS)."""
    sim = scaling_scene(N, prep_steps=1000 if time_it else 2)
    # every process loads both kernels' compiled code (each has its own entries), so that the
    # memory baseline at N = 512 carries the same fixed cost as every measured N
    default = sim._kind
    for kind in (layout.KIND_GENERAL, layout.KIND_LARGE, default):
        sim._kind = kind
        sim.run(1)
    out = {"N": N, "pairs": int(sim._lists[0][-1])}
    if time_it:
        steps = max(50, int(1e7 / N))
        other = layout.KIND_GENERAL if default == layout.KIND_LARGE else layout.KIND_LARGE

        def run(kind):
            sim._kind = kind
            sim.run(steps)

        b0, steal = sim.rebuilds, Steal()
        best = best_times({"default": lambda: run(default), "other": lambda: run(other)}, reps,
                          warm=False, steal=steal)
        s = {kt: t / (steps * N) for kt, t in best.items()}
        out.update(steps=steps, kernel=KERNELS[default], other_kernel=KERNELS[other],
                   s_per_particle_step_1=s["default", 1], s_per_particle_step_2=s["default", 2],
                   s_per_particle_step_1_other=s["other", 1],
                   s_per_particle_step_2_other=s["other", 2],
                   rebuild_fraction=(sim.rebuilds - b0) / (4 * reps * steps),
                   steal_percent=steal.percent)
    out["maxrss_kb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps(out))


def in_subprocess(N, reps, time_it=True):
    res = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", str(N),
                          str(reps), "1" if time_it else "0"],
                         capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main():
    ap = parser(__doc__)
    ap.add_argument("--max-n", type=int, default=65536)
    ap.add_argument("--reps", type=int, default=3, help="interleaved repetitions, best kept")
    ap.add_argument("--child", nargs=3, type=int, help=argparse.SUPPRESS)  # one N
    args = ap.parse_args()
    if args.child:
        child(args.child[0], args.child[1], bool(args.child[2]))
        return
    # the memory baseline: the same script at N = 512, without the timed run. Twice, keeping
    # the second: a first process may compile (LLVM alone adds ~100 MB of peak RSS), later
    # ones load the kernels from the cache like every measured N.
    in_subprocess(512, 1, time_it=False)
    base = in_subprocess(512, 1, time_it=False)["maxrss_kb"]
    rows = []
    for N in (n for n in NS if n <= args.max_n):
        r = in_subprocess(N, args.reps)
        r["bytes_per_particle"] = (r["maxrss_kb"] - base) * 1024 / (N - 512) if N > 512 else None
        r["speedup_2"] = r["s_per_particle_step_1"] / r["s_per_particle_step_2"]
        rows.append(r)
        print(f"N={N:6d}  {r['kernel']:7s} {1e9 * r['s_per_particle_step_1']:7.1f} ns (1 thr)  "
              f"{1e9 * r['s_per_particle_step_2']:7.1f} ns (2 thr)  x{r['speedup_2']:.2f}  "
              f"{r['other_kernel']} kernel {1e9 * r['s_per_particle_step_1_other']:7.1f} / "
              f"{1e9 * r['s_per_particle_step_2_other']:7.1f} ns", flush=True)
    result = {"machine": machine(), "phi": 0.72, "shape": "cross beta=0.5 alpha=4",
              "reps": args.reps, "max_n": args.max_n, "baseline_maxrss_kb": base, "rows": rows}
    write_result("scaling", result, markdown(result), args.out)


def markdown(res):
    reps, max_n = res.get("reps", 3), res.get("max_n", max(r["N"] for r in res["rows"]))
    lines = ["# Scaling with N, beta = 0.5 crosses, phi = 0.72", "",
             machine_line(res["machine"]) + f" Best of {reps} repetitions per thread count, in "
             "a fresh process per N; each N runs the pair kernel it gets and, for comparison, "
             "the other of the general and the large-system kernel. Memory: peak RSS minus the "
             f"N = 512 process ({res['baseline_maxrss_kb']} kB), per extra particle. CPU "
             "stolen: the share of the machine's CPU time the hypervisor gave to other guests "
             "during the timings (/proc/stat).", "",
             f"Regenerate: `python benchmarks/scaling.py --max-n {max_n} --reps {reps}`.", ""]
    rows = []
    for r in res["rows"]:
        bpp = r["bytes_per_particle"]
        rows.append([r["N"], r["pairs"], r["kernel"], f"{1e9 * r['s_per_particle_step_1']:.1f}",
                     f"{1e9 * r['s_per_particle_step_2']:.1f}", f"{r['speedup_2']:.2f}",
                     f"{100 * r['rebuild_fraction']:.2f} %", "-" if bpp is None else f"{bpp:.0f}",
                     f"{r['other_kernel']}: {1e9 * r['s_per_particle_step_1_other']:.1f} / "
                     f"{1e9 * r['s_per_particle_step_2_other']:.1f}",
                     f"{r['s_per_particle_step_1_other'] / r['s_per_particle_step_1']:.2f}",
                     f"{r.get('steal_percent', float('nan')):.1f} %"])
    lines += table(["N", "listed pairs", "kernel", "ns / particle-step, 1 thread", "2 threads",
                    "2/1", "steps rebuilding the list", "bytes / particle",
                    "the other kernel, 1 / 2 threads", "its time over the chosen one's, 1 thread",
                    "CPU stolen"], rows)
    by_n = {r["N"]: r for r in res["rows"]}
    if 2048 in by_n and max(by_n) > 2048:
        big = by_n[max(by_n)]
        lines += ["", f"N = {big['N']} vs 2048, 1 thread: "
                  f"{big['s_per_particle_step_1'] / by_n[2048]['s_per_particle_step_1']:.2f}x the "
                  "time per particle-step (target <= 1.3); target <= 2048 bytes per particle."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
