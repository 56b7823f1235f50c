"""the summary figures' common drawing: a style per shape and per strain rate, a shape's curves
at every rate, the legend, notes inside a panel, arrows at phi_J, the isolated particle's value
at the axis edge, plain tick labels on short log axes, and few ticks on a phi axis.

Each shape has its own marker and colour; each strain rate of the figure its own marker fill,
line style and opacity, graded from the smallest rate (closed symbols, solid lines, opaque; as
gamma_dot_1 in the paper's Fig. 4) to the largest (open or half-filled symbols, broken lines,
fainter). Error bars come from the _err columns.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from sheargear.analysis.jamming import round_key
from sheargear.analysis.shape_trends import column_by_phi, finite

from .data import display_label, format_rate

__all__ = [
    "COLORS", "CONVEXITY", "MARKERS", "PHI", "ROTATION", "Drawn", "RateStyle", "Style",
    "by_rate", "column_by_rate", "draw_isolated_marker", "draw_jamming_arrows", "draw_legend",
    "draw_rates", "figure_legend", "panel_note", "phi_ticks", "plain_log_ticks", "rate_styles",
    "rates_left_out", "shape_styles",
]

MARKERS = ("o", "s", "^", "D", "v", "p", "h", "<", ">", "*")
COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
          "#17becf", "#bcbd22", "#7f7f7f")
# per rate, smallest first: marker fill and line style (cycled beyond six rates)
FILLS = ("full", "none", "bottom", "left", "top", "right")
LINES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)))
FAINTEST = 0.55   # the opacity of the largest rate; the smallest is opaque
PHI_TICKS = 6     # major ticks on a phi axis, at most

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


@dataclass(frozen=True)
class RateStyle:
    """How one strain rate is drawn: marker fill, line style, opacity."""
    gamma_dot: float
    fill: str
    ls: object
    alpha: float


@dataclass
class Drawn:
    """What a panel shows, for its legend: {legend label: Style} of the shapes drawn and the
    rates drawn (keys of rate_styles)."""
    shapes: dict = field(default_factory=dict)
    rates: set = field(default_factory=set)


def shape_styles(rows):
    """{shape label: Style}, marker and colour in order of first appearance."""
    out = {}
    for r in rows:
        if r["shape"] not in out:
            k = len(out)
            out[r["shape"]] = Style(display_label(r), COLORS[k % len(COLORS)],
                                    MARKERS[k % len(MARKERS)])
    return out


def rate_styles(rows):
    """{gamma_dot: RateStyle} for every finite rate of rows (round_key), graded from the
    smallest to the largest."""
    rates = sorted({round_key(r["gamma_dot"]) for r in rows if finite(r["gamma_dot"])})
    top = max(len(rates) - 1, 1)
    return {g: RateStyle(g, FILLS[k % len(FILLS)], LINES[k % len(LINES)],
                         1.0 - (1.0 - FAINTEST) * k / top)
            for k, g in enumerate(rates)}


def by_rate(rows):
    """[(gamma_dot, rows at it)] for every finite rate, smaller first."""
    rates = sorted({round_key(r["gamma_dot"]) for r in rows if finite(r["gamma_dot"])})
    return [(g, [r for r in rows if finite(r["gamma_dot"]) and round_key(r["gamma_dot"]) == g])
            for g in rates]


def column_by_rate(rows, column):
    """(gamma_dot, value, error) of one phi, sorted by rate, repeats combined as
    column_by_phi combines them (the rate takes the place of phi as the curve's abscissa)."""
    return column_by_phi([dict(r, phi=r["gamma_dot"]) for r in rows], column)


def _series(sub, ycol, xcol):
    """(x, xerr, y, yerr) of one rate: y against phi, or parametric against xcol (by phi)."""
    if xcol == "phi":
        x, y, yerr = column_by_phi(sub, ycol)
        return x, None, y, yerr
    px, x, xerr = column_by_phi(sub, xcol)
    py, y, yerr = column_by_phi(sub, ycol)
    _, ix, iy = np.intersect1d(px, py, return_indices=True)
    return x[ix], np.nan_to_num(xerr[ix]), y[iy], yerr[iy]


def draw_rates(ax, rows, style, ycol, rates, drawn, xcol="phi", logy=False, label_suffix=""):
    """Every rate of one shape, each in its RateStyle (rates, from rate_styles); records the
    shape and the rates drawn in drawn (a Drawn). One errorbar container per rate, its data
    line's gid ``series:{shape label}|{gamma_dot}``. Returns the rates drawn."""
    out = []
    for g, sub in by_rate(rows):
        x, xerr, y, yerr = _series(sub, ycol, xcol)
        if logy:
            keep = y > 0
            x, y, yerr = x[keep], y[keep], yerr[keep]
            xerr = None if xerr is None else xerr[keep]
        if len(x) == 0:
            continue
        rs = rates[g]
        c = ax.errorbar(x, y, yerr=np.nan_to_num(yerr), xerr=xerr, marker=style.marker,
                        color=style.color, mfc=style.color, mec=style.color,
                        fillstyle=rs.fill, ls=rs.ls, alpha=rs.alpha, lw=0.8, ms=4.5,
                        capsize=1.5, elinewidth=0.7, zorder=3 - 0.1 * len(out))
        c.lines[0].set_gid(f"series:{rows[0]['shape']}|{g:.10g}")
        out.append(g)
    if out:
        drawn.shapes[style.label + label_suffix] = style
        drawn.rates.update(out)
    return out


def draw_legend(ax, drawn, rates, notes=()):
    """Shapes by colour and marker, then every rate drawn by its fill and line style, after
    any labelled artist of the panel (a reference curve), then notes (figure_legend)."""
    from matplotlib.lines import Line2D
    handles, labels = ax.get_legend_handles_labels()
    for label, s in drawn.shapes.items():
        handles.append(Line2D([], [], color=s.color, marker=s.marker, ls="-", lw=0.8, ms=4.5))
        labels.append(label)
    for g in sorted(drawn.rates):
        rs = rates[g]
        handles.append(Line2D([], [], color="0.3", marker="o", fillstyle=rs.fill, ls=rs.ls,
                              alpha=rs.alpha, lw=0.8, ms=4.5))
        labels.append(f"$\\dot\\gamma$ = {format_rate(g)}")
    return figure_legend(ax.get_figure(), handles, labels, notes)


def figure_legend(fig, handles, labels, notes=()):
    """The legend in the figure's right margin (five shapes and their rates would cover the
    data inside a panel), notes (str) after its entries, in grey with gid ``note``: a note
    about the data sits where no data can be under it."""
    from matplotlib.lines import Line2D
    handles = list(handles) + [Line2D([], [], ls="none") for _ in notes]
    legend = fig.legend(handles, list(labels) + list(notes), fontsize=7, frameon=False,
                        loc="outside right upper")
    for text in legend.get_texts()[len(legend.get_texts()) - len(notes):]:
        text.set_color("0.3")
        text.set_gid("note")
    return legend


def rates_left_out(rows_of_shape, used=2):
    """{shape label: [rates beyond the `used` smallest]} for the shapes that have more."""
    out = {}
    for label, sub in rows_of_shape.items():
        rates = [g for g, _ in by_rate(sub)]
        if len(rates) > used:
            out[label] = rates[used:]
    return out


def panel_note(ax, text, x=0.98, y=0.02, ha="right", va="bottom"):
    """A small grey note inside the panel (axes coordinates); gid ``note``."""
    return ax.text(x, y, text, transform=ax.transAxes, ha=ha, va=va, fontsize=6.5,
                   color="0.3", gid="note")


def draw_jamming_arrows(ax, estimates, styles):
    """Arrows at phi_J on the x axis, in each shape's colour (Figs. 9, 10, 12)."""
    for label, est in estimates.items():
        if label in styles and finite(est.phi_J):
            ax.annotate("", xy=(est.phi_J, 0.0), xytext=(est.phi_J, 0.09),
                        xycoords=ax.get_xaxis_transform(),
                        arrowprops={"arrowstyle": "-|>", "color": styles[label].color,
                                    "lw": 1.0})


def draw_isolated_marker(ax, style, value):
    """The isolated particle's value (Figs. 9, 10) as a marker on the left edge of the axes,
    in the shape's style: its height is data, its place is not, so the phi axis keeps the
    data's range. gid ``isolated:{shape label}``."""
    (line,) = ax.plot([0.0], [value], transform=ax.get_yaxis_transform(), marker=style.marker,
                      color=style.color, mfc=style.color, ms=6, mec="k", mew=0.6, ls="none",
                      zorder=5, clip_on=False)
    line.set_gid(f"isolated:{style.label}")
    return line


def phi_ticks(*axes, most=PHI_TICKS):
    """At most `most` major ticks on the x (phi) axis of each of axes, at 1, 2, 2.5 or 5
    times a power of ten, labelled with as many decimals as tell them apart and no offset:
    matplotlib's default locator fits its tick count to the axis length, and on a span of a
    few hundredths (phi 0.70 to 0.73) its labels (0.700, 0.705, ...) run into each other."""
    from matplotlib.ticker import MaxNLocator, ScalarFormatter
    for ax in axes:
        ax.xaxis.set_major_locator(MaxNLocator(nbins=most - 1, steps=[1, 2, 2.5, 5, 10],
                                               min_n_ticks=3))
        ax.xaxis.set_major_formatter(ScalarFormatter(useOffset=False))


def _plain(v, _pos=None):
    """A tick label: v in the shortest form (%g)."""
    return f"{v:g}"


def plain_log_ticks(ax, decades=2.0, plain=(1e-2, 1e5)):
    """Tick labels on every log axis of ax that spans fewer than `decades` decades, where
    matplotlib would label the minor ticks as powers of ten (2x10^1, 3x10^1): inside the
    range `plain`, plain numbers (20, 30, 50) at the major ticks and at the minor ticks of
    mantissa 2, 3, 5 (every mantissa below half a decade); outside it, where plain numbers
    grow long (0.0002), the powers of ten of the major ticks only, if two or more of them
    are in view. Call once the limits are set."""
    from matplotlib.ticker import FuncFormatter, NullFormatter
    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        lo, hi = sorted(lim)
        if axis.get_scale() != "log" or lo <= 0 or math.log10(hi / lo) >= decades:
            continue
        span = math.log10(hi / lo)
        if plain[0] <= lo and hi <= plain[1]:
            shown = set(range(1, 10)) if span < 0.5 else {2, 3, 5}
            axis.set_major_formatter(FuncFormatter(_plain))
            axis.set_minor_formatter(FuncFormatter(lambda v, _pos=None, shown=shown:
                                                   _plain(v) if _mantissa(v) in shown else ""))
        elif math.floor(math.log10(hi) + 1e-9) - math.ceil(math.log10(lo) - 1e-9) >= 1:
            axis.set_minor_formatter(NullFormatter())


def _mantissa(v):
    """The leading digit of v when v is a digit times a power of ten, else 0."""
    m = v / 10 ** math.floor(math.log10(v) + 1e-9)
    return round(m) if abs(m - round(m)) < 1e-6 else 0
