"""Cost and steady-state observables of the RKC scheme against the default and the paper's.

For N = 256 beta = 0.5 crosses below and above phi_J (phi = 0.65, 0.78) at gamma_dot = 1e-4
and 1e-5, three schemes run from the same prepared state over the same span of time:
  rkc       the RKC2 scheme (kernels.rkc) at the default tolerance and norm (tol 0.03 D, max),
            largest step the config's default (its stability bound, lowered to
            strain_step_bound / gamma_dot);
  adaptive  the default scheme (embedded Heun-Euler, tol 0.03 D, max norm, dt_max = the
            stability bound);
  heun      the paper's Heun, dt = 0.02.
Preparation: random placement (seed), strain 1 at gamma_dot = 1e-2 (Heun dt = 0.02), then
`--settle` of time at the study's rate with the default scheme. Per run: force evaluations per
t0 (the engine's count, whatever the load of the machine), steps, mean stages per RKC step,
rejected tries, the RKC spectral-radius estimate at the end, and the means of p/gamma_dot, Z
and -<theta_dot>/gamma_dot over `--samples` samples, with block-averaging errors. One thread.
Writes benchmarks/results/rkc_cost.json and .md.

    # ~6 min on a loaded 2-core machine
    python benchmarks/studies/rkc_cost.py [--span 2000] [--settle 2000] [--samples 40]
"""

import argparse
import json
import os
import platform
import time

if __name__ == "__main__":   # one thread as a script; imported (the report) it changes nothing
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from sheargear.analysis.observables import sample
from sheargear.analysis.statistics import block_average
from sheargear.kernels import rkc
from sheargear.model import shapes
from sheargear.model.limits import stability_bound, strain_step_bound
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(os.path.dirname(HERE), "results")
SCHEMES = ("rkc", "adaptive", "heun")


def machine():
    model = platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores (shared with other jobs)"


def make(system, pos, gamma_dot, scheme):
    """The scheme's Simulation at its default settings (as a config without dt runs it)."""
    if scheme == "heun":
        return Simulation(system, gamma_dot=gamma_dot, dt=0.02, pos=pos)
    dt = stability_bound(system.shape, system.mixture, scheme)
    dt = min(dt, strain_step_bound(system.shape, system.mixture) / gamma_dot)
    return Simulation(system, gamma_dot=gamma_dot, dt=dt, integrator=scheme, pos=pos)


def prepared(phi, gamma_dot, N, seed, settle):
    system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=N, phi=phi)
    sim = Simulation(system, gamma_dot=1e-2, seed=seed)
    sim.run(round(1.0 / (1e-2 * 0.02)))
    sim = make(system, sim.pos, gamma_dot, "adaptive")
    sim.run(round(settle / sim.dt))
    return system, sim.pos.copy()


def measure(system, pos, gamma_dot, scheme, span, samples):
    sim = make(system, pos, gamma_dot, scheme)
    every = round(span / samples / sim.dt)   # clock units per sample
    rows = []
    t = time.perf_counter()
    for _ in range(samples):
        sim.run(every)
        rows.append(sample(sim))
    wall = time.perf_counter() - t
    T = samples * every * sim.dt
    x = {k: np.array([r[k] for r in rows]) for k in ("pressure", "Z", "theta_dot")}
    obs = {}
    for name, series in (("p_over_gamma_dot", x["pressure"] / gamma_dot), ("Z", x["Z"]),
                         ("rotation", -x["theta_dot"])):
        b = block_average(series)
        obs[name] = (float(b.mean), float(b.stderr))
    out = {"scheme": scheme, "time": T, "strain": T * gamma_dot, "dt_max": sim.dt_max,
           "force_evaluations": sim.force_evaluations, "steps": sim.steps_taken,
           "rejected": sim.rejected_steps, "evals_per_t0": sim.force_evaluations / T,
           "mean_step": T / max(sim.steps_taken, 1), "wall": wall, "observables": obs}
    if scheme == "rkc":
        k, n = (int(v) for v in rkc.unpack(sim.state().controller)[:2])
        out["rho"] = float(sim._rho_bound * 2.0 ** (-n / rkc.RHO_GRID))
        out["rho_bound"] = float(sim._rho_bound)
        out["step_at_end"] = k * sim.dt   # the controller's next step on the trajectory
    return out


def markdown(report):
    lines = ["# RKC2 against the default scheme and the paper's Heun: first measurement", "",
             (f"Machine: {report['machine']}; N = {report['N']} beta = 0.5 crosses; seed "
              f"{report['seed']}; prepared by strain 1 at gamma_dot = 1e-2 and "
              f"{report['settle']:g} t0 of the default scheme at the study's rate; each "
              f"scheme from that state over {report['span']:g} t0, {report['samples']} "
              "samples (block-averaging errors: over so short a span they are rough). Force "
              "evaluations are the engine's count; evals/step per accepted step (RKC: with "
              "its spectral-radius estimates and the steps that land on the samples); rho "
              "the RKC estimate at the end (x 1.2 safety) against the a-priori bound, and "
              "the controller's next step at the end [t0]."), "",
             ("| phi, gamma_dot | scheme | evals / t0 | vs heun | mean step [t0] | evals/step "
              "| rejected | p/gamma_dot | Z | -<theta_dot>/gamma_dot |"),
             "|---|---|---|---|---|---|---|---|---|---|"]
    for case in report["cases"]:
        heun = next(r for r in case["runs"] if r["scheme"] == "heun")
        for r in case["runs"]:
            o = r["observables"]
            extra = (f" (rho {r['rho']:.2f} of {r['rho_bound']:.2f}, next step "
                     f"{r['step_at_end']:.3g})" if "rho" in r else "")
            lines.append(
                f"| {case['phi']:g}, {case['gamma_dot']:g} | {r['scheme']}{extra} | "
                f"{r['evals_per_t0']:.3g} | {heun['evals_per_t0'] / r['evals_per_t0']:.1f}x | "
                f"{r['mean_step']:.3g} | {r['force_evaluations'] / max(r['steps'], 1):.2f} | "
                f"{r['rejected']} | {o['p_over_gamma_dot'][0]:.4g} +- "
                f"{o['p_over_gamma_dot'][1]:.2g} | {o['Z'][0]:.4g} +- {o['Z'][1]:.2g} | "
                f"{o['rotation'][0]:.3g} +- {o['rotation'][1]:.2g} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--N", type=int, default=256)
    ap.add_argument("--phi", type=float, nargs="+", default=[0.65, 0.78])
    ap.add_argument("--gamma-dot", type=float, nargs="+", default=[1e-4, 1e-5])
    ap.add_argument("--span", type=float, default=2000.0, help="time per run [t0]")
    ap.add_argument("--settle", type=float, default=2000.0,
                    help="time at the study's rate before the runs [t0]")
    ap.add_argument("--samples", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=RESULTS)
    args = ap.parse_args()
    report = {"machine": machine(), "N": args.N, "span": args.span, "settle": args.settle,
                  "samples": args.samples, "seed": args.seed, "cases": []}
    for phi in args.phi:
        for gd in args.gamma_dot:
            system, pos = prepared(phi, gd, args.N, args.seed, args.settle)
            runs = []
            for scheme in SCHEMES:
                runs.append(measure(system, pos, gd, scheme, args.span, args.samples))
                r = runs[-1]
                print(f"phi {phi:g} gamma_dot {gd:g} {scheme}: {r['evals_per_t0']:.3g} "
                      f"evals/t0, {r['wall']:.0f} s", flush=True)
            report["cases"].append({"phi": phi, "gamma_dot": gd, "runs": runs})
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "rkc_cost.json"), "w") as fh:
        json.dump(report, fh, indent=1)
    text = markdown(report)
    with open(os.path.join(args.out, "rkc_cost.md"), "w") as fh:
        fh.write(text)
    print(text)


if __name__ == "__main__":
    main()
