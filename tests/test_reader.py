"""sheargear.open: what it reads is what the run file holds (compared with plain h5py), the
clock of each snapshot follows from its step (time = step dt, box strain = strain mod 1), and
a file that is not a run is refused in one line."""

import sys

import h5py
import numpy as np
import pytest

import sheargear
from sheargear.config import load_config
from sheargear.runs import output, reader


def _committed(path):
    with h5py.File(path, "r") as f:
        cur = int(f["checkpoint/current"][0])
        n_s, n_p = (int(v) for v in f[f"checkpoint/slot{cur}/meta"][1:3])
        ts = {k: f[f"timeseries/{k}"][:n_s] for k in f["timeseries"]}
        sn = {k: f[f"snapshots/{k}"][:n_p] for k in f["snapshots"]}
        summary = dict(f["summary"].attrs)
        attrs = dict(f.attrs)
    return ts, sn, summary, attrs


def test_open_is_the_public_reader(run_file):
    run = sheargear.open(run_file)
    assert isinstance(run, reader.RunFile) and run.status == "complete"
    assert "open" not in sheargear.__all__   # `from sheargear import *` keeps the built-in


def test_config_is_the_stored_one(run_file):
    run = reader.open(run_file)
    _, _, _, attrs = _committed(run_file)
    import yaml
    assert run.config == load_config(yaml.safe_load(attrs["config"]))
    assert run.config.N == 16 and run.config.phi == 0.5 and run.L == attrs["L"]


def test_timeseries_and_pandas_hold_the_files_rows(run_file):
    pytest.importorskip("xarray")
    pytest.importorskip("pandas")
    run = reader.open(run_file)
    ts, _, _, _ = _committed(run_file)
    ds = run.timeseries
    assert ds.sizes["strain"] == len(ts["strain"]) > 10
    assert np.array_equal(ds["strain"].values, ts["strain"])
    assert {"step", "time"} <= set(ds.coords)
    for k in ("pxy", "pressure", "Z", "theta_unwrapped"):
        assert np.array_equal(ds[k].values, ts[k]), k
    assert ds["pxy"].attrs["units"] == "k_e/D^2"
    # steady shear: strain = gamma_dot t, gamma_dot = 0.01
    assert np.allclose(ds["time"].values, ts["strain"] / 0.01, rtol=1e-12, atol=0)
    df = run.to_pandas()
    assert df.index.name == "strain" and np.array_equal(df.index.values, ts["strain"])
    assert np.array_equal(df["pxy"].values, ts["pxy"])


def test_timeseries_without_xarray_is_a_dict(run_file, monkeypatch):
    monkeypatch.setitem(sys.modules, "xarray", None)
    ts = reader.open(run_file).timeseries
    ref, _, _, _ = _committed(run_file)
    assert isinstance(ts, dict) and np.array_equal(ts["pxy"], ref["pxy"])


def test_snapshots_and_their_clock(run_file):
    run = reader.open(run_file)
    _, sn, _, _ = _committed(run_file)
    s = run.snapshots
    assert len(s) == len(sn["step"]) == 5
    assert np.array_equal(s.pos, sn["pos"]) and np.array_equal(s.step, sn["step"])
    assert np.array_equal(s.strain, sn["strain"])
    assert np.allclose(s.time, s.strain / 0.01, rtol=1e-12, atol=0)
    # the box strain is the total strain mod 1 in [-1/2, 1/2) (strains 0 ... 0.2 here)
    assert np.allclose(s.box_strain, s.strain, atol=1e-15)
    assert np.allclose(s.box_offset, s.strain * run.L, atol=1e-13)


def test_snapshot_clock_of_a_file_that_lacks_it(run_file, tmp_path):
    """Without the stored time and box strain the reader derives them from the step counter,
    as the kernels do (box.box_strain), so both agree bit for bit."""
    import shutil
    old = tmp_path / "old.h5"
    shutil.copy(run_file, old)
    stored = reader.open(run_file).snapshots
    with h5py.File(old, "a") as f:
        for k in ("time", "box_strain", "box_offset"):
            if k in f["snapshots"]:
                del f[f"snapshots/{k}"]
    derived = reader.open(old).snapshots
    assert np.array_equal(derived.box_strain, stored.box_strain)
    assert np.array_equal(derived.time, stored.time)


def test_box_is_freud_compatible(run_file):
    run = reader.open(run_file)
    k = 3
    Lx, Ly, xy = run.box(k)
    assert Lx == Ly == run.L and xy == run.snapshots.box_strain[k]
    freud = pytest.importorskip("freud")
    box = freud.Box.from_box(run.box(k))
    assert box.is2D and np.isclose(box.Lx, run.L) and np.isclose(box.xy, xy)


def test_summary_is_the_files(run_file):
    run = reader.open(run_file)
    _, _, summary, _ = _committed(run_file)
    got = run.summary
    assert set(got) == set(summary) and "pressure" in got
    assert got["pressure"] == summary["pressure"]


def test_config_dict_and_shape_are_the_files(run_file):
    import yaml
    run = reader.open(run_file)
    _, _, _, attrs = _committed(run_file)
    assert run.config_dict == yaml.safe_load(attrs["config"])
    assert load_config(run.config_dict) == run.config
    with h5py.File(run_file, "r") as f:
        shape = dict(f["shape"].attrs)
    assert set(run.shape_attrs) == set(shape) and run.shape_attrs["name"] == "cross"
    # C = delta_inertia / inertia, as the model computes it from the arm table
    assert run.shape_attrs["C"] == shape["C"] == run.config.system().shape.C


def test_series_is_a_dict_of_the_files_rows(run_file):
    run = reader.open(run_file)
    ts, _, _, _ = _committed(run_file)
    series = run.series
    assert isinstance(series, dict) and set(ts) <= set(series)
    for k, v in ts.items():
        assert isinstance(series[k], np.ndarray) and np.array_equal(series[k], v), k


@pytest.mark.parametrize("transient, expected", [(None, 4), (0.1, 3), (0.0, 5), (0.3, 0)])
def test_frames_after_the_transient(run_file, transient, expected):
    """Snapshots at strain 0, 0.05, ..., 0.2 (the run's transient 0.05): the frames are those
    whose stored strain reaches the transient, each its snapshot's positions with the strain
    mod 1 as its box strain (strains below 1/2 here: the strain itself)."""
    run = reader.open(run_file)
    _, sn, _, _ = _committed(run_file)
    t = 0.05 if transient is None else transient
    kept = np.nonzero(sn["strain"] >= t - 1e-12)[0]
    assert len(kept) == expected
    frames = run.frames(transient)
    assert len(frames) == expected
    for (pos, box_strain), k in zip(frames, kept):
        assert np.array_equal(pos, sn["pos"][k])
        assert box_strain == sn["strain"][k] - np.floor(sn["strain"][k] + 0.5)
        assert abs(box_strain - run.snapshots.box_strain[k]) < 1e-12


def test_frames_of_a_relaxation_are_all_its_snapshots(warm, tmp_path):
    """A relaxation's strain stays 0 and its transient is a time: every snapshot is a frame,
    for `sheargear analyze` and for the figures' analysis alike."""
    from sheargear.runs.driver import run
    from sheargear.viz.data import run_analysis
    path = tmp_path / "relax.h5"
    run(load_config({"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16,
                     "phi": 0.5, "gamma_dot": 0.0, "dt": 0.02, "integrator": "heun",
                     "time": 2.0, "transient": 1.0, "sample_interval": 0.5,
                     "snapshot_interval": 0.5, "output": str(path)}), quiet=True)
    r = reader.open(path)
    assert len(r.snapshots) == 5   # times 0, 0.5, ..., 2
    frames = r.frames()
    assert len(frames) == 5 and all(b == 0.0 for _, b in frames)
    notes = []
    res = run_analysis(r, notes)
    assert res["source"] == "computed" and notes == [
        f"{path}: no /analysis group: computed from 5 snapshots (`sheargear analyze` stores it)"]


def test_analysis_is_what_analyze_wrote(run_file, tmp_path):
    import shutil

    from sheargear.runs.analyze import analyze_run
    path = tmp_path / "analysed.h5"
    shutil.copy(run_file, path)
    assert reader.open(path).analysis == {}
    res = analyze_run(str(path))
    got = reader.open(path).analysis
    with h5py.File(path, "r") as f:
        g = f["analysis"]
        arrays = {k: g[k][...] for k in g}
        stored = dict(g.attrs)
    assert arrays and set(got) == set(arrays) | set(stored)
    for k, v in arrays.items():
        assert np.array_equal(got[k], v, equal_nan=True), k
        assert np.array_equal(got[k], res[k], equal_nan=True), k   # bins without pairs: NaN
    for k in res:
        if np.ndim(res[k]) == 0:
            assert got[k] == res[k] or (np.isnan(got[k]) and np.isnan(res[k])), k
    # the frames it analysed: the 4 snapshots at strain >= 0.05
    assert got["n_frames"] == len(reader.open(path).frames()) == 4


def test_a_relaxation_runs_clock_is_time(warm, tmp_path):
    pytest.importorskip("xarray")
    from sheargear.runs.driver import run
    path = tmp_path / "relax.h5"
    run(load_config({"shape": {"name": "rod", "alpha": 4.0}, "N": 16, "phi": 0.5,
                     "gamma_dot": 0.0, "dt": 0.02, "integrator": "heun", "time": 2.0,
                     "sample_interval": 0.2, "snapshot_interval": 1.0,
                     "output": str(path)}), quiet=True)
    r = reader.open(path)
    ds = r.timeseries
    assert "time" in ds.dims and np.allclose(ds["time"].values, np.arange(11) * 0.2)
    assert np.all(r.snapshots.box_strain == 0.0)
    assert r.to_pandas().index.name == "time"


@pytest.mark.parametrize("content", ["csv", "text", "foreign", "empty"])
def test_not_a_run_file(tmp_path, content):
    path = tmp_path / f"x.{content}"
    if content == "csv":
        path.write_text("a,b\n1,2\n")
    elif content == "text":
        path.write_text("hello\n")
    elif content == "empty":
        path.write_bytes(b"")
    else:
        with h5py.File(path, "w") as f:
            f["data"] = np.arange(3)
    with pytest.raises(output.NotARun) as e:
        reader.open(path)
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg and "not a sheargear run file" in msg


# ----------------------------------------------------------------------------------------------
# commands given a file that is not a run
# ----------------------------------------------------------------------------------------------

def _not_runs(tmp_path):
    csv = tmp_path / "table.csv"
    csv.write_text("a,b\n1,2\n")
    text = tmp_path / "notes.h5"
    text.write_text("not hdf5\n")
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["data"] = np.arange(3)
    return {"csv": csv, "text": text, "foreign": foreign}


@pytest.mark.parametrize("kind", ["csv", "text", "foreign"])
@pytest.mark.parametrize("command", [
    ["render"], ["analyze"], ["export"], ["plot", "--figure", "timeseries"],
])
def test_commands_refuse_a_file_that_is_not_a_run(tmp_path, kind, command):
    """One line naming the file and what it is not, exit 2, nothing written beside it."""
    from click.testing import CliRunner

    from sheargear.cli import main
    path = _not_runs(tmp_path)[kind]
    before = sorted(p.name for p in tmp_path.iterdir())
    res = CliRunner().invoke(main, [*command, str(path), "-o", str(tmp_path / "out.png")]
                             if command[0] in ("render", "plot") else [*command, str(path)])
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert res.exit_code == 2 and len(lines) == 1, res.output
    assert "Traceback" not in res.output and "HDF5" not in lines[0].replace("HDF5 file", "")
    if not (kind == "csv" and command[0] == "plot"):   # plot: a .csv is a summary, not a run
        assert str(path) in lines[0] and "not a sheargear run file" in lines[0], lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize("command", [["plot", "--figure", "rheology"], ["jamming"]])
def test_plot_and_jamming_refuse_a_binary_file_as_a_summary(tmp_path, command):
    from click.testing import CliRunner

    from sheargear.cli import main
    bad = tmp_path / "bin.csv"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n\xff\xfe" * 10)
    res = CliRunner().invoke(main, [command[0], str(bad), *command[1:],
                                    "-o", str(tmp_path / "x.png")])
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and "not a summary CSV" in lines[0], res.output
    assert not (tmp_path / "x.png").exists()


def test_reads_a_file_that_xarray_holds_open(run_file):
    """xarray's h5netcdf engine keeps its file open without SWMR; HDF5 opens a file a second
    time in one process only with the same flags, which the reader then takes."""
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    with xr.open_dataset(run_file, group="timeseries", engine="h5netcdf") as ds:
        run = reader.open(run_file)
        assert np.array_equal(run.to_pandas()["pxy"].values, ds["pxy"].values)
        assert len(run.snapshots) == 5
