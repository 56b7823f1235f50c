"""the summary figures' common drawing: a style per shape, a shape's curves at its two rates,
the legend, and arrows at phi_J.

Each shape has its own marker and colour and is drawn at its two smallest strain rates: closed
symbols and solid lines for the smaller rate gamma_dot_1, open symbols and dashed lines for
gamma_dot_2 (Fig. 4's convention; Figs. 9-12 of the paper swap it), error bars from the _err
columns.
"""

from dataclasses import dataclass

import numpy as np

from sheargear.analysis.shape_trends import column_by_phi, finite, two_rates

from .data import display_label, format_rate

__all__ = [
    "COLORS", "CONVEXITY", "MARKERS", "PHI", "ROTATION", "Style", "draw_isolated_point",
    "draw_jamming_arrows", "draw_legend", "draw_rates", "shape_styles",
]

MARKERS = ("o", "s", "^", "D", "v", "p", "h", "<", ">", "*")
COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
          "#17becf", "#bcbd22", "#7f7f7f")

# axis labels
PHI = "packing fraction $\\phi$"
CONVEXITY = "$\\mathcal{A}/\\mathcal{A}_{\\mathrm{env}}$"
ROTATION = "$-\\langle\\dot\\theta_i\\rangle/\\dot\\gamma$"


@dataclass(frozen=True)
class Style:
    """How one shape is drawn: legend label, colour, marker."""
    label: str
    color: str
    marker: str


def shape_styles(rows):
    """{shape label: Style}, marker and colour in order of first appearance."""
    out = {}
    for r in rows:
        if r["shape"] not in out:
            k = len(out)
            out[r["shape"]] = Style(display_label(r), COLORS[k % len(COLORS)],
                                    MARKERS[k % len(MARKERS)])
    return out


def draw_rates(ax, rows, style, ycol, xcol="phi", logy=False, label_suffix=""):
    """Both rates of one shape: closed/solid the smaller, open/dashed the other.
    Returns the rates drawn."""
    drawn = []
    for k, (g, sub) in enumerate(two_rates(rows)):
        if xcol == "phi":
            x, y, yerr = column_by_phi(sub, ycol)
            xerr = None
        else:  # parametric: pair the two curves by phi
            px, x, xerr = column_by_phi(sub, xcol)
            py, y, yerr = column_by_phi(sub, ycol)
            _, ix, iy = np.intersect1d(px, py, return_indices=True)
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


def draw_legend(ax, rates, **kw):
    """Shapes by colour and marker; rates by closed/open symbols (values if shared)."""
    from matplotlib.lines import Line2D
    handles, labels = ax.get_legend_handles_labels()
    common = {tuple(r) for r in rates.values() if r}
    if len(common) == 1:
        (pair,) = common
        names = [f"$\\dot\\gamma$ = {format_rate(g)}" for g in pair]
    else:
        names = ["smaller $\\dot\\gamma_1$", "larger $\\dot\\gamma_2$"]
    for k, name in enumerate(names[:max((len(r) for r in rates.values()), default=0)]):
        handles.append(Line2D([], [], color="0.3", marker="o", mfc="0.3" if k == 0 else "none",
                              ls="-" if k == 0 else "--", lw=0.8, ms=4.5))
        labels.append(name)
    ax.legend(handles, labels, fontsize=7, frameon=False, **kw)


def draw_jamming_arrows(ax, estimates, styles):
    """Arrows at phi_J on the x axis, in each shape's colour (Figs. 9, 10, 12)."""
    for label, est in estimates.items():
        if label in styles and finite(est.phi_J):
            ax.annotate("", xy=(est.phi_J, 0.0), xytext=(est.phi_J, 0.09),
                        xycoords=ax.get_xaxis_transform(),
                        arrowprops={"arrowstyle": "-|>", "color": styles[label].color,
                                    "lw": 1.0})


def draw_isolated_point(ax, style, value):
    """The isolated particle's value at phi = 0 (Figs. 9, 10), in the shape's style."""
    ax.plot([0.0], [value], marker=style.marker, color=style.color, mfc=style.color, ms=6,
            mec="k", mew=0.6, ls="none", zorder=5)
