"""Heun steps/s and particle-steps/s for N = 512 beta = 0.5 crosses at phi = 0.72, on 1 and 2
threads, from a sheared state, compile excluded. The full study is benchmarks/throughput.py.

    python benchmarks/quick_throughput.py [--phi 0.75] [--steps 1000] [--repeat 7] [--skin 0.4]
"""

import argparse
import platform
import time

import numba

from sheargear import shapes
from sheargear.simulation import Simulation
from sheargear.system import Species, System


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=1000, help="steps per repetition")
    ap.add_argument("--repeat", type=int, default=7, help="interleaved repetitions; best kept")
    ap.add_argument("--phi", type=float, default=0.72)
    ap.add_argument("--skin", type=float, default=None, help="[D]; default: the engine's")
    args = ap.parse_args()
    system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=512, phi=args.phi)
    prep = Simulation(system, gamma_dot=1e-2, seed=1)
    prep.run(5000)  # strain 1 at a fast rate: a sheared state, and the kernels compiled
    sim = Simulation(system, gamma_dot=1e-4, pos=prep.pos, step=0, skin=args.skin)
    sim.run(200)
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"{numba.config.NUMBA_NUM_THREADS} cores, numba {numba.__version__}")
    # best of interleaved repetitions: a shared machine's noise only ever slows a run down
    wall = {1: float("inf"), 2: float("inf")}
    b0 = sim.rebuilds
    for _ in range(args.repeat):
        for threads in wall:
            numba.set_num_threads(threads)
            t = time.perf_counter()
            sim.run(args.steps)
            wall[threads] = min(wall[threads], time.perf_counter() - t)
    rebuilt = 100 * (sim.rebuilds - b0) / (2 * args.repeat * args.steps)
    rates = {}
    for threads, w in wall.items():
        rates[threads] = args.steps * system.N / w
        print(f"{threads} thread(s): {args.steps / w:9.0f} Heun steps/s  "
              f"{rates[threads]:.3g} particle-steps/s")
    print(f"list rebuilt on {rebuilt:.2f} % of steps")
    print(f"2-thread speed-up: {rates[2] / rates[1]:.2f}")


if __name__ == "__main__":
    main()
