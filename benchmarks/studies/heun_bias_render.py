"""The tables and the figure of benchmarks/studies/heun_bias.py's result (a dict as stored in
benchmarks/results/heun_bias.json): its section of docs/performance.md and heun_bias.png."""

import os

import numpy as np
from common import machine_line, sci, table

NAME = "heun_bias"
# (key, what it is)
OBSERVABLES = (("p_over_gamma_dot", "p/gamma_dot"), ("Z", "Z"),
               ("rotation_net", "-<theta_dot>/gamma_dot (net rotation)"), ("S2", "S2"))
# the noise the scheme comparisons are built to reach (per setting): 1 % of p/gamma_dot and Z,
# 0.01 of the rotation and of S2
STUDY_NOISE = {"p_over_gamma_dot": ("relative", 0.01), "Z": ("relative", 0.01),
               "rotation_net": ("absolute", 0.01), "S2": ("absolute", 0.01)}
PAPER_DT = 0.02
# the coupled check's observables: not Z, a count of contacts, which moves in whole contacts
COUPLED = ("p_over_gamma_dot", "rotation_net", "S2")
RESOLVED = 3.0   # the bias at the largest dt in sigma from which an exponent means something
EXPONENT_RANGE = (0.25, 5.0)   # the ends of power_fit.EXPONENTS


def pm(v, e, digits=2):
    """v ± e, both to digits significant figures of e."""
    if not np.isfinite(e) or e <= 1e-9 * abs(v):
        return f"{v:.4g}"
    places = max(0, digits - 1 - int(np.floor(np.log10(e))))
    return f"{v:.{places}f} ± {e:.{places}f}"


def exponent(p, e):
    """An exponent ± its error, or where the fit ran to an end of the grid (power_fit's
    EXPONENTS), the bound it reached."""
    if p >= EXPONENT_RANGE[1] - 1e-6:
        return f"≥ {EXPONENT_RANGE[1]:g} (the grid's end)"
    if p <= EXPONENT_RANGE[0] + 1e-6:
        return f"≤ {EXPONENT_RANGE[0]:g} (the grid's end)"
    return pm(p, e)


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
        p = exponent(*f["p"]) if abs(z) >= RESOLVED else f"not resolved ({exponent(*f['p'])})"
        inner = result.get("fits_within_bound", {}).get(key)
        # what the pairing gains: the paired error against that of two independent means
        gain = top["bias_err"] / np.hypot(top["mean_err"], ref[key]["mean_err"])
        rows.append([name, f"{z:+.1f}", f"{gain:.2f}", p, exponent(*inner["p"]) if inner else "-",
                     f"{f['chi2_per_dof']:.2f}",
                     f"{f['chi2_per_dof_dt2']:.2f}",
                     f"{b[0]:.2g} ± {b[1]:.1g}" if abs(z) >= RESOLVED else "-",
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


def short_lines(short, shapes=None):
    """The coupled check's paragraph and tables (nothing without it)."""
    if not short:
        return []
    top = short["dts"][-1]
    lines = ["", (f"The integrator's own error, as a check that these observables see it: "
             f"every dt = {', '.join(f'{d:g}' for d in short['dts'])} run from the same "
             f"prepared state for time {short['time']:g} (strain {short['strain']:.3g}, a whole "
             "number of steps of each), where the runs are still coupled; the rms over "
             f"{short['seeds']} seeds of the paired difference against dt = "
             f"{short['dts'][0]:g} at that instant (the net rotation over it), fitted as above."),
             ""]
    rows = []
    for key, name in OBSERVABLES:
        if key not in COUPLED:
            continue
        o = short["observables"][key]
        rows.append([name, exponent(*o["fit"]["p"]), f"{o['fit']['chi2_per_dof']:.2f}",
                     f"{o['rms'][1]:.2g} ± {o['rms_err'][1]:.1g}",
                     f"{o['rms'][-1]:.2g} ± {o['rms_err'][-1]:.1g}",
                     pm(o["mean"][-1], o["mean_err"][-1])])
    lines += table(["observable", "exponent p of the rms", "chi2/dof",
                    f"rms at dt = {short['dts'][1]:g}", f"rms at dt = {top:g}",
                    f"mean difference at dt = {top:g}"], rows)
    return lines + other_shapes(shapes or {})


def other_shapes(shapes):
    """The coupled check's exponents on the other shapes ("-" where the observable does not
    move: a disk's angle)."""
    rows = []
    for shape, s in shapes.items():
        if "observables" not in s:
            continue
        cells = [shape, f"{s['phi']:g}", str(s["seeds"])]
        for key in COUPLED:
            o = s["observables"][key]
            cells.append(exponent(*o["fit"]["p"]) if o["rms"][-1] > 1e-9 else "-")
        rows.append(cells)
    if not rows:
        return []
    return (["", ("The same check on other shapes (bidisperse, N and gamma_dot as above): the "
                  "exponent p of the rms paired difference."), ""]
            + table(["shape", "phi", "seeds"] + [name for key, name in OBSERVABLES
                                                 if key in COUPLED], rows))


def reading(result):
    """One paragraph: where a bias is resolved, and the dt^2 bound on each at dt = 0.02."""
    seen = []
    for key, name in OBSERVABLES:
        at = [r["dt"] for r in result["rows"][1:]
              if abs(r[key]["bias"]) >= RESOLVED * r[key]["bias_err"]]
        if at:
            seen.append(f"{name} at dt = " + ", ".join(f"{d:g}" for d in at))
    bounds = []
    for key, name in OBSERVABLES:
        b, m = result["fits"][key]["bias_paper_dt_dt2"], result["rows"][0][key]["mean"]
        most = abs(b[0]) + 2 * b[1]
        bounds.append(f"{most:.1g} ({name}; {most / abs(m):.0e} of its value)")
    linear = []   # c (dt - dt_ref) below |bias| + 2 sigma at every dt: the least such c
    ref = result["rows"][0]["dt"]
    for key, name in OBSERVABLES:
        c = min((abs(r[key]["bias"]) + 2 * r[key]["bias_err"]) / (r["dt"] - ref)
                for r in result["rows"][1:])
        m = result["rows"][0][key]["mean"]
        linear.append(f"{c * PAPER_DT:.1g} ({name}; {c * PAPER_DT / abs(m):.0e})")
    return (f"Biases at least {RESOLVED:g} sigma from 0: " + ("; ".join(seen) or "none")
            + ". At dt = 0.02 the dt^2 fit (which overstates it where the bias rises faster "
            "than dt^2) puts the bias at most (|c| 0.02^2 + 2 sigma) at " + ", ".join(bounds)
            + ". Were it first order in dt, like the coupled check's errors below, it would "
            "still be at most (c 0.02 with c (dt - " + f"{ref:g}" + ") under |bias| + 2 sigma "
            "at every dt) " + ", ".join(linear) + ".")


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
        ("Fit: the mean at dt as a + c dt^p, weighted by 1/error^2 (the offset a takes up "
        f"the noise of dt = {ref:g}, which every paired difference shares), p free (error: "
        "delete-one-seed jackknife of the whole fit) and p = 2; bias at dt = 0.02 is c 0.02^p "
        "(against dt -> 0) from the p = 2 fit (the free fit's, where resolved, in the column "
        "before); the last column is that bias in units of the noise the scheme comparisons "
        "aim at (1 % of p/gamma_dot and Z, 0.01 of the rotation and S2). An exponent is given "
        "only where the "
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
              "line); open symbols have the sign opposite to the fit's; triangles the coupled "
              "check below."), "", reading(result)]
    lines += short_lines(result.get("short"), result.get("short_shapes"))
    lines += ["", f"![Heun's bias against dt]({image})"]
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
        top = result["rows"][-1][key]
        seen = abs(top["bias"]) >= RESOLVED * top["bias_err"]
        ax.plot(fine, np.abs(c * (fine ** p - dts[0] ** p)), "C1-",
                label=f"p = {p:.2f} ± {f['p'][1]:.2f}" + ("" if seen else " (not resolved)"))
        c2 = f["c_dt2"][0]
        ax.plot(fine, np.abs(c2 * (fine ** 2 - dts[0] ** 2)), "k--", label="dt^2")
        b = f["bias_paper_dt_dt2"]
        ax.errorbar([PAPER_DT], [abs(b[0])], yerr=[[min(b[1], 0.9 * abs(b[0]))], [b[1]]],
                    fmt="*", color="C3", ms=10, label="at dt = 0.02 (dt^2 fit)")
        short = result.get("short")
        if short and key in short["observables"]:
            o = short["observables"][key]
            x = np.array(short["dts"][1:])
            ax.errorbar(x, o["rms"][1:], yerr=o["rms_err"][1:], fmt="^", color="0.45",
                        ms=4, capsize=2, label=f"coupled, t = {short['time']:g}: p = "
                        f"{o['fit']['p'][0]:.2f} ± {o['fit']['p'][1]:.2f}")
        ax.axvline(result["stability_bound"], color="0.6", lw=0.8, ls=":")
        shown = [y[y > 0], [abs(b[0])] if b[0] else [], y + e]
        if short:
            shown += [np.array(o["rms"][1:]) + np.array(o["rms_err"][1:]), o["rms"][1:]]
        shown = np.concatenate(shown)
        shown = shown[shown > 0]
        if shown.size:
            ax.set_ylim(shown.min() / 5, 3 * shown.max())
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
