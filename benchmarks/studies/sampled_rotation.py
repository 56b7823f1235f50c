"""What the velocity at a sampled state carries: the run's states relaxed by the paper's Heun.

The time series sample -<theta_dot>/gamma_dot (and p, Z) at the state a run's scheme reached.
An overdamped trajectory's velocity is a function of its state, so on the exact trajectory the
time average of the sampled theta_dot is the net rotation rate. A scheme that steps near its
stability limit leaves the stiffest modes of the state decaying slowly from step to step: the
state is off the exact trajectory's slow manifold by a small displacement whose velocity (the
stiff mode's rate times its amplitude) is large, and that velocity is not how the particles
turn. This study measures it: from each of the last K snapshots of a run, Heun dt = 0.02 (the
paper's scheme, which resolves every mode of these states: its step is a 13th of their
a-priori stability bound or less) advances the same state for MARKS[-1] = 100 t0 (strain 1e-3
at 1e-5, so the slow state hardly moves) and the observables are read at MARKS t0 on the way.
A stiff residual shows as a sampled value (t = 0) that the first t0 of accurate integration
removes: the spread (standard deviation) over the states of -<theta_dot>/gamma_dot falls and
the paired difference start - relaxed is its bias. The physical fluctuation of the slow state
stays. Beside it, the run's own two estimators (summary: the time average of the sampled
theta_dot and the net-angle rotation).

Inputs: run files with snapshots (the reproduction's sweeps write one per strain), given as
--run PATH; the rods' run is the default scheme's, configs/sweeps/reproduction/rods_1e-5.yaml
without its `dt` (run into RUNS/rods_1e-5_default). Every (run, snapshot) is cached as a small
JSON file under --work, so a stopped study resumes where it was. One thread. Writes
benchmarks/results/sampled_rotation.json and .md:

    python benchmarks/studies/sampled_rotation.py --work DIR \\
        --run RUNS/cross_beta0.25_1e-5_measured/phi=0.83.h5 \\
        --run RUNS/cross_beta0.25_1e-5/phi=0.78.h5 \\
        --run RUNS/cross_beta0.25_1e-5_measured/phi=0.6.h5 \\
        --run RUNS/rods_1e-5_default/phi=0.9.h5 --run RUNS/staples_1e-5/phi=0.6.h5
"""

import os
import sys

if __name__ == "__main__":   # one thread as a script; imported (the report) it changes nothing
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # common
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # coupled_bias
from common import cached, machine, parser, table, write_result

REFERENCE = "heun:dt=0.02"
MARKS = (0.0, 0.5, 1.0, 2.0, 5.0, 20.0, 100.0)   # [t0] after the snapshot
STATES = 25


def one(run_path, frame, work):
    """Observables at MARKS of Heun dt = 0.02 from snapshot `frame` of the run (cached)."""
    key = os.path.join(work, os.path.basename(os.path.dirname(run_path)),
                       f"{os.path.basename(run_path)}_{frame}_relaxed.json")
    return cached(key, lambda: relax(run_path, frame))


def relax(run_path, frame):
    """Observables at MARKS of Heun dt = 0.02 from snapshot `frame` of the run."""
    from coupled_bias import simulation
    from sheargear.runs.reader import RunFile
    run = RunFile(run_path)
    cfg, snaps = run.config, run.snapshots
    gamma_dot = cfg.gamma_dot
    pos, t = np.array(snaps.pos[frame]), float(snaps.time[frame])
    sim, tick = simulation(cfg.system(), gamma_dot, REFERENCE, pos, t)
    theta0 = sim.theta_unwrapped.copy()
    out = {"rotation": [], "p_over_gamma_dot": [], "Z": []}
    done = 0
    for mark in MARKS:
        steps = round(mark / tick)
        sim.run(steps - done)
        done = steps
        m = sim.measure()
        out["rotation"].append(float(-np.mean(m["theta_dot"]) / gamma_dot))
        out["p_over_gamma_dot"].append(m["pressure"] / gamma_dot)
        out["Z"].append(m["Z"])
    out["rotation_net"] = float(-np.mean(sim.theta_unwrapped - theta0) / (gamma_dot * MARKS[-1]))
    return out


def study(runs, states, work):
    from sheargear.analysis.summary import shape_label
    from sheargear.runs.reader import RunFile
    result = {"marks": list(MARKS), "states": states, "reference": REFERENCE, "runs": {}}
    for path in runs:
        run = RunFile(path)
        cfg = run.config.to_dict()
        shape = shape_label(cfg["shape"], cfg["mixture"]).replace("|", " ")  # a table cell
        label = f"{shape}, φ = {cfg['phi']:g}"
        n = len(run.snapshots)
        if n < states:
            raise SystemExit(f"{path}: {n} snapshots, fewer than --states {states}")
        per = [one(path, k, work) for k in range(n - states, n)]
        summ = run.summary
        r = {"path": os.path.join(os.path.basename(os.path.dirname(path)), os.path.basename(path)),
             "N": cfg["N"], "gamma_dot": cfg["gamma_dot"],
             "scheme": (cfg["integrator"] + f", dt ≤ {cfg['dt']:.3g}"
                        + (f", stability {cfg['stability']}" if cfg.get("stability") else "")),
             "summary": {k: [float(summ[k]), float(summ[k + "_err"])]
                         for k in ("rotation", "rotation_net")}}
        for obs in ("rotation", "p_over_gamma_dot", "Z"):
            a = np.array([p[obs] for p in per])            # (states, marks)
            d = a - a[:, :1]                                # paired with the sampled value
            r[obs] = {"mean": a.mean(0).tolist(), "spread": a.std(0).tolist(),
                      "change": d.mean(0).tolist(),
                      "change_err": (d.std(0, ddof=1) / np.sqrt(len(d))).tolist()}
        net = np.array([p["rotation_net"] for p in per])
        r["rotation_net_relax"] = [float(net.mean()), float(net.std(ddof=1) / np.sqrt(len(net)))]
        result["runs"][label] = r
        print(f"{label}: spread {r['rotation']['spread'][0]:.3g} -> "
              f"{r['rotation']['spread'][-1]:.3g}",
              flush=True)
    result["machine"] = machine()
    return result


def markdown(result):
    marks = result["marks"]
    lines = ["# The velocity at a sampled state, relaxed by the paper's Heun", "",
             (f"From the last {result['states']} snapshots of each run (one strain apart), "
              f"`{result['reference']}` advances the same state {marks[-1]:g} t0 and reads the "
              "observables on the way; t = 0 is the run's own sampled value. A stiff residual "
              "left by steps near the stability limit shows as a spread of the sampled rotation "
              "that the first t0 of accurate integration removes; the physical fluctuation of "
              "the state stays. Rotation: −⟨θ̇⟩/γ̇ (Eq. (16), mean over the particles)."), "",
             ("Regenerate: `python benchmarks/studies/sampled_rotation.py --work DIR --run "
              "RUN.h5 ...` (its docstring says which runs)."), ""]
    heads = ["run", "scheme", "run's time average of θ̇", "run's net angle"] + [
        f"spread at {m:g} t0" for m in marks] + [f"sampled − relaxed ({marks[-1]:g} t0)"]
    rows = []
    for label, r in result["runs"].items():
        rot = r["rotation"]
        (ti, te), (ni, ne) = r["summary"]["rotation"], r["summary"]["rotation_net"]
        rows.append([f"{label}, N = {r['N']}, γ̇ = {r['gamma_dot']:g}",
                     r["scheme"], f"{ti:.3f} ± {te:.3f}", f"{ni:.4f} ± {ne:.4f}"]
                    + [f"{x:.3g}" for x in rot["spread"]]
                    + [f"{-rot['change'][-1]:+.3f} ± {rot['change_err'][-1]:.3f}"])
    lines += ["Rotation: the spread (standard deviation) over the states at each time, and the "
              "mean paired difference "
              "of the sampled value from the relaxed one.", ""] + table(heads, rows) + [""]
    heads = ["run", "p/γ̇ sampled", f"p/γ̇ at {marks[1]:g} t0 − sampled",
             f"at {marks[-1]:g} t0 − sampled", "Z sampled", f"Z at {marks[-1]:g} t0 − sampled"]
    rows = []
    for label, r in result["runs"].items():
        p, z = r["p_over_gamma_dot"], r["Z"]
        p0 = p["mean"][0]
        rel = [f"{100 * p['change'][i] / p0:+.2f} ± {100 * p['change_err'][i] / p0:.2f} %"
               for i in (1, -1)]
        rows.append([label, f"{p0:.4g}", *rel, f"{z['mean'][0]:.4g}",
                     f"{z['change'][-1]:+.3g} ± {z['change_err'][-1]:.2g}"])
    lines += ["Pressure and contacts over the same relaxation (means over the states).", ""
              ] + table(heads, rows) + [""]
    return "\n".join(lines) + "\n"


def main():
    ap = parser(__doc__)
    ap.add_argument("--run", action="append", required=True, metavar="PATH",
                    help="a run file with snapshots (repeat)")
    ap.add_argument("--work", required=True, help="the cache of states (outside the repository)")
    ap.add_argument("--states", type=int, default=STATES, help="snapshots per run")
    args = ap.parse_args()
    result = study(args.run, args.states, args.work)
    write_result("sampled_rotation", result, markdown(result), args.out)


if __name__ == "__main__":
    main()
