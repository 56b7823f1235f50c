"""The cost of one paper point at gamma_dot = 1e-6: wall time for strain 110 on this machine.

One N = 512 beta = 0.5 cross point at the paper's slowest rate, each scheme timed from the same
state with `sheargear run NEW.yaml --from STATE.h5` (what a user runs), over a short stretch of
strain, on 1 and on 2 threads; the wall time of strain 110 is extrapolated from it (the run's
own wall_seconds, start-up and compilation excluded) and said to be so. The schemes: the
default (adaptive, its stability bound and tol), the same with its steps limited by the measured
spectral radius (stability: measured), rkc at tol 0.003 D under the max, p99 and rms
norms, and rkc with damping 5 at its default tol 0.03 D (what their accuracy is:
rkc_vs_default.py and coupled_bias.py for the max norm; for p99 and rms the norm_* study
sweeps (results/studies/README.md); this script measures cost only).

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
from common import load_result, machine, machine_line, parser, table, write_result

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


FULL_OBSERVABLES = (("p_over_gamma_dot", "p/γ̇", 4), ("Z", "Z", 4), ("mu", "μ", 3),
                    ("rotation_net", "−⟨θ̇⟩/γ̇ (net)", 3), ("S2", "S₂", 3))


def scheme_text(cfg):
    """A run config's scheme in the words of the tables above."""
    text = cfg.integrator
    if cfg.integrator == "rkc" and cfg.rkc_damping is not None:
        text += f", damping {cfg.rkc_damping:g}"
    if cfg.integrator in ("adaptive", "rkc"):
        text += f", tol {cfg.tol:g} D, {cfg.error_norm or 'max'} norm"
    if cfg.stability == "measured":
        text += ", stability measured"
    return text


def full_run(path):
    """A whole run's cost and steady state, from its file's config and its summary CSV."""
    from sheargear.runs.reader import RunFile
    cfg = RunFile(path).config
    with open(str(path) + ".summary.csv") as f:
        row = list(csv.DictReader(f))[-1]
    if abs(float(row["strain"]) - cfg.strain) > 1e-9 or cfg.gamma_dot != GAMMA_DOT:
        raise SystemExit(f"{path}: not a finished run at gamma_dot = {GAMMA_DOT:g} "
                         f"(strain {row['strain']} of {cfg.strain:g})")
    return whole_run(os.path.basename(str(path)), cfg, row)


def whole_run(name, cfg, row):
    """The table row of a finished run: its config (attributes) and its summary row (strings)."""
    keys = ("integration_steps", "force_evaluations", "rejected_steps", "wall_seconds")
    r = {k: float(row[k]) for k in keys}
    for k, _, _ in FULL_OBSERVABLES:
        r[k], r[k + "_err"] = float(row[k]), float(row[k + "_err"])
    t0 = cfg.strain / cfg.gamma_dot
    return {"file": name, "phi": cfg.phi, "N": cfg.N,
            "scheme": scheme_text(cfg), "threads": cfg.threads, "strain": cfg.strain,
            "transient": cfg.transient, **r,
            "evals_per_t0": r["force_evaluations"] / t0,
            "mean_step": t0 / r["integration_steps"], "hours": r["wall_seconds"] / 3600.0}


def full_lines(runs):
    lines = ["## Whole runs", "",
             ("Each run from its random start to its last strain, on the threads given (0: all "
              "cores), as `sheargear sweep` ran it; wall time the run's own (compilation and "
              "start-up excluded, summed over resumes). Observables over the steady state "
              "(after the transient), ± block errors."), "",
             ("Regenerate: `python benchmarks/studies/slow_rate_point.py --full RUN.h5`, the "
              "run of configs/sweeps/studies/rkc_damping_1e-6_cross_beta0.5.yaml."), ""]
    rows = [[f"{r['phi']:g}", r["scheme"], r["threads"], f"{r['strain']:g} ({r['transient']:g})",
             f"{r['evals_per_t0']:.3g}", f"{HEUN_PER_T0 / r['evals_per_t0']:.3g}x",
             f"{r['mean_step']:.3g}",
             f"{r['rejected_steps'] / max(r['integration_steps'], 1):.3f}",
             f"{r['hours']:.3g} h"]
            + [f"{r[k]:.{d}g} ± {r[k + '_err']:.2g}" for k, _, d in FULL_OBSERVABLES]
            for r in runs]
    lines += table(["φ", "scheme", "threads", "strain (transient)", "force evaluations / t0",
                    "fewer than Heun", "mean step [t0]", "rejected / step", "wall"]
                   + [label for _, label, _ in FULL_OBSERVABLES], rows)
    return lines + [""]


def markdown(result):
    m = result["machine"]
    lines = ["# One paper point at gamma_dot = 1e-6: the cost of strain 110", "",
             machine_line(m), "",
             ("N = 512 beta = 0.5 crosses at gamma_dot = 1e-6. Each scheme timed from the same "
             "state over the strain given, its wall time (the run's own, without start-up and "
             "compilation) extrapolated to strain 110. Force evaluations per t0: the paper's "
             f"Heun {HEUN_PER_T0:g}. Cost only: the accuracy of each scheme is measured by "
             "rkc_vs_default.py and coupled_bias.py (at 1e-6: coupled_bias_1e-6) for the max "
             "norm; for p99 and rms the norm_* study sweeps (results/studies/README.md)."), "",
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
    if result.get("full"):
        lines += full_lines(result["full"])
    return "\n".join(lines)


def main():
    ap = parser(__doc__)
    ap.add_argument("--from-070", help="steady state at 1e-6, phi = 0.70")
    ap.add_argument("--from-078", help="state at phi = 0.78 (1e-4 run's end)")
    ap.add_argument("--strain-070", type=float, default=1.0)
    ap.add_argument("--strain-078", type=float, default=0.02)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--work", help="directory for the runs (outside the repo)")
    ap.add_argument("--full", nargs="+", metavar="RUN.h5",
                    help="finished whole runs at 1e-6 to report (their .summary.csv beside)")
    ap.add_argument("--collect", action="store_true",
                    help="only rewrite the .md from the stored .json")
    args = ap.parse_args()
    if args.collect or (args.full and not args.from_070):
        result = load_result("slow_rate_point", args.out)
        if result is None:
            ap.error(f"no stored result in {args.out}: time the schemes first (--from-070 ...)")
        if args.full:
            result["full"] = [full_run(p) for p in args.full]
        write_result("slow_rate_point", result, markdown(result), out=args.out)
        return
    if not (args.from_070 and args.from_078 and args.work):
        ap.error("--from-070, --from-078 and --work are needed to time the schemes")
    os.makedirs(args.work, exist_ok=True)
    states = {0.7: (args.from_070, args.strain_070,
                    ("From a checkpoint of the steady state at gamma_dot = 1e-6 (past its "
                    "transient).")),
              0.78: (args.from_078, args.strain_078,
                     ("From the end of the gamma_dot = 1e-4 run: the window is the start of the "
                     "relaxation toward 1e-6, so its figures estimate the steady state's."))}
    result = {"machine": machine(), "threads": args.threads, "phis": {}}
    if args.full:
        result["full"] = [full_run(p) for p in args.full]
    else:
        # the whole runs stay until --full replaces them
        kept = (load_result("slow_rate_point", args.out) or {}).get("full")
        if kept:
            result["full"] = kept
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
