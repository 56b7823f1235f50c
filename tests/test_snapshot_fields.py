"""snapshot_fields: per-particle force, torque and contact number, and the contact list,
stored with every snapshot. They are the force evaluation at the snapshot's positions
(recomputed here through the Simulation API), measuring them never changes the trajectory,
the contact list and the per-particle fields agree (z and F summed from the list), and they
survive a resume and an extension bit for bit."""

import os

import h5py
import numpy as np
import pytest
from click.testing import CliRunner
from conftest import assert_same_run

from sheargear.cli import main
from sheargear.config import ConfigError, load_config
from sheargear.model.simulation import Simulation
from sheargear.runs import output, reader
from sheargear.runs.driver import run

BASE = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 24, "phi": 0.6,
        "gamma_dot": 0.01, "dt": 0.02, "integrator": "heun", "strain": 0.3,
        "transient": 0.05, "sample_interval": 0.01, "snapshot_interval": 0.05, "seed": 2}


# ----------------------------------------------------------------------------------------------
# the config key
# ----------------------------------------------------------------------------------------------

def test_snapshot_fields_default_and_order():
    assert load_config(BASE).snapshot_fields == ()
    assert "snapshot_fields" not in load_config(BASE).to_dict()
    cfg = load_config(dict(BASE, snapshot_fields=["contacts", "forces", "contacts"]))
    assert cfg.snapshot_fields == ("forces", "contacts")
    assert load_config(cfg.to_dict()) == cfg
    assert load_config(dict(BASE, snapshot_fields=None)).snapshot_fields == ()


@pytest.mark.parametrize("value, words", [
    (["force"], "did you mean 'forces'?"),
    ("forces", "must be a list of 'forces', 'contacts'"),
    ([3], "3 is not one of them"),
])
def test_bad_snapshot_fields(value, words):
    with pytest.raises(ConfigError) as e:
        load_config(dict(BASE, snapshot_fields=value))
    assert e.value.key == "snapshot_fields" and words in str(e.value)
    assert "\n" not in str(e.value)


def test_snapshot_fields_need_snapshots():
    with pytest.raises(ConfigError, match="set snapshot_interval"):
        load_config(dict(BASE, snapshot_fields=["forces"], snapshot_interval=0))


def test_bad_snapshot_fields_exit_2(tmp_path):
    import yaml
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(dict(BASE, snapshot_fields=["torques"])))
    res = CliRunner().invoke(main, ["validate", str(path)])
    assert res.exit_code == 2
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].count("snapshot_fields = ['torques']") == 1
    assert "'forces', 'contacts'" in lines[0]


# ----------------------------------------------------------------------------------------------
# the stored fields
# ----------------------------------------------------------------------------------------------

def _run(path, **changes):
    cfg = load_config(dict(BASE, output=str(path), **changes))
    run(cfg, quiet=True)
    return cfg


@pytest.fixture(scope="module", params=["heun", "adaptive"])
def pair(request, warm, tmp_path_factory):
    """The same run with both snapshot_fields and without any: (config, with, without)."""
    d = tmp_path_factory.mktemp(f"fields_{request.param}")
    extra = {"integrator": request.param}
    if request.param == "adaptive":
        extra["dt"] = None
    cfg = _run(d / "fields.h5", snapshot_fields=["forces", "contacts"], **extra)
    _run(d / "plain.h5", **extra)
    return cfg, d / "fields.h5", d / "plain.h5"


def _datasets(path, group):
    with h5py.File(path, "r") as f:
        return {k: v[...] for k, v in f[group].items()}


def test_fields_do_not_change_the_run(pair):
    _, with_fields, plain = pair
    for group in ("timeseries", "checkpoint/slot0", "checkpoint/slot1"):
        a, b = _datasets(with_fields, group), _datasets(plain, group)
        if "meta" in b:
            # all but the counts of list builds and force evaluations (meta[3], meta[6]): an
            # adaptive run's exact branches to a requested tick add to them where wall-clock
            # chunks end, so two runs without fields differ there too
            keep = [0, 1, 2, 4, 5, 7]
            a["meta"], b["meta"] = a["meta"][keep], b["meta"][keep]
        assert all(np.array_equal(a[k], b[k]) for k in b), group
    a, b = _datasets(with_fields, "snapshots"), _datasets(plain, "snapshots")
    assert set(b) < set(a)
    assert all(np.array_equal(a[k], b[k]) for k in b)


def test_forces_are_the_force_evaluation_at_each_snapshot(pair):
    """Recomputed by a Simulation placed at each stored snapshot (its box strain from the
    clock): the same F and tau; Newton's third law makes the pair forces sum to zero."""
    cfg, path, _ = pair
    r = reader.open(path)
    sn = r.snapshots
    system = cfg.system()
    for k in range(len(sn)):
        sim = Simulation(system, gamma_dot=cfg.gamma_dot, dt=cfg.tick, integrator="heun",
                         pos=sn.pos[k], step=int(sn.step[k]))
        assert sim.box_strain == sn.box_strain[k]
        F = sim.forces()
        assert np.array_equal(sn.force[k], F[:, :2]) and np.array_equal(sn.torque[k], F[:, 2])
        scale = np.abs(sn.force[k]).max()
        assert scale > 0 and np.abs(sn.force[k].sum(axis=0)).max() < 1e-12 * scale * cfg.N


def test_contact_numbers_are_the_time_series_z(pair):
    """z per particle sums to 2 (contacts + side-to-side), what the sample counts, at every
    snapshot (samples fall on every snapshot's step)."""
    _, path, _ = pair
    sn = reader.open(path).snapshots
    ts = _datasets(path, "timeseries")
    rows = np.searchsorted(ts["step"], sn.step)
    assert np.array_equal(ts["step"][rows], sn.step)
    assert np.array_equal(sn.z.sum(axis=1), 2 * (ts["n_contacts"] + ts["n_side"])[rows])
    assert np.array_equal(sn.z.mean(axis=1), ts["Z"][rows])


def test_contact_list_gives_the_per_particle_fields(pair):
    """Counted and summed per particle from the list: the stored z exactly, F and tau to
    round-off (tau from the contact point: r_c x f on i, (r_c - s) x (-f) on j)."""
    cfg, path, _ = pair
    r = reader.open(path)
    sn = r.snapshots
    N = cfg.N
    for k in range(len(sn)):
        c = r.contacts(k)
        assert len(c) == int(h5py.File(path, "r")["snapshots/contact_count"][k])
        w = 1 + c.side.astype(int)
        z = np.bincount(c.i, w, N) + np.bincount(c.j, w, N)
        assert np.array_equal(z, sn.z[k])
        F = np.zeros((N, 2))
        tau = np.zeros(N)
        np.add.at(F, c.i, c.force)
        np.add.at(F, c.j, -c.force)
        cross = c.point[:, 0] * c.force[:, 1] - c.point[:, 1] * c.force[:, 0]
        arm_j = c.point - c.separation
        cross_j = -(arm_j[:, 0] * c.force[:, 1] - arm_j[:, 1] * c.force[:, 0])
        np.add.at(tau, c.i, cross)
        np.add.at(tau, c.j, cross_j)
        assert np.allclose(F, sn.force[k], rtol=0, atol=1e-13)
        assert np.allclose(tau, sn.torque[k], rtol=0, atol=1e-12)
        assert np.allclose(np.hypot(*c.normal.T), 1.0)


def test_every_field_dataset_has_units_and_xarray_reads_them(pair):
    _, path, _ = pair
    with h5py.File(path, "r") as f:
        names = [f"snapshots/{k}" for k in ("force", "torque", "z", "contact_start",
                                              "contact_count")]
        names += [f"contacts/{k}" for k in f["contacts"]]
        assert all(f[n].attrs.get("units") for n in names)
        datasets = []
        f.visititems(lambda n, o: datasets.append(n) if isinstance(o, h5py.Dataset) else None)
        assert [n for n in datasets if not f[n].attrs.get("units")] == []
        force = f["snapshots/force"][...]
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    with xr.open_dataset(path, group="snapshots", engine="h5netcdf") as ds:
        assert ds["force"].dims == ("strain", "particle", "component")
        assert ds["z"].dims == ds["torque"].dims == ("strain", "particle")
        assert np.array_equal(ds["force"].values, force)


def test_contacts_have_dimension_scales_and_xarray_opens_them(pair):
    """/contacts/contact (the row index) along every contact dataset's rows and
    /contacts/component along the last axis of the (n_contacts, 2) ones, as h5py sees them;
    xarray's h5netcdf engine opens the group (no phony dimensions: no warning) with the
    rows read as stored."""
    import warnings
    _, path, _ = pair
    with h5py.File(path, "r") as f:
        g = f["contacts"]
        n = g["i"].shape[0]
        assert n > 0
        assert h5py.h5ds.is_scale(g["contact"].id) and h5py.h5ds.is_scale(g["component"].id)
        assert np.array_equal(g["contact"][...], np.arange(n))
        assert list(g["component"][...]) == [b"x", b"y"]
        columns = [k for k in g if k not in ("contact", "component")]
        for k in columns:
            assert g[k].dims[0][0].name == "/contacts/contact", k
            if g[k].ndim == 2:
                assert g[k].dims[1][0].name == "/contacts/component", k
        stored = {k: g[k][...] for k in columns}
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with xr.open_dataset(path, group="contacts", engine="h5netcdf") as ds:
            assert dict(ds.sizes) == {"contact": n, "component": 2}
            assert ds["point"].dims == ("contact", "component") and ds["r"].dims == ("contact",)
            for k, values in stored.items():
                assert np.array_equal(ds[k].values, values), k


def _drop_contact_scales(path):
    """path as an older sheargear wrote it: /contacts without its dimension scales."""
    with h5py.File(path, "a") as f:
        g = f["contacts"]
        for name, ds in g.items():
            if name in ("contact", "component"):
                continue
            ds.dims[0].detach_scale(g["contact"])
            if ds.ndim == 2:
                ds.dims[1].detach_scale(g["component"])
        del g["contact"], g["component"]


def test_a_run_without_fields_reads_none(pair):
    _, _, plain = pair
    r = reader.open(plain)
    assert r.fields == () and r.contacts(0) is None
    assert r.snapshots.force is None and r.snapshots.z is None
    assert reader.open(pair[1]).fields == ("forces", "contacts")


def test_forces_alone(warm, tmp_path):
    _run(tmp_path / "f.h5", snapshot_fields=["forces"], strain=0.1)
    r = reader.open(tmp_path / "f.h5")
    assert r.fields == ("forces",) and r.contacts(-1) is None
    assert r.snapshots.force.shape == (3, BASE["N"], 2)


# ----------------------------------------------------------------------------------------------
# resume and extension
# ----------------------------------------------------------------------------------------------

HERE = os.path.dirname(__file__)
LONG = dict(BASE, snapshot_fields=["forces", "contacts"], checkpoint={"strain": 0.05})


def _fields(path):
    """The committed snapshots' fields and their contact lists, whole."""
    r = reader.open(path)
    sn = r.snapshots
    out = {"pos": sn.pos, "force": sn.force, "torque": sn.torque, "z": sn.z}
    for k in range(len(sn)):
        c = r.contacts(k)
        for name in ("i", "j", "a", "b", "r", "point", "normal", "force", "separation",
                     "side"):
            out[f"contacts/{k}/{name}"] = getattr(c, name)
    return out


def _same_fields(a, b):
    fa, fb = _fields(a), _fields(b)
    assert set(fa) == set(fb)
    for k in fa:
        assert np.array_equal(fa[k], fb[k]), k


@pytest.fixture(scope="module")
def uninterrupted(warm, tmp_path_factory):
    path = tmp_path_factory.mktemp("fields_ref") / "ref.h5"
    run(load_config(dict(LONG, output=str(path))), quiet=True)
    return path


@pytest.mark.parametrize("point,n", [("append", 100), ("written:checkpoint", 3),
                                     ("open:checkpoint", 4)])
def test_killed_and_resumed_fields_are_the_uninterrupted_ones(uninterrupted, tmp_path,
                                                               point, n):
    """SIGKILL inside a checkpoint (after some of its appends: the positions written, the
    fields and the pointer not; after all its writes; just opened), then --resume: every
    committed snapshot's fields and contacts equal an uninterrupted run's."""
    import subprocess
    import sys
    path = tmp_path / "run.h5"
    cfg = tmp_path / "run.yaml"
    cfg.write_text(load_config(dict(LONG, output=str(path))).to_yaml())
    env = dict(os.environ, PYTHONUNBUFFERED="1", NUMBA_NUM_THREADS="1")
    killed = subprocess.run([sys.executable, os.path.join(HERE, "kill_at.py"), point, str(n),
                             "run", str(cfg), "-q"], capture_output=True, text=True, env=env,
                            check=False, timeout=300)
    assert killed.returncode == -9, killed.stderr
    r = reader.open(path)
    assert len(r.snapshots) < 7 and r.snapshots.force.shape[0] == len(r.snapshots)
    resumed = subprocess.run([sys.executable, "-m", "sheargear.cli", "run", str(cfg), "-q",
                              "--resume"], capture_output=True, text=True, env=env,
                             check=False, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    _same_fields(path, uninterrupted)


def _field_datasets(path):
    """Every dataset of /snapshots and /contacts, whole (rows past the last checkpoint
    included)."""
    out = {}
    with output.open_run(path) as f:
        for group in ("snapshots", "contacts"):
            for name, ds in f[group].items():
                out[f"{group}/{name}"] = ds[...]
    return out


# A checkpoint appends 16 field datasets: force, torque, z, contact_start, contact_count, the
# 10 contact columns and the contacts' row index. The kills below land in the second
# checkpoint (appends 17-32) after force (17), after the snapshots' contact index (21),
# after half the contact columns (26: i to r and point written, the rest not), after all of
# them (32), and in the fifth checkpoint after z (67).
@pytest.mark.parametrize("n, columns_half_written", [(17, False), (21, False), (26, True),
                                                     (32, False), (67, False)])
def test_killed_while_the_fields_are_appended(uninterrupted, tmp_path, n,
                                              columns_half_written):
    """SIGKILL after the n-th append of a field's dataset, flushed (kill_at append:fields):
    the file holds the new positions and some of the new fields past the last checkpoint.
    --resume makes the file the uninterrupted run's, bit for bit: time series, snapshots and
    the checkpoint (conftest.assert_same_run), every committed snapshot's fields and
    contacts, and every field dataset whole."""
    import subprocess
    import sys
    path = tmp_path / "run.h5"
    cfg = tmp_path / "run.yaml"
    cfg.write_text(load_config(dict(LONG, output=str(path))).to_yaml())
    env = dict(os.environ, PYTHONUNBUFFERED="1", NUMBA_NUM_THREADS="1")
    killed = subprocess.run([sys.executable, os.path.join(HERE, "kill_at.py"),
                             "append:fields", str(n), "run", str(cfg), "-q"],
                            capture_output=True, text=True, env=env, check=False, timeout=300)
    assert killed.returncode == -9, killed.stderr
    committed = len(reader.open(path).snapshots)
    rows = {k: len(v) for k, v in _field_datasets(path).items()}
    assert rows["snapshots/pos"] == committed + 1           # positions past the checkpoint
    assert rows["snapshots/force"] == committed + 1          # and some of the fields
    half = rows["contacts/i"] != rows["contacts/side"]
    assert half == columns_half_written and rows["contacts/side"] == rows["contacts/contact"]
    resumed = subprocess.run([sys.executable, "-m", "sheargear.cli", "run", str(cfg), "-q",
                              "--resume"], capture_output=True, text=True, env=env,
                             check=False, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert_same_run(path, uninterrupted)
    _same_fields(path, uninterrupted)
    a, b = _field_datasets(path), _field_datasets(uninterrupted)
    assert set(a) == set(b)
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_extended_fields_are_the_long_runs(uninterrupted, tmp_path):
    """strain 0.15 with fields, then --extend-to 0.3: the fields of the run asked for 0.3."""
    cfg = tmp_path / "short.yaml"
    path = tmp_path / "run.h5"
    cfg.write_text(load_config(dict(LONG, output=str(path), strain=0.15)).to_yaml())
    assert CliRunner().invoke(main, ["run", str(cfg), "-q"]).exit_code == 0
    res = CliRunner().invoke(main, ["run", str(cfg), "-q", "--extend-to", "0.3"])
    assert res.exit_code == 0, res.output
    _same_fields(path, uninterrupted)


def test_a_file_without_contact_scales_reads_and_extends(uninterrupted, tmp_path):
    """A file whose /contacts has no dimension scales (an older sheargear's) reads its
    contacts as before and extends to the long run's fields (appends leave the scales out)."""
    cfg = tmp_path / "short.yaml"
    path = tmp_path / "run.h5"
    cfg.write_text(load_config(dict(LONG, output=str(path), strain=0.15)).to_yaml())
    assert CliRunner().invoke(main, ["run", str(cfg), "-q"]).exit_code == 0
    before = _fields(path)
    _drop_contact_scales(path)
    after = _fields(path)
    assert set(after) == set(before)
    assert all(np.array_equal(after[k], before[k]) for k in before)
    res = CliRunner().invoke(main, ["run", str(cfg), "-q", "--extend-to", "0.3"])
    assert res.exit_code == 0, res.output
    _same_fields(path, uninterrupted)
    with h5py.File(path, "r") as f:
        assert "contact" not in f["contacts"]


def test_resume_with_other_fields_is_refused(warm, tmp_path):
    """The datasets are made with the file: a resume that asks for other fields says so."""
    path = tmp_path / "run.h5"
    cfg = tmp_path / "run.yaml"
    cfg.write_text(load_config(dict(LONG, output=str(path), strain=0.1)).to_yaml())
    assert CliRunner().invoke(main, ["run", str(cfg), "-q"]).exit_code == 0
    res = CliRunner().invoke(main, ["run", str(cfg), "-q", "--extend-to", "0.2",
                                    "--set", "snapshot_fields=[]"])
    assert res.exit_code == 2
    assert "snapshot_fields" in res.output and len(res.output.strip().splitlines()) == 1


# ----------------------------------------------------------------------------------------------
# GSD export
# ----------------------------------------------------------------------------------------------

def test_gsd_holds_the_per_particle_fields(pair, tmp_path):
    """Read back with gsd.hoomd: force (F_x, F_y, 0), torque (0, 0, tau) and the contact
    number of every particle in every frame, as stored; a run without fields writes none."""
    gsd_hoomd = pytest.importorskip("gsd.hoomd")
    from sheargear.runs import export
    _, path, plain = pair
    sn = reader.open(path).snapshots
    out = tmp_path / "f.gsd"
    assert export.export(path, out) == len(sn)
    with gsd_hoomd.open(out, "r") as traj:
        for k, fr in enumerate(traj):
            force = fr.log["particles/sheargear/force"]
            torque = fr.log["particles/sheargear/torque"]
            assert force.shape == torque.shape == (BASE["N"], 3)
            assert np.array_equal(force[:, :2], sn.force[k]) and not force[:, 2].any()
            assert np.array_equal(torque[:, 2], sn.torque[k]) and not torque[:, :2].any()
            assert np.array_equal(fr.log["particles/sheargear/contact_number"], sn.z[k])
    export.export(plain, tmp_path / "p.gsd")
    with gsd_hoomd.open(tmp_path / "p.gsd", "r") as traj:
        assert not any(key.startswith("particles/") for key in traj[0].log)


def test_a_commit_with_fields_grows_the_file_by_less_than_its_bound(warm, tmp_path):
    """The free-space check before a checkpoint counts the fields: what a commit of 20
    snapshots with fields (some 3000 contacts, several chunks of the list) adds to the file
    stays below output.commit_bytes with fields.nbytes."""
    import os as _os

    from sheargear.analysis.observables import sample
    from sheargear.runs import fields, output
    cfg = load_config(dict(BASE, N=64, phi=0.7, snapshot_fields=["forces", "contacts"],
                           output=str(tmp_path / "c.h5")))
    system = cfg.system()
    path = str(tmp_path / "c.h5")
    output.create(path, cfg.to_dict(), system, cfg.n_steps)
    sim = Simulation(system, gamma_dot=cfg.gamma_dot, dt=cfg.dt, seed=1)
    samples, snaps = [], []
    for _ in range(20):
        sim.run(5)
        row = sample(sim)
        row["step"] = sim.step_count
        samples.append(row)
        snaps.append((sim.step_count, sim.strain, sim.pos.copy(),
                      fields.measure(sim, cfg.snapshot_fields)))
    records = [s[3] for s in snaps]
    assert sum(len(r["contacts"]) for r in records) > 2 * fields.CHUNK
    before = _os.path.getsize(path)
    output.commit(path, samples, snaps, sim.pos, sim.turns, sim.state(), sim.rebuilds)
    grown = _os.path.getsize(path) - before
    bound = output.commit_bytes(len(samples), len(snaps), cfg.N,
                                fields.nbytes(records, cfg.N))
    assert 0 < grown <= bound
    assert bound - output.commit_bytes(len(samples), len(snaps), cfg.N) >= sum(
        sum(np.asarray(v).nbytes for v in (r["force"], r["torque"], r["z"])) for r in records)
