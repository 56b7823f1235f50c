"""Heun steps/s and particle-steps/s for N = 512 beta = 0.5 crosses at phi = 0.72, on 1 and 2
threads, from a sheared state, compile excluded. The full study is benchmarks/throughput.py.

With --integrator adaptive: the default scheme (dt_max at the stability bound, default tol),
timed over the strain of --steps steps of dt_max; its rates count the integration steps it
took and its force evaluations (two per step and one per rejected try).

    python benchmarks/quick_throughput.py [--phi 0.75] [--steps 1000] [--repeat 7] [--skin 0.4]
                                          [--integrator heun|adaptive]
"""

import argparse
import platform
import time

import numba


from sheargear.model import shapes
from sheargear.model.limits import stability_bound
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System
from sheargear.kernels import layout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=1000, help="steps per repetition")
    ap.add_argument("--repeat", type=int, default=7, help="interleaved repetitions; best kept")
    ap.add_argument("--phi", type=float, default=0.72)
    ap.add_argument("--skin", type=float, default=None, help="[D]; default: the engine's")
    ap.add_argument("--integrator", choices=("heun", "adaptive"), default="heun")
    args = ap.parse_args()
    shape = shapes.cross(4.0, beta=0.5)
    system = System(shape, (Species(),), N=512, phi=args.phi)
    prep = Simulation(system, gamma_dot=1e-2, seed=1)
    prep.run(5000)  # strain 1 at a fast rate: a sheared state, and the kernels compiled
    kw = {}
    clock = args.steps  # clock units per repetition
    if args.integrator == "adaptive":
        kw = dict(integrator="adaptive", dt=stability_bound(shape, integrator="adaptive"))
        clock = args.steps * layout.TICKS
    sim = Simulation(system, gamma_dot=1e-4, pos=prep.pos, step=0, skin=args.skin, **kw)
    sim.run(clock // 5)
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"{numba.config.NUMBA_NUM_THREADS} cores, numba {numba.__version__}")
    # best of interleaved repetitions: a shared machine's noise only ever slows a run down
    wall = {1: float("inf"), 2: float("inf")}
    steps = {1: 0, 2: 0}
    evals = {1: 0, 2: 0}
    b0, s0 = sim.rebuilds, sim.steps_taken
    for _ in range(args.repeat):
        for threads in wall:
            numba.set_num_threads(threads)
            n0, f0 = sim.steps_taken, sim.force_evaluations
            t = time.perf_counter()
            sim.run(clock)
            w = time.perf_counter() - t
            # each repetition covers the same strain; the adaptive scheme's steps per
            # repetition vary a little, so its best is taken as a rate
            if w / (sim.steps_taken - n0) < wall[threads] / max(steps[threads], 1):
                wall[threads], steps[threads] = w, sim.steps_taken - n0
                evals[threads] = sim.force_evaluations - f0
    rebuilt = 100 * (sim.rebuilds - b0) / (sim.steps_taken - s0)
    rates = {}
    for threads, w in wall.items():
        rates[threads] = steps[threads] * system.N / w
        print(f"{threads} thread(s): {steps[threads] / w:9.0f} {args.integrator} steps/s  "
              f"{rates[threads]:.3g} particle-steps/s  {evals[threads] / w:.0f} force evals/s")
    print(f"list rebuilt on {rebuilt:.2f} % of steps")
    print(f"2-thread speed-up: {rates[2] / rates[1]:.2f}")


if __name__ == "__main__":
    main()
