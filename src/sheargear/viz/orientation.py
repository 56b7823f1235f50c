"""the orientation figures: rotation (Fig. 9), order (Fig. 10), rotation against order
(Fig. 11) and director (Fig. 12) from summaries; the isolated particle (Fig. 3) from the
shapes alone."""

import numpy as np

from sheargear.analysis.shape_trends import (
    PAPER_ALPHA,
    finite,
    is_fourfold,
    isolated_curves,
    jamming_estimates,
    rows_by_shape,
    shape_of,
)

from .canvas import new_figure
from .curves import (
    PHI,
    ROTATION,
    Drawn,
    draw_isolated_marker,
    draw_jamming_arrows,
    draw_legend,
    draw_rates,
    phi_ticks,
    rate_styles,
    shape_styles,
)
from .data import need_columns, plain_number

__all__ = ["fig_director", "fig_isolated", "fig_order", "fig_rotation", "fig_rotation_order",
           "rotation_column"]


def rotation_column(rows, notes):
    """The column that estimates -<theta_dot>/gamma_dot: ``rotation_net`` (each particle's net,
    unwrapped rotation over the window, where the elastic oscillations of theta_dot telescope
    away: the same mean with a smaller error) when every row has it, else ``rotation`` (the time
    average of theta_dot), with a note."""
    if rows and all(finite(r.get("rotation_net")) for r in rows):
        return "rotation_net"
    notes.append("rotation: some rows have no rotation_net; the time average of theta_dot shown")
    return "rotation"


def fig_rotation(rows, notes):
    """Fig. 9: -<theta_dot>/gamma_dot vs phi at every rate (net-angle estimator,
    `rotation_column`); the isolated particle (Eq. 21) at the left edge; 1/2."""
    from sheargear.model.shapes import isolated_rotation
    need_columns(rows, ("rotation",), "rotation")
    column = rotation_column(rows, notes)
    styles, rates, est = shape_styles(rows), rate_styles(rows), jamming_estimates(rows, [])
    fig = new_figure(6.0, 3.3)
    ax = fig.add_subplot()
    drawn = Drawn()
    for label, sub in rows_by_shape(rows).items():
        draw_rates(ax, sub, styles[label], column, rates, drawn)
        shape = shape_of(sub[0])
        if shape is None:
            notes.append(f"{label}: shape not rebuilt (custom?): no isolated value")
        else:
            draw_isolated_marker(ax, styles[label], float(isolated_rotation(min(shape.C, 1.0))))
    ax.axhline(0.5, color="0.4", ls="--", lw=0.8)
    draw_jamming_arrows(ax, est, styles)
    ax.set(xlabel=PHI, ylabel=ROTATION)
    phi_ticks(ax)
    ax.set_title("left edge: isolated particle, Eq. (21); dashed: 1/2", fontsize=8, loc="left")
    draw_legend(ax, drawn, rates)
    return fig


def _order_column(shape, kind):
    """('S4', ' ($S_4$)') for 4-fold shapes, else ('S2', '')."""
    m = 4 if is_fourfold(shape) else 2
    sym = "S" if kind == "S" else "\\theta"
    return f"{'S' if kind == 'S' else 'theta'}{m}", (f" (${sym}_4$)" if m == 4 else "")


def fig_order(rows, notes):
    """Fig. 10: S_2 vs phi (S_4 for 4-fold shapes) at every rate, the isolated particle
    (Eq. 22) at the left edge."""
    from sheargear.model.shapes import isolated_order
    need_columns(rows, ("S2", "S4"), "order")
    styles, rates, est = shape_styles(rows), rate_styles(rows), jamming_estimates(rows, [])
    fig = new_figure(6.0, 3.3)
    ax = fig.add_subplot()
    drawn, any4 = Drawn(), False
    for label, sub in rows_by_shape(rows).items():
        shape = shape_of(sub[0])
        col, suffix = _order_column(shape, "S")
        any4 |= bool(suffix)
        draw_rates(ax, sub, styles[label], col, rates, drawn, label_suffix=suffix)
        if shape is None:
            notes.append(f"{label}: shape not rebuilt (custom?): S_2 shown, no isolated value")
        else:  # an isolated 4-fold particle rotates uniformly: S_m = 0 for all m
            iso = 0.0 if is_fourfold(shape) else float(isolated_order(min(shape.C, 1.0)))
            draw_isolated_marker(ax, styles[label], iso)
    draw_jamming_arrows(ax, est, styles)
    ax.set(xlabel=PHI, ylabel="$S_2$" + (" ($S_4$ for 4-fold shapes)" if any4 else ""))
    phi_ticks(ax)
    ax.set_title("left edge: isolated particle, Eq. (22)", fontsize=8, loc="left")
    draw_legend(ax, drawn, rates)
    return fig


def fig_rotation_order(rows, notes):
    """Fig. 11: -<theta_dot>/gamma_dot vs S_2 (S_4 for 4-fold shapes), parametric in phi.

    The grey curve is the isolated particle, Eqs. (21)-(22) with C eliminated:
    -<theta_dot>/gamma_dot = (1 - S_2^2) / (2 (1 + S_2^2)).
    """
    need_columns(rows, ("rotation", "S2", "S4"), "rotation-order")
    column = rotation_column(rows, notes)
    styles, rates = shape_styles(rows), rate_styles(rows)
    fig = new_figure(6.0, 3.3)
    ax = fig.add_subplot()
    S = np.linspace(0.0, 1.0, 101)
    ax.plot(S, 0.5 * (1 - S**2) / (1 + S**2), color="0.6", lw=1.0, label="isolated, Eqs. (21)-(22)")
    drawn, any4 = Drawn(), False
    for label, sub in rows_by_shape(rows).items():
        col, suffix = _order_column(shape_of(sub[0]), "S")
        any4 |= bool(suffix)
        draw_rates(ax, sub, styles[label], column, rates, drawn, xcol=col, label_suffix=suffix)
    ax.axhline(0.5, color="0.4", ls="--", lw=0.8)
    ax.set(xlabel="$S_2$" + (" ($S_4$ for 4-fold shapes)" if any4 else ""), ylabel=ROTATION)
    draw_legend(ax, drawn, rates)
    return fig


def fig_director(rows, notes):
    """Fig. 12: theta_2 vs phi (theta_4 for 4-fold shapes) at every rate."""
    need_columns(rows, ("theta2", "theta4"), "director")
    styles, rates, est = shape_styles(rows), rate_styles(rows), jamming_estimates(rows, [])
    fig = new_figure(6.0, 3.3)
    ax = fig.add_subplot()
    drawn, any4 = Drawn(), False
    for label, sub in rows_by_shape(rows).items():
        col, suffix = _order_column(shape_of(sub[0]), "theta")
        any4 |= bool(suffix)
        draw_rates(ax, sub, styles[label], col, rates, drawn, label_suffix=suffix)
    ax.axhline(0.0, color="0.6", lw=0.6)
    draw_jamming_arrows(ax, est, styles)
    ax.set(xlabel=PHI, ylabel="director $\\theta_2$" + (" ($\\theta_4$ for 4-fold)" if any4 else "")
           + " [rad]")
    phi_ticks(ax)
    draw_legend(ax, drawn, rates)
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
           label="$\\beta$ = " + ", ".join(plain_number(x) for x in d["marked_beta"]), gid="marked_C")
    a.axvline(1.0 / alpha, color="0.6", ls=":", lw=0.8)
    a.text(1.0 / alpha, 0.03, " $\\beta = 1/\\alpha$", fontsize=7, color="0.4")
    a.set(xlabel="cross aspect ratio $\\beta = L'/L$", ylabel="$C = \\Delta I/I$",
          xlim=(0, 1.02), ylim=(0, 1.02))
    a.set_title(f"(a) crosses, $\\alpha$ = {plain_number(alpha)}", fontsize=8, loc="left")
    a.legend(fontsize=7, frameon=False)
    b.plot(d["C"], d["rotation"], "-", color="C0", lw=1.2, label=ROTATION + ", Eq. (21)",
           gid="rotation")
    b.plot(d["C"], d["S2"], "--", color="C1", lw=1.2, label="$S_2$, Eq. (22)", gid="S2")
    b.plot(d["marked_C"], d["marked_rotation"], "o", color="C0", ms=6, ls="none",
           gid="marked_rotation")
    b.plot(d["marked_C"], d["marked_S2"], "s", color="C1", ms=6, ls="none", gid="marked_S2")
    for c, r, bt in zip(d["marked_C"], d["marked_rotation"], d["marked_beta"]):
        b.annotate(f"$\\beta$={plain_number(bt)}", (c, r), textcoords="offset points", xytext=(3, 4),
                   fontsize=6.5)
    b.set(xlabel="$C = \\Delta I/I$", ylabel="isolated particle", xlim=(-0.02, 1.02),
          ylim=(0, 1.02))
    b.set_title("(b) isolated particle", fontsize=8, loc="left")
    b.legend(fontsize=7, frameon=False, loc="upper left")
    fig.sheargear_data = d
    return fig
