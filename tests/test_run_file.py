"""the run file describes itself: units on every dataset, no 'null' for a setting the run
used (the values the engine resolved them to), the clock as dimension scales that xarray
reads as coordinates, each snapshot's time and box strain, and where the file came from."""

import h5py
import numpy as np
import pytest

from sheargear.config import load_config
from sheargear.model.simulation import Simulation
from sheargear.runs import analyze, output
from sheargear.runs.driver import run

BASE = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 24, "phi": 0.5,
        "gamma_dot": 0.01, "strain": 0.3, "transient": 0.05, "sample_interval": 0.01,
        "snapshot_interval": 0.1}


@pytest.fixture(scope="module", params=["adaptive", "heun"])
def analysed(request, warm, tmp_path_factory):
    """A complete run of each scheme, analysed (so /analysis is there too)."""
    path = tmp_path_factory.mktemp(request.param) / "run.h5"
    extra = {"integrator": request.param}
    if request.param == "heun":
        extra["dt"] = 0.02
    cfg = load_config(dict(BASE, output=str(path), **extra))
    run(cfg, quiet=True)
    analyze.analyze_run(str(path))
    return cfg, path


def _walk(path):
    """(datasets {name: units or None}, every attribute as (object name, key, value))."""
    datasets, attrs = {}, []
    with h5py.File(path, "r") as f:
        attrs += [("/", k, v) for k, v in f.attrs.items()]

        def visit(name, obj):
            attrs.extend((name, k, v) for k, v in obj.attrs.items())
            if isinstance(obj, h5py.Dataset):
                datasets[name] = obj.attrs.get("units")
        f.visititems(visit)
    return datasets, attrs


def test_every_dataset_has_units(analysed):
    _, path = analysed
    datasets, _ = _walk(path)
    assert any(name.startswith("analysis/") for name in datasets)
    missing = [name for name, units in datasets.items() if not units]
    assert not missing


def test_no_attribute_is_null(analysed):
    _, path = analysed
    _, attrs = _walk(path)
    nulls = [(obj, k) for obj, k, v in attrs
             if isinstance(v, (str, bytes)) and (v.decode() if isinstance(v, bytes) else v)
             in ("null", "None")]
    assert not nulls


def test_resolved_settings_are_the_engines(analysed):
    """The stored value of each default is what a Simulation built from the config uses."""
    cfg, path = analysed
    attrs = output.read_attrs(path)
    sim = Simulation(cfg.system(), gamma_dot=cfg.gamma_dot, dt=cfg.dt,
                     integrator=cfg.integrator, skin=cfg.skin, tol=cfg.tol,
                     error_norm=cfg.error_norm, pair_kernel=cfg.pair_kernel,
                     tick=cfg.tick if cfg.integrator == "adaptive" else None)
    assert attrs["config.skin"] == sim.skin
    assert attrs["config.pair_kernel"] == "branched"   # N = 24: the large-system kernel is off
    if cfg.integrator == "adaptive":
        assert attrs["config.tol"] == sim.tol and attrs["config.error_norm"] == sim.error_norm
        assert attrs["tick"] == sim.dt   # the adaptive clock's tick [t0]
        assert attrs["config.stability"] == sim.stability == "bound"
        assert set(attrs["config.defaults_resolved"].split(", ")) == {
            "skin", "pair_kernel", "tol", "error_norm", "stability"}
    else:
        assert attrs["config.tol"].startswith("not used")
        assert attrs["config.stability"].startswith("not used")
        assert attrs["tick"] == cfg.dt == sim.dt
    assert attrs["strain_per_tick"] == cfg.gamma_dot * sim.dt


def test_the_resolved_rkc_damping_is_the_engines(warm):
    """rkc: the damping the run's Simulation uses (driver._simulation), named among the
    defaults when it was one; the other schemes: not used."""
    from sheargear.kernels import layout
    from sheargear.runs import driver
    from sheargear.runs.metadata import resolved_settings
    raw = {"shape": {"name": "rod", "alpha": 4.0}, "N": 16, "phi": 0.3, "gamma_dot": 0.01,
           "integrator": "rkc", "strain": 0.2}
    for given in (None, 5.0):
        cfg = load_config(dict(raw, rkc_damping=given))
        settings = resolved_settings(cfg, cfg.system())
        sim = driver._simulation(cfg, cfg.system(), None, None)
        assert settings["rkc_damping"] == sim.rkc_damping == \
            (layout.RKC_DAMPING if given is None else given)
        assert ("rkc_damping" in settings["defaults_resolved"]) == (given is None)
    heun = load_config(dict(raw, integrator="heun", dt=0.02))
    assert resolved_settings(heun, heun.system())["rkc_damping"] == \
        "not used (integrator: heun)"


def test_snapshot_clock(analysed):
    """Each snapshot's time is strain / gamma_dot; its box strain is the total strain mod 1 in
    [-1/2, 1/2) (strains 0 ... 0.3 here: the strain itself) and its offset box strain L."""
    cfg, path = analysed
    with h5py.File(path, "r") as f:
        sn = {k: f[f"snapshots/{k}"][...] for k in f["snapshots"]}
        L = f.attrs["L"]
        ts_time, ts_strain = f["timeseries/time"][...], f["timeseries/strain"][...]
    assert len(sn["step"]) == 4
    assert np.allclose(sn["time"], sn["strain"] / cfg.gamma_dot, rtol=1e-12, atol=0)
    assert np.allclose(sn["box_strain"], sn["strain"], rtol=0, atol=1e-15)
    assert np.allclose(sn["box_offset"], sn["strain"] * L, rtol=0, atol=1e-13)
    assert np.allclose(ts_time, ts_strain / cfg.gamma_dot, rtol=1e-12, atol=0)


def test_xarray_reads_strain_as_a_coordinate(analysed):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    _, path = analysed
    with h5py.File(path, "r") as f:
        strain = f["timeseries/strain"][...]
        pos = f["snapshots/pos"][...]
        snap_strain = f["snapshots/strain"][...]
    with xr.open_dataset(path, group="timeseries", engine="h5netcdf") as ds:
        assert ds["pxy"].dims == ("strain",)
        assert np.array_equal(ds["strain"].values, strain)
        assert {"time", "step"} <= set(ds.coords)
        assert ds["pxy"].attrs["units"] == "k_e/D^2"
    with xr.open_dataset(path, group="snapshots", engine="h5netcdf") as ds:
        assert ds["pos"].dims == ("strain", "particle", "coordinate")
        assert np.array_equal(ds["strain"].values, snap_strain)
        assert np.array_equal(ds["pos"].values, pos)
        assert {"time", "box_strain", "box_offset", "step"} <= set(ds.coords)


def test_provenance(analysed):
    import datetime
    _, path = analysed
    attrs = output.read_attrs(path)
    for key in ("sheargear_version", "numba_version", "numpy_version", "h5py_version",
                "hdf5_version", "python_version", "host", "command"):
        assert attrs[f"provenance.{key}"], key
    assert attrs["provenance.numpy_version"] == np.__version__
    started = datetime.datetime.fromisoformat(attrs["provenance.started"])
    ended = datetime.datetime.fromisoformat(attrs["provenance.ended"].decode())
    assert started <= ended <= datetime.datetime.now(datetime.timezone.utc)
