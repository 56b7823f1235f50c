"""Work-precision study: trajectory and steady-state errors against force evaluations and wall
time, for Euler, Heun at fixed dt and the adaptive embedded Heun-Euler scheme.

    python benchmarks/studies/speed_vs_error.py           # every setting, strain-6 ramps
    python benchmarks/studies/speed_vs_error.py --quick   # fewer settings, shorter ramps
    python benchmarks/studies/speed_vs_error.py --quick --strain 2 --gamma-dot 1e-4 1e-5
                                    # the stored results (about 10 min per scene at 1e-4,
                                    # 50 at 1e-5); --reuse adds settings to stored scenes

Two error measures, both from the same sheared dense starting state of each scene:
1. trajectory: positions and angles after a fixed strain, against Heun dt = 0.001 (max and rms
   displacement [D] and angle [rad] errors);
2. steady state: p/gamma_dot, Z, -<theta_dot>/gamma_dot, S2 (S4 for 4-fold shapes) over a
   strain ramp, with block-averaging error bars, against the paper's Heun dt = 0.02, and
   whether every observable agrees within the combined error (|a - b| <= 2 sqrt(ea^2 + eb^2)).
Writes benchmarks/results/speed_vs_error.json and .md, and speed_vs_error.png when matplotlib
is there. Force evaluations are counted by the engine (Simulation.force_evaluations).
"""

import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # common
from common import at_rate, machine, machine_line, parser, prepared, sci, table  # noqa: E402
from sheargear.analysis.observables import sample  # noqa: E402
from sheargear.analysis.statistics import block_average, jackknife_blocks  # noqa: E402
from sheargear.kernels import layout  # noqa: E402
from sheargear.model import shapes  # noqa: E402
from sheargear.model.limits import stability_bound  # noqa: E402
from sheargear.model.simulation import Simulation, Unstable  # noqa: E402
from sheargear.model.system import Species, System  # noqa: E402

SCENES = {
    "cross0.5_phi0.65": (lambda: shapes.cross(4.0, beta=0.5), (Species(),), 0.65),
    "cross0.5_phi0.78": (lambda: shapes.cross(4.0, beta=0.5), (Species(),), 0.78),
    "rods4_phi0.85": (lambda: shapes.rod(4.0), (Species(1.0, 0.5), Species(1.4, 0.5)), 0.85),
}


def settings(quick):
    fixed = [("euler", 0.02), ("heun", 0.02), ("heun", 0.05), ("heun", 0.1), ("heun", 0.2)]
    if not quick:
        fixed = [("euler", 0.01)] + fixed[:1] + [("heun", 0.01)] + fixed[1:] + [("heun", 0.3)]
    tols = [1e-2, 3e-2] if quick else [1e-3, 3e-3, 1e-2, 3e-2]
    # dt_max: the scene's linear stability bound (what the config allows, and the default),
    # and 0.5 beyond it, to show what the bound costs
    # the max norm at both tolerances and both largest steps (the default: max, tol 0.03, the
    # bound), and the rms norm at both tolerances
    return [dict(integrator=i, dt=dt) for i, dt in fixed] + [
        dict(integrator="adaptive", dt=dtmax, tol=tol, norm="max") for tol in tols
        for dtmax in ("bound", 0.5)] + [
        dict(integrator="adaptive", dt="bound", tol=tol, norm="rms") for tol in (1e-2, 3e-2)]


def trajectory_only():
    """Settings cheap enough for the trajectory error only: the small and the large fixed steps
    (0.5 is beyond every scene's stability bound: it shows the bound) and tight tolerances."""
    return ([dict(integrator=i, dt=dt) for i in ("euler", "heun") for dt in (0.005, 0.01)] +
            [dict(integrator="heun", dt=0.5)] +
            [dict(integrator="adaptive", dt="bound", tol=tol, norm="max") for tol in (1e-3, 3e-3)])


def label(s):
    if s["integrator"] == "adaptive":
        # a setting without a norm is the max norm
        return f"adaptive {s.get('norm', 'max')} tol={s['tol']:g} dt<={s['dt']}"
    return f"{s['integrator']} dt={s['dt']:g}"


def resolve(setups, system):
    """Setups with dt_max = "bound" replaced by the scene's stability bound."""
    bound = stability_bound(system.shape, system.mixture, "adaptive")
    return [dict(s, dt=round(bound, 4)) if s["dt"] == "bound" else s for s in setups]


def prepared_state(scene, N, gamma_dot, seed=1):
    make, mixture, phi = SCENES[scene]
    system = System(make(), mixture, N=N, phi=phi)
    pos = prepared(system, seed=seed)  # strain 1 at a fast rate
    sim = at_rate(system, pos, gamma_dot, int(round(0.2 / (gamma_dot * 0.02))))  # 0.2 at the rate
    return system, sim.pos.copy()


def make_sim(system, pos, gamma_dot, s):
    kw = dict(tol=s["tol"], error_norm=s.get("norm", "max")) if s["integrator"] == "adaptive" \
        else {}
    return Simulation(system, gamma_dot=gamma_dot, dt=s["dt"], integrator=s["integrator"],
                      pos=pos, **kw)


def advance_strain(sim, strain):
    sim.run(int(round(strain / (sim.gamma_dot * sim.dt))))


def trajectory_errors(system, pos, gamma_dot, strain, setups):
    ref = make_sim(system, pos, gamma_dot, dict(integrator="heun", dt=0.001))
    advance_strain(ref, strain)
    L = system.L
    out = []
    for s in setups:
        sim = make_sim(system, pos, gamma_dot, s)
        t = time.perf_counter()
        try:
            advance_strain(sim, strain)
        except Unstable:
            out.append(dict(setting=label(s), **s, unstable=True))
            continue
        wall = time.perf_counter() - t
        d = sim.pos[:, :2] - ref.pos[:, :2]
        d -= L * np.round(d / L)  # the same particle may sit at opposite edges
        dr = np.hypot(d[:, 0], d[:, 1])
        dth = np.angle(np.exp(1j * (sim.pos[:, 2] - ref.pos[:, 2])))
        out.append(dict(setting=label(s), **s, force_evals=sim.force_evaluations, wall=wall,
                        max_dr=float(dr.max()), rms_dr=float(np.sqrt((dr**2).mean())),
                        max_dtheta=float(np.abs(dth).max()),
                        rms_dtheta=float(np.sqrt((dth**2).mean()))))
    return out


def steady_observables(system, pos, gamma_dot, strain, every, s, fourfold):
    sim = make_sim(system, pos, gamma_dot, s)
    n = int(round(strain / every))
    steps = int(round(every / (gamma_dot * sim.dt)))
    rows = []
    t = time.perf_counter()
    try:
        for _ in range(n):
            sim.run(steps)
            rows.append(sample(sim))
    except Unstable:
        return dict(setting=label(s), **s, unstable=True, force_evals=sim.force_evaluations,
                    agrees_with_reference=False)
    wall = time.perf_counter() - t
    x = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    m = 4 if fourfold else 2
    res = {}
    for name, series in (("p_over_gamma_dot", x["pressure"] / gamma_dot), ("Z", x["Z"]),
                         ("rotation", -x["theta_dot"])):
        b = block_average(series)
        res[name] = (b.mean, b.stderr)
    jk = jackknife_blocks(lambda c, s_: np.hypot(c, s_), x[f"cos{m}"], x[f"sin{m}"])
    res[f"S{m}"] = (float(jk.value), float(jk.stderr))
    return dict(setting=label(s), **s, force_evals=sim.force_evaluations, wall=wall,
                observables=res)


def main():
    ap = parser(__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer settings, shorter ramps")
    ap.add_argument("--N", type=int, default=256)
    ap.add_argument("--gamma-dot", type=float, nargs="+", default=[1e-4])
    ap.add_argument("--strain", type=float, default=None, help="steady-state ramp per setting")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES))
    ap.add_argument("--plot-only", action="store_true",
                    help="remake the table and plot from the stored results")
    ap.add_argument("--reuse", action="store_true",
                    help="keep stored steady-state rows of this scene and rate, run only the "
                         "settings they lack (trajectory rows are always rerun: they need one "
                         "starting state)")
    args = ap.parse_args()
    if args.plot_only:
        with open(os.path.join(args.out, "speed_vs_error.json")) as fh:
            report = json.load(fh)
        for sc in report["scenes"].values():
            for r in sc["trajectory"] + sc["steady"]:
                r["setting"] = label(r)
        write_markdown(report, args.out)
        plot(report, args.out)
        return
    strain = args.strain or (1.0 if args.quick else 6.0)
    report = dict(machine=machine(), N=args.N, strain=strain, scenes={})
    stored = {}
    if args.reuse:
        try:
            with open(os.path.join(args.out, "speed_vs_error.json")) as fh:
                old = json.load(fh)
            if old.get("N") == args.N and old.get("strain") == strain:
                stored = old["scenes"]
        except (OSError, ValueError):
            pass
    for scene in args.scenes:
        for gd in args.gamma_dot:
            t0 = time.perf_counter()
            system, pos = prepared_state(scene, args.N, gd)
            setups = resolve(settings(args.quick), system)
            fourfold = system.shape.C < 1e-9
            extra = [s for s in resolve(trajectory_only(), system)
                     if label(s) not in {label(t) for t in setups}]
            traj = sorted(trajectory_errors(system, pos, gd, 0.002 if args.quick else 0.005,
                                            [s for s in setups if s["dt"] <= 0.5] + extra),
                          key=lambda r: (r["integrator"], r.get("norm", ""), r["dt"],
                                         -r.get("tol", 0.0)))
            key = f"{scene}_gd{gd:g}"
            kept = {label(r): dict(r, setting=label(r))
                    for r in stored.get(key, {}).get("steady", [])}
            steady = [kept.get(label(s)) or
                      steady_observables(system, pos, gd, strain, 0.01, s, fourfold)
                      for s in setups]
            ref = next(r for r in steady if r["setting"] == "heun dt=0.02")
            for r in steady:
                if r.get("unstable"):
                    r["force_eval_ratio"] = float("nan")
                    continue
                ok = True
                for k, (v, e) in r["observables"].items():
                    rv, re_ = ref["observables"][k]
                    ok &= abs(v - rv) <= 2 * np.hypot(e, re_)
                r["agrees_with_reference"] = bool(ok)
                r["force_eval_ratio"] = ref["force_evals"] / r["force_evals"]
            report["scenes"][key] = dict(trajectory=traj, steady=steady,
                                         seconds=time.perf_counter() - t0)
            best = max((r for r in steady if r.get("agrees_with_reference")),
                       key=lambda r: r["force_eval_ratio"])
            print(f"{key}: fastest setting within error bars of Heun dt=0.02: "
                  f"{best['setting']} ({best['force_eval_ratio']:.1f}x fewer force evaluations)",
                  flush=True)
            save(report, args.out)  # after every scene: a stopped study keeps what it has
    plot(report, args.out)


def save(report, out):
    """Write the report to out, keeping scenes of earlier invocations that this one did not
    rerun."""
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "speed_vs_error.json")
    try:
        with open(path) as fh:
            old = json.load(fh)
    except (OSError, ValueError):
        old = None
    if old and old.get("N") == report["N"] and old.get("strain") == report["strain"]:
        report["scenes"] = {**{k: v for k, v in old["scenes"].items()
                               if k not in report["scenes"]}, **report["scenes"]}
    with open(path, "w") as fh:
        json.dump(report, fh, indent=1)
    write_markdown(report, out)


def write_markdown(report, out):
    with open(os.path.join(out, "speed_vs_error.md"), "w") as fh:
        fh.write(markdown(report))


def header(report):
    keys = scene_keys(report)
    return [machine_line(report["machine"]) + f" N = {report['N']}; steady-state ramp: strain "
            f"{report['strain']:g} per setting, from one sheared state per scene (strain 1 at "
            "gamma_dot = 1e-2, then 0.2 at the study's rate).", "",
            f"Regenerate: `python benchmarks/studies/speed_vs_error.py --quick --N {report['N']} "
            f"--strain {report['strain']:g} --gamma-dot "
            + " ".join(sci(g) for g in sorted({gd for _, gd in keys}, reverse=True))
            + " --scenes " + " ".join(sorted({sc for sc, _ in keys})) + "`.", ""]


def markdown(report):
    """Every table of the study: per scene, trajectory errors and steady-state observables."""
    lines = ["# Work-precision study", ""] + header(report)
    for key, sc in report["scenes"].items():
        lines += [f"## {key}", ""]
        lines += table(["setting", "force evals", "wall [s]", "max dr [D]", "rms dr [D]",
                        "max dtheta"],
                       [[r["setting"], "unstable", "", "", "", ""] if r.get("unstable") else
                        [r["setting"], r["force_evals"], f"{r['wall']:.2f}", f"{r['max_dr']:.2e}",
                         f"{r['rms_dr']:.2e}", f"{r['max_dtheta']:.2e}"]
                        for r in sc["trajectory"]])
        names = list(next(r for r in sc["steady"] if "observables" in r)["observables"])
        rows = []
        for r in sc["steady"]:
            if r.get("unstable"):
                rows.append([r["setting"], "unstable"] + [""] * (len(names) + 2))
                continue
            rows.append([r["setting"], r["force_evals"], f"{r['force_eval_ratio']:.1f}"]
                        + [f"{v:.4g} ± {e:.2g}" for v, e in r["observables"].values()]
                        + ["yes" if r["agrees_with_reference"] else "NO"])
        lines += [""] + table(["setting", "force evals", "x fewer than Heun 0.02"] + names
                              + ["within errors"], rows) + [""]
    return "\n".join(lines)


def scene_keys(report):
    """[(scene, gamma_dot)] of the stored scenes, in the order of their keys."""
    return [(k.rsplit("_gd", 1)[0], float(k.rsplit("_gd", 1)[1])) for k in report["scenes"]]


def family_label(r):
    """A setting's label with an adaptive dt_max at the scene's bound written "bound"."""
    if r["integrator"] != "adaptive":
        return label(r)
    dt = "0.5" if r["dt"] == 0.5 else "bound"
    default = (r.get("norm", "max") == layout.DEFAULT_NORM and r["tol"] == layout.DEFAULT_TOL
               and dt == "bound")
    return (f"adaptive {r.get('norm', 'max')} tol={r['tol']:g} dt<={dt}"
            + (" (default)" if default else ""))


def summary(report):
    """One table: force evaluations saved against Heun dt = 0.02 per setting and scene, and
    whether every observable agreed; the settings that agreed everywhere."""
    keys = sorted(report["scenes"], key=lambda k: (-float(k.rsplit("_gd", 1)[1]), k))
    cells, agreed = {}, {}
    for k in keys:
        for r in report["scenes"][k]["steady"]:
            name = family_label(r)
            if name == "heun dt=0.02":
                continue
            ok = bool(r.get("agrees_with_reference"))
            cells.setdefault(name, {})[k] = ("unstable" if r.get("unstable") else
                                             f"{r['force_eval_ratio']:.1f}x "
                                             + ("agrees" if ok else "**no**"))
            agreed.setdefault(name, []).append(ok)
    lines = ["# Work-precision: force evaluations saved against the paper's Heun dt = 0.02",
             ""] + header(report) + [
             "Agrees: every observable (p/gamma_dot, Z, -<theta_dot>/gamma_dot, S2) within two "
             "combined block-averaging standard errors of Heun dt = 0.02. One strain ramp per "
             "scene: near jamming its error bars are too small (the correlation strain is of "
             "order 1), so a single disagreement is as likely noise as bias. Every table: "
             "benchmarks/results/speed_vs_error.md; plot: speed_vs_error.png beside it.", ""]
    lines += table(["setting"] + [f"{sc}, gamma_dot = {sci(gd)}" for sc, gd in
                                  (scene_keys({"scenes": dict.fromkeys(keys)}))],
                   [[name] + [row.get(k, "-") for k in keys] for name, row in cells.items()])
    everywhere = [n for n, oks in agreed.items() if all(oks) and len(oks) == len(keys)]
    lines += ["", "Agreed on every scene: " + (", ".join(everywhere) or "none") + " (at these "
              "error bars; the coupled checks, \"Each scheme's bias\" and the sections after it, "
              "resolve a 1 % bias)."]
    return "\n".join(lines) + "\n"


def deviation(r, ref):
    """Largest |observable - reference| over the combined standard error, across observables."""
    return max(abs(v - ref["observables"][k][0]) / np.hypot(e, ref["observables"][k][1])
               for k, (v, e) in r["observables"].items())


def plot(report, out):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no plot (pip install matplotlib)")
        return
    keys = list(report["scenes"])
    fig, axes = plt.subplots(3, len(keys), figsize=(4.2 * len(keys), 10), squeeze=False)
    families = (("euler", "s"), ("heun", "o"), ("adaptive max, dt <= bound", "^"),
                ("adaptive max, dt <= 0.5", "v"), ("adaptive rms, dt <= bound", "D"))

    def family(r):
        if r["integrator"] != "adaptive":
            return r["integrator"]
        norm = r.get("norm", "max")
        return f"adaptive {norm}, dt <= " + ("0.5" if r["dt"] == 0.5 else "bound")

    for c, key in enumerate(keys):
        sc = report["scenes"][key]
        ref = next(r for r in sc["steady"] if r["setting"] == "heun dt=0.02")
        for fam, mk in families:
            rs = sorted((r for r in sc["trajectory"] if family(r) == fam and not r.get("unstable")),
                        key=lambda r: r["force_evals"])
            for row, xk in ((0, "force_evals"), (1, "wall")):
                if rs:
                    axes[row, c].loglog([r[xk] for r in rs],
                                        [max(r["max_dr"], 1e-16) for r in rs], mk + "-",
                                        label=fam)
            ss = sorted((r for r in sc["steady"] if family(r) == fam and "observables" in r),
                        key=lambda r: r["force_evals"])
            if ss:
                axes[2, c].semilogx([r["force_evals"] for r in ss], [deviation(r, ref) for r in ss],
                                    mk + "-", label=fam)
        axes[0, c].set_xlabel("force evaluations (trajectory)")
        axes[1, c].set_xlabel("wall time [s] (trajectory)")
        for row in (0, 1):
            axes[row, c].set_ylabel("max displacement error [D]")
        axes[2, c].axhline(2.0, color="k", lw=0.8, ls="--")
        axes[2, c].set_xlabel("force evaluations (steady state)")
        axes[2, c].set_ylabel("max |obs - Heun 0.02| / combined error")
        axes[0, c].set_title(key)
        axes[0, c].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "speed_vs_error.png"), dpi=60)


if __name__ == "__main__":
    main()
