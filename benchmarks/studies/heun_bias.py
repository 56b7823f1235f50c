"""The steady-state bias of fixed-step Heun against its step dt: it should scale like dt^2.

A check of the method of the accuracy studies: the bias of a second-order scheme in a
steady-state average is C dt^2 + o(dt^2), so |bias| against dt on log-log axes is a line of
slope 2, and the paper's dt = 0.02 sits (0.02 / dt)^2 below the bias measured at a larger dt.

Scene: N = 64 beta = 0.5 crosses (the accuracy studies' shape) at phi = 0.75, above phi_J,
sheared at gamma_dot = 1e-2, where a strain costs little (5 t0 per 0.05 of strain). The steps
run from 0.02 to the stability bound (dt_max = 0.3324, model.limits.stability_bound) and two
past it, 0.45 and 0.64, where Heun is still stable: the bound assumes Z_MAX stiff contacts at
once, about 3x the spectral radius of sheared states, and inside it the bias stays below the
noise that the budget buys. Per seed:
a random placement sheared for strain `--prep` with Heun dt = 0.02 (common.prepared); from that
one state every dt of `--dt` runs a transient (`--transient`, discarded), then `--blocks`
blocks of `--block-strain` each, with a sample every strain `--every`. Per block: the means of
p/gamma_dot, Z, cos 2 theta and sin 2 theta, and -<theta_dot>/gamma_dot as the net rotation
-(Theta(end) - Theta(start)) / strain span (the summaries' rotation_net); S2 from the seed's
means of cos and sin.

The bias of dt is the mean over seeds of the paired difference (that seed's mean at dt minus
its mean at the reference dt, the first of `--dt`), from the same prepared states (common
random numbers); its error is the spread of the paired differences across the independent
seeds / sqrt(seeds), with the block-averaging error of the same differences beside it as a
check. Fit per observable: bias(dt) = c (dt^p - dt_ref^p) by weighted least squares (1/err^2),
p free (its error from a delete-one-seed jackknife of the whole fit) and p = 2, over every dt
and over dt <= dt_max alone; then the bias at dt = 0.02 against dt -> 0, c 0.02^p, from the
fit. An exponent counts only where the bias at the largest dt is RESOLVED sigma from 0.

Every (dt, seed) point is cached as a small JSON file under --work (outside the repository), so
a stopped study resumes where it was. One thread. Writes benchmarks/results/heun_bias.json,
.md and .png.

    python benchmarks/studies/heun_bias.py --work /work/runs/heun_bias   # ~30 CPU minutes
    python benchmarks/studies/heun_bias.py --work ... --seeds 4 --blocks 4   # a pilot, ~1 min
    python benchmarks/studies/heun_bias.py --work ... --collect-only        # tables, plot only
"""

import json
import os
import sys
import time

if __name__ == "__main__":   # one thread as a script; imported (the report) it changes nothing
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # common
from common import machine, machine_line, parser, prepared, sci, table, write_result

from sheargear.analysis.observables import sample
from sheargear.model import shapes
from sheargear.model.limits import stability_bound
from sheargear.model.simulation import Simulation, Unstable
from sheargear.model.system import Species, System

NAME = "heun_bias"
# up to the stability bound (0.3324 here), and two steps past it, where Heun is still stable
# (the bound assumes Z_MAX stiff contacts at once: about 3x the spectral radius measured in
# sheared states) and its bias grows large enough to be seen
DTS = (0.02, 0.04, 0.08, 0.11, 0.16, 0.22, 0.32, 0.45, 0.64)
# (key, what it is); the block series of each point, S2 formed from cos2 and sin2
OBSERVABLES = (("p_over_gamma_dot", "p/gamma_dot"), ("Z", "Z"),
               ("rotation_net", "-<theta_dot>/gamma_dot (net rotation)"), ("S2", "S2"))
SERIES = ("p_over_gamma_dot", "Z", "cos2", "sin2", "rotation_net")
# the noise the scheme comparisons are built to reach (per setting): 1 % of p/gamma_dot and Z,
# 0.01 of the rotation and of S2
STUDY_NOISE = {"p_over_gamma_dot": ("relative", 0.01), "Z": ("relative", 0.01),
               "rotation_net": ("absolute", 0.01), "S2": ("absolute", 0.01)}
PAPER_DT = 0.02
EXPONENTS = np.arange(0.25, 5.0 + 1e-9, 0.0025)   # the grid the exponent is profiled on
RESOLVED = 3.0   # the bias at the largest dt in sigma from which an exponent means something


# --- the runs --------------------------------------------------------------------------------

def scene(cfg):
    return System(shapes.cross(4.0, beta=0.5), (Species(),), N=cfg["N"], phi=cfg["phi"])


def run_point(system, pos, cfg, dt):
    """One (dt, seed) point from the prepared state pos: block series of SERIES, the clock and
    its cost. A run that goes unstable returns unstable=True."""
    gd = cfg["gamma_dot"]
    sim = Simulation(system, gamma_dot=gd, dt=dt, integrator="heun", pos=pos)
    every = max(1, round(cfg["every"] / (gd * dt)))          # steps between samples
    per_block = max(1, round(cfg["block_strain"] / cfg["every"]))
    t0 = time.process_time()
    blocks = {k: [] for k in SERIES}
    try:
        sim.run(round(cfg["transient"] / (gd * dt)))
        for _ in range(cfg["blocks"]):
            start, theta0 = sim.strain, sample(sim)["theta_unwrapped"]
            rows = []
            for _ in range(per_block):
                sim.run(every)
                rows.append(sample(sim))
            for k in ("cos2", "sin2", "Z"):
                blocks[k].append(float(np.mean([r[k] for r in rows])))
            blocks["p_over_gamma_dot"].append(float(np.mean([r["pressure"] for r in rows]) / gd))
            blocks["rotation_net"].append(-(rows[-1]["theta_unwrapped"] - theta0)
                                          / (sim.strain - start))
    except Unstable as e:
        return {"dt": dt, "unstable": True, "why": str(e), "cpu": time.process_time() - t0}
    return {"dt": dt, "unstable": False, "blocks": blocks, "strain_per_block": sim.strain - start,
            "steps": sim.step_count, "cpu": time.process_time() - t0}


def config_key(cfg):
    """The folder of a configuration's points under --work."""
    return (f"N{cfg['N']}_phi{cfg['phi']:g}_gd{cfg['gamma_dot']:g}_prep{cfg['prep']:g}"
            f"_tr{cfg['transient']:g}_b{cfg['blocks']}x{cfg['block_strain']:g}_ev{cfg['every']:g}")


def point_path(work, cfg, dt, seed):
    return os.path.join(work, config_key(cfg), f"dt{dt:g}_seed{seed}.json")


def load_point(path, cfg):
    try:
        with open(path) as fh:
            point = json.load(fh)
    except (OSError, ValueError):
        return None
    return point if point.get("config") == cfg else None


def store_point(path, point):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(point, fh)
    os.replace(tmp, path)   # a point is on disk whole or not at all


def run_all(cfg, work, seeds, dts):
    """Every missing (dt, seed) point, seed by seed (so that a stopped study has whole seeds)."""
    system = scene(cfg)
    gd = cfg["gamma_dot"]
    for seed in seeds:
        todo = [dt for dt in dts if load_point(point_path(work, cfg, dt, seed), cfg) is None]
        if not todo:
            continue
        t0 = time.process_time()
        pos = prepared(system, gamma_dot=gd, steps=round(cfg["prep"] / (gd * PAPER_DT)),
                       seed=seed)
        prep_cpu = time.process_time() - t0
        for dt in todo:
            point = dict(run_point(system, pos, cfg, dt), seed=seed, config=cfg,
                         prep_cpu=prep_cpu)
            store_point(point_path(work, cfg, dt, seed), point)
            print(f"seed {seed} dt {dt:g}: {point['cpu']:.1f} s CPU"
                  + (" unstable" if point["unstable"] else ""), flush=True)


# --- the paired differences ------------------------------------------------------------------

def seed_values(point):
    """{observable: (seed mean, (blocks,) block values)}: S2 linearised per block about the
    seed's own means, (C cos_b + S sin_b) / hypot(C, S), whose mean is exactly hypot(C, S)."""
    b = {k: np.asarray(v) for k, v in point["blocks"].items()}
    out = {k: (float(b[k].mean()), b[k]) for k in ("p_over_gamma_dot", "Z", "rotation_net")}
    C, S = b["cos2"].mean(), b["sin2"].mean()
    out["S2"] = (float(np.hypot(C, S)), (C * b["cos2"] + S * b["sin2"]) / np.hypot(C, S))
    return out


def read_points(cfg, work, seeds, dts):
    """(seeds whose every dt is on disk, {dt: [points of those seeds]}, unstable dts)."""
    points = {(dt, s): load_point(point_path(work, cfg, dt, s), cfg) for dt in dts for s in seeds}
    whole = [s for s in seeds if all(points[dt, s] is not None for dt in dts)]
    unstable = sorted({dt for (dt, s), p in points.items() if p and p["unstable"]})
    return whole, {dt: [points[dt, s] for s in whole] for dt in dts}, unstable


def paired(values, blocks):
    """Per dt (rows of values, (dts, seeds)): the mean paired difference against row 0, its
    error from the seeds' spread, and the block-averaging error of the same differences
    (blocks: (dts, seeds, blocks))."""
    d = values - values[0]
    n = values.shape[1]
    seed_err = d.std(axis=1, ddof=1) / np.sqrt(n)
    db = blocks - blocks[0]
    per_seed = db.std(axis=2, ddof=1) / np.sqrt(db.shape[2])   # (dts, seeds)
    block_err = np.sqrt((per_seed ** 2).sum(axis=1)) / n
    return d.mean(axis=1), seed_err, block_err


# --- the fit ---------------------------------------------------------------------------------

def fit_scale(x, d, w):
    """c of d = c x by weighted least squares (weights w), and its chi^2."""
    c = float((w * x * d).sum() / (w * x * x).sum())
    return c, float((w * (d - c * x) ** 2).sum())


def fit_power(dts, d, w, exponents=EXPONENTS):
    """(p, c, chi^2) of d = c (dt^p - dt_0^p) over dts[1:] (d[0] is the reference's 0), p the
    best of exponents (a scalar exponents fixes it)."""
    dts = np.asarray(dts, dtype=float)
    best = None
    for p in np.atleast_1d(exponents):
        c, chi2 = fit_scale(dts[1:] ** p - dts[0] ** p, d[1:], w[1:])
        if best is None or chi2 < best[2]:
            best = (float(p), c, chi2)
    return best


def fit_observable(dts, values, err):
    """The free and the dt^2 fits of one observable's paired differences, values (dts, seeds),
    with delete-one-seed jackknife errors of p, c and the bias at dt = 0.02 (c 0.02^p)."""
    w = np.zeros(len(dts))
    w[1:] = 1.0 / np.maximum(err[1:], 1e-300) ** 2
    n = values.shape[1]

    def fits(v):
        d = (v - v[0]).mean(axis=1)
        p, c, chi2 = fit_power(dts, d, w)
        _, c2, chi2_2 = fit_power(dts, d, w, 2.0)
        return np.array([p, c, c * PAPER_DT ** p, c2, c2 * PAPER_DT ** 2]), chi2, chi2_2

    full, chi2, chi2_2 = fits(values)
    jack = np.array([fits(np.delete(values, i, axis=1))[0] for i in range(n)])
    jerr = np.sqrt((n - 1) / n * ((jack - jack.mean(axis=0)) ** 2).sum(axis=0))
    points = len(dts) - 1   # the reference's difference is 0 by construction
    keys = ("p", "c", "bias_paper_dt", "c_dt2", "bias_paper_dt_dt2")
    out = {k: [float(v), float(e)] for k, v, e in zip(keys, full, jerr)}
    out.update(chi2_per_dof=chi2 / (points - 2), chi2_per_dof_dt2=chi2_2 / (points - 1))
    return out


def collect(cfg, work, seeds, dts):
    """The result: per dt the seed means and paired differences of every observable, per
    observable the fits; None while fewer than 3 seeds are whole."""
    whole, points, unstable = read_points(cfg, work, seeds, dts)
    dts = [dt for dt in dts if dt not in unstable]
    if len(whole) < 3:
        return None
    sv = {dt: [seed_values(p) for p in points[dt]] for dt in dts}
    bound = stability_bound(scene(cfg).shape, scene(cfg).mixture, "heun")
    result = {"machine": machine(), "config": cfg, "seeds": whole, "dts": dts,
              "unstable_dts": unstable, "stability_bound": bound, "rows": [], "fits": {},
              "fits_within_bound": {}, "per_seed": {},
              "cpu_seconds": sum(p["cpu"] for dt in dts for p in points[dt])
              + sum(p["prep_cpu"] for p in points[dts[0]])}
    for dt in dts:
        result["rows"].append({"dt": dt, "of_bound": dt / bound,
                               "cpu": sum(p["cpu"] for p in points[dt]),
                               "strain_per_block": points[dt][0]["strain_per_block"]})
    for key, _ in OBSERVABLES:
        values = np.array([[v[key][0] for v in sv[dt]] for dt in dts])
        blocks = np.array([[v[key][1] for v in sv[dt]] for dt in dts])
        d, seed_err, block_err = paired(values, blocks)
        for row, v, x, e, be in zip(result["rows"], values, d, seed_err, block_err):
            row[key] = {"mean": float(v.mean()),
                        "mean_err": float(v.std(ddof=1) / np.sqrt(v.size)),
                        "bias": float(x), "bias_err": float(e), "bias_block_err": float(be)}
        result["fits"][key] = fit_observable(dts, values, seed_err)
        inside = [k for k, dt in enumerate(dts) if dt <= bound]
        if len(inside) >= 4 and len(inside) < len(dts):   # the fit without the steps past it
            result["fits_within_bound"][key] = fit_observable(
                [dts[k] for k in inside], values[inside], seed_err[inside])
        result["per_seed"][key] = values.tolist()
    return result



# --- the tables and the figure ---------------------------------------------------------------

def command(args):
    """The command that measures the result again."""
    return ("python benchmarks/studies/heun_bias.py --work WORK"
            f" --N {args.N} --phi {args.phi:g} --gamma-dot {sci(args.gamma_dot)}"
            " --dt " + " ".join(f"{dt:g}" for dt in args.dt)
            + f" --seeds {args.seeds} --prep {args.prep:g} --transient {args.transient:g}"
            f" --blocks {args.blocks} --block-strain {args.block_strain:g}"
            f" --every {args.every:g}")


def pm(v, e, digits=2):
    """v ± e, both to digits significant figures of e."""
    if not np.isfinite(e) or e <= 0:
        return f"{v:.4g}"
    places = max(0, digits - 1 - int(np.floor(np.log10(e))))
    return f"{v:.{places}f} ± {e:.{places}f}"


def against_noise(key, bias, ref_mean):
    """|bias| in units of the noise the scheme comparisons are built to reach."""
    kind, size = STUDY_NOISE[key]
    return abs(bias) / (size * abs(ref_mean) if kind == "relative" else size)


def fit_rows(result):
    rows = []
    ref = result["rows"][0]
    for key, name in OBSERVABLES:
        f = result["fits"][key]
        top = result["rows"][-1][key]
        z = top["bias"] / top["bias_err"]
        b, b2 = f["bias_paper_dt"], f["bias_paper_dt_dt2"]
        p = pm(*f["p"]) if abs(z) >= RESOLVED else f"not resolved ({pm(*f['p'])})"
        inner = result.get("fits_within_bound", {}).get(key)
        # what the pairing gains: the paired error against that of two independent means
        gain = top["bias_err"] / np.hypot(top["mean_err"], ref[key]["mean_err"])
        rows.append([name, f"{z:+.1f}", f"{gain:.2f}", p, pm(*inner["p"]) if inner else "-",
                     f"{f['chi2_per_dof']:.2f}",
                     f"{f['chi2_per_dof_dt2']:.2f}", f"{b[0]:.2g} ± {b[1]:.1g}",
                     f"{b2[0]:.2g} ± {b2[1]:.1g}",
                     f"{against_noise(key, b2[0], ref[key]['mean']):.1g}"])
    return rows


def bias_rows(result):
    rows = []
    for r in result["rows"]:
        cells = [f"{r['dt']:g}", f"{r['of_bound']:.2f}"]
        for key, _ in OBSERVABLES:
            o = r[key]
            cells.append(f"{o['mean']:.4g}" if r is result["rows"][0] else
                         f"{pm(o['bias'], o['bias_err'])} ({o['bias_block_err']:.1g})")
        rows.append(cells)
    return rows


def reading(result):
    """One paragraph: which biases the study resolves, and the bound on the rest at 0.02."""
    top = result["rows"][-1]
    seen = [name for key, name in OBSERVABLES
            if abs(top[key]["bias"]) >= RESOLVED * top[key]["bias_err"]]
    hidden = [(name, result["fits"][key]["bias_paper_dt_dt2"], result["rows"][0][key]["mean"])
              for key, name in OBSERVABLES if name not in seen]
    text = ("Resolved at the largest dt: " + (", ".join(seen) if seen else "none") + ".")
    if hidden:
        text += (" Below the noise at every dt: " + ", ".join(n for n, _, _ in hidden)
                 + "; if the bias scales like dt^2, at dt = 0.02 it is at most (2 sigma of the "
                 "dt^2 fit) " + ", ".join(f"{abs(b[0]) + 2 * b[1]:.1g} ({n}; "
                                         f"{(abs(b[0]) + 2 * b[1]) / abs(m):.0e} of its value)"
                                         for n, b, m in hidden) + ".")
    return text


def markdown(result, image="../benchmarks/results/heun_bias.png"):
    """The study's section: the fits, the paired differences per dt, the figure."""
    cfg = result["config"]
    n = len(result["seeds"])
    ref = result["rows"][0]["dt"]
    span = cfg["blocks"] * cfg["block_strain"]
    lines = [
        "# Heun's steady-state bias against dt", "",
        machine_line(result["machine"]) + f" One thread; {result['cpu_seconds'] / 60:.0f} CPU "
        "minutes.", "",
        (f"Regenerate: `{result['command']}` (WORK: a directory outside the repository where "
        "every (dt, seed) point is cached; a stopped study resumes)."), "",
        f"N = {cfg['N']} beta = 0.5 crosses at phi = {cfg['phi']:g}, gamma_dot = "
        f"{sci(cfg['gamma_dot'])}; {n} seeds, each prepared once (strain {cfg['prep']:g} of "
        f"Heun dt = 0.02) and run from that state at every dt: strain {cfg['transient']:g} "
        f"discarded, then {cfg['blocks']} blocks of strain {cfg['block_strain']:g} "
        f"({span:g} per seed and dt, {n * span:g} in all). Bias: the mean over seeds of the "
        f"paired difference against Heun dt = {ref:g}, ± the seeds' spread / sqrt({n}); in "
        "brackets the block-averaging error of the same differences. The stability bound of "
        f"the scene is dt_max = {result['stability_bound']:.4f}. "
        + (f"Unstable (left out): dt = {', '.join(f'{d:g}' for d in result['unstable_dts'])}. "
           if result["unstable_dts"] else ""), "",
        (f"Fit: bias(dt) = c (dt^p - {ref:g}^p), weighted by 1/error^2, p free (error: "
        "delete-one-seed jackknife of the whole fit) and p = 2; bias at dt = 0.02 is c 0.02^p "
        "(against dt -> 0) from the p = 2 fit (the free fit's in the column before); the "
        "last column is that bias in units of the noise the scheme comparisons aim at (1 % of "
        "p/gamma_dot and Z, 0.01 of the rotation and S2). An exponent is given only where the "
        f"bias at the largest dt is at least {RESOLVED:g} sigma from 0."), ""]
    lines += table(["observable", f"bias at dt = {result['rows'][-1]['dt']:g} [sigma]",
                    "its error paired / unpaired",
                    "exponent p", "p (dt <= dt_max)", "chi2/dof (p free)",
                    "chi2/dof (p = 2)",
                    "bias at 0.02 (p free)", "bias at 0.02 (p = 2)", "/ study noise"],
                   fit_rows(result))
    lines += [""] + table(["dt", "dt / dt_max"] + [name for _, name in OBSERVABLES],
                          bias_rows(result))
    lines += ["", ("First row: the reference's means; below it the bias against it. Figure: "
              "|bias| against dt, the free fit (line), the dt^2 fit (dashed), the bias at "
              "dt = 0.02 from the dt^2 fit (star); squares are steps past dt_max (dotted "
              "line); open symbols have the sign opposite to the fit's."), "",
              reading(result), "", f"![Heun's bias against dt]({image})"]
    return "\n".join(lines) + "\n"


def plot(result, out):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.ticker
    except ImportError:
        print("matplotlib not installed: no plot (pip install matplotlib)")
        return
    dts = np.array([r["dt"] for r in result["rows"]])
    # the fits of the differences vanish at the reference: drawn from 1.5 times it on
    fine = np.geomspace(1.5 * dts[0], dts[-1] * 1.05, 200)
    fig, axes = plt.subplots(2, 2, figsize=(9, 7.5))
    for ax, (key, name) in zip(axes.flat, OBSERVABLES):
        f = result["fits"][key]
        d = np.array([r[key]["bias"] for r in result["rows"]])[1:]
        e = np.array([r[key]["bias_err"] for r in result["rows"]])[1:]
        same = np.sign(d) == np.sign(f["c_dt2"][0])
        y = np.abs(d)
        low = np.minimum(e, 0.9 * y)
        past = dts[1:] > result["stability_bound"]
        for mask, face, mk in ((same & ~past, "C0", "o"), (~same & ~past, "none", "o"),
                               (same & past, "C0", "s"), (~same & past, "none", "s")):
            ax.errorbar(dts[1:][mask], y[mask], yerr=[low[mask], e[mask]], fmt=mk,
                        mfc=face, mec="C0", ecolor="C0", capsize=2)
        p, c = f["p"][0], f["c"][0]
        ax.plot(fine, np.abs(c * (fine ** p - dts[0] ** p)), "C1-",
                label=f"p = {p:.2f} ± {f['p'][1]:.2f}")
        c2 = f["c_dt2"][0]
        ax.plot(fine, np.abs(c2 * (fine ** 2 - dts[0] ** 2)), "k--", label="dt^2")
        b = f["bias_paper_dt_dt2"]
        ax.errorbar([PAPER_DT], [abs(b[0])], yerr=[[min(b[1], 0.9 * abs(b[0]))], [b[1]]],
                    fmt="*", color="C3", ms=10, label="at dt = 0.02 (dt^2 fit)")
        ax.axvline(result["stability_bound"], color="0.6", lw=0.8, ls=":")
        shown = np.concatenate([y[y > 0], [abs(b[0])] if b[0] else []])
        if shown.size:
            ax.set_ylim(shown.min() / 5, 3 * (y + e).max())
        ax.set_xscale("log")
        ax.set_yscale("log")
        ticks = [PAPER_DT * 2 ** k for k in range(6) if PAPER_DT * 2 ** k <= 1.1 * dts[-1]]
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("dt [t0]")
        ax.set_ylabel(f"|bias| of {name}")
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Heun: bias against dt = {dts[0]:g} (N = {result['config']['N']}, "
                 f"phi = {result['config']['phi']:g}, gamma_dot = "
                 f"{sci(result['config']['gamma_dot'])}, {len(result['seeds'])} seeds)")
    fig.tight_layout()
    path = os.path.join(out, NAME + ".png")
    fig.savefig(path, dpi=70)
    print(f"wrote {path}")

# --- command line ----------------------------------------------------------------------------

def arguments():
    ap = parser(__doc__)
    ap.add_argument("--work", required=True,
                    help="directory of the cached (dt, seed) points (outside the repository)")
    ap.add_argument("--N", type=int, default=64)
    ap.add_argument("--phi", type=float, default=0.75)
    ap.add_argument("--gamma-dot", type=float, default=1e-2)
    ap.add_argument("--dt", type=float, nargs="+", default=list(DTS),
                    help="the steps [t0], the first the reference")
    ap.add_argument("--seeds", type=int, default=48)
    ap.add_argument("--prep", type=float, default=3.0, help="strain of the preparation")
    ap.add_argument("--transient", type=float, default=1.0, help="strain discarded per run")
    ap.add_argument("--blocks", type=int, default=15)
    ap.add_argument("--block-strain", type=float, default=10.0)
    ap.add_argument("--every", type=float, default=0.05, help="strain between samples")
    ap.add_argument("--collect-only", action="store_true",
                    help="no runs: the result from the points on disk")
    return ap.parse_args()


def main():
    args = arguments()
    cfg = {"N": args.N, "phi": args.phi, "gamma_dot": args.gamma_dot, "prep": args.prep,
           "transient": args.transient, "blocks": args.blocks,
           "block_strain": args.block_strain, "every": args.every}
    seeds = list(range(1, args.seeds + 1))
    if not args.collect_only:
        run_all(cfg, args.work, seeds, args.dt)
    result = collect(cfg, args.work, seeds, args.dt)
    if result is None:
        print("fewer than 3 seeds have every dt on disk: nothing to write")
        return
    result["command"] = command(args)
    write_result(NAME, result, markdown(result, image=NAME + ".png"), args.out)
    plot(result, args.out)


if __name__ == "__main__":
    main()
