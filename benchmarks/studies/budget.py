"""Strain units per hour for each paper scene: the recommended default against the paper's Heun.

For each shipped paper config (configs/*.yaml but the demo) at gamma_dot = 1e-5 and 1e-4: a
random state is sheared to strain 1 at gamma_dot = 1e-2, brought to the rate by the default
(adaptive) scheme over strain 0.05, then timed on all threads over a further stretch with
  - the recommended default (integrator adaptive, dt_max = the stability bound, default tol),
  - the same with its steps limited by the measured spectral radius (stability: measured, dt
    twice the bound),
  - the paper's Heun, dt = 0.02,
from the same state. Reports wall seconds and force evaluations per strain unit and strain
units per hour. Accuracy is not measured here: that is speed_vs_error.py.
Writes benchmarks/results/budget.json and .md.

    python benchmarks/studies/budget.py [--strain 0.02] [--gamma-dot 1e-5 1e-4]
"""

import glob
import os
import sys

import numba

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # common
from common import (  # noqa: E402
    ROOT,
    at_rate,
    machine,
    machine_line,
    parser,
    prepared,
    sci,
    table,
    timed,
    write_result,
)

from sheargear.config import load_config  # noqa: E402
from sheargear.model.limits import MEASURED_DT, stability_bound  # noqa: E402
from sheargear.model.simulation import Simulation  # noqa: E402


def cost(system, pos, gamma_dot, strain, **scheme):
    """Wall time, force evaluations and strain per hour of a run over strain from pos."""
    sim = Simulation(system, gamma_dot=gamma_dot, pos=pos, **scheme)
    sim.run(1)  # compiled, list built
    e0 = sim.force_evaluations
    s0 = sim.strain
    steps = max(1, int(round(strain / (gamma_dot * sim.dt))))
    wall, _ = timed(lambda: sim.run(steps))
    done = sim.strain - s0
    return {"wall_per_strain": wall / done, "evals_per_strain": (sim.force_evaluations - e0) / done,
            "strain_per_hour": 3600.0 * done / wall}


def main():
    ap = parser(__doc__)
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
        start = prepared(system)  # strain 1 at gamma_dot = 1e-2
        for gd in args.gamma_dot:
            settle = at_rate(system, start, gd, int(round(0.05 / (gd * bound))), dt=bound,
                             integrator="adaptive")
            pos = settle.pos.copy()
            rec = cost(system, pos, gd, args.strain, dt=bound, integrator="adaptive")
            measured = cost(system, pos, gd, args.strain, dt=MEASURED_DT * bound,
                            integrator="adaptive", stability="measured")
            paper = cost(system, pos, gd, args.strain / 10, dt=0.02, integrator="heun")
            row = {"scene": name, "N": system.N, "phi": system.phi, "gamma_dot": gd,
                   "dt_max": bound, "recommended": rec, "measured": measured, "paper": paper,
                   "speedup": rec["strain_per_hour"] / paper["strain_per_hour"],
                   "eval_ratio": paper["evals_per_strain"] / rec["evals_per_strain"]}
            rows.append(row)
            print(f"{name:16s} gd={gd:g}: paper {paper['strain_per_hour']:.3g} strain/h, "
                  f"recommended {rec['strain_per_hour']:.3g} strain/h "
                  f"(x{row['speedup']:.1f} wall, x{row['eval_ratio']:.1f} force evaluations)",
                  flush=True)
    result = {"machine": machine(), "threads": numba.config.NUMBA_NUM_THREADS,
              "timed_strain": args.strain, "gamma_dot": args.gamma_dot, "rows": rows}
    write_result("budget", result, markdown(result), args.out)


def markdown(res):
    strain, gds = res["timed_strain"], res.get("gamma_dot", [1e-5, 1e-4])
    lines = ["# Budget: strain units per hour, paper scenes", "",
             machine_line(res["machine"]) + f" {res['threads']} threads. Timed over strain "
             f"{strain:g} (adaptive) and {strain / 10:g} (Heun) from the same state, after "
             "strain 1 at gamma_dot = 1e-2 and 0.05 at the rate. Default: integrator adaptive "
             "with dt_max the stability bound and the default tol; measured: the same with "
             "stability: measured (dt twice the bound; where its accuracy is checked: the "
             "coupled bias sections); paper: Heun dt = 0.02.", "",
             f"Regenerate: `python benchmarks/studies/budget.py --strain {strain:g} --gamma-dot "
             + " ".join(sci(g) for g in gds) + "`.", ""]
    def hours(r, key):
        return f"{110 / r[key]['strain_per_hour']:.2g} h" if key in r else "–"

    def evals(r, key):
        return f"{r[key]['evals_per_strain']:.3g}" if key in r else "–"

    rows = [[r["scene"], r["N"], f"{r['phi']:.2f}", sci(r["gamma_dot"]), f"{r['dt_max']:.3f}",
             f"{r['paper']['strain_per_hour']:.3g}",
             f"{r['recommended']['strain_per_hour']:.3g}",
             f"{r['measured']['strain_per_hour']:.3g}" if "measured" in r else "–",
             f"{r['speedup']:.1f}",
             f"{hours(r, 'paper')} -> {hours(r, 'recommended')}, {hours(r, 'measured')}",
             f"{evals(r, 'paper')} / {evals(r, 'recommended')} / {evals(r, 'measured')}"]
            for r in res["rows"]]
    lines += table(["config", "N", "phi", "gamma_dot", "dt_max", "strain/hour, paper",
                    "strain/hour, default", "strain/hour, measured", "wall gain (default)",
                    "strain 110: paper -> default, measured",
                    "force evaluations per strain: paper / default / measured"], rows)
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
