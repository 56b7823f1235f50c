"""Strain units per hour for each paper scene: the recommended default against the paper's Heun.

For each shipped paper config (configs/*.yaml but the demo) at gamma_dot = 1e-5 and 1e-4: a
random state is sheared to strain 1 at gamma_dot = 1e-2, brought to the rate by the default
(adaptive) scheme over strain 0.05, then timed on all threads over a further stretch with
  - the recommended default (integrator adaptive, dt_max = the stability bound, default tol),
  - the paper's Heun, dt = 0.02,
from the same state. Reports wall seconds and force evaluations per strain unit and strain
units per hour. Accuracy is not measured here: that is benchmarks/speed_vs_error.py.
Writes benchmarks/results/budget.json and .md.

    python benchmarks/budget.py [--strain 0.02]
"""

import argparse
import glob
import json
import os
import sys
import time

import numba

from sheargear.run.config import load_config

from sheargear.model.limits import stability_bound
from sheargear.model.simulation import Simulation

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def timed(system, pos, gamma_dot, strain, **scheme):
    sim = Simulation(system, gamma_dot=gamma_dot, pos=pos, **scheme)
    sim.run(1)  # compiled, list built
    e0 = sim.force_evaluations
    s0 = sim.strain
    steps = max(1, int(round(strain / (gamma_dot * sim.dt))))
    t = time.perf_counter()
    sim.run(steps)
    wall = time.perf_counter() - t
    done = sim.strain - s0
    return {"wall_per_strain": wall / done, "evals_per_strain": (sim.force_evaluations - e0) / done,
            "strain_per_hour": 3600.0 * done / wall}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--strain", type=float, default=0.02, help="timed strain, adaptive")
    ap.add_argument("--gamma-dot", type=float, nargs="+", default=[1e-5, 1e-4])
    args = ap.parse_args()
    rows = []
    for path in sorted(glob.glob(os.path.join(ROOT, "configs", "*.yaml"))):
        name = os.path.splitext(os.path.basename(path))[0]
        if name == "demo":
            continue
        cfg = load_config(path)
        system = cfg.system()
        bound = stability_bound(system.shape, system.mixture, "adaptive")
        prep = Simulation(system, gamma_dot=1e-2, seed=1)
        prep.run(int(round(1.0 / (1e-2 * 0.02))))
        for gd in args.gamma_dot:
            settle = Simulation(system, gamma_dot=gd, dt=bound, integrator="adaptive",
                                pos=prep.pos)
            settle.run(int(round(0.05 / (gd * settle.dt))))
            pos = settle.pos.copy()
            rec = timed(system, pos, gd, args.strain, dt=bound, integrator="adaptive")
            paper = timed(system, pos, gd, args.strain / 10, dt=0.02, integrator="heun")
            row = {"scene": name, "N": system.N, "phi": system.phi, "gamma_dot": gd,
                   "dt_max": bound, "recommended": rec, "paper": paper,
                   "speedup": rec["strain_per_hour"] / paper["strain_per_hour"],
                   "eval_ratio": paper["evals_per_strain"] / rec["evals_per_strain"]}
            rows.append(row)
            print(f"{name:16s} gd={gd:g}: paper {paper['strain_per_hour']:.3g} strain/h, "
                  f"recommended {rec['strain_per_hour']:.3g} strain/h "
                  f"(x{row['speedup']:.1f} wall, x{row['eval_ratio']:.1f} force evaluations)",
                  flush=True)
    sys.path.insert(0, HERE)
    from throughput import machine
    result = {"machine": machine(), "threads": numba.config.NUMBA_NUM_THREADS,
              "timed_strain": args.strain, "rows": rows}
    out = os.path.join(HERE, "results")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "budget.json"), "w") as f:
        json.dump(result, f, indent=1)
    m = result["machine"]
    lines = ["# Budget: strain units per hour, paper scenes", "",
             f"Machine: {m['cpu']}, {m['cores']} cores, numba {m['numba']}, "
             f"{result['threads']} threads. Timed over strain {args.strain:g} (adaptive) and "
             f"{args.strain / 10:g} (Heun) from the same state, after strain 1 at gamma_dot "
             "= 1e-2 and 0.05 at the rate. Recommended: the default, integrator adaptive with "
             "dt_max the stability bound and the default tol; paper: Heun dt = 0.02.", "",
             "| scene | N | phi | gamma_dot | dt_max | strain/hour, paper | strain/hour, "
             "recommended | wall gain | force evaluations per strain, paper / recommended |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['N']} | {r['phi']:.2f} | {r['gamma_dot']:g} | "
                     f"{r['dt_max']:.3f} | {r['paper']['strain_per_hour']:.3g} | "
                     f"{r['recommended']['strain_per_hour']:.3g} | {r['speedup']:.1f} | "
                     f"{r['paper']['evals_per_strain']:.3g} / "
                     f"{r['recommended']['evals_per_strain']:.3g} |")
    with open(os.path.join(out, "budget.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
