"""Each scheme's bias against the paper's Heun dt = 0.02, from the same steady states (coupled).

A steady-state comparison of two schemes needs error bars below the bias it looks for: at
N = 512 and gamma_dot = 1e-5 a 1 % bias in Z takes many seeds x strain 30 of each scheme. The
coupled test sees a bias for a small fraction of that: from K states of one steady state (the
snapshots of a run, one strain apart, so independent), every scheme advances the same span T
[t0] from the same positions, and the observables at the end (or over the span, the net
rotation) are compared with those of the reference scheme from the same state, state by
state. The paired differences share the state's own fluctuation, which cancels; their mean over
the K states is the bias the scheme builds up over T, and its error is their spread / sqrt(K).
A bias of the steady state cannot be smaller than the one that builds up from it; it can be
larger (what a scheme loses per span may accumulate), so a scheme that passes here still needs
its steady state checked, and one that fails here fails there.

Observables per state: Z (contacts per particle, side-to-side ones counted twice, Eq. (16)),
p/gamma_dot and mu = sigma_xy/p at the end of the span, S2 (the nematic order of the
orientations at the end), and the net rotation -(Theta(T) - Theta(0))/(gamma_dot T) averaged
over the particles. Force evaluations per t0 are each scheme's own count (the reference: 100).

Inputs: run files with snapshots (the reproduction's sweeps write
one per strain: configs/sweeps/reproduction/*.yaml), given as --run PHI=PATH; the last K
snapshots of each are the states. Schemes are specs `integrator[:key=value...]` with keys dt
[t0], tol [D], norm (max, rms, pQ), damping (rkc's eps) and stability (adaptive's: bound or
measured); `heun:dt=0.02` is the reference.
Every (run, state, scheme) is cached as a small JSON file under --work, so a stopped study
resumes where it was. One thread. Writes benchmarks/results/NAME.json and .md (--name):
coupled_bias, the beta = 0.5 crosses at gamma_dot = 1e-5 over every scheme (the command below);
coupled_bias_shapes, the default and the measured stability limit on the other shapes' runs at
1e-5 (beta = 1 crosses at phi = 0.645, staples at 0.52); coupled_bias_beta0.25, the same on
beta = 0.25 crosses at the paper's phi_J (0.78); coupled_bias_rods, rods at the paper's phi_J
(0.9, the states of the default scheme's run: configs/sweeps/reproduction/rods_1e-5.yaml
without its `dt`, run into RUNS/rods_1e-5_default) with the default, the measured limit, a
smaller largest step, a tighter tolerance, fixed-step Heun at dt = 0.1 and rkc (--schemes
heun:dt=0.02,adaptive,adaptive:stability=measured,adaptive:dt=0.133,adaptive:tol=0.003,
heun:dt=0.1,rkc,rkc:tol=0.01); coupled_bias_rods_1e-4, the same rods at 1e-4 (the point
phi = 0.9 of configs/sweeps/reproduction/rods_1e-4.yaml, --span 300, strain 0.03 as at 1e-5;
--schemes heun:dt=0.02,adaptive,adaptive:dt=0.133); coupled_bias_rods_0.7, the rods below their
jamming (phi = 0.7, the point of configs/sweeps/reproduction/rods_1e-5.yaml run to strain 10,
its 6 states past the transient: --states 6; --schemes heun:dt=0.02,adaptive,
adaptive:stability=measured,adaptive:dt=0.133,rkc:damping=5:tol=0.01,rkc:tol=0.01);
coupled_bias_staples, staples at phi = 0.6 (the point of
configs/sweeps/reproduction/staples_1e-5.yaml; --schemes heun:dt=0.02,adaptive,adaptive:dt=0.37);
coupled_bias_disks, bidisperse disks
at their jamming (phi = 0.84, the states of configs/sweeps/studies/coupled_disks_1e-5.yaml;
--schemes heun:dt=0.02,adaptive,adaptive:stability=measured,rkc,rkc:damping=5);
coupled_bias_1e-6, the beta = 0.5 crosses at 1e-6 (phi = 0.70, the states of
configs/sweeps/studies/rkc_1e-6_cross_beta0.5.yaml, --span 30000, strain 0.03 as at 1e-5).

    python benchmarks/studies/coupled_bias.py --work DIR \\
        --run 0.55=RUNS/cross_beta0.5_1e-5/phi=0.55.h5 --run 0.7=... --run 0.78=...
"""

import os
import sys
import time

if __name__ == "__main__":   # one thread as a script; imported (the report) it changes nothing
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # common
from common import cached, machine, parser, table, write_result

REFERENCE = "heun:dt=0.02"
SCHEMES = [REFERENCE, "adaptive", "adaptive:dt=0.5", "adaptive:dt=0.66",
           "rkc", "rkc:tol=0.01", "rkc:tol=0.003", "rkc:dt=10", "rkc:dt=3", "rkc:dt=1",
           "rkc:norm=rms:tol=0.003", "rkc:norm=p99:tol=0.01",
           "rkc:damping=1", "rkc:damping=5", "rkc:damping=10"]
OBSERVABLES = (("Z", "Z"), ("p_over_gamma_dot", "p/γ̇"), ("mu", "μ"), ("S2", "S₂"),
               ("rotation_net", "−⟨θ̇⟩/γ̇ (net)"))
# The accuracy targets: a relative bias of p/gamma_dot, Z and mu, an absolute one of S2 and the
# rotation; a scheme meets them where |bias| + 2 errors is below, fails where |bias| - 2 errors
# is above, and is unresolved between.
TARGETS = {"Z": ("relative", 0.01), "p_over_gamma_dot": ("relative", 0.01),
           "mu": ("relative", 0.01), "S2": ("absolute", 0.01), "rotation_net": ("absolute", 0.01)}
SPAN = 3000.0      # [t0]: strain 0.03 at 1e-5
TITLE = "Each scheme's bias against the paper's Heun, from the same steady states"
STATES = 16


def parse_scheme(spec):
    """(integrator, {dt, tol, norm, damping}) from `integrator[:key=value...]`."""
    name, *rest = spec.split(":")
    kw = {}
    for item in rest:
        key, _, value = item.partition("=")
        if key not in ("dt", "tol", "norm", "damping", "stability"):
            raise SystemExit(f"scheme {spec!r}: unknown key {key!r} "
                             "(dt, tol, norm, damping, stability)")
        kw[key] = value if key in ("norm", "stability") else float(value)
    return name, kw


def simulation(system, gamma_dot, spec, pos, t):
    """The scheme of spec at state pos, time t [t0], on its own exact clock."""
    from sheargear.config.clock import clock_quantum
    from sheargear.kernels.layout import TICKED
    from sheargear.model.limits import MEASURED_DT, stability_bound
    from sheargear.model.simulation import Simulation
    name, kw = parse_scheme(spec)
    extra = {}
    if "damping" in kw:
        extra["rkc_damping"] = kw["damping"]
    if "stability" in kw:
        extra["stability"] = kw["stability"]
    dt = kw.get("dt")
    if dt is None:
        dt = (stability_bound(system.shape, system.mixture, name, rkc_damping=kw.get("damping"))
              if name in TICKED else 0.02)
        if kw.get("stability") == "measured":
            dt *= MEASURED_DT
    tick = float(clock_quantum(gamma_dot, dt, name)) / gamma_dot
    step = round(t / tick)
    if abs(step * tick - t) > 1e-6 * tick * max(1, step):
        raise SystemExit(f"{spec}: t = {t} is not a whole number of its steps")
    sim = Simulation(system, gamma_dot=gamma_dot, dt=dt, integrator=name, pos=pos, step=step,
                     tol=kw.get("tol"), error_norm=kw.get("norm"),
                     tick=tick if name in TICKED else None, **extra)
    return sim, tick


def observe(sim, gamma_dot):
    m = sim.measure()
    P, p = m["stress"], m["pressure"]
    th = sim.pos[:, 2]
    return {"Z": m["Z"], "p_over_gamma_dot": p / gamma_dot, "mu": -0.5 * (P[0, 1] + P[1, 0]) / p,
            "S2": float(np.hypot(np.mean(np.cos(2 * th)), np.mean(np.sin(2 * th))))}


def one(run_path, frame, spec, span, work):
    """The scheme's observables after span from snapshot `frame` of the run (cached)."""
    key = os.path.join(work, os.path.basename(os.path.dirname(run_path)),
                       f"{os.path.basename(run_path)}_{frame}_{spec.replace(':', '_')}_"
                       f"{span:g}.json")
    return cached(key, lambda: advance(run_path, frame, spec, span))


def advance(run_path, frame, spec, span):
    """The scheme's observables after span from snapshot `frame` of the run."""
    from sheargear.runs.reader import RunFile
    run = RunFile(run_path)
    cfg, snaps = run.config, run.snapshots
    system, gamma_dot = cfg.system(), cfg.gamma_dot
    pos, t = np.array(snaps.pos[frame]), float(snaps.time[frame])
    sim, tick = simulation(system, gamma_dot, spec, pos, t)
    if abs(sim.box_strain - float(snaps.box_strain[frame])) > 1e-9:
        raise SystemExit(f"{spec}: box strain {sim.box_strain} != the snapshot's "
                         f"{snaps.box_strain[frame]}")
    theta0 = sim.theta_unwrapped.copy()
    tic = time.process_time()
    sim.run(round(span / tick))
    out = observe(sim, gamma_dot)
    out["rotation_net"] = float(-np.mean(sim.theta_unwrapped - theta0) / (gamma_dot * span))
    out["force_evaluations"] = int(sim.force_evaluations)
    out["cpu_seconds"] = time.process_time() - tic
    return out


def study(runs, schemes, span, states, work):
    from sheargear.analysis.summary import shape_label
    from sheargear.runs.reader import RunFile
    result = {"span": span, "states": states, "schemes": schemes, "reference": schemes[0],
              "runs": {}}
    for phi, path in runs:
        run = RunFile(path)
        n = len(run.snapshots)
        cfg = run.config
        frames = list(range(n - states, n))
        rows = {}
        for spec in schemes:
            per = [one(path, k, spec, span, work) for k in frames]
            rows[spec] = per
            print(f"phi {phi} {spec}: {np.mean([r['force_evaluations'] for r in per]) / span:.3g} "
                  "evaluations per t0", flush=True)
        ref = rows[schemes[0]]
        summary = {}
        for spec in schemes:
            per = rows[spec]
            s = {"evaluations_per_t0": float(np.mean([r["force_evaluations"] for r in per]) / span),
                 "cpu_seconds": float(np.sum([r["cpu_seconds"] for r in per]))}
            for obs, _ in OBSERVABLES:
                d = np.array([a[obs] - b[obs] for a, b in zip(per, ref)])
                s[obs] = [float(np.mean([a[obs] for a in per])), float(d.mean()),
                          float(d.std(ddof=1) / np.sqrt(len(d)))]
            summary[spec] = s
        keys = cfg.to_dict()
        result["runs"][phi] = {"path": os.path.basename(path),
                               "shape": shape_label(keys["shape"], keys["mixture"]),
                               "N": cfg.N, "gamma_dot": cfg.gamma_dot, "frames": frames,
                               "summary": summary}
    result["machine"] = machine()
    return result


def verdict(s, ref):
    """'meets', 'fails' or 'unresolved' against TARGETS, over the observables."""
    worst = "meets"
    for obs, (kind, target) in TARGETS.items():
        _, d, e = s[obs]
        scale = abs(ref[obs][0]) if kind == "relative" else 1.0
        if abs(d) - 2 * e > target * scale:
            return "fails"
        if abs(d) + 2 * e > target * scale:
            worst = "unresolved"
    return worst


def markdown(result):
    ref = result["reference"]
    lines = [f"# {result.get('title', TITLE)}", "",
             (f"From {result['states']} states of each steady state (its last snapshots, one "
             f"strain apart) every scheme advances {result['span']:g} t0 from the same "
             f"positions; each cell is the scheme's mean over the states and, in brackets, its "
             f"mean paired difference from `{ref}` (the paper's scheme) ± the standard error of "
             "that difference over the states, and its multiple of that error. Scheme specs: "
             "integrator, then dt [t0] (adaptive, rkc: the largest step; default the stability "
             "bound), tol [D] (default 0.03), norm (default max), damping (rkc's eps, default "
             "2/13), stability (adaptive's: measured limits each step by the spectral radius "
             "measured along the run, with dt 2x the bound by default)."), "",
             ("Regenerate: `python benchmarks/studies/coupled_bias.py --work DIR --run PHI=RUN.h5 "
             "...` (its docstring says which runs)."), ""]
    for phi, r in result["runs"].items():
        lines += [f"## φ = {phi}: {r['shape']}, N = {r['N']}, γ̇ = {r['gamma_dot']:g} "
                  f"({r['path']})", ""]
        heads = ["scheme", "force evaluations per t0", "fewer than Heun", "targets"] + [
            label for _, label in OBSERVABLES]
        ref_cost = r["summary"][ref]["evaluations_per_t0"]
        rows = []
        for spec, s in r["summary"].items():
            cells = [f"`{spec}`", f"{s['evaluations_per_t0']:.3g}",
                     f"{ref_cost / s['evaluations_per_t0']:.3g}×",
                     "-" if spec == ref else verdict(s, r["summary"][ref])]
            for obs, _ in OBSERVABLES:
                mean, d, e = s[obs]
                if spec == ref:
                    cells.append(f"{mean:.4g}")
                else:
                    z = d / e if e > 0 else 0.0
                    cells.append(f"{mean:.4g} ({d:+.2g} ± {e:.2g}, {z:+.1f}σ)")
            rows.append(cells)
        lines += table(heads, rows) + [""]
    lines += [("targets: a bias below 1 % of p/γ̇, Z and μ and below 0.01 of S₂ and the rotation "
              "(the accuracy the slow-rate studies ask of a scheme): *meets* where every |bias| "
              "+ 2 errors is below its target, *fails* where some |bias| − 2 errors is above, "
              "*unresolved* otherwise. Over the span only: a bias that builds up beyond it "
              "(the steady "
              "state) can be larger, never smaller. The orientations turn little over a span "
              "this short (S₂ and the rotation follow the strain, here a few hundredths): "
              "their steady states are compared in rkc_vs_default."), ""]
    return "\n".join(lines) + "\n"


def main():
    ap = parser(__doc__)
    ap.add_argument("--run", action="append", required=True, metavar="PHI=PATH",
                    help="a run file with snapshots and its label (repeat)")
    ap.add_argument("--work", required=True, help="the cache of points (outside the repository)")
    ap.add_argument("--schemes", default=",".join(SCHEMES),
                    help="comma-separated scheme specs, the reference first")
    ap.add_argument("--span", type=float, default=SPAN, help="the span of each coupled run [t0]")
    ap.add_argument("--states", type=int, default=STATES, help="states per run")
    ap.add_argument("--name", default="coupled_bias",
                    help="the result's name (out/NAME.json and .md)")
    ap.add_argument("--title", default=TITLE, help="the result's heading")
    args = ap.parse_args()
    runs = [tuple(r.split("=", 1)) for r in args.run]
    result = study(runs, args.schemes.split(","), args.span, args.states, args.work)
    result["title"] = args.title
    write_result(args.name, result, markdown(result), args.out)


if __name__ == "__main__":
    main()
