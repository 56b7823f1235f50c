"""the rheology figures from summaries: pressure and contacts (Fig. 4), phi_J against
convexity (Fig. 5), macroscopic friction (Figs. 6-7), and flow curves (p/gamma_dot against
gamma_dot at fixed phi)."""

import math

import numpy as np

from sheargear.analysis.jamming import Z_ISO, round_key
from sheargear.analysis.shape_trends import (
    finite,
    friction_at_jamming,
    jamming_estimates,
    jamming_points,
    linear_fit,
    rows_by_shape,
)

from .canvas import new_figure
from .curves import (
    CONVEXITY,
    PHI,
    Drawn,
    column_by_rate,
    draw_legend,
    draw_rates,
    figure_legend,
    panel_note,
    phi_ticks,
    plain_log_ticks,
    rate_styles,
    rates_left_out,
    shape_styles,
)
from .data import format_rate, need_columns

__all__ = ["fig_flow", "fig_friction", "fig_jamming", "fig_rheology"]

UNDEFINED_PHI_J = ("$\\phi_J$ undefined: needs two rates that agree below jamming\n"
                   "($\\phi_1$) and Z crossing 6 ($\\phi_2$)")
BOUNDS_KEY = ("$\\triangle$: $\\phi_1$ only, $\\phi_J$ above; $\\bigtriangledown$: $\\phi_2$ "
              "only, $\\phi_J$ below")
TEX = {"phi_1": "$\\phi_1$", "phi_2": "$\\phi_2$", "phi_J": "$\\phi_J$"}


def two_rate_note(rows, styles, what, notes):
    """The panel note (and a line in notes) naming the rates that `what` (a key of TEX)
    leaves out: it is defined on each shape's two smallest rates. Empty when no shape has
    more."""
    left = rates_left_out(rows_by_shape(rows))
    if not left:
        return ""
    notes.append(f"{what} from each shape's two smallest rates; not used: " + "; ".join(
        f"{label} at gamma_dot = {', '.join(f'{g:g}' for g in gs)}" for label, gs in left.items()))
    return (f"{TEX[what]} from the two smallest rates; not used:\n" + "\n".join(
        f"{styles[label].label}: {', '.join(format_rate(g) for g in gs)}"
        for label, gs in left.items()))


def fig_rheology(rows, notes):
    """Fig. 4: p/gamma_dot vs phi (log) with phi_1, and Z vs phi with phi_2 and Z_iso, at
    every rate."""
    need_columns(rows, ("p_over_gamma_dot", "Z"), "rheology")
    styles, rates, est = shape_styles(rows), rate_styles(rows), jamming_estimates(rows, notes)
    fig = new_figure(9.0, 3.0)
    a, b = fig.subplots(1, 2)
    drawn, with_phi_1, with_phi_2 = Drawn(), [], False
    for label, sub in rows_by_shape(rows).items():
        s = styles[label]
        draw_rates(a, sub, s, "p_over_gamma_dot", rates, drawn, logy=True)
        draw_rates(b, sub, s, "Z", rates, Drawn())
        e = est.get(label)
        if e is not None and finite(e.phi_1):
            a.axvline(e.phi_1, color=s.color, ls="--", lw=0.8)
            with_phi_1.append(label)
        if e is not None and finite(e.phi_2):
            b.axvline(e.phi_2, color=s.color, ls="--", lw=0.8)
            with_phi_2 = True
    b.axhline(Z_ISO, color="0.5", ls=":", lw=0.8)
    b.text(0.02, Z_ISO, "$Z_{\\mathrm{iso}}$", transform=b.get_yaxis_transform(), va="bottom",
           fontsize=7, color="0.4")
    a.set_yscale("log")
    a.set(xlabel=PHI, ylabel="$p/\\dot\\gamma$ [$k_e t_0/D^2$]")
    b.set(xlabel=PHI, ylabel="contacts per particle $Z$")
    phi_ticks(a, b)
    a.set_title("(a) dashed: $\\phi_1$" if with_phi_1 else "(a)", fontsize=8, loc="left")
    b.set_title("(b) dashed: $\\phi_2$ ($Z = Z_{\\mathrm{iso}}$ at $\\dot\\gamma_1$)"
                if with_phi_2 else "(b)", fontsize=8, loc="left")
    note = two_rate_note([r for r in rows if r["shape"] in with_phi_1], styles, "phi_1", notes)
    draw_legend(a, drawn, rates, [note] if note else [])
    plain_log_ticks(a)
    return fig


def _draw_bound(ax, p, s):
    """A shape without phi_J: its one bound, an open triangle pointing where phi_J lies,
    which is also its legend entry."""
    for key, marker in (("phi_1", "^"), ("phi_2", "v")):
        if finite(p[key]):
            ax.plot([p["convexity"]], [p[key]], marker=marker, color=s.color, mfc="none",
                    ms=7, ls="none", gid=f"{key}:{p['shape']}", label=s.label + " (one bound)")


def fig_jamming(rows, notes):
    """Fig. 5: phi_J vs A/A_env with the bracket [phi_1, phi_2] and a linear fit; a shape with
    only one bound shows it as an open triangle (up: phi_1, phi_J above; down: phi_2, below)."""
    pts = jamming_points(rows, notes, bounds=True)
    if not pts:
        raise ValueError("--figure jamming: no shape has phi_1 or phi_2 (phi_1 needs two rates "
                         "whose p/gamma_dot agree, phi_2 Z crossing 6)")
    styles = shape_styles(rows)
    fig = new_figure(7.0, 3.3)
    ax = fig.add_subplot()
    full = [p for p in pts if finite(p["phi_J"])]
    for p in pts:
        s = styles[p["shape"]]
        if finite(p["phi_J"]):
            lo, hi = sorted((p["phi_1"], p["phi_2"]))
            ax.errorbar([p["convexity"]], [p["phi_J"]], yerr=[[p["phi_J"] - lo], [hi - p["phi_J"]]],
                        marker=s.marker, color=s.color, ls="none", ms=6, capsize=3, label=s.label)
        else:
            _draw_bound(ax, p, s)
    slope, icpt, icpt_err = linear_fit([p["convexity"] for p in full], [p["phi_J"] for p in full])
    if finite(slope):
        xs = np.linspace(0.0, 1.0, 2)
        ax.plot(xs, icpt + slope * xs, "k--", lw=0.8, label="linear fit")
        err = f" $\\pm$ {icpt_err:.2f}" if finite(icpt_err) else ""
        ax.text(0.04, 0.96, f"$\\phi_J$ = {icpt:.3f}{err} + {slope:.3f} {CONVEXITY}\n"
                f"intercept $\\phi_J(0)$ = {icpt:.3f}{err}", transform=ax.transAxes,
                va="top", fontsize=7.5)
        notes.append(f"linear fit: phi_J = {icpt:.4f} + {slope:.4f} A/A_env "
                     f"(intercept {icpt:.4f}{'' if not finite(icpt_err) else f' +- {icpt_err:.4f}'})")
    else:
        notes.append("linear fit: needs two shapes of different A/A_env with a finite phi_J")
    lines = []
    if len(full) < len(pts):
        lines += [BOUNDS_KEY, UNDEFINED_PHI_J]
    lines += [n for n in [two_rate_note(rows, styles, "phi_1", notes)] if n]
    ax.set(xlim=(0.0, 1.02), xlabel=CONVEXITY, ylabel="jamming packing $\\phi_J$")
    figure_legend(fig, *ax.get_legend_handles_labels(), lines)
    return fig


def fig_friction(rows, notes):
    """Fig. 6: mu vs phi at every rate, with phi_J; Fig. 7: mu_J vs A/A_env (a note in the
    panel where no shape has phi_J)."""
    need_columns(rows, ("mu",), "friction")
    styles, rates, est = shape_styles(rows), rate_styles(rows), jamming_estimates(rows, [])
    fig = new_figure(8.8, 3.0)
    a, b = fig.subplots(1, 2)
    drawn, with_phi_J = Drawn(), False
    for label, sub in rows_by_shape(rows).items():
        draw_rates(a, sub, styles[label], "mu", rates, drawn)
        e = est.get(label)
        if e is not None and finite(e.phi_J):
            a.axvline(e.phi_J, color=styles[label].color, ls="--", lw=0.8)
            with_phi_J = True
    a.set(xlabel=PHI, ylabel="macroscopic friction $\\mu = \\sigma_d/p$")
    phi_ticks(a)
    a.set_title("(a) dashed: $\\phi_J$" if with_phi_J else "(a)", fontsize=8, loc="left")
    draw_legend(a, drawn, rates)
    shown = 0
    for p in friction_at_jamming(rows, notes):
        if not finite(p["mu_J"]):
            continue
        shown += 1
        s = styles[p["shape"]]
        b.errorbar([p["convexity"]], [p["mu_J"]], yerr=[np.nan_to_num(p["mu_J_err"])],
                   marker=s.marker, color=s.color, ls="none", ms=6, capsize=3, label=s.label)
        spread = [v for v in (p["mu_1"], p["mu_2"]) if finite(v)]
        if spread:  # the spread of mu over the phi_J bracket, faint
            b.plot([p["convexity"]] * 2, [min(spread + [p["mu_J"]]), max(spread + [p["mu_J"]])],
                   color=s.color, lw=4, alpha=0.25, solid_capstyle="butt")
    b.set(xlabel=CONVEXITY, ylabel="$\\mu_J = \\mu(\\phi_J)$ at $\\dot\\gamma_1$")
    if shown:
        b.set_title("(b) bar: error; band: $\\mu$ over $[\\phi_1, \\phi_2]$", fontsize=8,
                    loc="left")
    else:
        b.set_title("(b)", fontsize=8, loc="left")
        b.set(xlim=(0.0, 1.02), yticks=[])
        panel_note(b, UNDEFINED_PHI_J.replace(": ", ":\n", 1), x=0.5, y=0.5, ha="center",
                   va="center")
        notes.append("friction (b): no shape has phi_J (two rates that agree below jamming "
                     "and Z crossing 6)")
    return fig


def _flow_panel(ax, sub, style, cmap, norm):
    """One shape's flow curves: p/gamma_dot against gamma_dot, one curve per phi. Returns
    the number of phi with a single rate."""
    by_phi = {}
    for r in sub:
        if finite(r["phi"]):
            by_phi.setdefault(round_key(r["phi"]), []).append(r)
    single = 0
    for phi in sorted(by_phi):
        g, y, yerr = column_by_rate(by_phi[phi], "p_over_gamma_dot")
        keep = (y > 0) & (g > 0)
        if not keep.any():
            continue
        single += int(keep.sum() == 1)
        c = ax.errorbar(g[keep], y[keep], yerr=np.nan_to_num(yerr[keep]), marker=style.marker,
                        color=cmap(norm(phi)), ls="-", lw=0.9, ms=4, capsize=1.5,
                        elinewidth=0.7)
        c.lines[0].set_gid(f"flow:{sub[0]['shape']}|{phi:.10g}")
    return single


def fig_flow(rows, notes):
    """Flow curves: p/gamma_dot against gamma_dot (log-log), one curve per phi coloured by
    phi, one panel per shape. Flat below phi_J (Newtonian, p ~ gamma_dot), falling as
    1/gamma_dot above it (a yield stress, p -> p_0 as gamma_dot -> 0)."""
    need_columns(rows, ("p_over_gamma_dot",), "flow")
    from matplotlib import colormaps
    from matplotlib.colors import Normalize
    styles, shapes = shape_styles(rows), rows_by_shape(rows)
    ncols = min(len(shapes), 3)
    nrows = math.ceil(len(shapes) / ncols)
    fig = new_figure(3.0 * ncols + 0.6, 2.7 * nrows)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    cmap = colormaps["viridis"]
    for ax, (label, sub) in zip(axes, shapes.items()):
        phis = [r["phi"] for r in sub if finite(r["phi"])]
        norm = Normalize(min(phis), max(phis) if max(phis) > min(phis) else min(phis) + 1e-3)
        single = _flow_panel(ax, sub, styles[label], cmap, norm)
        ax.set(xscale="log", yscale="log", xlabel="strain rate $\\dot\\gamma$ [$1/t_0$]",
               ylabel="$p/\\dot\\gamma$ [$k_e t_0/D^2$]")
        title = styles[label].label
        if single:
            title += f"\n{single} $\\phi$ at one rate only: a point, no curve"
            notes.append(f"{label}: {single} phi at one rate only (a point, no curve)")
        ax.set_title(title, fontsize=8, loc="left")
        fig.colorbar(_mappable(cmap, norm), ax=ax, label="$\\phi$", pad=0.02, fraction=0.06)
        plain_log_ticks(ax)
    for ax in axes[len(shapes):]:
        ax.set_axis_off()
    return fig


def _mappable(cmap, norm):
    from matplotlib.cm import ScalarMappable
    return ScalarMappable(norm=norm, cmap=cmap)
