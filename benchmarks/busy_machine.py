"""How the OpenMP threads' wait policy sets a 2-thread step's speed on a busy machine.

Numba's parallel loops run on the omp threading layer here (GNU libgomp). Between regions
its threads spin-wait GOMP_SPINCOUNT iterations before they sleep (libgomp's default
300 000), which keeps the fork-join of the step's short regions (8-35 us, two_threads.py)
cheap on an idle machine. When other processes hold the cores (a sweep's workers, a second
run), a spinning thread burns the time slice that its partner needs to finish the region.
This measures the 512-particle Heun step (beta = 0.5 crosses, phi = 0.75, sheared at
gamma_dot = 1e-4, dt = 0.02) on 2 threads under each wait setting, and on 1 thread, with 0,
1 and 2 other CPU-bound processes on the machine. libgomp reads the setting once, when it
loads, so each measurement is a fresh process; the settings are alternated within each
repetition and the median over repetitions is kept. Writes
benchmarks/results/busy_machine.json and busy_machine.md.

    python benchmarks/busy_machine.py [--seconds 3] [--repeats 3]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import common
from common import machine, machine_line, parser, table, write_result

# (label, environment; "" removes the variable); sheargear's own default is
# kernels.jit.SPIN_COUNT, set when neither variable is
SETTINGS = [
    ("libgomp's default (GOMP_SPINCOUNT=300000)", {"GOMP_SPINCOUNT": "300000"}),
    ("GOMP_SPINCOUNT=30000", {"GOMP_SPINCOUNT": "30000"}),
    ("GOMP_SPINCOUNT=10000", {"GOMP_SPINCOUNT": "10000"}),
    ("GOMP_SPINCOUNT=1000", {"GOMP_SPINCOUNT": "1000"}),
    ("OMP_WAIT_POLICY=PASSIVE", {"OMP_WAIT_POLICY": "PASSIVE", "GOMP_SPINCOUNT": ""}),
    ("1 thread", {"NUMBA_NUM_THREADS": "1"}),
]
LOADS = (0, 1, 2)
HOG = "while True: pass"


def scene():
    from sheargear.model import shapes
    from sheargear.model.system import System
    return System(shapes.cross(4.0, beta=0.5), common.MONO, N=512, phi=0.75)


def child(pos_file, seconds):
    """In a fresh process: us per Heun step over at least `seconds` of steps."""
    pos = np.load(pos_file)
    sim = common.at_rate(scene(), pos, 1e-4, 50, integrator="heun", dt=0.02)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        sim.run(50)
        steps += 50
    print(json.dumps({"us_per_step": 1e6 * (time.perf_counter() - t0) / steps}))


def measure(pos_file, env_over, seconds):
    env = dict(os.environ, NUMBA_NUM_THREADS="2")
    for k, v in env_over.items():
        if v:
            env[k] = v
        else:
            env.pop(k, None)
    res = subprocess.run([sys.executable, __file__, "--child", pos_file, "--seconds",
                          str(seconds)], env=env, capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])["us_per_step"]


def markdown(result):
    loads = result["loads"]
    lines = ["# A step on a busy machine (N = 512 beta = 0.5 crosses, Heun, 2 threads)", "",
             machine_line(result["machine"]) + f" Median over {result['repeats']} "
             f"repetitions of {result['seconds']:g} s of steps, each in a fresh process; "
             "'other processes': CPU-bound jobs running meanwhile (a sweep's workers, another "
             "run).", "",
             f"Regenerate: `python benchmarks/busy_machine.py --seconds {result['seconds']:g} "
             f"--repeats {result['repeats']}`.", ""]
    header = ["wait setting"] + [f"us per step, {n} other" + ("s" if n != 1 else "")
                                 for n in loads]
    rows = []
    for label, _ in SETTINGS:
        t = result["us_per_step"][label]
        rows.append([label] + [f"{np.median(t[str(n)]):.0f}" for n in loads])
    lines += table(header, rows)
    from sheargear.kernels.jit import SPIN_COUNT
    lines += ["", f"sheargear sets GOMP_SPINCOUNT={SPIN_COUNT} when neither GOMP_SPINCOUNT nor "
              "OMP_WAIT_POLICY is set (`sheargear.kernels.jit.SPIN_COUNT`). Where the cores are "
              "shared, one thread per run is faster still: give a sweep one thread per point "
              "(its default) and a single run `--threads 1`."]
    return "\n".join(lines) + "\n"


def main():
    ap = parser(__doc__)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--child", help=argparse.SUPPRESS)   # a measurement's own process
    args = ap.parse_args()
    if args.child:
        child(args.child, args.seconds)
        return
    with tempfile.TemporaryDirectory() as tmp:
        pos_file = os.path.join(tmp, "pos.npy")
        np.save(pos_file, common.prepared(scene()))
        times = {label: {str(n): [] for n in LOADS} for label, _ in SETTINGS}
        for n in LOADS:
            hogs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(n)]
            try:
                for r in range(args.repeats):
                    for label, env in SETTINGS:
                        t = measure(pos_file, env, args.seconds)
                        times[label][str(n)].append(t)
                        print(f"{n} others, repeat {r + 1}: {label}: {t:.0f} us/step",
                              flush=True)
            finally:
                for h in hogs:
                    h.kill()
    result = {"machine": machine(), "seconds": args.seconds, "repeats": args.repeats,
              "loads": list(LOADS), "us_per_step": times}
    write_result("busy_machine", result, markdown(result), args.out)


if __name__ == "__main__":
    main()
