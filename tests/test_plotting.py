"""plotting: every figure builds from a synthetic summary or a real tiny run; the isolated
curves are Eqs. (21)-(23); without matplotlib the command exits 2 with the install hint."""

import csv
import math
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from sheargear.viz import figures as plotting

from sheargear.model import shapes
from sheargear.analysis.summary import COLUMNS
from sheargear.cli import plot as plot_cli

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
    data = open(path, "rb").read()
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
    assert res.output.strip() == 'error: plotting needs matplotlib: pip install "sheargear[plot]"'
    assert not out.exists()


def test_bad_inputs_exit_2(summary_csv, tmp_path):
    r = CliRunner()
    res = r.invoke(plot_cli.plot, [summary_csv, "-f", "rheology", "-o", str(tmp_path / "a.gif")])
    assert res.exit_code == 2 and "suffix" in res.output
    res = r.invoke(plot_cli.plot, ["-f", "rheology", "-o", str(tmp_path / "a.png")])
    assert res.exit_code == 2 and "summary CSV" in res.output
    res = r.invoke(plot_cli.plot, [summary_csv, "-f", "contacts", "-o", str(tmp_path / "a.png")])
    assert res.exit_code == 2 and "run files" in res.output
    one_rate = write_csv(synthetic_rows(rates=(1e-5,)), tmp_path / "one.csv")
    res = r.invoke(plot_cli.plot, [one_rate, "-f", "jamming", "-o", str(tmp_path / "j.png")])
    assert res.exit_code == 2 and "phi_J" in res.output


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
