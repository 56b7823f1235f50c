"""Compile time, warm-cache start-up, and the speed of cached against freshly compiled kernels.

Every measurement runs in a fresh subprocess with NUMBA_CACHE_DIR pointing at a temporary
directory, so the user's cache is neither used nor touched:
  - cold: an empty cache; the first Simulation.run compiles every kernel it uses (and fills
    the cache); once with the small-system kernels, once more with the large-system one
    (layout.KIND_LARGE, which small runs never compile);
  - warm: the same cache again; start-up is loading the kernels;
  - speed: Heun particle-steps/s (N = 512 beta = 0.5 crosses, phi = 0.75, sheared) of the code
    compiled in that process (cold) and of the code loaded from the cache (warm), alternated;
    numba's report #8085 finds cached parallel=True code 1.3-1.9x slower than fresh;
  - the CLI: `sheargear run` on a tiny config, wall time of the whole command, warm cache.
Writes benchmarks/results/compile_cache.json and .md.

    python benchmarks/compile_cache.py [--pairs 2] [--steps 1000]
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

from common import HERE, machine, machine_line, parser, table, write_result

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from sheargear.model import shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System
t_import = time.perf_counter() - t0
steps, reps, kernel = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
t1 = time.perf_counter()
for integrator in ("heun", "adaptive"):  # the paper's scheme and the default
    tiny = Simulation(System(shapes.cross(4.0, beta=0.5), (Species(),), N=16, phi=0.3),
                      gamma_dot=1e-3, seed=1, integrator=integrator, pair_kernel=kernel)
    tiny.run(2)
    tiny.measure()
t_first = time.perf_counter() - t1
out = {"import_s": t_import, "first_run_s": t_first, "startup_s": time.perf_counter() - t0}
if steps:
    sys.path.insert(0, sys.argv[4])  # benchmarks/, after the timed start-up
    from common import best_times, sheared
    sim = sheared(System(shapes.cross(4.0, beta=0.5), (Species(),), N=512, phi=0.75),
                  prep_steps=2000)
    best = best_times({"run": lambda: sim.run(steps)}, reps, warm=False)
    out["rate_1"], out["rate_2"] = (steps * 512 / best["run", t] for t in (1, 2))
print(json.dumps(out))
"""

TINY = """shape: {name: cross, alpha: 4.0, beta: 0.5}
N: 32
phi: 0.5
gamma_dot: 1.0e-1
strain: 0.2
transient: 0.1
sample_interval: 0.02
snapshot_interval: 0.1
seed: 1
output: tiny.h5
"""


def child(cache, steps, reps, kernel="auto"):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    t = time.perf_counter()
    res = subprocess.run([sys.executable, "-c", CHILD, str(steps), str(reps), kernel, HERE],
                         env=env, capture_output=True, text=True, check=True)
    out = json.loads(res.stdout.strip().splitlines()[-1])
    out["wall_s"] = time.perf_counter() - t
    return out


def cli(cache, work):
    """Wall time of `sheargear run` on the tiny config; None (and the error) if it fails."""
    exe = os.path.join(os.path.dirname(sys.executable), "sheargear")
    cfg = os.path.join(work, "tiny.yaml")
    with open(cfg, "w") as f:
        f.write(TINY)
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    t = time.perf_counter()
    res = subprocess.run([exe, "run", cfg, "-q", "--force", "-o", os.path.join(work, "tiny.h5")],
                         env=env, cwd=work, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if res.returncode != 0:
        return None, (res.stderr or res.stdout).strip().splitlines()[-1:]
    return wall, None


def main():
    ap = parser(__doc__)
    ap.add_argument("--pairs", type=int, default=2, help="cold/warm pairs for the speed test")
    ap.add_argument("--steps", type=int, default=1000, help="timed steps per repetition")
    ap.add_argument("--reps", type=int, default=4, help="interleaved repetitions, best kept")
    args = ap.parse_args()
    rows = []
    tmp = tempfile.mkdtemp(prefix="sheargear-cache-bench-")
    try:
        for p in range(args.pairs):
            cache = os.path.join(tmp, f"cache{p}")
            os.makedirs(cache)
            cold = child(cache, args.steps, args.reps)
            warm = child(cache, args.steps, args.reps)
            rows.append({"cold": cold, "warm": warm})
            print(f"pair {p}: cold first run {cold['first_run_s']:.1f} s, warm start-up "
                  f"{warm['startup_s']:.2f} s; fresh {cold['rate_1']:.3g}/{cold['rate_2']:.3g}, "
                  f"cached {warm['rate_1']:.3g}/{warm['rate_2']:.3g} particle-steps/s (1/2 thr)",
                  flush=True)
        # a large system's first run: the same tiny runs with the large-system kernel
        cache = os.path.join(tmp, "cache-large")
        os.makedirs(cache)
        large = child(cache, 0, 0, "unbranched")
        print(f"large-system kernel: cold first run {large['first_run_s']:.1f} s", flush=True)
        work = os.path.join(tmp, "cli")
        os.makedirs(work)
        cache = os.path.join(tmp, "cache0")
        cli(cache, work)  # compiles whatever the CLI needs beyond the engine
        cli_walls, err = [], None
        for _ in range(3):
            w, err = cli(cache, work)
            if w is None:
                break
            cli_walls.append(w)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    best = {k: max(r["cold"][k] for r in rows) for k in ("rate_1", "rate_2")}
    bestw = {k: max(r["warm"][k] for r in rows) for k in ("rate_1", "rate_2")}
    summary = {
        "cold_compile_s": min(r["cold"]["first_run_s"] for r in rows),
        "cold_compile_large_s": large["first_run_s"],
        "warm_startup_s": min(r["warm"]["startup_s"] for r in rows),
        "warm_import_s": min(r["warm"]["import_s"] for r in rows),
        "fresh_rate_1": best["rate_1"], "fresh_rate_2": best["rate_2"],
        "cached_rate_1": bestw["rate_1"], "cached_rate_2": bestw["rate_2"],
        "cached_over_fresh_1": bestw["rate_1"] / best["rate_1"],
        "cached_over_fresh_2": bestw["rate_2"] / best["rate_2"],
        "cli_warm_s": min(cli_walls) if cli_walls else None,
        "cli_error": err if not cli_walls else None,
    }
    result = {"machine": machine(), "pairs": args.pairs, "steps": args.steps, "reps": args.reps,
              "runs": rows, "large": large, "summary": summary}
    text = markdown(result)
    write_result("compile_cache", result, text, args.out)
    print(text, end="")


def markdown(res):
    s = res["summary"]
    pairs = res.get("pairs", len(res["runs"]))
    cli_line = (f"{s['cli_warm_s']:.2f} s (target <= 3 s)" if s["cli_warm_s"] is not None
                else f"failed: {s['cli_error']}")
    lines = ["# Compile time and the numba cache", "",
             machine_line(res["machine"]) + " Fresh subprocesses, NUMBA_CACHE_DIR a temporary "
             f"directory; {pairs} cold/warm pairs, best values.", "",
             f"Regenerate: `python benchmarks/compile_cache.py --pairs {pairs} --steps "
             f"{res['steps']} --reps {res['reps']}`.", ""]
    lines += table(["quantity", "value"], [
        ["cold compile (first tiny runs, Heun and adaptive: every kernel a run uses)",
         f"{s['cold_compile_s']:.1f} s (target <= 60 s)"],
        ["the same with the large-system kernel (N >= 4096; one run)",
         f"{s['cold_compile_large_s']:.1f} s"],
        ["warm start-up (import + tiny run + measure)", f"{s['warm_startup_s']:.2f} s"],
        ["warm `sheargear run` on a 32-particle config (whole command)", cli_line],
        ["fresh code, particle-steps/s, 1 / 2 threads",
         f"{s['fresh_rate_1']:.3g} / {s['fresh_rate_2']:.3g}"],
        ["cached code, particle-steps/s, 1 / 2 threads",
         f"{s['cached_rate_1']:.3g} / {s['cached_rate_2']:.3g}"],
        ["cached / fresh, 1 / 2 threads",
         f"{s['cached_over_fresh_1']:.2f} / {s['cached_over_fresh_2']:.2f}"]])
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
