"""plotting: every figure builds from a synthetic summary or a real tiny run; the isolated
curves are Eqs. (21)-(23); without matplotlib the command exits 2 with the install hint."""

import csv
import itertools
import math
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from sheargear.analysis.summary import COLUMNS
from sheargear.cli import plot as plot_cli
from sheargear.model import shapes
from sheargear.viz import figures as plotting

pytest.importorskip("matplotlib")

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

# (shape label, shape_name, alpha, beta, phi_J of the synthetic rheology)
SYNTHETIC_SHAPES = (
    ("cross(alpha=4,beta=0.5)", "cross", 4.0, 0.5, 0.74),
    ("rod(alpha=4)", "rod", 4.0, float("nan"), 0.86),
    ("cross(alpha=4,beta=1)", "cross", 4.0, 1.0, 0.67),
)


def synthetic_rows(shape_table=SYNTHETIC_SHAPES[:2], rates=(1e-5, 1e-4), n_phi=9):
    """Summary rows with the paper's qualitative rheology (Sec. 5.1), all columns present.

    p = gamma_dot A / (phi_J - phi)^2 below phi_J (Newtonian: p/gamma_dot the same at both
    rates), plus a yield stress above; Z = 6 (phi / (phi_J + 0.01))^3, so Z_iso is crossed
    0.01 above phi_J. The other observables are smooth, plausible functions of phi.
    """
    rows = []
    for label, name, alpha, beta, phi_J in shape_table:
        shape = shapes.build_shape(name, **({"alpha": alpha} if math.isnan(beta)
                                            else {"alpha": alpha, "beta": beta}))
        C = min(shape.C, 1.0)
        for gd in rates:
            for phi in np.linspace(phi_J - 0.16, phi_J + 0.04, n_phi):
                eta = 0.05 / max(phi_J - phi, 0.02) ** 2
                p = gd * eta + (0.02 * (phi - phi_J) if phi > phi_J else 0.0)
                row = {"shape": label, "shape_name": name, "alpha": alpha, "beta": beta,
                       "N": 512, "phi": phi, "gamma_dot": gd, "dt": 0.02, "integrator": "heun",
                       "strain": 100.0, "transient": 10.0, "seed": 1,
                       "output": f"{name}_{phi:.3f}_{gd:g}.h5"}
                values = {
                    "pressure": p, "p_over_gamma_dot": p / gd, "pxx": p, "pxy": -0.3 * p,
                    "pyy": p, "sigma_d": 0.3 * p, "mu": 0.1 + 0.3 * phi * shape.convexity,
                    "energy": 1e-3 * p, "Z": 6.0 * (phi / (phi_J + 0.01)) ** 3,
                    "rotation": 0.5 * math.sqrt(1 - C * C) + 0.1 * math.sin(4 * phi),
                    "rotation_net": 0.5 * math.sqrt(1 - C * C) + 0.1 * math.sin(4 * phi),
                    "S2": 0.0 if C < 1e-9 else 0.3 + 0.3 * phi, "theta2": 0.2 * phi,
                    "S4": 0.05 + 0.1 * phi, "theta4": 0.1 * phi,
                }
                for k, _ in COLUMNS:
                    row[k] = values[k]
                    row[f"{k}_err"] = 0.02 * abs(values[k]) + 1e-4
                row.update(n_samples=1000, correlation_strain=0.5, reliable=True, notes="",
                           wall_seconds=1.0)
                rows.append(row)
    return rows


def write_csv(rows, path):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return str(path)


def assert_image(path, magic=PNG_MAGIC):
    with open(path, "rb") as fh:
        data = fh.read()
    assert data[: len(magic)] == magic
    assert len(data) > 1024


@pytest.fixture(scope="module")
def summary_csv(tmp_path_factory):
    return write_csv(synthetic_rows(), tmp_path_factory.mktemp("sum") / "sweep.summary.csv")


SUMMARY_FIGURES = [k for k, v in plotting.FIGURES.items() if v.kind == "summary"]


@pytest.mark.parametrize("name", SUMMARY_FIGURES)
def test_summary_figures_write_png(name, summary_csv, tmp_path):
    out = tmp_path / f"{name}.png"
    res = CliRunner().invoke(plot_cli.plot, [summary_csv, "--figure", name, "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert_image(out)


def test_two_csvs_and_pdf_svg(tmp_path):
    a = write_csv(synthetic_rows(SYNTHETIC_SHAPES[:1]), tmp_path / "a.csv")
    b = write_csv(synthetic_rows(SYNTHETIC_SHAPES[2:]), tmp_path / "b.csv")
    for suffix, magic in ((".pdf", b"%PDF"), (".svg", b"<?xml")):
        out = tmp_path / f"fig{suffix}"
        res = CliRunner().invoke(plot_cli.plot, [a, b, "-f", "order", "-o", str(out)])
        assert res.exit_code == 0, res.output
        assert_image(out, magic)


def test_jamming_points_and_fit():
    """phi_J of the synthetic data lies in its bracket: phi_1 is the last phi below phi_J
    where the rates agree, phi_2 = phi_J + 0.01 where Z = 6 by construction."""
    rows = synthetic_rows()
    pts = plotting.jamming_points(rows)
    assert [p["shape"] for p in pts] == [s[0] for s in SYNTHETIC_SHAPES[:2]]
    for p, (_, name, alpha, beta, phi_J) in zip(pts, SYNTHETIC_SHAPES):
        assert p["phi_2"] == pytest.approx(phi_J + 0.01, abs=2e-3)  # linear interpolation of a cubic
        assert p["phi_1"] <= phi_J + 1e-12 and p["phi_1"] > phi_J - 0.03
        assert p["convexity"] == pytest.approx(
            shapes.build_shape(name, **({"alpha": alpha} if math.isnan(beta) else
                                        {"alpha": alpha, "beta": beta})).convexity)
    slope, icpt, err = plotting.linear_fit([0.0, 1.0, 2.0], [1.0, 3.0, 5.0])
    assert (slope, icpt) == pytest.approx((2.0, 1.0)) and err == pytest.approx(0.0, abs=1e-12)
    assert math.isnan(plotting.linear_fit([0.5], [0.7])[0])


def test_friction_at_jamming_interpolates_mu():
    rows = synthetic_rows()
    for p in plotting.friction_at_jamming(rows):
        convexity = p["convexity"]
        # mu = 0.1 + 0.3 phi A/A_env is linear in phi: interpolation is exact
        assert p["mu_J"] == pytest.approx(0.1 + 0.3 * p["phi_J"] * convexity, rel=1e-12)
        assert p["mu_1"] == pytest.approx(0.1 + 0.3 * p["phi_1"] * convexity, rel=1e-12)


def test_isolated_curves_are_eqs_21_to_23():
    d = plotting.isolated_curves()
    C = d["C"]
    assert C[0] == 0.0 and C[-1] == 1.0
    np.testing.assert_allclose(d["rotation"], 0.5 * np.sqrt(1 - C**2), rtol=1e-14)
    inner = C > 0
    # Eq. (22) as printed cancels digits at small C (1 - sqrt(1 - C^2) ~ C^2/2): it is good to
    # about eps / C absolute, hence atol
    np.testing.assert_allclose(d["S2"][inner], (1 - np.sqrt(1 - C[inner] ** 2)) / C[inner],
                               rtol=1e-12, atol=1e-13)
    a, b = 4.0, d["beta_eq23"]
    eq23 = ((4 * a * (1 - b) + 3 * np.pi * a**2 * (1 - b**2) + 4 * a**3 * (1 - b**3))
            / (3 * np.pi - 8 + 12 * a * (1 + b) + 3 * np.pi * a**2 * (1 + b**2) + 4 * a**3 * (1 + b**3)))
    np.testing.assert_allclose(d["C_eq23"], eq23, rtol=1e-14)
    # the exact union agrees with Eq. (23) where it holds (beta >= 1/alpha)
    valid = d["beta"] >= 0.25
    eq23_at = np.interp(d["beta"][valid], b, eq23)
    np.testing.assert_allclose(d["C_shape"][valid], eq23_at, atol=2e-3)  # interpolation error
    for beta, C_m in zip(d["marked_beta"], d["marked_C"]):
        assert C_m == pytest.approx(shapes.cross_C_eq23(4.0, beta), abs=1e-9)
    np.testing.assert_allclose(d["marked_beta"], (0.25, 0.5, 1.0))


def test_isolated_figure_plots_those_curves(tmp_path):
    fig = plotting.make_figure("isolated")
    lines = {ln.get_gid(): ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid()}
    C, r = lines["rotation"].get_data()
    np.testing.assert_allclose(r, 0.5 * np.sqrt(1 - np.asarray(C) ** 2), rtol=1e-14)
    C, S = lines["S2"].get_data()
    C, S = np.asarray(C)[1:], np.asarray(S)[1:]
    np.testing.assert_allclose(S, (1 - np.sqrt(1 - C**2)) / C, rtol=1e-12, atol=1e-13)
    beta, C = lines["C_eq23"].get_data()
    np.testing.assert_allclose(C, [shapes.cross_C_eq23(4.0, x) for x in beta], rtol=1e-14)
    out = tmp_path / "iso.png"
    res = CliRunner().invoke(plot_cli.plot, ["--figure", "isolated", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert_image(out)


def test_without_matplotlib_exits_2_with_hint(monkeypatch, summary_csv, tmp_path):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    out = tmp_path / "x.png"
    res = CliRunner().invoke(plot_cli.plot, [summary_csv, "-f", "rheology", "-o", str(out)])
    assert res.exit_code == 2
    # the installed package's extra and a source checkout's editable install, both named
    assert res.output.strip() == ('error: plotting needs matplotlib: pip install '
                                  '"sheargear[plot]" (in a source checkout: pip install -e '
                                  '".[plot]")')
    assert not out.exists()


def test_bad_inputs_exit_2(summary_csv, tmp_path):
    r = CliRunner()
    res = r.invoke(plot_cli.plot, [summary_csv, "-f", "rheology", "-o", str(tmp_path / "a.gif")])
    assert res.exit_code == 2 and "suffix" in res.output
    res = r.invoke(plot_cli.plot, ["-f", "rheology", "-o", str(tmp_path / "a.png")])
    assert res.exit_code == 2 and "summary CSV" in res.output
    res = r.invoke(plot_cli.plot, [summary_csv, "-f", "contacts", "-o", str(tmp_path / "a.png")])
    assert res.exit_code == 2 and "run files" in res.output
    res = r.invoke(plot_cli.plot, [str(tmp_path), "-f", "rheology", "-o", str(tmp_path / "d.png")])
    assert res.exit_code == 2 and "summary.csv" in res.output
    assert len(res.output.strip().splitlines()) == 1


# ----------------------------------------------------------------------------------------------
# run-file figures, from a real tiny run
# ----------------------------------------------------------------------------------------------



@pytest.mark.parametrize("name", ["timeseries", "contacts", "correlations"])
def test_run_figures_write_png(name, run_file, tmp_path):
    out = tmp_path / f"{name}.png"
    res = CliRunner().invoke(plot_cli.plot, [run_file, "-f", name, "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert_image(out)


def test_analysis_from_file_matches_on_the_fly(run_file, tmp_path):
    """With an /analysis group (as `sheargear analyze` writes it) the figure reads it; without
    one it computes the same arrays from the snapshots after the transient."""
    import shutil

    import h5py
    computed = plotting.run_analysis(run_file)
    assert computed["source"] == "computed"
    copy = tmp_path / "with_analysis.h5"
    shutil.copy(run_file, copy)
    with h5py.File(copy, "a") as f:
        g = f.create_group("analysis")
        for k, v in computed.items():
            if np.ndim(v) and k != "source":
                g.create_dataset(k, data=np.asarray(v))
            elif k != "source":
                g.attrs[k] = v
    stored = plotting.run_analysis(str(copy))
    assert stored["source"] == "file"
    for k in ("contact_x", "contact_g", "contact_G2", "r", "g_x", "G2_y"):
        np.testing.assert_array_equal(stored[k], computed[k])
    fig = plotting.make_figure("contacts", [str(copy)])
    assert len(fig.axes) >= 2


@pytest.mark.parametrize("figure", ["rotation", "rotation-order"])
def test_rotation_figures_show_the_net_angle_estimator(figure):
    """Figs. 9 and 11 draw rotation_net (net unwrapped angles) where every row has it, and
    the time average of theta_dot, with a note, where some row lacks it: the curves' y values
    are the column's, set apart here by an offset between the two columns."""
    from sheargear.viz import orientation
    rows = synthetic_rows(SYNTHETIC_SHAPES[:1])
    for r in rows:
        r["rotation_net"] = r["rotation"] + 1.0
    draw = {"rotation": orientation.fig_rotation,
            "rotation-order": orientation.fig_rotation_order}[figure]

    def drawn_y(rows, notes):
        fig = draw(rows, notes)
        ys = [y for line in fig.axes[0].lines for y in np.atleast_1d(line.get_ydata())]
        return ys
    notes = []
    ys = drawn_y(rows, notes)
    assert notes == []
    assert max(ys) > 1.0 + min(r["rotation"] for r in rows)   # the offset column is drawn
    rows[0]["rotation_net"] = float("nan")
    notes = []
    ys = drawn_y(rows, notes)
    assert any("rotation_net" in n for n in notes)
    assert max(ys) < 1.0 + min(r["rotation"] for r in rows)


# ----------------------------------------------------------------------------------------------
# every rate, graceful panels, the isolated value at the edge, tick labels, sweep directories
# ----------------------------------------------------------------------------------------------

THREE_RATES = (1e-5, 1e-4, 1e-3)


def series(ax):
    """{(shape, gamma_dot): (x, y)} of the per-rate series drawn on ax (their gids)."""
    out = {}
    for line in ax.get_lines():
        gid = line.get_gid() or ""
        if gid.startswith("series:"):
            shape, g = gid[len("series:"):].rsplit("|", 1)
            out[(shape, float(g))] = (np.asarray(line.get_xdata()), np.asarray(line.get_ydata()))
    return out


def notes_in(ax):
    """The notes of a panel: in it, or after the entries of its figure's legend."""
    texts = list(ax.texts) + [t for lg in ax.get_figure().legends for t in lg.get_texts()]
    return [t.get_text() for t in texts if t.get_gid() == "note"]


# (figure, index of its per-phi axes)
RATE_PANELS = [("rheology", 0), ("rheology", 1), ("friction", 0), ("rotation", 0),
               ("order", 0), ("rotation-order", 0), ("director", 0)]


@pytest.mark.parametrize("name,k", RATE_PANELS)
def test_every_rate_is_drawn(name, k):
    """One series per (shape, rate) of the input, three rates each, and one errorbar
    container per series: none dropped."""
    rows = synthetic_rows(rates=THREE_RATES)
    pairs = {(r["shape"], r["gamma_dot"]) for r in rows}
    fig = plotting.FIGURES[name].build(rows, [])
    ax = fig.axes[k]
    assert set(series(ax)) == pairs
    assert len(ax.containers) == len(pairs)
    legend = [t.get_text() for lg in fig.legends for t in lg.get_texts()]
    if k == 0:   # the legend names each rate
        for g in ("$10^{-5}$", "$10^{-4}$", "$10^{-3}$"):
            assert any(g in t for t in legend), legend


def test_series_hold_the_rows_values():
    """The p/gamma_dot series of each rate are the rows' values at that rate, by phi."""
    rows = synthetic_rows(rates=THREE_RATES)
    fig = plotting.FIGURES["rheology"].build(rows, [])
    drawn = series(fig.axes[0])
    for (shape, g), (x, y) in drawn.items():
        sub = sorted((r for r in rows if r["shape"] == shape and r["gamma_dot"] == g),
                     key=lambda r: r["phi"])
        np.testing.assert_allclose(x, [r["phi"] for r in sub], rtol=1e-12)
        np.testing.assert_allclose(y, [r["p_over_gamma_dot"] for r in sub], rtol=1e-12)


def test_rates_beyond_two_are_named_where_phi_1_uses_two():
    """phi_1 compares the two smallest rates: with three, the panel and the notes name the
    third; with two, no such note."""
    notes = []
    fig = plotting.FIGURES["rheology"].build(synthetic_rows(rates=THREE_RATES), notes)
    (note,) = notes_in(fig.axes[0])
    assert "not used" in note and "$10^{-3}$" in note and "$10^{-5}$" not in note
    assert any("not used" in n and "0.001" in n for n in notes)
    fig = plotting.FIGURES["rheology"].build(synthetic_rows(), [])
    assert notes_in(fig.axes[0]) == []


def test_flow_curves_hold_p_over_gamma_dot_per_phi(tmp_path):
    """One curve per (shape, phi): x the rates at that phi, y the synthetic rheology's
    p/gamma_dot = 0.05/max(phi_J - phi, 0.02)^2 + 0.02 (phi - phi_J)_+ / gamma_dot."""
    rows = synthetic_rows(rates=THREE_RATES)
    fig = plotting.make_figure("flow", [write_csv(rows, tmp_path / "flow.csv")])
    curves = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            gid = line.get_gid() or ""
            if gid.startswith("flow:"):
                shape, phi = gid[len("flow:"):].rsplit("|", 1)
                curves[(shape, float(phi))] = line
    pairs = {(r["shape"], float(f"{r['phi']:.10g}")) for r in rows}
    assert set(curves) == pairs
    phi_J = {s[0]: s[4] for s in SYNTHETIC_SHAPES}
    for (shape, phi), line in curves.items():
        g = np.asarray(line.get_xdata())
        np.testing.assert_allclose(g, THREE_RATES, rtol=1e-12)
        expect = (0.05 / max(phi_J[shape] - phi, 0.02) ** 2
                  + 0.02 * max(phi - phi_J[shape], 0.0) / g)
        np.testing.assert_allclose(line.get_ydata(), expect, rtol=1e-9)
    log_axes = [ax for ax in fig.axes if ax.get_xscale() == "log"]
    assert len(log_axes) == len(SYNTHETIC_SHAPES[:2])
    assert all(ax.get_yscale() == "log" for ax in log_axes)


def test_one_rate_panels_degrade_with_a_note(tmp_path):
    """With one rate phi_1, hence phi_J, is undefined: friction's panel (b) says so, no
    panel title claims a dashed phi_1 or phi_J, and jamming draws the bound it has: phi_2
    (Z = 6, by construction 0.01 above the synthetic phi_J) as a downward triangle."""
    rows = synthetic_rows(rates=(1e-5,))
    fig = plotting.FIGURES["friction"].build(rows, [])
    a, b = fig.axes[:2]
    assert "dashed" not in a.get_title(loc="left")
    (note,) = notes_in(b)
    assert note.startswith("$\\phi_J$ undefined") and "two rates" in note
    fig = plotting.FIGURES["rheology"].build(rows, [])
    assert "dashed" not in fig.axes[0].get_title(loc="left")
    assert "$\\phi_2$" in fig.axes[1].get_title(loc="left")   # phi_2 needs one rate
    path = write_csv(rows, tmp_path / "one.csv")
    res = CliRunner().invoke(plot_cli.plot, [path, "-f", "jamming", "-o", str(tmp_path / "j.png")])
    assert res.exit_code == 0, res.output
    fig = plotting.make_figure("jamming", [path])
    ax = fig.axes[0]
    bounds = {ln.get_gid(): ln for ln in ax.get_lines() if (ln.get_gid() or "").startswith("phi_")}
    assert set(bounds) == {f"phi_2:{s[0]}" for s in SYNTHETIC_SHAPES[:2]}
    for label, *_, phi_J in SYNTHETIC_SHAPES[:2]:
        line = bounds[f"phi_2:{label}"]
        assert line.get_marker() == "v"
        assert line.get_ydata()[0] == pytest.approx(phi_J + 0.01, abs=2e-3)
    keyed = [h for h, lab in zip(*ax.get_legend_handles_labels()) if lab.endswith("(one bound)")]
    assert len(keyed) == 2    # each keyed by the open triangle drawn, not the shape's marker
    assert all(h.get_marker() == "v" and h.get_markerfacecolor() == "none" for h in keyed)
    assert any("undefined" in n for n in notes_in(ax))


def test_jamming_without_any_bound_exits_2(tmp_path):
    """One rate (no phi_1) and Z below 6 everywhere (no phi_2): nothing to draw, one line."""
    rows = synthetic_rows(rates=(1e-5,))
    for r in rows:
        r["Z"] = 3.0
    path = write_csv(rows, tmp_path / "none.csv")
    res = CliRunner().invoke(plot_cli.plot, [path, "-f", "jamming", "-o", str(tmp_path / "j.png")])
    assert res.exit_code == 2
    assert res.output.startswith("error: ") and len(res.output.strip().splitlines()) == 1
    assert not (tmp_path / "j.png").exists()


@pytest.mark.parametrize("name", ["rotation", "order"])
def test_isolated_value_at_the_edge_keeps_the_phi_range(name):
    """The isolated particle is a marker on the left edge at its Eq. (21) / (22) height; the
    x axis spans the data's phi (with matplotlib's 5 % margin), not phi = 0."""
    rows = synthetic_rows()
    fig = plotting.FIGURES[name].build(rows, [])
    ax = fig.axes[0]
    phi = [r["phi"] for r in rows]
    lo, hi = ax.get_xlim()
    margin = 0.1 * (max(phi) - min(phi))
    assert min(phi) - margin <= lo <= min(phi) and max(phi) <= hi <= max(phi) + margin
    iso = {ln.get_gid()[len("isolated:"):]: ln.get_ydata()[0] for ln in ax.get_lines()
           if (ln.get_gid() or "").startswith("isolated:")}
    assert len(iso) == 2
    for label, name_, alpha, beta, _ in SYNTHETIC_SHAPES[:2]:
        shape = shapes.build_shape(name_, **({"alpha": alpha} if math.isnan(beta)
                                             else {"alpha": alpha, "beta": beta}))
        C = min(shape.C, 1.0)
        if name == "rotation":
            expect = 0.5 * math.sqrt(1 - C * C)                          # Eq. (21)
        else:   # Eq. (22); a 4-fold shape's isolated order is 0 (uniform rotation)
            expect = 0.0 if shape.C < 1e-9 else (1 - math.sqrt(1 - C * C)) / C
        (value,) = [v for k, v in iso.items() if k.startswith(label.split("(")[0])]
        assert value == pytest.approx(expect, rel=1e-12, abs=1e-15)


def _log_labels(lo, hi, axis="y"):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from sheargear.viz.curves import plain_log_ticks
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.plot([lo, hi] if axis == "x" else [0, 1], [0, 1] if axis == "x" else [lo, hi])
    getattr(ax, f"set_{axis}scale")("log")
    getattr(ax, f"set_{axis}lim")(lo, hi)
    plain_log_ticks(ax)
    fig.canvas.draw()
    ticks = getattr(ax, f"get_{axis}ticklabels")
    return [t.get_text() for t in ticks() + ticks(minor=True) if t.get_text()]


def test_short_log_axes_have_plain_tick_labels():
    """Under two decades plain numbers (20, 30, 50), never 2x10^1; a long axis keeps the
    powers of ten; a short axis of small numbers (rates) keeps its powers of ten only."""
    labels = _log_labels(15.0, 70.0)
    assert {"20", "30", "50"} <= set(labels)
    assert not any("times" in t or "^" in t for t in labels)
    labels = _log_labels(1.5, 120.0)
    assert {"10", "100"} <= set(labels) and not any("^" in t for t in labels)
    assert all("10^" in t for t in _log_labels(1e-3, 1e3))
    labels = _log_labels(8e-5, 1.2e-3, axis="x")
    assert labels and all("10^{-" in t and "times" not in t for t in labels)


def _phi_labels(fig):
    """[[tick label text] of each phi axis of fig, as drawn, in view], [their extents]."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from sheargear.viz.curves import PHI
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    texts, boxes = [], []
    for ax in fig.axes:
        if ax.get_xlabel() != PHI:
            continue
        lo, hi = sorted(ax.get_xlim())
        pad = 1e-9 * (hi - lo)
        shown = sorted((t for t in ax.get_xticklabels()
                        if t.get_text() and lo - pad <= t.get_position()[0] <= hi + pad),
                       key=lambda t: t.get_position()[0])
        texts.append([t.get_text() for t in shown])
        boxes.append([t.get_window_extent(renderer) for t in shown])
    return texts, boxes


@pytest.mark.parametrize("lo, hi", [(0.70, 0.73), (0.700, 0.703), (0.7, 0.7001),
                                    (0.50, 0.80)])
def test_phi_axes_have_few_distinct_tick_labels(lo, hi):
    """On a narrow phi span as on a wide one, every phi axis of the summary figures shows,
    as matplotlib draws it, 2 to 7 tick labels, all different, none overlapping the next,
    with no offset: each label is the phi at its tick."""
    rows = synthetic_rows(SYNTHETIC_SHAPES[:1], n_phi=7)
    p0, p1 = min(r["phi"] for r in rows), max(r["phi"] for r in rows)
    for r in rows:
        r["phi"] = lo + (r["phi"] - p0) / (p1 - p0) * (hi - lo)
    axes = 0
    for name in SUMMARY_FIGURES:
        fig = plotting.FIGURES[name].build(rows, [])
        texts, boxes = _phi_labels(fig)
        axes += len(texts)
        for labels, extents in zip(texts, boxes):
            assert 2 <= len(labels) <= 7 and len(set(labels)) == len(labels), (name, labels)
            assert all(a.x1 < b.x0 for a, b in itertools.pairwise(extents)), (name, labels)
            values = [float(t.replace("\u2212", "-")) for t in labels]
            assert all(lo - (hi - lo) <= v <= hi + (hi - lo) for v in values), (name, labels)
        for ax in fig.axes:
            assert not ax.xaxis.get_offset_text().get_text(), name
    assert axes == 6   # rheology's two panels, friction's first, rotation, order, director


def test_sweep_directories_are_read_through_their_summary(tmp_path):
    """`plot DIR/ DIR2/` reads DIR/summary.csv: the same series as the CSVs themselves."""
    d1, d2 = tmp_path / "a", tmp_path / "b"
    d1.mkdir()
    d2.mkdir()
    write_csv(synthetic_rows(SYNTHETIC_SHAPES[:1]), d1 / "summary.csv")
    write_csv(synthetic_rows(SYNTHETIC_SHAPES[2:]), d2 / "summary.csv")
    out = tmp_path / "r.png"
    res = CliRunner().invoke(plot_cli.plot, [f"{d1}/", str(d2), "-f", "rheology", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert_image(out)
    by_dir = series(plotting.make_figure("rheology", [d1, d2]).axes[0])
    by_csv = series(plotting.make_figure("rheology", [d1 / "summary.csv",
                                                      d2 / "summary.csv"]).axes[0])
    assert set(by_dir) == set(by_csv) and len(by_dir) == 4
    for k in by_dir:
        np.testing.assert_array_equal(by_dir[k][1], by_csv[k][1])
