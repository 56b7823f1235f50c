"""the paper's figures (Marschall & Teitel, Figs. 3-7, 9-12, 14-16) from summaries and run files.

Summary figures read one or more summary CSVs (summary.py, one row per run) and draw each
shape with its own marker and colour, at its two smallest strain rates: closed symbols and
solid lines for the smaller rate gamma_dot_1, open symbols and dashed lines for gamma_dot_2
(Fig. 4's convention; Figs. 9-12 of the paper swap it), error bars from the _err columns.
Repeated runs of one state point are combined as jamming.estimate_jamming combines them.
Run figures read one or more run files (output.py layout). `isolated` needs no input.

    >>> fig = make_figure("rheology", ["sweep/a.h5.summary.csv", "sweep/b.h5.summary.csv"])
    >>> save_figure(fig, "fig4.pdf")
    >>> isolated_curves()["rotation"]          # Eq. (21) on a grid of C

matplotlib is imported lazily (`require_matplotlib`), and figures are drawn with the Agg
canvas through matplotlib.figure.Figure: no pyplot, no global backend state, no display.
"""

import csv
import math
import os
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .canvas import MissingMatplotlib, new_figure, require_matplotlib, save_figure

__all__ = [
    "FIGURES", "MissingMatplotlib", "require_matplotlib", "save_figure", "make_figure",
    "read_summaries", "shape_of", "display_label", "isolated_curves", "jamming_points",
    "linear_fit", "friction_at_jamming", "run_analysis",
]

# The paper's crosses (Fig. 3): alpha = 4 long arm, three aspect ratios.
PAPER_ALPHA = 4.0
PAPER_BETAS = (0.25, 0.5, 1.0)
# Shapes with C = dI/I below this are 4-fold: S_4 and theta_4 replace S_2 and theta_2.
FOURFOLD_C = 1e-9
MARKERS = ("o", "s", "^", "D", "v", "p", "h", "<", ">", "*")
COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
          "#17becf", "#bcbd22", "#7f7f7f")
# Columns of a summary CSV that are text; every other column is read as a float.
TEXT_COLUMNS = ("shape", "shape_name", "integrator", "output", "notes")


# ----------------------------------------------------------------------------------------------
# summary tables
# ----------------------------------------------------------------------------------------------

def _number(text):
    if text is None or str(text).strip() == "":
        return math.nan
    if text in ("True", "False"):
        return text == "True"
    try:
        return float(text)
    except ValueError:
        return text


def read_summaries(paths):
    """The rows of summary CSVs, concatenated: text columns as str, the rest as floats
    (NaN where empty; `reliable` as bool). Raises ValueError for a file without `shape`."""
    rows = []
    for path in paths:
        try:
            with open(path, newline="") as fh:
                reader = csv.DictReader(fh)
                if reader.fieldnames is None or "shape" not in reader.fieldnames:
                    raise ValueError(f"SUMMARY = {str(path)!r}: not a summary CSV (no 'shape' "
                                     "column)")
                for r in reader:
                    rows.append({k: (v if k in TEXT_COLUMNS else _number(v))
                                 for k, v in r.items()})
        except UnicodeDecodeError:
            raise ValueError(f"SUMMARY = {str(path)!r}: not a summary CSV (not a text file; "
                             "a summary is the .summary.csv beside a run file)") from None
    return rows


def _need(rows, columns, figure):
    for c in columns:
        if rows and not all(c in r for r in rows):
            raise ValueError(f"--figure {figure}: the summaries lack the column {c!r}")


def _finite(x):
    return isinstance(x, float) and math.isfinite(x)


@lru_cache(maxsize=64)
def _build(name, params):
    from sheargear.model.shapes import build_shape
    return build_shape(name, **dict(params))


def shape_of(row):
    """The shapes.Shape of a summary row, rebuilt from shape_name, alpha, beta; None for
    custom shapes (their arms are not in the table) or parameters that do not build."""
    from sheargear.model.shapes import ShapeError
    name = row.get("shape_name", "")
    if name == "custom" or not name:
        return None
    params = tuple((k, float(row[k])) for k in ("alpha", "beta") if _finite(row.get(k)))
    try:
        return _build(name, params)
    except ShapeError:
        return None


def _g(x):
    return f"{x:g}"


def display_label(row):
    """A legend label: 'cross, β = 0.5', 'rod, α = 4, D = 1, 1.4', ..."""
    name = row.get("shape_name") or row["shape"].split("(")[0]
    alpha, beta = row.get("alpha"), row.get("beta")
    parts = [name]
    if name == "cross":
        parts.append(f"$\\beta$ = {_g(beta)}")
        if _finite(alpha) and alpha != PAPER_ALPHA:
            parts.append(f"$\\alpha$ = {_g(alpha)}")
    elif name in ("rod", "staple") and _finite(alpha):
        parts.append(f"$\\alpha$ = {_g(alpha)}")
    elif name == "custom":
        parts = [row["shape"].split("|")[0]]
    if "|D=" in row["shape"]:
        sizes = [s.split(":")[0] for s in row["shape"].split("|D=")[1].split(",")]
        parts.append("$D$ = " + ", ".join(sizes))
    return ", ".join(parts)


def _by_shape(rows):
    out = {}
    for r in rows:
        out.setdefault(r["shape"], []).append(r)
    return out


def _two_rates(rows):
    """[(gamma_dot, rows at it)] for the two smallest rates, smaller first."""
    from sheargear.analysis.jamming import round_key
    rates = sorted({round_key(r["gamma_dot"]) for r in rows if _finite(r["gamma_dot"])})[:2]
    return [(g, [r for r in rows if _finite(r["gamma_dot"]) and round_key(r["gamma_dot"]) == g])
            for g in rates]


def curve_by_phi(rows, column):
    """(phi, value, error) of one rate, sorted by phi, repeats combined (jamming's rule)."""
    from sheargear.analysis.jamming import curve_by_phi as combine
    err = f"{column}_err"
    rows = [dict(r, **{err: r.get(err, math.nan)}) for r in rows]
    phi, v, e, _ = combine(rows, column, err)
    return phi, v, e


def _fourfold(shape):
    return shape is not None and shape.C < FOURFOLD_C


@dataclass(frozen=True)
class _Style:
    label: str
    color: str
    marker: str


def _styles(rows):
    """Marker and colour per shape label, in order of first appearance."""
    out = {}
    for r in rows:
        if r["shape"] not in out:
            k = len(out)
            out[r["shape"]] = _Style(display_label(r), COLORS[k % len(COLORS)],
                                     MARKERS[k % len(MARKERS)])
    return out


def _fmt_rate(g):
    """1e-05 -> $10^{-5}$, 5e-06 -> $5\\times10^{-6}$."""
    e = int(math.floor(math.log10(g)))
    m = g / 10**e
    if abs(m - round(m)) < 1e-9:
        m = round(m)
    return f"$10^{{{e}}}$" if m == 1 else f"${_g(m)}\\times10^{{{e}}}$"


def _draw_rates(ax, rows, style, ycol, xcol="phi", logy=False, label_suffix=""):
    """Both rates of one shape: closed/solid the smaller, open/dashed the other.
    Returns the rates drawn."""
    drawn = []
    for k, (g, sub) in enumerate(_two_rates(rows)):
        if xcol == "phi":
            x, y, yerr = curve_by_phi(sub, ycol)
            xerr = None
        else:  # parametric: pair the two curves by phi
            px, x, xerr = curve_by_phi(sub, xcol)
            py, y, yerr = curve_by_phi(sub, ycol)
            common, ix, iy = np.intersect1d(px, py, return_indices=True)
            x, xerr, y, yerr = x[ix], xerr[ix], y[iy], yerr[iy]
            xerr = np.nan_to_num(xerr)
        if logy:
            keep = y > 0
            x, y, yerr = x[keep], y[keep], yerr[keep]
            xerr = None if xerr is None else xerr[keep]
        if len(x) == 0:
            continue
        ax.errorbar(x, y, yerr=np.nan_to_num(yerr), xerr=xerr, marker=style.marker,
                    color=style.color, mfc=style.color if k == 0 else "none",
                    mec=style.color, ls="-" if k == 0 else "--", lw=0.8, ms=4.5, capsize=1.5,
                    elinewidth=0.7, zorder=3 - k,
                    label=(style.label + label_suffix) if k == 0 else None)
        drawn.append(g)
    return drawn


def _legend(ax, rates, **kw):
    """Shapes by colour and marker; rates by closed/open symbols (values if shared)."""
    from matplotlib.lines import Line2D
    handles, labels = ax.get_legend_handles_labels()
    common = {tuple(r) for r in rates.values() if r}
    if len(common) == 1:
        (pair,) = common
        names = [f"$\\dot\\gamma$ = {_fmt_rate(g)}" for g in pair]
    else:
        names = ["smaller $\\dot\\gamma_1$", "larger $\\dot\\gamma_2$"]
    for k, name in enumerate(names[:max((len(r) for r in rates.values()), default=0)]):
        handles.append(Line2D([], [], color="0.3", marker="o", mfc="0.3" if k == 0 else "none",
                              ls="-" if k == 0 else "--", lw=0.8, ms=4.5))
        labels.append(name)
    ax.legend(handles, labels, fontsize=7, frameon=False, **kw)


def _arrows(ax, estimates, styles):
    """Arrows at phi_J on the x axis, in each shape's colour (Figs. 9, 10, 12)."""
    for label, est in estimates.items():
        if label in styles and _finite(est.phi_J):
            ax.annotate("", xy=(est.phi_J, 0.0), xytext=(est.phi_J, 0.09),
                        xycoords=ax.get_xaxis_transform(),
                        arrowprops=dict(arrowstyle="-|>", color=styles[label].color, lw=1.0))


def _estimates(rows, notes):
    """{shape label: jamming.JammingEstimate}; notes for NaN estimates."""
    from sheargear.analysis.jamming import estimate_jamming
    out = {}
    for est in estimate_jamming(rows):
        out[est.shape] = est
        if est.note:
            notes.append(f"{est.shape}: {est.note}")
    return out


# ----------------------------------------------------------------------------------------------
# data behind the figures
# ----------------------------------------------------------------------------------------------

def isolated_curves(alpha=PAPER_ALPHA, betas=PAPER_BETAS, n_beta=50, n_C=201):
    """The curves of Fig. 3 for crosses with long-arm asphericity alpha.

    Returns dict of arrays: ``beta`` (n_beta,) in (0, 1] and ``C_shape``, C = dI/I of the
    exact union (shapes.cross); ``beta_eq23`` in [1/alpha, 1] and ``C_eq23``, Eq. (23);
    ``C`` (n_C,) in [0, 1], ``rotation`` = -<theta_dot>/gamma_dot, Eq. (21), ``S2``, Eq. (22);
    ``marked_beta`` (the paper's three beta), ``marked_C``, ``marked_rotation``, ``marked_S2``.
    """
    from sheargear.model import shapes
    beta = np.linspace(1.0 / n_beta, 1.0, n_beta)
    C_shape = np.array([min(shapes.cross(alpha, beta=float(b)).C, 1.0) for b in beta])
    beta_eq23 = np.linspace(1.0 / alpha, 1.0, n_beta)
    C_eq23 = np.array([shapes.cross_C_eq23(alpha, float(b)) for b in beta_eq23])
    C = np.linspace(0.0, 1.0, n_C)
    marked_beta = np.asarray(betas, dtype=np.float64)
    marked_C = np.array([min(shapes.cross(alpha, beta=float(b)).C, 1.0) for b in marked_beta])
    return {
        "beta": beta, "C_shape": C_shape, "beta_eq23": beta_eq23, "C_eq23": C_eq23,
        "C": C, "rotation": shapes.isolated_rotation(C), "S2": shapes.isolated_order(C),
        "marked_beta": marked_beta, "marked_C": marked_C,
        "marked_rotation": shapes.isolated_rotation(marked_C),
        "marked_S2": shapes.isolated_order(marked_C),
    }


def jamming_points(rows, notes=None):
    """Fig. 5's points: per shape (first appearance order) a dict with shape, label,
    convexity A/A_env, phi_1, phi_2, phi_J, phi_J_err (jamming.estimate_jamming). Shapes
    that cannot be rebuilt (custom) or without a finite phi_J are left out with a note."""
    notes = [] if notes is None else notes
    first = {}
    for r in rows:
        first.setdefault(r["shape"], r)
    out = []
    for label, est in _estimates(rows, notes).items():
        shape = shape_of(first[label])
        if shape is None:
            notes.append(f"{label}: shape not rebuilt from the table (custom?): left out")
            continue
        if not _finite(est.phi_J):
            notes.append(f"{label}: no finite phi_J: left out")
            continue
        out.append(dict(shape=label, label=display_label(first[label]),
                        convexity=shape.convexity, phi_1=est.phi_1, phi_2=est.phi_2,
                        phi_J=est.phi_J, phi_J_err=est.phi_J_err))
    return out


def linear_fit(x, y):
    """Least-squares y = intercept + slope x. Returns (slope, intercept, intercept_err);
    the error from the residuals needs three points or more (else NaN)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if len(x) < 2 or np.ptp(x) == 0:
        return math.nan, math.nan, math.nan
    if len(x) >= 3:
        (slope, intercept), cov = np.polyfit(x, y, 1, cov="unscaled")
        resid = y - (intercept + slope * x)
        s2 = float(resid @ resid) / (len(x) - 2)
        return float(slope), float(intercept), float(math.sqrt(cov[1, 1] * s2))
    slope, intercept = np.polyfit(x, y, 1)
    return float(slope), float(intercept), math.nan


def friction_at_jamming(rows, notes=None):
    """Fig. 7's points: mu_J = mu(phi_J) interpolated linearly in phi at the smallest rate.

    Per shape a dict as jamming_points plus ``mu_J``, ``mu_J_err`` (the error interpolated
    alike) and ``mu_1``, ``mu_2``, mu at phi_1 and phi_2 (the bracket's spread). NaN where
    phi_J lies outside the phi range of the mu data (no extrapolation).
    """
    notes = [] if notes is None else notes
    by_shape = _by_shape(rows)
    out = []
    for p in jamming_points(rows, notes):
        rates = _two_rates(by_shape[p["shape"]])
        phi, mu, err = curve_by_phi(rates[0][1], "mu")

        def at(x):
            if len(phi) == 0 or not phi[0] <= x <= phi[-1]:
                return math.nan
            return float(np.interp(x, phi, mu))

        mu_J = at(p["phi_J"])
        if not _finite(mu_J):
            notes.append(f"{p['shape']}: phi_J = {p['phi_J']:.4g} outside the mu data: no mu_J")
        e = float(np.interp(p["phi_J"], phi, np.nan_to_num(err))) if _finite(mu_J) else math.nan
        out.append(dict(p, mu_J=mu_J, mu_J_err=e, mu_1=at(p["phi_1"]), mu_2=at(p["phi_2"])))
    return out


# ----------------------------------------------------------------------------------------------
# summary figures
# ----------------------------------------------------------------------------------------------

PHI = "packing fraction $\\phi$"
CONVEXITY = "$\\mathcal{A}/\\mathcal{A}_{\\mathrm{env}}$"
ROTATION = "$-\\langle\\dot\\theta_i\\rangle/\\dot\\gamma$"


def fig_rheology(rows, notes):
    """Fig. 4: p/gamma_dot vs phi (log) with phi_1, and Z vs phi with phi_2 and Z_iso."""
    from sheargear.analysis.jamming import Z_ISO
    _need(rows, ("p_over_gamma_dot", "Z"), "rheology")
    styles, est = _styles(rows), _estimates(rows, notes)
    fig = new_figure(7.2, 3.0)
    a, b = fig.subplots(1, 2)
    rates = {}
    for label, sub in _by_shape(rows).items():
        s = styles[label]
        rates[label] = _draw_rates(a, sub, s, "p_over_gamma_dot", logy=True)
        _draw_rates(b, sub, s, "Z")
        e = est.get(label)
        if e is not None and _finite(e.phi_1):
            a.axvline(e.phi_1, color=s.color, ls="--", lw=0.8)
        if e is not None and _finite(e.phi_2):
            b.axvline(e.phi_2, color=s.color, ls="--", lw=0.8)
    b.axhline(Z_ISO, color="0.5", ls=":", lw=0.8)
    b.text(0.02, Z_ISO, "$Z_{\\mathrm{iso}}$", transform=b.get_yaxis_transform(), va="bottom",
           fontsize=7, color="0.4")
    a.set_yscale("log")
    a.set(xlabel=PHI, ylabel="$p/\\dot\\gamma$ [$k_e t_0/D^2$]")
    b.set(xlabel=PHI, ylabel="contacts per particle $Z$")
    a.set_title("(a) dashed: $\\phi_1$", fontsize=8, loc="left")
    b.set_title("(b) dashed: $\\phi_2$ ($Z = Z_{\\mathrm{iso}}$)", fontsize=8, loc="left")
    _legend(a, rates, loc="upper left")
    return fig


def fig_jamming(rows, notes):
    """Fig. 5: phi_J vs A/A_env with the bracket [phi_1, phi_2] and a linear fit."""
    pts = jamming_points(rows, notes)
    if not pts:
        raise ValueError("--figure jamming: no shape has a finite phi_J (need two rates and "
                         "Z crossing 6; see the notes)")
    styles = _styles(rows)
    fig = new_figure(4.2, 3.3)
    ax = fig.add_subplot()
    for p in pts:
        s = styles[p["shape"]]
        lo, hi = sorted((p["phi_1"], p["phi_2"]))
        ax.errorbar([p["convexity"]], [p["phi_J"]], yerr=[[p["phi_J"] - lo], [hi - p["phi_J"]]],
                    marker=s.marker, color=s.color, ls="none", ms=6, capsize=3, label=s.label)
    slope, icpt, icpt_err = linear_fit([p["convexity"] for p in pts], [p["phi_J"] for p in pts])
    if _finite(slope):
        xs = np.linspace(0.0, 1.0, 2)
        ax.plot(xs, icpt + slope * xs, "k--", lw=0.8, label="linear fit")
        err = f" $\\pm$ {icpt_err:.2f}" if _finite(icpt_err) else ""
        ax.text(0.04, 0.96, f"$\\phi_J$ = {icpt:.3f}{err} + {slope:.3f} {CONVEXITY}\n"
                f"intercept $\\phi_J(0)$ = {icpt:.3f}{err}", transform=ax.transAxes,
                va="top", fontsize=7.5)
        notes.append(f"linear fit: phi_J = {icpt:.4f} + {slope:.4f} A/A_env "
                     f"(intercept {icpt:.4f}{'' if not _finite(icpt_err) else f' +- {icpt_err:.4f}'})")
    else:
        notes.append("linear fit: needs two shapes of different A/A_env")
    ax.set(xlim=(0.0, 1.02), xlabel=CONVEXITY, ylabel="jamming packing $\\phi_J$")
    ax.legend(fontsize=7, frameon=False, loc="lower right")
    return fig


def fig_friction(rows, notes):
    """Fig. 6: mu vs phi with phi_J; Fig. 7: mu_J vs A/A_env."""
    _need(rows, ("mu",), "friction")
    styles, est = _styles(rows), _estimates(rows, [])
    fig = new_figure(7.2, 3.0)
    a, b = fig.subplots(1, 2)
    rates = {}
    for label, sub in _by_shape(rows).items():
        rates[label] = _draw_rates(a, sub, styles[label], "mu")
        e = est.get(label)
        if e is not None and _finite(e.phi_J):
            a.axvline(e.phi_J, color=styles[label].color, ls="--", lw=0.8)
    a.set(xlabel=PHI, ylabel="macroscopic friction $\\mu = \\sigma_d/p$")
    a.set_title("(a) dashed: $\\phi_J$", fontsize=8, loc="left")
    _legend(a, rates)
    for p in friction_at_jamming(rows, notes):
        if not _finite(p["mu_J"]):
            continue
        s = styles[p["shape"]]
        b.errorbar([p["convexity"]], [p["mu_J"]], yerr=[np.nan_to_num(p["mu_J_err"])],
                   marker=s.marker, color=s.color, ls="none", ms=6, capsize=3, label=s.label)
        spread = [v for v in (p["mu_1"], p["mu_2"]) if _finite(v)]
        if spread:  # the spread of mu over the phi_J bracket, faint
            b.plot([p["convexity"]] * 2, [min(spread + [p["mu_J"]]), max(spread + [p["mu_J"]])],
                   color=s.color, lw=4, alpha=0.25, solid_capstyle="butt")
    b.set(xlabel=CONVEXITY, ylabel="$\\mu_J = \\mu(\\phi_J)$ at $\\dot\\gamma_1$")
    b.set_title("(b) bar: error; band: $\\mu$ over $[\\phi_1, \\phi_2]$", fontsize=8, loc="left")
    return fig


def _isolated_point(ax, style, value):
    ax.plot([0.0], [value], marker=style.marker, color=style.color, mfc=style.color, ms=6,
            mec="k", mew=0.6, ls="none", zorder=5)


def fig_rotation(rows, notes):
    """Fig. 9: -<theta_dot>/gamma_dot vs phi; isolated particle at phi = 0 (Eq. 21); 1/2."""
    from sheargear.model.shapes import isolated_rotation
    _need(rows, ("rotation",), "rotation")
    styles, est = _styles(rows), _estimates(rows, [])
    fig = new_figure(4.4, 3.3)
    ax = fig.add_subplot()
    rates = {}
    for label, sub in _by_shape(rows).items():
        rates[label] = _draw_rates(ax, sub, styles[label], "rotation")
        shape = shape_of(sub[0])
        if shape is None:
            notes.append(f"{label}: shape not rebuilt (custom?): no isolated value at phi = 0")
        else:
            _isolated_point(ax, styles[label], float(isolated_rotation(min(shape.C, 1.0))))
    ax.axhline(0.5, color="0.4", ls="--", lw=0.8)
    _arrows(ax, est, styles)
    ax.set(xlabel=PHI, ylabel=ROTATION, xlim=(-0.02, None))
    ax.set_title("$\\phi = 0$: isolated particle, Eq. (21); dashed: 1/2", fontsize=8, loc="left")
    _legend(ax, rates)
    return fig


def _order_column(shape, kind):
    """('S4', ' ($S_4$)') for 4-fold shapes, else ('S2', '')."""
    m = 4 if _fourfold(shape) else 2
    sym = "S" if kind == "S" else "\\theta"
    return f"{'S' if kind == 'S' else 'theta'}{m}", (f" (${sym}_4$)" if m == 4 else "")


def fig_order(rows, notes):
    """Fig. 10: S_2 vs phi (S_4 for 4-fold shapes), isolated particle at phi = 0 (Eq. 22)."""
    from sheargear.model.shapes import isolated_order
    _need(rows, ("S2", "S4"), "order")
    styles, est = _styles(rows), _estimates(rows, [])
    fig = new_figure(4.4, 3.3)
    ax = fig.add_subplot()
    rates, any4 = {}, False
    for label, sub in _by_shape(rows).items():
        shape = shape_of(sub[0])
        col, suffix = _order_column(shape, "S")
        any4 |= bool(suffix)
        rates[label] = _draw_rates(ax, sub, styles[label], col, label_suffix=suffix)
        if shape is None:
            notes.append(f"{label}: shape not rebuilt (custom?): S_2 shown, no isolated value")
        else:  # an isolated 4-fold particle rotates uniformly: S_m = 0 for all m
            iso = 0.0 if _fourfold(shape) else float(isolated_order(min(shape.C, 1.0)))
            _isolated_point(ax, styles[label], iso)
    _arrows(ax, est, styles)
    ax.set(xlabel=PHI, ylabel="$S_2$" + (" ($S_4$ for 4-fold shapes)" if any4 else ""),
           xlim=(-0.02, None))
    ax.set_title("$\\phi = 0$: isolated particle, Eq. (22)", fontsize=8, loc="left")
    _legend(ax, rates)
    return fig


def fig_rotation_order(rows, notes):
    """Fig. 11: -<theta_dot>/gamma_dot vs S_2 (S_4 for 4-fold shapes), parametric in phi.

    The grey curve is the isolated particle, Eqs. (21)-(22) with C eliminated:
    -<theta_dot>/gamma_dot = (1 - S_2^2) / (2 (1 + S_2^2)).
    """
    _need(rows, ("rotation", "S2", "S4"), "rotation-order")
    styles = _styles(rows)
    fig = new_figure(4.4, 3.3)
    ax = fig.add_subplot()
    S = np.linspace(0.0, 1.0, 101)
    ax.plot(S, 0.5 * (1 - S**2) / (1 + S**2), color="0.6", lw=1.0, label="isolated, Eqs. (21)-(22)")
    rates, any4 = {}, False
    for label, sub in _by_shape(rows).items():
        col, suffix = _order_column(shape_of(sub[0]), "S")
        any4 |= bool(suffix)
        rates[label] = _draw_rates(ax, sub, styles[label], "rotation", xcol=col,
                                   label_suffix=suffix)
    ax.axhline(0.5, color="0.4", ls="--", lw=0.8)
    ax.set(xlabel="$S_2$" + (" ($S_4$ for 4-fold shapes)" if any4 else ""), ylabel=ROTATION)
    _legend(ax, rates)
    return fig


def fig_director(rows, notes):
    """Fig. 12: theta_2 vs phi (theta_4 for 4-fold shapes)."""
    _need(rows, ("theta2", "theta4"), "director")
    styles, est = _styles(rows), _estimates(rows, [])
    fig = new_figure(4.4, 3.3)
    ax = fig.add_subplot()
    rates, any4 = {}, False
    for label, sub in _by_shape(rows).items():
        col, suffix = _order_column(shape_of(sub[0]), "theta")
        any4 |= bool(suffix)
        rates[label] = _draw_rates(ax, sub, styles[label], col, label_suffix=suffix)
    ax.axhline(0.0, color="0.6", lw=0.6)
    _arrows(ax, est, styles)
    ax.set(xlabel=PHI, ylabel="director $\\theta_2$" + (" ($\\theta_4$ for 4-fold)" if any4 else "")
           + " [rad]")
    _legend(ax, rates)
    return fig


def fig_isolated(notes, alpha=PAPER_ALPHA):
    """Fig. 3: (a) C = dI/I vs beta for alpha = 4 crosses, Eq. (23) and the exact union;
    (b) -<theta_dot>/gamma_dot (Eq. 21) and S_2 (Eq. 22) vs C for an isolated particle."""
    d = isolated_curves(alpha)
    fig = new_figure(7.2, 3.0)
    a, b = fig.subplots(1, 2)
    a.plot(d["beta_eq23"], d["C_eq23"], "k-", lw=1.2, label="Eq. (23)", gid="C_eq23")
    a.plot(d["beta"], d["C_shape"], "o", color="C0", mfc="none", ms=3, mew=0.7,
           label="exact union (shapes.cross)", gid="C_shape")
    a.plot(d["marked_beta"], d["marked_C"], "o", color="C3", ms=6, ls="none",
           label="$\\beta$ = " + ", ".join(_g(x) for x in d["marked_beta"]), gid="marked_C")
    a.axvline(1.0 / alpha, color="0.6", ls=":", lw=0.8)
    a.text(1.0 / alpha, 0.03, " $\\beta = 1/\\alpha$", fontsize=7, color="0.4")
    a.set(xlabel="cross aspect ratio $\\beta = L'/L$", ylabel="$C = \\Delta I/I$",
          xlim=(0, 1.02), ylim=(0, 1.02))
    a.set_title(f"(a) crosses, $\\alpha$ = {_g(alpha)}", fontsize=8, loc="left")
    a.legend(fontsize=7, frameon=False)
    b.plot(d["C"], d["rotation"], "-", color="C0", lw=1.2, label=ROTATION + ", Eq. (21)",
           gid="rotation")
    b.plot(d["C"], d["S2"], "--", color="C1", lw=1.2, label="$S_2$, Eq. (22)", gid="S2")
    b.plot(d["marked_C"], d["marked_rotation"], "o", color="C0", ms=6, ls="none",
           gid="marked_rotation")
    b.plot(d["marked_C"], d["marked_S2"], "s", color="C1", ms=6, ls="none", gid="marked_S2")
    for c, r, bt in zip(d["marked_C"], d["marked_rotation"], d["marked_beta"]):
        b.annotate(f"$\\beta$={_g(bt)}", (c, r), textcoords="offset points", xytext=(3, 4),
                   fontsize=6.5)
    b.set(xlabel="$C = \\Delta I/I$", ylabel="isolated particle", xlim=(-0.02, 1.02),
          ylim=(0, 1.02))
    b.set_title("(b) isolated particle", fontsize=8, loc="left")
    b.legend(fontsize=7, frameon=False, loc="upper left")
    fig.sheargear_data = d
    return fig


# ----------------------------------------------------------------------------------------------
# run-file figures
# ----------------------------------------------------------------------------------------------

def _run_meta(path):
    """(config dict, shape C, legend label) of a run file."""
    import yaml

    from sheargear.run import output
    from sheargear.analysis.summary import shape_label
    attrs = output.read_attrs(path)
    cfg = yaml.safe_load(attrs["config"])
    with output.open_run(path) as f:
        C = float(f["shape"].attrs["C"])
    sh = cfg["shape"]
    row = {"shape": shape_label(sh, cfg["mixture"]), "shape_name": sh["name"],
           "alpha": float(sh.get("alpha", math.nan)), "beta": float(sh.get("beta", math.nan))}
    label = (f"{display_label(row)}, $\\phi$ = {cfg['phi']:g}, "
             f"$\\dot\\gamma$ = {_fmt_rate(float(cfg['gamma_dot']))}")
    return cfg, C, label


def fig_timeseries(paths, notes):
    """p, Z, S_m and -theta_dot/gamma_dot vs strain; the discarded transient shaded, the
    steady-state means dashed (S_m from the averaged moments, Eq. 18)."""
    from sheargear.run import output
    from sheargear.analysis.order import order_parameter
    fig = new_figure(6.0, 7.0)
    axes = fig.subplots(4, 1, sharex=True)
    transients = set()
    for n, path in enumerate(paths):
        cfg, C, label = _run_meta(path)
        ts = output.read_timeseries(path)
        if len(ts["strain"]) == 0:
            notes.append(f"{path}: no committed samples")
            continue
        m = 4 if C < FOURFOLD_C else 2
        x = ts["strain"]
        t = float(cfg["transient"])
        steady = x >= t - 1e-12
        color = COLORS[n % len(COLORS)]
        series = [("pressure", ts["pressure"]), ("Z", ts["Z"]), (f"S{m}", ts[f"S{m}"]),
                  ("rotation", -ts["theta_dot"])]
        for ax, (name, y) in zip(axes, series):
            ax.plot(x, y, color=color, lw=0.8, label=label if ax is axes[0] else None)
            if steady.any():
                if name.startswith("S"):
                    mean = order_parameter(ts[f"cos{m}"][steady].mean(),
                                           ts[f"sin{m}"][steady].mean(), m)[0]
                else:
                    mean = np.nanmean(y[steady])
                ax.axhline(mean, color=color, ls="--", lw=0.8)
        if t not in transients:
            for ax in axes:
                ax.axvspan(0.0, t, color="0.88", zorder=0,
                           label="transient (discarded)" if (ax is axes[0] and not transients) else None)
            transients.add(t)
    if not transients:
        raise ValueError("--figure timeseries: no run file holds samples")
    ms = sorted({_run_meta(p)[1] < FOURFOLD_C for p in paths})
    s_label = " / ".join("$S_4$ (4-fold)" if f else "$S_2$" for f in ms)
    labels = ["pressure $p$ [$k_e/D^2$]", "$Z$", s_label, "$-\\dot\\theta/\\dot\\gamma$"]
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
    fig.suptitle("shaded: discarded transient; dashed: steady-state mean "
                 "($S_m$ from the averaged moments, Eq. 18)", fontsize=8)
    axes[-1].set_xlabel("strain $\\gamma$")
    axes[0].legend(fontsize=7, frameon=False)
    return fig


def run_analysis(path, notes=None):
    """The analysis of a run file as a dict (names of analysis.analyze_frames): its
    /analysis group if present, else computed now from the snapshots at strain >= transient
    (all snapshots if none is). Adds ``source``: "file" or "computed"."""
    import yaml

    from sheargear.run import output
    notes = [] if notes is None else notes
    with output.open_run(path) as f:
        if "analysis" in f and "contact_g" in f["analysis"]:
            g = f["analysis"]
            out = {k: g[k][...] for k in g}
            out.update({k: v for k, v in g.attrs.items()})
            out["source"] = "file"
            return out
    from sheargear.analysis.correlations import analyze_frames
    from sheargear.run.config import load_config
    attrs = output.read_attrs(path)
    cfg = load_config(yaml.safe_load(attrs["config"]))
    pos, strain, _ = output.read_snapshots(path)
    if len(strain) == 0:
        raise ValueError(f"RUN = {str(path)!r}: no /analysis group and no snapshots to compute "
                         "one from (set snapshot_interval)")
    keep = np.nonzero(strain >= cfg.transient - 1e-12)[0]
    if len(keep) == 0:
        notes.append(f"{path}: no snapshot after the transient: using all {len(strain)}")
        keep = np.arange(len(strain))
    frames = [(pos[k], float(strain[k] - np.floor(strain[k] + 0.5))) for k in keep]
    notes.append(f"{path}: no /analysis group: computed from {len(frames)} snapshots "
                 "(`sheargear analyze` stores it)")
    out = analyze_frames(cfg.system(), frames)
    out["source"] = "computed"
    return out


def _director_m(res, C):
    return int(res.get("m_director", 4 if C < FOURFOLD_C else 2))


def fig_contacts(paths, notes):
    """Fig. 14: g~(x~, y~) (log scale) and G~_m(x~, y~) in the particle frame, one row per
    run; m = 2, or 4 for 4-fold shapes. The particle (width 1) is outlined at the origin."""
    from matplotlib.colors import LogNorm
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    from sheargear.run import output
    from .render import body_path
    fig = new_figure(7.4, 3.3 * len(paths))
    axes = np.atleast_2d(fig.subplots(len(paths), 2))
    for (a, b), path in zip(axes, paths):
        cfg, C, label = _run_meta(path)
        res = run_analysis(path, notes)
        m = _director_m(res, C)
        x = np.asarray(res["contact_x"])
        g = np.asarray(res["contact_g"], dtype=np.float64)
        G = np.asarray(res.get(f"contact_G{m}", np.full_like(g, np.nan)), dtype=np.float64)
        h = 0.5 * (x[1] - x[0]) if len(x) > 1 else 0.5
        ext = (x[0] - h, x[-1] + h, x[0] - h, x[-1] + h)
        pos_g = g[g > 0]
        if len(pos_g):
            im = a.imshow(np.ma.masked_where(g.T <= 0, g.T), origin="lower", extent=ext,
                          norm=LogNorm(pos_g.min(), pos_g.max()), cmap="viridis")
            fig.colorbar(im, ax=a, shrink=0.85).set_label("$\\tilde g$ [$1/D_{ij}^2$]", fontsize=8)
        else:
            notes.append(f"{path}: no contacts in the map")
        im = b.imshow(np.ma.masked_invalid(G.T), origin="lower", extent=ext, cmap="RdBu",
                      vmin=-1, vmax=1)
        fig.colorbar(im, ax=b, shrink=0.85).set_label(f"$\\tilde G_{m}$", fontsize=8)
        with output.open_run(path) as f:
            verts, codes = body_path(f["shape/arms"][...])
        for ax in (a, b):
            ax.add_patch(PathPatch(Path(verts, codes), fill=False, lw=0.7, ec="k"))
            ax.set(xlabel="$\\tilde x$ [$D_{ij}$]", ylabel="$\\tilde y$ [$D_{ij}$]")
        a.set_title(label.replace(", $\\phi$", "\n$\\phi$", 1) + "\ncontact density (log scale)",
                    fontsize=7, loc="left")
        b.set_title(f"$\\tilde G_{m} = \\langle\\cos {m}(\\theta_j - \\theta_i)\\rangle$\n"
                    f"blue: parallel, red: at $\\pi/{m}$", fontsize=7, loc="left")
    return fig


def fig_correlations(paths, notes):
    """Figs. 15-16: g(x', 0), g(0, y'), G_m(x', 0), G_m(0, y') along the director axes
    (x' at theta_2, theta_4 for 4-fold shapes); runs overlaid."""
    fig = new_figure(7.0, 5.6)
    axes = fig.subplots(2, 2, sharex=True)
    ms = set()
    for n, path in enumerate(paths):
        cfg, C, label = _run_meta(path)
        res = run_analysis(path, notes)
        m = _director_m(res, C)
        ms.add(m)
        r = np.asarray(res["r"])
        kw = dict(color=COLORS[n % len(COLORS)], marker=MARKERS[n % len(MARKERS)], ms=3.5,
                  markevery=5, lw=0.9)
        axes[0, 0].plot(r, res["g_x"], label=label, **kw)
        axes[0, 1].plot(r, res["g_y"], **kw)
        axes[1, 0].plot(r, res[f"G{m}_x"], **kw)
        axes[1, 1].plot(r, res[f"G{m}_y"], **kw)
    Gm = "/".join(f"G_{m}" for m in sorted(ms))
    for ax, lab, ref in ((axes[0, 0], "$g(x', 0)$", 1.0), (axes[0, 1], "$g(0, y')$", 1.0),
                         (axes[1, 0], f"${Gm}(x', 0)$", 0.0), (axes[1, 1], f"${Gm}(0, y')$", 0.0)):
        ax.axhline(ref, color="0.6", lw=0.6, ls="--")
        ax.set_ylabel(lab)
    axes[1, 0].set_xlabel("$x'$ [$D$]")
    axes[1, 1].set_xlabel("$y'$ [$D$]")
    axes[0, 0].legend(fontsize=6.5, frameon=False)
    return fig


# ----------------------------------------------------------------------------------------------
# dispatch and command
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Figure:
    build: object
    kind: str   # "summary" (CSV rows), "run" (run files) or "none"
    paper: str


FIGURES = {
    "rheology": _Figure(fig_rheology, "summary", "Fig. 4"),
    "jamming": _Figure(fig_jamming, "summary", "Fig. 5"),
    "friction": _Figure(fig_friction, "summary", "Figs. 6-7"),
    "rotation": _Figure(fig_rotation, "summary", "Fig. 9"),
    "order": _Figure(fig_order, "summary", "Fig. 10"),
    "rotation-order": _Figure(fig_rotation_order, "summary", "Fig. 11"),
    "director": _Figure(fig_director, "summary", "Fig. 12"),
    "isolated": _Figure(fig_isolated, "none", "Fig. 3"),
    "timeseries": _Figure(fig_timeseries, "run", "-"),
    "contacts": _Figure(fig_contacts, "run", "Fig. 14"),
    "correlations": _Figure(fig_correlations, "run", "Figs. 15-16"),
}


def _is_run_file(path):
    return os.path.splitext(str(path))[1].lower() in (".h5", ".hdf5")


def make_figure(name, sources=(), notes=None):
    """The Figure `name` (a key of FIGURES) from summary CSVs or run files.

    notes (a list) collects what was left out and why. Raises ValueError for the wrong
    kind or number of inputs, MissingMatplotlib without matplotlib.
    """
    require_matplotlib()
    notes = [] if notes is None else notes
    if name not in FIGURES:
        raise ValueError(f"--figure = {name!r}: must be one of {', '.join(FIGURES)}")
    spec = FIGURES[name]
    sources = [str(s) for s in sources]
    if spec.kind == "none":
        if sources:
            notes.append(f"--figure {name} is drawn from the shapes alone: inputs ignored")
        return spec.build(notes)
    runs = [s for s in sources if _is_run_file(s)]
    if spec.kind == "run":
        if not sources or len(runs) != len(sources):
            raise ValueError(f"--figure {name}: give one or more run files (.h5), got "
                             f"{sources or 'none'}")
        from sheargear.run.output import check_run_file
        for path in runs:
            check_run_file(path)   # NotARun, a ValueError naming the file
        return spec.build(runs, notes)
    if not sources or runs:
        raise ValueError(f"--figure {name}: give one or more summary CSVs, got "
                         f"{sources or 'none'}")
    rows = read_summaries(sources)
    if not rows:
        raise ValueError(f"--figure {name}: the summaries hold no rows")
    return spec.build(rows, notes)
