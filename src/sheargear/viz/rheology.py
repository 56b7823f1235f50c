"""the rheology figures from summaries: pressure and contacts (Fig. 4), phi_J against
convexity (Fig. 5), macroscopic friction (Figs. 6-7)."""

import numpy as np

from sheargear.analysis.jamming import Z_ISO
from sheargear.analysis.shape_trends import (
    finite,
    friction_at_jamming,
    jamming_estimates,
    jamming_points,
    linear_fit,
    rows_by_shape,
)

from .canvas import new_figure
from .curves import CONVEXITY, PHI, draw_legend, draw_rates, shape_styles
from .data import need_columns

__all__ = ["fig_friction", "fig_jamming", "fig_rheology"]


def fig_rheology(rows, notes):
    """Fig. 4: p/gamma_dot vs phi (log) with phi_1, and Z vs phi with phi_2 and Z_iso."""
    need_columns(rows, ("p_over_gamma_dot", "Z"), "rheology")
    styles, est = shape_styles(rows), jamming_estimates(rows, notes)
    fig = new_figure(7.2, 3.0)
    a, b = fig.subplots(1, 2)
    rates = {}
    for label, sub in rows_by_shape(rows).items():
        s = styles[label]
        rates[label] = draw_rates(a, sub, s, "p_over_gamma_dot", logy=True)
        draw_rates(b, sub, s, "Z")
        e = est.get(label)
        if e is not None and finite(e.phi_1):
            a.axvline(e.phi_1, color=s.color, ls="--", lw=0.8)
        if e is not None and finite(e.phi_2):
            b.axvline(e.phi_2, color=s.color, ls="--", lw=0.8)
    b.axhline(Z_ISO, color="0.5", ls=":", lw=0.8)
    b.text(0.02, Z_ISO, "$Z_{\\mathrm{iso}}$", transform=b.get_yaxis_transform(), va="bottom",
           fontsize=7, color="0.4")
    a.set_yscale("log")
    a.set(xlabel=PHI, ylabel="$p/\\dot\\gamma$ [$k_e t_0/D^2$]")
    b.set(xlabel=PHI, ylabel="contacts per particle $Z$")
    a.set_title("(a) dashed: $\\phi_1$", fontsize=8, loc="left")
    b.set_title("(b) dashed: $\\phi_2$ ($Z = Z_{\\mathrm{iso}}$)", fontsize=8, loc="left")
    draw_legend(a, rates, loc="upper left")
    return fig


def fig_jamming(rows, notes):
    """Fig. 5: phi_J vs A/A_env with the bracket [phi_1, phi_2] and a linear fit."""
    pts = jamming_points(rows, notes)
    if not pts:
        raise ValueError("--figure jamming: no shape has a finite phi_J (need two rates and "
                         "Z crossing 6; see the notes)")
    styles = shape_styles(rows)
    fig = new_figure(4.2, 3.3)
    ax = fig.add_subplot()
    for p in pts:
        s = styles[p["shape"]]
        lo, hi = sorted((p["phi_1"], p["phi_2"]))
        ax.errorbar([p["convexity"]], [p["phi_J"]], yerr=[[p["phi_J"] - lo], [hi - p["phi_J"]]],
                    marker=s.marker, color=s.color, ls="none", ms=6, capsize=3, label=s.label)
    slope, icpt, icpt_err = linear_fit([p["convexity"] for p in pts], [p["phi_J"] for p in pts])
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
        notes.append("linear fit: needs two shapes of different A/A_env")
    ax.set(xlim=(0.0, 1.02), xlabel=CONVEXITY, ylabel="jamming packing $\\phi_J$")
    ax.legend(fontsize=7, frameon=False, loc="lower right")
    return fig


def fig_friction(rows, notes):
    """Fig. 6: mu vs phi with phi_J; Fig. 7: mu_J vs A/A_env."""
    need_columns(rows, ("mu",), "friction")
    styles, est = shape_styles(rows), jamming_estimates(rows, [])
    fig = new_figure(7.2, 3.0)
    a, b = fig.subplots(1, 2)
    rates = {}
    for label, sub in rows_by_shape(rows).items():
        rates[label] = draw_rates(a, sub, styles[label], "mu")
        e = est.get(label)
        if e is not None and finite(e.phi_J):
            a.axvline(e.phi_J, color=styles[label].color, ls="--", lw=0.8)
    a.set(xlabel=PHI, ylabel="macroscopic friction $\\mu = \\sigma_d/p$")
    a.set_title("(a) dashed: $\\phi_J$", fontsize=8, loc="left")
    draw_legend(a, rates)
    for p in friction_at_jamming(rows, notes):
        if not finite(p["mu_J"]):
            continue
        s = styles[p["shape"]]
        b.errorbar([p["convexity"]], [p["mu_J"]], yerr=[np.nan_to_num(p["mu_J_err"])],
                   marker=s.marker, color=s.color, ls="none", ms=6, capsize=3, label=s.label)
        spread = [v for v in (p["mu_1"], p["mu_2"]) if finite(v)]
        if spread:  # the spread of mu over the phi_J bracket, faint
            b.plot([p["convexity"]] * 2, [min(spread + [p["mu_J"]]), max(spread + [p["mu_J"]])],
                   color=s.color, lw=4, alpha=0.25, solid_capstyle="butt")
    b.set(xlabel=CONVEXITY, ylabel="$\\mu_J = \\mu(\\phi_J)$ at $\\dot\\gamma_1$")
    b.set_title("(b) bar: error; band: $\\mu$ over $[\\phi_1, \\phi_2]$", fontsize=8, loc="left")
    return fig

