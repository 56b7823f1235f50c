"""the run-file figures: time series of a run, contact maps (Fig. 14) and correlations along
the director (Figs. 15-16), from one or more run files (read through sheargear.open)."""

import numpy as np

from sheargear.analysis.snapshots import FOURFOLD_C

from .canvas import new_figure
from .curves import COLORS, MARKERS
from .data import as_run, run_analysis, run_meta

__all__ = ["fig_contacts", "fig_correlations", "fig_timeseries"]


def fig_timeseries(paths, notes):
    """p, Z, S_m and -theta_dot/gamma_dot vs strain; the discarded transient shaded, the
    steady-state means dashed (S_m from the averaged moments, Eq. 18)."""
    from sheargear.analysis.order import order_parameter
    fig = new_figure(6.0, 7.0)
    axes = fig.subplots(4, 1, sharex=True)
    transients = set()
    runs = [as_run(p) for p in paths]
    for n, run in enumerate(runs):
        cfg, C, label = run_meta(run)
        ts = run.series
        if len(ts["strain"]) == 0:
            notes.append(f"{run.path}: no committed samples")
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
    ms = sorted({run_meta(run)[1] < FOURFOLD_C for run in runs})
    s_label = " / ".join("$S_4$ (4-fold)" if f else "$S_2$" for f in ms)
    labels = ["pressure $p$ [$k_e/D^2$]", "$Z$", s_label, "$-\\dot\\theta/\\dot\\gamma$"]
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
    fig.suptitle("shaded: discarded transient; dashed: steady-state mean "
                 "($S_m$ from the averaged moments, Eq. 18)", fontsize=8)
    axes[-1].set_xlabel("strain $\\gamma$")
    axes[0].legend(fontsize=7, frameon=False)
    return fig


def _director_m(res, C):
    return int(res.get("m_director", 4 if C < FOURFOLD_C else 2))


def fig_contacts(paths, notes):
    """Fig. 14: g~(x~, y~) (log scale) and G~_m(x~, y~) in the particle frame, one row per
    run; m = 2, or 4 for 4-fold shapes. The particle (width 1) is outlined at the origin."""
    from matplotlib.colors import LogNorm
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    from .render import body_path
    fig = new_figure(7.4, 3.3 * len(paths))
    axes = np.atleast_2d(fig.subplots(len(paths), 2))
    for (a, b), path in zip(axes, paths):
        run = as_run(path)
        _, C, label = run_meta(run)
        res = run_analysis(run, notes)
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
            notes.append(f"{run.path}: no contacts in the map")
        im = b.imshow(np.ma.masked_invalid(G.T), origin="lower", extent=ext, cmap="RdBu",
                      vmin=-1, vmax=1)
        fig.colorbar(im, ax=b, shrink=0.85).set_label(f"$\\tilde G_{m}$", fontsize=8)
        verts, codes = body_path(run.arms)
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
        run = as_run(path)
        _, C, label = run_meta(run)
        res = run_analysis(run, notes)
        m = _director_m(res, C)
        ms.add(m)
        r = np.asarray(res["r"])
        kw = {"color": COLORS[n % len(COLORS)], "marker": MARKERS[n % len(MARKERS)], "ms": 3.5,
              "markevery": 5, "lw": 0.9}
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
