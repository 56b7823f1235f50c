"""The cost of one paper point at gamma_dot = 1e-6: wall time for strain 110 on this machine.

One N = 512 beta = 0.5 cross point at the paper's slowest rate, each scheme timed from the same
state with `sheargear run NEW.yaml --from STATE.h5` (what a user runs), over a short stretch of
strain, on 1 and on 2 threads; the wall time of strain 110 is extrapolated from it (the run's
own wall_seconds, start-up and compilation excluded) and said to be so. The schemes: the
default (adaptive, its stability bound and tol), the same with its steps limited by the measured
spectral radius (stability: measured), rkc at tol 0.003 D under the max, p99 and rms
norms, and rkc with damping 5 at its default tol 0.03 D (what their accuracy is: rkc_vs_default.py, coupled_bias.py and the norm_* study
sweeps; this script measures cost only).

The states (--from, one per phi): the phi = 0.70 one is a checkpoint of the steady state at
gamma_dot = 1e-6 (configs/sweeps/studies/rkc_1e-6_cross_beta0.5.yaml, its phi = 0.7 point, past
its transient); the phi = 0.78 one is the end of the reproduction's gamma_dot = 1e-4 run
(configs/sweeps/reproduction/cross_beta0.5_1e-4.yaml), so its window is the start of the
relaxation toward 1e-6 and its figures an estimate of the steady state's. Each run's files go
under --work (outside the repository). Writes benchmarks/results/slow_rate_point.json and .md.

    python benchmarks/studies/slow_rate_point.py --from-070 A.h5 --from-078 B.h5 --work DIR
        [--strain-070 1.0] [--strain-078 0.02] [--collect]
"""

import csv
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # common
from common import machine, machine_line, parser, table, write_result

TARGET_STRAIN = 110.0
GAMMA_DOT = 1e-6
HEUN_PER_T0 = 1.0 / 0.02 * 2      # the paper's Heun: two force evaluations per dt = 0.02
SCHEMES = [("default (adaptive)", {"integrator": "adaptive"}),
           ("adaptive, measured", {"integrator": "adaptive", "stability": "measured"}),
           ("rkc, max", {"integrator": "rkc", "tol": 0.003, "error_norm": "max"}),
           ("rkc, p99", {"integrator": "rkc", "tol": 0.003, "error_norm": "p99"}),
           ("rkc, rms", {"integrator": "rkc", "tol": 0.003, "error_norm": "rms"}),
           ("rkc, damping 5", {"integrator": "rkc", "rkc_damping": 5.0})]


def config_text(phi, strain, threads, scheme, output):
    lines = ["shape: {name: cross, alpha: 4.0, beta: 0.5}", "N: 512", f"phi: {phi}",
             f"gamma_dot: {GAMMA_DOT}", f"strain: {strain}", f"transient: {strain / 2}",
             f"sample_interval: {strain / 20}", f"snapshot_interval: {strain}",
             f"checkpoint: {{strain: {strain}}}", f"threads: {threads}", f"output: {output}"]
    lines += [f"{k}: {v}" for k, v in scheme.items()]
    return "\n".join(lines) + "\n"


def timed_run(work, phi, strain, threads, name, scheme, source):
    """One run from source; its summary row (steps, force evaluations, wall) as floats."""
    tag = (f"phi{phi}_{name.split()[0].strip(',')}_{scheme.get('error_norm', 'max')}"
           f"{'_measured' if scheme.get('stability') == 'measured' else ''}"
           f"{'_damped' if 'rkc_damping' in scheme else ''}_{threads}t")
    out = os.path.join(work, tag + ".h5")
    cfg = os.path.join(work, tag + ".yaml")
    with open(cfg, "w") as f:
        f.write(config_text(phi, strain, threads, scheme, out))
    subprocess.run([sys.executable, "-m", "sheargear", "run", cfg, "--from", source, "-q",
                    "--force"], check=True)
    with open(out + ".summary.csv") as f:
        row = list(csv.DictReader(f))[-1]
    keys = ("integration_steps", "force_evaluations", "rejected_steps", "wall_seconds",
            "p_over_gamma_dot", "Z")
    return {k: float(row[k]) for k in keys}


def point(r, strain, threads, name):
    t0 = strain / GAMMA_DOT
    hours = r["wall_seconds"] / strain * TARGET_STRAIN / 3600.0
    return {"scheme": name, "threads": threads, "strain": strain, **r,
            "evals_per_t0": r["force_evaluations"] / t0,
            "mean_step": t0 / r["integration_steps"], "hours_110": hours}


def threads_line(points):
    """Wall time on more threads against one thread, per scheme timed on both."""
    one = {p["scheme"]: p["wall_seconds"] / p["strain"] for p in points if p["threads"] == 1}
    ratios = [f"{p['scheme']} {p['wall_seconds'] / p['strain'] / one[p['scheme']]:.2f}"
              for p in points if p["threads"] > 1 and p["scheme"] in one]
    if not ratios:
        return "One thread only."
    return ("Wall time on 2 threads over that on 1 (below 1: the second thread helps): "
            + ", ".join(ratios) + ".")


def markdown(result):
    m = result["machine"]
    lines = ["# One paper point at gamma_dot = 1e-6: the cost of strain 110", "",
             machine_line(m), "",
             ("N = 512 beta = 0.5 crosses at gamma_dot = 1e-6. Each scheme timed from the same "
             "state over the strain given, its wall time (the run's own, without start-up and "
             "compilation) extrapolated to strain 110. Force evaluations per t0: the paper's "
             f"Heun {HEUN_PER_T0:g}. Cost only: the accuracy of each scheme is measured by "
             "rkc_vs_default.py, coupled_bias.py (at 1e-6: coupled_bias_1e-6) and the norm_* "
             "study sweeps."), "",
             ("Regenerate: `python benchmarks/studies/slow_rate_point.py --from-070 A.h5 "
             "--from-078 B.h5 --work DIR --threads "
             + " ".join(str(t) for t in result.get("threads", [1, 2]))
             + "` (the states: the script's docstring)."), ""]
    for phi, block in result["phis"].items():
        lines += [f"## phi = {phi}", "", block["state"], ""]
        rows = [[p["scheme"], p["threads"], f"{p['evals_per_t0']:.3g}",
                 f"{HEUN_PER_T0 / p['evals_per_t0']:.3g}x", f"{p['mean_step']:.3g}",
                 f"{p['rejected_steps'] / max(p['integration_steps'], 1):.3f}",
                 f"{p['wall_seconds'] / p['strain']:.4g}", f"{p['hours_110']:.3g} h"]
                for p in block["points"]]
        lines += table(["scheme", "threads", "force evaluations / t0", "fewer than Heun",
                        "mean step [t0]", "rejected / step", "wall s per strain",
                        "strain 110"], rows)
        lines += ["", threads_line(block["points"]), ""]
    return "\n".join(lines)


def main():
    ap = parser(__doc__)
    ap.add_argument("--from-070", required=True, help="steady state at 1e-6, phi = 0.70")
    ap.add_argument("--from-078", required=True, help="state at phi = 0.78 (1e-4 run's end)")
    ap.add_argument("--strain-070", type=float, default=1.0)
    ap.add_argument("--strain-078", type=float, default=0.02)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--work", required=True, help="directory for the runs (outside the repo)")
    ap.add_argument("--collect", action="store_true",
                    help="only rewrite the .md from the stored .json")
    args = ap.parse_args()
    if args.collect:
        from common import load_result
        result = load_result("slow_rate_point", args.out)
        write_result("slow_rate_point", result, markdown(result), out=args.out)
        return
    os.makedirs(args.work, exist_ok=True)
    states = {0.7: (args.from_070, args.strain_070,
                    ("From a checkpoint of the steady state at gamma_dot = 1e-6 (past its "
                    "transient).")),
              0.78: (args.from_078, args.strain_078,
                     ("From the end of the gamma_dot = 1e-4 run: the window is the start of the "
                     "relaxation toward 1e-6, so its figures estimate the steady state's."))}
    result = {"machine": machine(), "threads": args.threads, "phis": {}}
    for phi, (source, strain, note) in states.items():
        points = []
        for threads in args.threads:
            for name, scheme in SCHEMES:
                if phi == 0.78 and threads > 1 and name.startswith("rkc"):
                    continue   # hours of rkc above jamming: one thread says enough
                r = timed_run(args.work, phi, strain, threads, name, scheme, source)
                points.append(point(r, strain, threads, name))
                print(points[-1]["scheme"], threads, f"{points[-1]['hours_110']:.3g} h",
                      flush=True)
        result["phis"][str(phi)] = {"state": note, "points": points}
    write_result("slow_rate_point", result, markdown(result), out=args.out)


if __name__ == "__main__":
    main()
