"""render --color pressure|Z|theta_dot: the colour of every drawn particle is its virial
pressure share, contact number or rotation rate, each checked against a value found another
way (a loop over the contact list, the time series, the kernels' own theta_dot); a run that
lacks the fields says which snapshot_fields to set; the offset label at a whole strain."""

import numpy as np
import pytest
from click.testing import CliRunner

from sheargear.cli import plot as plot_cli
from sheargear.config import load_config
from sheargear.model.probe import forces_at
from sheargear.runs import output, reader
from sheargear.runs.driver import run

pytest.importorskip("matplotlib")
from sheargear.viz import render

BASE = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 24, "phi": 0.65,
        "gamma_dot": 0.01, "dt": 0.02, "integrator": "heun", "strain": 0.2,
        "transient": 0.05, "sample_interval": 0.01, "snapshot_interval": 0.05, "seed": 5}


@pytest.fixture(scope="module")
def files(warm, tmp_path_factory):
    """Runs with both fields, with forces only and with none: {name: path}."""
    d = tmp_path_factory.mktemp("render_fields")
    out = {}
    for name, fields in (("both", ["forces", "contacts"]), ("forces", ["forces"]),
                         ("plain", None)):
        path = d / f"{name}.h5"
        cfg = dict(BASE, output=str(path))
        if fields:
            cfg["snapshot_fields"] = fields
        run(load_config(cfg), quiet=True)
        out[name] = str(path)
    return out


def _sample_at(path, k):
    """The time-series row of snapshot k (samples fall on every snapshot)."""
    r = reader.open(path)
    ts = output.read_timeseries(path)
    row = int(np.searchsorted(ts["step"], r.snapshots.step[k]))
    assert ts["step"][row] == r.snapshots.step[k]
    return {key: v[row] for key, v in ts.items()}


def test_pressure_shares_sum_to_the_pressure_times_area(files):
    """p_i: a Python loop over the stored contact list gives the same shares; they add up to
    L^2 p of the sample at that step (Eq. 24, the kernels' own sum)."""
    rf = render.read_run(files["both"])
    src = reader.open(files["both"])
    for k in range(len(rf)):
        values = rf.frame(k, "pressure").values
        c = src.contacts(k)
        loop = np.zeros(len(values))
        for i, j, s, f in zip(c.i, c.j, c.separation, c.force):
            share = -0.25 * (s[0] * f[0] + s[1] * f[1])
            loop[i] += share
            loop[j] += share
        assert np.allclose(values, loop, rtol=1e-12, atol=1e-15)
        p = _sample_at(files["both"], k)["pressure"]
        assert values.sum() == pytest.approx(rf.L ** 2 * p, rel=1e-12)


def test_contact_number_colours_are_the_stored_z(files):
    for name in ("both", "forces"):
        rf = render.read_run(files[name])
        sn = reader.open(files[name]).snapshots
        for k in range(len(rf)):
            z = rf.frame(k, "Z").values
            assert np.array_equal(z, sn.z[k])
            assert z.mean() == _sample_at(files[name], k)["Z"]


def test_theta_dot_colours_are_the_kernels_rotation_rates(files):
    """theta_dot_i / gamma_dot from the stored torque: the force evaluation's own theta_dot
    at the snapshot (forces_at, as Simulation.measure), bit for bit; its mean is the sample's."""
    rf = render.read_run(files["forces"])
    cfg = reader.open(files["forces"]).config
    for k in range(len(rf)):
        fr = rf.frame(k, "theta_dot")
        _, theta_dot = forces_at(cfg.system(), fr.pos, fr.box_strain, cfg.gamma_dot)
        assert np.array_equal(fr.values, theta_dot / cfg.gamma_dot)
        assert fr.values.mean() == pytest.approx(_sample_at(files["forces"], k)["theta_dot"],
                                                 rel=1e-12)


@pytest.mark.parametrize("color", ["pressure", "Z", "theta_dot"])
def test_drawn_colours_are_the_values_on_the_colour_bar(files, color):
    """Each particle drawn in the box has the colour of its value on the colour bar's scale,
    and the colour bar names the quantity with its unit."""
    import matplotlib as mpl
    from matplotlib.collections import PathCollection
    from matplotlib.colors import Normalize
    fr = render.read_run(files["both"]).frame(-1, color)
    fig = render.snapshot_figure(fr, color)
    colors, scale = render.particle_colors(fr, color)
    expected = mpl.colormaps[scale.cmap](Normalize(scale.vmin, scale.vmax)(fr.values))
    assert np.allclose(colors, expected)
    ax, bar = fig.axes
    box = next(c for c in ax.collections if isinstance(c, PathCollection))
    idx, _ = render.image_translations(fr.pos[:, :2], fr.reach, fr.L, fr.offset)
    assert np.allclose(box.get_facecolors(), colors[idx])
    assert bar.get_ylim() == pytest.approx((scale.vmin, scale.vmax))
    label = bar.get_ylabel()
    assert {"pressure": "[$k_e$]", "Z": "$z_i$", "theta_dot": "/\\dot\\gamma"}[color] in label
    if color == "theta_dot":
        assert scale.vmin == -scale.vmax   # centred on no rotation


@pytest.mark.parametrize("name, color, needed", [("forces", "pressure", "contacts"),
                                                 ("plain", "theta_dot", "forces"),
                                                 ("plain", "Z", "forces")])
def test_missing_fields_say_which_to_set(files, tmp_path, name, color, needed):
    res = CliRunner().invoke(plot_cli.render, [files[name], "--color", color,
                                               "-o", str(tmp_path / "a.png")])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and f"snapshot_fields: [{needed}]" in lines[0]
    assert not (tmp_path / "a.png").exists()


def test_render_command_with_quantities(files, tmp_path):
    out, gif = tmp_path / "p.png", tmp_path / "z.gif"
    res = CliRunner().invoke(plot_cli.render, [files["both"], "--color", "pressure",
                                               "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    res = CliRunner().invoke(plot_cli.render, [files["forces"], "--color", "Z",
                                               "--movie", str(gif)])
    assert res.exit_code == 0, res.output
    from PIL import Image
    assert Image.open(gif).n_frames == 5


# ----------------------------------------------------------------------------------------------
# the offset label
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("box_strain", [0.0, -8.881784197001252e-16, 1.7763568394002505e-15])
def test_the_offset_at_a_whole_strain_is_zero(box_strain):
    """At strain 8 the kernels' box strain is 8e6 ticks x 1.0000000000000002e-06 minus 8, a
    few ulps from 0 on either side: the offset gamma L mod L is 0, not L or 3e-14 D."""
    L = 48.3
    assert render.wrapped_offset(box_strain * L, L) == 0.0
    assert render.offset_label(box_strain * L, L).endswith("= 0 $D$")
    assert render.wrapped_offset(0.25 * L, L) == pytest.approx(0.25 * L)
    assert render.wrapped_offset(-0.25 * L, L) == pytest.approx(0.75 * L)


def test_the_offset_label_of_a_run_at_strain_8(warm, tmp_path):
    """A run to strain 8 (the adaptive scheme, whose tick is no exact binary fraction): the
    last snapshot's label says 0 D, the one at strain 7.5 says L/2."""
    path = tmp_path / "s8.h5"
    run(load_config(dict(BASE, N=16, phi=0.4, gamma_dot=0.1, dt=None, integrator="adaptive",
                         strain=8.0, transient=1.0, sample_interval=0.1,
                         snapshot_interval=0.5, output=str(path))), quiet=True)
    rf = render.read_run(str(path))
    assert rf.strain[-1] == 8.0 and rf.strain[-2] == 7.5
    texts = []
    for k in (-1, -2):
        fig = render.snapshot_figure(rf.frame(k))
        texts.append(next(t.get_text() for t in fig.axes[0].texts if "offset" in t.get_text()))
    assert texts[0].endswith("= 0 $D$")
    assert texts[1].endswith(f"= {0.5 * rf.L:.3g} $D$")
