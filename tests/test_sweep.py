"""`sheargear sweep`: points, files, summary, resume, refusals, ladders, the local pool and Dask.

Expected values come from running the same configs one by one with driver.run (the summary),
from the run files themselves (bit-identical time series and final states between the local
pool and a Dask cluster: the kernels are thread-count deterministic), from the ladder's
definition (a point's first snapshot is its predecessor's final checkpoint, rescaled by
sqrt(phi_old / phi_new) for a phi ladder), and from the manifest's attempt counts and the
files' modification times (what a rerun touched).
"""

import csv
import itertools
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from sheargear import config, sweep
from sheargear.cli.sweep import sweep as sweep_command
from sheargear.runs import driver, output

TINY = {
    "shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16, "phi": 0.5,
    "gamma_dot": 0.01, "dt": 0.02, "integrator": "heun", "strain": 0.2, "transient": 0.05,
    "sample_interval": 0.002, "snapshot_interval": 0.05,
}
GRID = {"phi": [0.5, 0.55], "seed": [1, 2]}
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NAMES = ["phi=0.5_seed=1", "phi=0.5_seed=2", "phi=0.55_seed=1", "phi=0.55_seed=2"]


def write_sweep(path, out, axes=GRID, base=None, **keys):
    doc = {"base": dict(TINY, **(base or {})), "axes": axes, "output_dir": str(out),
           "workers": 2, "threads_per_worker": 1}
    doc.update(keys)
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def invoke(*args):
    return CliRunner().invoke(sweep_command, [str(a) for a in args], catch_exceptions=False)


def manifest(out):
    with open(os.path.join(out, "manifest.yaml")) as fh:
        return {p["name"]: p for p in yaml.safe_load(fh)["points"]}


def summary_rows(out):
    with open(os.path.join(out, "summary.csv"), newline="") as fh:
        return list(csv.DictReader(fh))


def run_file(path):
    """Everything a run file holds that the dynamics decided: time series, snapshots, final
    state."""
    with h5py.File(path, "r") as f:
        data = {f"timeseries/{k}": f[f"timeseries/{k}"][...] for k in f["timeseries"]}
        for k in ("pos", "strain", "step"):
            data[f"snapshots/{k}"] = f[f"snapshots/{k}"][...]
    ck = output.read_checkpoint(path)
    data["final_pos"], data["final_step"] = ck["pos"], ck["step"]
    return data


class InlinePool:
    """The Executor interface, running each point at once in this process (fast tests of
    the sweep logic; the real pools are tested below)."""

    kind = "inline"

    def __init__(self, fail_first=()):
        self.done, self.fail_first, self.seen = [], set(fail_first), []

    def has_room(self):
        return True

    def busy(self):
        return bool(self.done)

    def submit(self, spec):
        self.seen.append(spec["name"])
        if spec["name"] in self.fail_first:
            self.fail_first.discard(spec["name"])
            self.done.append((spec, sweep.point_result(spec, "died", kind="error",
                                                       error="worker process died (test)")))
            return
        self.done.append((spec, sweep.execute_point(spec)))

    def poll(self, timeout):
        out, self.done = self.done, []
        return out

    def interrupt(self):
        pass

    def kill(self):
        pass

    def close(self):
        import numba
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)   # the points set it to 1


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory, warm):
    """The 2 x 2 (phi x seed) sweep run once on the local process pool."""
    tmp = tmp_path_factory.mktemp("local")
    path = write_sweep(tmp / "sweep.yaml", tmp / "out")
    res = invoke(path)
    assert res.exit_code == 0, res.output
    return tmp / "out"


# ----------------------------------------------------------------------------------------------
# The sweep file
# ----------------------------------------------------------------------------------------------

def test_ranges_and_names():
    assert sweep.axis_values("phi", {"start": 0.7, "stop": 0.8, "num": 5}) == \
        (0.7, 0.725, 0.75, 0.775, 0.8)
    assert sweep.axis_values("gamma_dot", {"geom": [1e-3, 1e-6, 4]}) == \
        (1e-3, 1e-4, 1e-5, 1e-6)
    assert sweep.axis_values("seed", {"start": 1, "stop": 7, "step": 3}) == (1, 4, 7)
    assert sweep.axis_values("phi", {"start": 0.7, "stop": 0.76, "step": 0.02}) == \
        (0.7, 0.72, 0.74, 0.76)
    assert sweep.axis_values("N", {"start": 256, "stop": 1024, "num": 4}) == (256, 512, 768, 1024)
    name = sweep.point_name({"phi": 0.72, "gamma_dot": 1e-5, "shape.beta": 0.5})
    assert name == "phi=0.72_gamma_dot=1e-05_shape.beta=0.5"
    assert sweep.point_name({"mixture[1].D": 1.4, "shape.name": "rod"}) == \
        "mixture.1.D=1.4_shape.name=rod"
    assert sweep.point_name({"gamma_dot": 1e20}) == "gamma_dot=1e20"


def test_the_documented_sweep_file_reference_holds(tmp_path):
    text = sweep.__doc__.split("Sweep file reference::")[1].split("\n\n")[1]
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    text = text.replace("cross_beta0.5.yaml", os.path.join(root, "configs", "cross_beta0.5.yaml"))
    (tmp_path / "sweep.yaml").write_text(text)
    sw = sweep.load_sweep(tmp_path / "sweep.yaml")
    assert dict(sw.axes) == {"phi": (0.70, 0.72, 0.74), "gamma_dot": (1e-3, 1e-4, 1e-5),
                             "shape.beta": (0.25, 0.5, 0.75, 1.0), "seed": (1, 2, 3, 4)}
    assert (sw.combine, sw.ladder, sw.workers, sw.threads_per_worker, sw.retries) == \
        ("grid", None, None, 1, 1)
    points = sweep.sweep_points(sw)
    assert len(points) == 3 * 3 * 4 * 4 and all(p.config is not None for p in points)
    assert points[0].name == "phi=0.7_gamma_dot=0.001_shape.beta=0.25_seed=1"
    assert points[-1].config.shape["beta"] == 1.0 and points[-1].config.N == 512


SHIPPED_SWEEPS = sorted(
    os.path.relpath(os.path.join(d, f), ROOT)
    for d, _, files in os.walk(os.path.join(ROOT, "configs", "sweeps"))
    for f in files if f.endswith(".yaml"))


@pytest.mark.parametrize("path", SHIPPED_SWEEPS)
def test_every_shipped_sweep_file_is_a_valid_sweep(path, tmp_path):
    """Each sweep file under configs/sweeps loads, and every one of its points is a valid run
    config (what `sheargear sweep` checks before it runs anything)."""
    sw = sweep.load_sweep(os.path.join(ROOT, path), output_dir=str(tmp_path))
    points = sweep.sweep_points(sw)
    sweep.check_points(points)      # raises InvalidPoints naming each bad point
    assert points and len({p.name for p in points}) == len(points)


def test_grid_zip_and_ladder_chains(tmp_path):
    grid = sweep.sweep_points(sweep.load_sweep(
        {"base": TINY, "axes": {"phi": [0.5, 0.6], "gamma_dot": [0.01, 0.005]},
         "ladder": "gamma_dot", "output_dir": str(tmp_path)}))
    assert [p.name for p in grid] == ["phi=0.5_gamma_dot=0.01", "phi=0.5_gamma_dot=0.005",
                                      "phi=0.6_gamma_dot=0.01", "phi=0.6_gamma_dot=0.005"]
    assert [p.prev for p in grid] == [None, 0, None, 2]
    assert all(p.config.output == os.path.join(str(tmp_path), p.name + ".h5") for p in grid)
    assert grid[1].note is not None and "Lees-Edwards" in grid[1].note   # strain 0.2
    zipped = sweep.sweep_points(sweep.load_sweep(
        {"base": TINY, "axes": {"phi": [0.5, 0.6], "gamma_dot": [0.01, 0.005]},
         "combine": "zip", "ladder": "phi", "output_dir": str(tmp_path)}))
    assert [p.name for p in zipped] == ["phi=0.5_gamma_dot=0.01", "phi=0.6_gamma_dot=0.005"]
    assert zipped[1].prev == 0 and zipped[1].scale == pytest.approx(np.sqrt(0.5 / 0.6))


@pytest.mark.parametrize("doc, key", [
    ({"axes": {"phi": [0.5]}}, "base"),
    ({"base": TINY, "axes": {"phi": [0.5]}, "workres": 2}, "workres"),
    ({"base": TINY, "axes": {"phii": [0.5]}}, "axes.phii"),
    ({"base": TINY, "axes": {"phi": []}}, "axes.phi"),
    ({"base": TINY, "axes": {"phi": {"start": 0.5, "stop": 0.6}}}, "axes.phi"),
    ({"base": TINY, "axes": {"phi": [0.5, 0.5000000000001]}}, "axes.phi"),
    ({"base": TINY, "axes": {"output": ["a.h5"]}}, "axes.output"),
    ({"base": TINY, "axes": {"phi": [0.5, 0.6], "seed": [1]}, "combine": "zip"}, "combine"),
    ({"base": TINY, "axes": {"phi": [0.5]}, "combine": "product"}, "combine"),
    ({"base": TINY, "axes": {"phi": [0.5]}, "ladder": "gamma_dot"}, "ladder"),
    ({"base": TINY, "axes": {"N": [16, 32]}, "ladder": "N"}, "ladder"),
    ({"base": TINY, "axes": {"seed": [1, 2]}, "ladder": "seed"}, "ladder"),
    ({"base": TINY, "axes": {"shape.beta": [0.5, 1.0]}, "ladder": "shape.beta"}, "ladder"),
    ({"base": TINY, "axes": {"phi": [0.5]}, "retries": -1}, "retries"),
    ({"base": TINY, "axes": {"phi": [0.5]}, "threads_per_worker": 0}, "threads_per_worker"),
])
def test_bad_sweep_files_are_refused_with_one_line(tmp_path, doc, key):
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(doc))
    res = invoke(path)
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {key} = "), res.output


def test_base_file_is_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "tiny.yaml").write_text(yaml.safe_dump(TINY))
    (tmp_path / "configs" / "sweep.yaml").write_text(
        "base: tiny.yaml\naxes: {gamma_dot: [1e-2, 5e-3]}\n")
    sw = sweep.load_sweep(tmp_path / "configs" / "sweep.yaml")
    assert sw.base_file == str(tmp_path / "configs" / "tiny.yaml")
    assert sw.axes == (("gamma_dot", (0.01, 0.005)),)   # 1e-2 read as a number (YAML 1.2)
    assert sw.output_dir == os.path.abspath("sweep")     # default: the sweep file's name


def test_command_registers_under_the_cli_group(tmp_path):
    import click
    group = click.Group(commands=[])      # as cli.main.add_command(sweep.sweep_command)
    group.add_command(sweep_command)
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out")
    res = CliRunner().invoke(group, ["sweep", str(path), "--dry-run", "--calibration-steps",
                                     "0"])
    assert res.exit_code == 0, res.output
    assert "to run: 4 points" in res.output and not (tmp_path / "out").exists()


def test_too_many_workers_for_the_cores_is_refused(tmp_path):
    cores = sweep.available_cores()
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out", workers=cores,
                       threads_per_worker=2)
    res = invoke(path)
    assert res.exit_code == 2 and res.output.startswith("error: workers = "), res.output


# ----------------------------------------------------------------------------------------------
# The local pool
# ----------------------------------------------------------------------------------------------

def test_local_sweep_matches_runs_one_by_one(local_sweep, tmp_path, warm):
    files = sorted(f for f in os.listdir(local_sweep) if f.endswith(".h5"))
    assert files == sorted(n + ".h5" for n in NAMES)
    rows = summary_rows(local_sweep)
    assert [r["point"] for r in rows] == NAMES
    assert list(rows[0])[:3] == ["point", "phi", "seed"]
    m = manifest(local_sweep)
    assert all(m[n]["status"] == "done" and m[n]["attempts"] == 1 and m[n]["host"]
               for n in NAMES)
    for n, row in zip(NAMES, rows):
        phi, seed = float(n.split("_")[0][4:]), int(n.split("=")[-1])
        cfg = config.load_config(TINY, [("phi", phi), ("seed", seed),
                                        ("output", str(tmp_path / f"{n}.h5"))])
        res = driver.run(cfg, quiet=True)
        with open(driver.summary_path(res.path), newline="") as fh:
            ref = next(csv.DictReader(fh))
        for key, value in ref.items():
            if key not in ("wall_seconds", "output_path"):   # the same run in another file
                assert row[key] == value, (n, key)
        assert row["output_path"] == os.path.abspath(os.path.join(local_sweep, n + ".h5"))
        assert output.read_attrs(os.path.join(local_sweep, n + ".h5"))["status"] == "complete"


def test_dask_cluster_gives_bit_identical_runs(local_sweep, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        res = invoke(path, "--scheduler", cluster.scheduler_address)
    assert res.exit_code == 0, res.output
    for n in NAMES:
        a = run_file(os.path.join(local_sweep, n + ".h5"))
        b = run_file(tmp_path / "out" / f"{n}.h5")
        assert a.keys() == b.keys()
        for k in a:
            assert np.array_equal(a[k], b[k]), (n, k)
    assert [r["point"] for r in summary_rows(tmp_path / "out")] == NAMES


def test_rerun_skips_done_points_and_reruns_lost_and_corrupted_ones(local_sweep, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(local_sweep, out)
    path = write_sweep(tmp_path / "sweep.yaml", out)
    lost, broken = out / f"{NAMES[1]}.h5", out / f"{NAMES[2]}.h5"
    lost.unlink()
    with open(broken, "r+b") as fh:   # the superblock: h5py cannot open it any more
        fh.write(b"\0" * 512)
    kept = {n: os.stat(out / f"{n}.h5").st_mtime_ns for n in (NAMES[0], NAMES[3])}
    res = invoke(path)
    assert res.exit_code == 0, res.output
    m = manifest(out)
    assert {n: m[n]["attempts"] for n in NAMES} == {NAMES[0]: 1, NAMES[1]: 2, NAMES[2]: 2,
                                                    NAMES[3]: 1}
    assert all(m[n]["status"] == "done" for n in NAMES)
    assert {n: os.stat(out / f"{n}.h5").st_mtime_ns for n in kept} == kept
    assert (out / f"{NAMES[2]}.h5.corrupt").exists()
    for n in (NAMES[1], NAMES[2]):   # rerun from scratch: the same run, bit for bit
        a, b = run_file(os.path.join(local_sweep, n + ".h5")), run_file(out / f"{n}.h5")
        assert all(np.array_equal(a[k], b[k]) for k in a)
    # the same rows, but for wall times and output_path (the copied CSVs name the files they
    # were written beside)
    same = ("wall_seconds", "output_path")
    for a, b in zip(summary_rows(local_sweep), summary_rows(out)):
        assert {k: v for k, v in a.items() if k not in same} == \
            {k: v for k, v in b.items() if k not in same}
    res = invoke(path)   # and now nothing is left to do
    assert res.exit_code == 0 and {n: manifest(out)[n]["attempts"] for n in NAMES} == \
        {n: m[n]["attempts"] for n in NAMES}


def test_changed_base_is_refused_and_force_reruns(local_sweep, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(local_sweep, out)
    path = write_sweep(tmp_path / "sweep.yaml", out, base={"dt": 0.01})
    res = invoke(path)
    assert res.exit_code == 2
    assert res.output.count("\n") == 1 and "dt: 0.02 there, 0.01 here" in res.output
    assert {n: manifest(out)[n]["attempts"] for n in NAMES} == {n: 1 for n in NAMES}
    res = invoke(path, "--force")
    assert res.exit_code == 0, res.output
    assert {n: manifest(out)[n]["attempts"] for n in NAMES} == {n: 2 for n in NAMES}
    for n in NAMES:
        stored = yaml.safe_load(output.read_attrs(out / f"{n}.h5")["config"])
        assert stored["dt"] == 0.01


INVALID_AXES = {"phi": [0.5, 1.5], "dt": [0.02, 0.5]}
INVALID = {"phi=0.5_dt=0.5": (0.5, 0.5), "phi=1.5_dt=0.02": (1.5, 0.02),
           "phi=1.5_dt=0.5": (1.5, 0.5)}   # point name: (phi, dt)


def point_errors():
    """{point name: the one-line error load_config gives its config} of the points of
    INVALID_AXES that are not valid, and their expected words: phi must lie in (0, 1); dt =
    0.5 lies above heun's stability bound for these crosses (limits.stability_bound, 0.33)."""
    from sheargear.model.limits import stability_bound
    from sheargear.model.shapes import cross
    from sheargear.model.system import Species
    bound = stability_bound(cross(4.0, beta=0.5), (Species(),), "heun")
    assert 0.02 < bound < 0.5
    errors = {}
    for name, (phi, dt) in INVALID.items():
        with pytest.raises(config.ConfigError) as e:
            config.load_config(TINY, [("phi", phi), ("dt", dt)])
        errors[name] = str(e.value)
    assert errors["phi=0.5_dt=0.5"].startswith(f"dt = 0.5: must be <= {bound:.4g} [t0]")
    assert errors["phi=1.5_dt=0.02"] == "phi = 1.5: must be a number in (0, 1)"
    return errors


def error_lines(output):
    return [line for line in output.splitlines() if line.startswith("error: ")]


@pytest.mark.parametrize("dry", [True, False])
def test_invalid_points_refuse_the_sweep_before_anything_is_written(tmp_path, dry):
    """One valid point and three that are not: every invalid one named with its config
    error (as load_config gives it), a closing line, exit 2, and no output directory."""
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out", axes=INVALID_AXES)
    res = invoke(path, *(["--dry-run", "--calibration-steps", "0"] if dry else []))
    assert res.exit_code == 2, res.output
    errors = point_errors()
    closing = ("error: 3 of 4 points are not valid run configs: nothing is run until every "
               "point is (change or remove their axis values)")
    assert error_lines(res.output) == [f"error: {n}: {errors[n]}" for n in INVALID] + [closing]
    if dry:   # the table still shows the points
        assert "phi=0.5_dt=0.02.h5  new" in res.output and "to run: 1 points" in res.output
    else:
        assert res.output.count("\n") == 4, res.output
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("dry", [True, False])
def test_invalid_points_leave_an_earlier_sweep_untouched(tmp_path, warm, dry):
    """A sweep run once; invalid values added to its axes: refused with exit 2 (dry run and
    run), and every file of the directory keeps its content and modification time."""
    out = tmp_path / "out"
    sw = sweep.load_sweep({"base": dict(TINY, strain=0.1), "axes": {"phi": [0.5]},
                           "output_dir": str(out)})
    assert sweep.run_sweep(sw, pool=InlinePool(), quiet=True) == 0
    before = {f: ((out / f).read_bytes(), os.stat(out / f).st_mtime_ns)
              for f in os.listdir(out)}
    assert "manifest.yaml" in before and "phi=0.5.h5" in before
    path = write_sweep(tmp_path / "sweep.yaml", out, base={"strain": 0.1},
                       axes={"phi": [0.5, 1.5]})
    res = invoke(path, *(["--dry-run", "--calibration-steps", "0"] if dry else []))
    assert res.exit_code == 2, res.output
    closing = ("error: 1 of 2 points is not a valid run config: nothing is run until every "
               "point is (change or remove their axis values)")
    assert error_lines(res.output) == [
        "error: phi=1.5: phi = 1.5: must be a number in (0, 1)", closing]
    with pytest.raises(sweep.InvalidPoints, match=r"^axes = 'phi=1\.5': is not a valid run"):
        sweep.run_sweep(sweep.load_sweep(path), pool=InlinePool(), quiet=True)
    assert {f: ((out / f).read_bytes(), os.stat(out / f).st_mtime_ns)
            for f in os.listdir(out)} == before


def test_gamma_dot_ladder_hands_on_the_final_state(tmp_path):
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out",
                       axes={"gamma_dot": [0.01, 0.005, 0.02]}, ladder="gamma_dot")
    res = invoke(path)
    assert res.exit_code == 0, res.output
    names = ["gamma_dot=0.01", "gamma_dot=0.005", "gamma_dot=0.02"]
    m = manifest(tmp_path / "out")
    assert [m[n].get("initial_from") for n in names] == [None, names[0] + ".h5",
                                                         names[1] + ".h5"]
    assert "Lees-Edwards" in m[names[1]]["note"]     # strain 0.2 is not an integer
    for a, b in itertools.pairwise(names):
        final = output.read_checkpoint(tmp_path / "out" / f"{a}.h5")
        pos, strain, step = output.read_snapshots(tmp_path / "out" / f"{b}.h5")
        assert strain[0] == 0.0 and step[0] == 0
        assert np.array_equal(pos[0], final["pos"])
        assert not np.array_equal(pos[-1], pos[0])


# ----------------------------------------------------------------------------------------------
# The sweep logic, with points run in this process
# ----------------------------------------------------------------------------------------------

def test_phi_ladder_rescales_positions_affinely(tmp_path, warm):
    sw = sweep.load_sweep({"base": dict(TINY, strain=0.1), "axes": {"phi": [0.5, 0.52]},
                           "ladder": "phi", "output_dir": str(tmp_path)})
    assert sweep.run_sweep(sw, pool=InlinePool(), quiet=True) == 0
    final = output.read_checkpoint(tmp_path / "phi=0.5.h5")["pos"]
    first = output.read_snapshots(tmp_path / "phi=0.52.h5")[0][0]
    L = config.load_config(TINY, [("phi", 0.52)]).derived()["L"]
    expect = final.copy()
    expect[:, :2] *= np.sqrt(0.5 / 0.52)
    expect[:, :2] %= L
    assert np.allclose(first, expect, rtol=0, atol=1e-12)
    assert np.array_equal(first[:, 2], final[:, 2])


def test_passing_failures_are_retried_and_ladders_wait(tmp_path, warm):
    sw = sweep.load_sweep({"base": dict(TINY, strain=0.1), "retries": 1,
                           "axes": {"gamma_dot": [0.01, 0.02]}, "ladder": "gamma_dot",
                           "output_dir": str(tmp_path)})
    pool = InlinePool(fail_first=["gamma_dot=0.01"])
    assert sweep.run_sweep(sw, pool=pool, quiet=True) == 0
    assert pool.seen == ["gamma_dot=0.01", "gamma_dot=0.01", "gamma_dot=0.02"]
    m = manifest(tmp_path)
    assert m["gamma_dot=0.01"]["attempts"] == 2 and m["gamma_dot=0.02"]["attempts"] == 1
    # no retries left: the point fails, and the ladder point after it is not run
    sw0 = sweep.load_sweep({"base": dict(TINY, strain=0.1), "retries": 0,
                            "axes": {"gamma_dot": [0.01, 0.02]}, "ladder": "gamma_dot",
                            "output_dir": str(tmp_path / "b")})
    pool = InlinePool(fail_first=["gamma_dot=0.01"])
    assert sweep.run_sweep(sw0, pool=pool, quiet=True) == 1
    m = manifest(tmp_path / "b")
    assert m["gamma_dot=0.01"]["status"] == "failed"
    assert m["gamma_dot=0.02"]["status"] == "failed" and \
        "ladder predecessor" in m["gamma_dot=0.02"]["error"]
    assert pool.seen == ["gamma_dot=0.01"]


def test_changed_base_is_refused_even_without_the_files(tmp_path, warm):
    doc = {"base": dict(TINY, strain=0.1), "axes": {"seed": [1]}, "output_dir": str(tmp_path)}
    assert sweep.run_sweep(sweep.load_sweep(doc), pool=InlinePool(), quiet=True) == 0
    os.remove(tmp_path / "seed=1.h5")
    changed = dict(doc, base=dict(TINY, strain=0.1, transient=0.02))
    with pytest.raises(config.ConfigError, match=r"^base = .*transient: 0\.05 then, 0\.02 now"):
        sweep.run_sweep(sweep.load_sweep(changed), pool=InlinePool(), quiet=True)
    # a change that does not change results (threads, checkpoint) is not one
    same = dict(doc, base=dict(TINY, strain=0.1, checkpoint={"minutes": 5.0}))
    assert sweep.run_sweep(sweep.load_sweep(same), pool=InlinePool(), quiet=True) == 0


def test_adding_a_ladder_to_done_points_is_refused(tmp_path, warm):
    doc = {"base": dict(TINY, strain=0.1), "axes": {"gamma_dot": [0.01, 0.02]},
           "output_dir": str(tmp_path)}
    assert sweep.run_sweep(sweep.load_sweep(doc), pool=InlinePool(), quiet=True) == 0
    # same configs, but the second point would now start from the first one's final state
    with pytest.raises(config.ConfigError, match="initial state: 'random placement' then, "
                                                 "'gamma_dot=0.01.h5' now"):
        sweep.run_sweep(sweep.load_sweep(dict(doc, ladder="gamma_dot")), pool=InlinePool(),
                        quiet=True)
    pool = InlinePool()
    assert sweep.run_sweep(sweep.load_sweep(dict(doc, ladder="gamma_dot")), pool=pool,
                           quiet=True, force=True) == 0
    assert pool.seen == ["gamma_dot=0.02"]   # force reruns the point that changed...
    m = manifest(tmp_path)                   # ...which now starts from its predecessor
    assert m["gamma_dot=0.02"]["initial_from"] == "gamma_dot=0.01.h5"


def test_sweep_log_speaks_strain(tmp_path, warm, monkeypatch):
    """sweep.log says where a point stopped and resumed in strain, and its done line gives the
    strain, the steps (heun: 0.1 / (0.01 x 0.02) = 500), the force evaluations (two a step)
    and the rate; never ticks or particle-steps."""
    import re

    from sheargear.sweep import executor
    doc = {"base": dict(TINY, strain=0.1), "axes": {"seed": [1]}, "output_dir": str(tmp_path)}
    create = driver.output.create

    def create_then_sigint(*args, **kw):   # the run stops after its first chunk
        create(*args, **kw)
        os.kill(os.getpid(), signal.SIGINT)
    monkeypatch.setattr(driver.output, "create", create_then_sigint)
    assert sweep.run_sweep(sweep.load_sweep(doc), pool=InlinePool(), quiet=True) == 1
    monkeypatch.setattr(driver.output, "create", create)
    monkeypatch.setattr(executor, "_STOP", False)   # the stop ends with the sweep
    step = output.read_checkpoint(tmp_path / "seed=1.h5")["step"]
    reached = config.load_config(TINY).clock_at(step)
    assert sweep.run_sweep(sweep.load_sweep(doc), pool=InlinePool(), quiet=True) == 0
    log = (tmp_path / "sweep.log").read_text()
    stop = re.search(r"seed=1: SIGINT: stopped at strain (\S+) of 0\.1;", log)
    resume = re.search(r"seed=1: resuming \S+ at strain (\S+) of 0\.1$", log, re.MULTILINE)
    assert stop and resume, log
    assert float(stop.group(1)) == float(resume.group(1)) == pytest.approx(reached, rel=1e-5)
    done = re.search(r"seed=1: done in \S+ s on \S+: strain 0\.1, 500 steps, 1000 force "
                     r"evaluations, (\S+) steps/s$", log, re.MULTILINE)
    assert done and float(done.group(1)) > 0, log
    assert "tick" not in log and "particle" not in log


# ----------------------------------------------------------------------------------------------
# Progress while points run
# ----------------------------------------------------------------------------------------------

def test_sweep_progress_counts_running_points_by_their_strain(tmp_path):
    """One point ended, two running at strain 0.5 and 1.5 of 2 (their progress files): 1 +
    0.25 + 0.75 = 2 of 3 points; a point without a file yet (compiling) counts 0."""
    from sheargear.sweep.files import progress_path
    from sheargear.sweep.progress import PointWatch, SweepProgress, read_fraction
    files = {i: str(tmp_path / f"p{i}.h5") for i in range(3)}
    PointWatch(progress_path(files[0]))(0.5, 2.0)
    PointWatch(progress_path(files[1]))(1.5, 2.0)
    assert read_fraction(progress_path(files[2])) is None
    log = tmp_path / "sweep.log"
    shown = SweepProgress(4, quiet=True, log_path=str(log), every=0.0, tty=False)
    shown.end(3)
    shown.last_read = -float("inf")   # read now
    shown.poll(files)
    assert shown.n == pytest.approx(2.0)
    assert "progress points=2.00/4 running=3 ended=1 " in log.read_text()
    watch = PointWatch(progress_path(files[0]))
    watch.close()
    assert not os.path.exists(progress_path(files[0]))


def test_a_bad_log_interval_is_refused_with_one_line(tmp_path):
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out")
    res = invoke(path, "--log-every", "soon")
    assert res.exit_code == 2 and res.output.count("\n") == 1, res.output
    assert res.output.startswith("error: --log-every = 'soon': must be a positive duration")
    assert not (tmp_path / "out").exists()


def test_a_running_sweep_logs_each_points_progress(tmp_path, warm):
    """Three points, two workers, a checkpoint every 0.5 of strain 2: sweep.log holds each
    point's checkpoint lines at strain 0.5, 1, 1.5, 2; the sweep's own lines (on stderr too,
    a pipe here) count points done, running ones by their strain, never going back, and end
    at 3 of 3; no progress file is left."""
    import re
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out", axes={"seed": [1, 2, 3]},
                       base={"strain": 2.0, "transient": 0.5, "sample_interval": 0.01,
                             "snapshot_interval": None, "checkpoint": {"strain": 0.5}})
    proc = subprocess.run(
        [sys.executable, "-m", "sheargear.cli", "sweep", str(path), "--log-every", "0.5s"],
        capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr
    log = (tmp_path / "out" / "sweep.log").read_text()
    for seed in (1, 2, 3):
        strains = re.findall(rf"seed={seed}: checkpoint strain=(\S+)/2 p=", log)
        assert [float(x) for x in strains] == [0.5, 1.0, 1.5, 2.0], log
        assert re.search(rf"seed={seed}: done in .*: strain 2, 10000 steps, 20000 force "
                         "evaluations", log), log
    for text in (log, proc.stderr):
        counts = [float(x) for x in re.findall(r"progress points=(\S+)/3 ", text)]
        assert counts and counts == sorted(counts) and counts[-1] == 3.0, text
    assert "progress points=3.00/3 running=0 ended=3 " in proc.stderr
    assert not [f for f in os.listdir(tmp_path / "out") if f.endswith(".progress")]


@pytest.mark.parametrize("integrator", ["heun", "adaptive"])
def test_calibration_counts_steps_in_the_clock_of_the_point(warm, tmp_path, integrator):
    """The dry run divides a point's clock (n_steps: steps, or ticks for a controller) by the
    calibration's ticks per step. A Heun step is one tick and two force evaluations; an
    adaptive step covers between one tick and dt_max (int(dt // tick) ticks) and costs two
    evaluations and one per rejected try (the calibration once timed 300 ticks, a step or
    two, and overestimated an adaptive sweep 30x)."""
    cfg = config.load_config({"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 32,
                              "phi": 0.6, "gamma_dot": 1e-3, "strain": 0.1,
                              "integrator": integrator, "output": str(tmp_path / "c.h5")})
    cal = sweep.calibrate(cfg, steps=40)
    assert 0 < cal.step_rate < float("inf")
    if integrator == "heun":
        assert (cal.ticks_per_step, cal.evaluations_per_step) == (1.0, 2.0)
    else:
        assert 1 < cal.ticks_per_step <= int(cfg.dt // cfg.tick)
        assert cal.evaluations_per_step >= 2.0
        cost = sweep.point_cost(cfg, cal)
        assert cost.estimated and cost.steps == pytest.approx(cfg.n_steps / cal.ticks_per_step)


def _dry_table(text):
    """{file: (steps, force_evaluations)} of the dry run's table, as printed."""
    head, *rows = [line.split() for line in text.splitlines() if line.startswith("  ")]
    i, j = head.index("steps"), head.index("force_evaluations")
    return {r[head.index("file")]: (r[i], r[j]) for r in rows}


def test_dry_run_prints_points_cost_and_estimate(local_sweep, tmp_path):
    path = write_sweep(tmp_path / "sweep.yaml", local_sweep,
                       axes={"phi": [0.5, 0.55, 0.6], "seed": [1, 2]},
                       base={"strain": 0.3, "gamma_dot": 0.005})
    res = invoke(path, "--dry-run", "--calibration-steps", "50", "--force")
    assert res.exit_code == 0, res.output
    text = res.output
    assert "particle" not in text and "tick" not in text
    table = _dry_table(text)
    # heun: strain / (gamma_dot dt) = 0.3 / (0.005 x 0.02) = 3000 steps, two evaluations each
    assert set(table.values()) == {("3000", "6000")} and len(table) == 6
    assert text.count(" changed ") == 4 and text.count(" new ") == 2
    # the totals are the sums over the points to run
    assert "to run: 6 points, 18000 steps, 36000 force evaluations" in text
    assert "steps/s" in text and "estimated wall time" in text
    assert not (local_sweep / "phi=0.6_seed=1.h5").exists()


def test_dry_run_estimates_a_controllers_steps(tmp_path, warm):
    """Adaptive points: their steps and evaluations marked as estimates, from one
    calibration per system (the two seeds share one), the totals their sums."""
    import re
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out", axes={"seed": [1, 2]},
                       base={"integrator": "adaptive", "dt": 0.3})
    res = invoke(path, "--dry-run", "--calibration-steps", "20")
    assert res.exit_code == 0, res.output
    assert res.output.count("calibration: 20 steps of seed=1 ") == 1, res.output
    assert "seed=2 (N" not in res.output
    steps = [float(s[1:]) for s, _ in _dry_table(res.output).values()]
    assert all(s.startswith("~") for row in _dry_table(res.output).values() for s in row)
    total = re.search(r"to run: 2 points, ~(\S+) steps", res.output)
    assert float(total.group(1)) == pytest.approx(sum(steps), rel=0.01)
    # between the fewest steps (every step dt_max) and one per tick
    cfg = config.load_config(dict(TINY, integrator="adaptive", dt=0.3))
    assert cfg.n_steps / int(cfg.dt // cfg.tick) <= steps[0] < cfg.n_steps


def test_dry_run_without_calibration_prints_a_controllers_floor(tmp_path):
    """--calibration-steps 0: an adaptive or rkc point takes at least strain / (gamma_dot
    dt) steps, dt its largest step (the stability bound, or the strain-per-step bound over
    gamma_dot where that is lower), and two force evaluations each (Heun-Euler's two; RKC2's
    two stages at the least), printed as floors and summed with the exact Heun count."""
    import re

    from sheargear.model import shapes
    from sheargear.model.limits import stability_bound, strain_step_bound
    from sheargear.model.system import DEFAULT_MIXTURE
    strain, gamma_dot = 20.0, 1e-4
    base = {"gamma_dot": gamma_dot, "strain": strain, "dt": None, "transient": 2.0,
            "sample_interval": 0.1, "snapshot_interval": 1.0}
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out",
                       axes={"integrator": ["heun", "adaptive", "rkc"]}, base=base)
    res = invoke(path, "--dry-run", "--calibration-steps", "0")
    assert res.exit_code == 0, res.output
    assert "?" not in "".join(f"{s}{e}" for s, e in _dry_table(res.output).values())
    table = _dry_table(res.output)
    shape = shapes.cross(alpha=4.0, beta=0.5)
    heun = strain / (gamma_dot * 0.02)
    assert table["integrator=heun.h5"] == (str(round(heun)), str(round(2 * heun)))
    floors = {}
    for scheme in ("adaptive", "rkc"):
        dt = min(stability_bound(shape, DEFAULT_MIXTURE, scheme),
                 strain_step_bound(shape, DEFAULT_MIXTURE) / gamma_dot)
        floors[scheme] = strain / (gamma_dot * dt)
        steps, evals = table[f"integrator={scheme}.h5"]
        assert steps.startswith(">=") and evals.startswith(">=")
        # 3 digits, rounded down; the clock's tick may lower dt by a part in 1e3
        assert floors[scheme] * 0.99 <= float(steps[2:]) <= floors[scheme] * 1.002
        assert 2 * floors[scheme] * 0.99 <= float(evals[2:]) <= 2 * floors[scheme] * 1.002
    assert floors["adaptive"] == pytest.approx(strain / (gamma_dot * 0.332), rel=2e-3)
    total = re.search(r"to run: 3 points, >=(\S+) steps, >=(\S+) force evaluations",
                      res.output)
    least = heun + sum(floors.values())
    assert least * 0.99 <= float(total.group(1)) <= least * 1.002
    assert 2 * least * 0.99 <= float(total.group(2)) <= 2 * least * 1.002
    assert ">=: the fewest" in res.output and "~" not in res.output


def test_dry_run_over_an_rkc_damping_axis(tmp_path):
    """rkc_damping is an axis like any key: a point per damping, each with its own stability
    bound (beta(RKC_STAGES_MAX) at that damping over the a-priori spectral bound), which is
    its largest step dt here and so sets its floor, strain / (gamma_dot dt), 3 digits rounded
    down. A damping given to a heun base is refused before anything is written."""
    from sheargear.kernels.layout import RKC_STAGES_MAX
    from sheargear.model import shapes
    from sheargear.model.limits import rkc_stage_bound, spectral_bound
    from sheargear.model.system import DEFAULT_MIXTURE
    strain, gamma_dot = 20.0, 5e-5
    base = {"integrator": "rkc", "gamma_dot": gamma_dot, "strain": strain, "dt": None,
            "transient": 2.0, "sample_interval": 0.1, "snapshot_interval": 1.0}
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out",
                       axes={"rkc_damping": [1.0, 5.0, 10.0]}, base=base)
    res = invoke(path, "--dry-run", "--calibration-steps", "0")
    assert res.exit_code == 0, res.output
    table = _dry_table(res.output)
    lam = spectral_bound(shapes.cross(alpha=4.0, beta=0.5), DEFAULT_MIXTURE)
    floors = []
    for eps in (1, 5, 10):
        dt = rkc_stage_bound(RKC_STAGES_MAX, eps) / lam
        assert gamma_dot * dt < 0.04   # below the strain-step bound: dt is the stability bound
        floors.append(strain / (gamma_dot * dt))
        steps, _ = table[f"rkc_damping={eps}.h5"]
        assert steps.startswith(">=")
        assert floors[-1] * 0.99 <= float(steps[2:]) <= floors[-1] * 1.002
    assert floors[0] < floors[1] < floors[2]   # stronger damping, shorter largest steps
    heun = write_sweep(tmp_path / "heun.yaml", tmp_path / "out2",
                       axes={"rkc_damping": [1.0, 5.0]}, base={"integrator": "heun"})
    res = invoke(heun, "--dry-run", "--calibration-steps", "0")
    assert res.exit_code == 2 and "only applies to integrator: rkc" in res.output
    assert not (tmp_path / "out2").exists()


def test_dry_run_with_a_failed_calibration_totals_at_least_about(tmp_path, monkeypatch):
    """One system calibrated (its counts ~), the other's calibration failing (its counts
    floors, >=): the totals are their sums, marked at least about (>=~), and both marks
    explained."""
    import re

    from sheargear.sweep import estimate

    def calibrate(cfg, steps=300, threads=1):
        if cfg.integrator == "rkc":
            raise RuntimeError("no room")
        return estimate.Calibration(step_rate=1e4, ticks_per_step=0.5 * int(cfg.dt // cfg.tick),
                                    evaluations_per_step=2.5)
    monkeypatch.setattr(estimate, "calibrate", calibrate)
    base = {"gamma_dot": 1e-4, "strain": 20.0, "dt": None, "transient": 2.0,
            "sample_interval": 0.1, "snapshot_interval": 1.0}
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out",
                       axes={"integrator": ["adaptive", "rkc"]}, base=base)
    res = invoke(path, "--dry-run", "--calibration-steps", "10")
    assert res.exit_code == 0, res.output
    table = _dry_table(res.output)
    adaptive, rkc = table["integrator=adaptive.h5"], table["integrator=rkc.h5"]
    assert all(c.startswith("~") for c in adaptive) and all(c.startswith(">=") for c in rkc)
    # half the largest step on average: twice the fewest steps
    cfg = config.load_config(dict(TINY, **base, integrator="adaptive"))
    assert float(adaptive[0][1:]) == pytest.approx(2 * cfg.n_steps / int(cfg.dt // cfg.tick),
                                                   rel=5e-3)
    total = re.search(r"to run: 2 points, >=~(\S+) steps, >=~(\S+) force evaluations",
                      res.output)
    assert total, res.output
    assert float(total.group(1)) == pytest.approx(float(adaptive[0][1:]) + float(rkc[0][2:]),
                                                  rel=5e-3)
    assert "calibration of integrator=rkc failed (RuntimeError: no room)" in res.output
    assert "~: estimated" in res.output and ">=: the fewest" in res.output


# ----------------------------------------------------------------------------------------------
# Stopping
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("signum,group,code", [
    (signal.SIGINT, False, 130),   # Ctrl-C to the sweep alone: it forwards the stop
    (signal.SIGTERM, True, 143),   # a batch system's stop reaches every process of the job
])
def test_a_stop_reaches_every_worker_and_each_keeps_its_checkpoint(tmp_path, signum, group,
                                                                   code):
    path = write_sweep(tmp_path / "sweep.yaml", tmp_path / "out", base={"strain": 50.0},
                       axes={"seed": [1, 2, 3]})
    log = tmp_path / "out" / "sweep.log"
    proc = subprocess.Popen(
        [sys.executable, "-c", ("import sys; from sheargear.cli.sweep import sweep; "
                                "sweep(sys.argv[1:])"), str(path), "-q"],
        start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            if log.exists() and log.read_text().count("started on") == 2:
                break
            time.sleep(0.2)
        time.sleep(1.0)
        if group:
            os.killpg(proc.pid, signum)
        else:
            os.kill(proc.pid, signum)
        out, _ = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, out
    assert "Traceback" not in out, out
    m = manifest(tmp_path / "out")
    assert [m[f"seed={s}"]["status"] for s in (1, 2, 3)] == ["interrupted", "interrupted",
                                                             "pending"]
    for s in (1, 2):
        f = tmp_path / "out" / f"seed={s}.h5"
        assert output.read_attrs(f)["status"] == "interrupted"
        assert 0 < output.read_checkpoint(f)["step"] < 250_000


def test_a_worker_killed_while_the_pool_stops_returns_its_point():
    """A second Ctrl-C (or a batch system's SIGKILL) kills the workers of a stopping pool: each
    point they held comes back as died, with its spec, so that the sweep can record it."""
    from sheargear.sweep.executor import LocalExecutor
    pool = LocalExecutor(1, 1)
    try:
        spec = {"index": 7, "name": "phi=0.7"}
        pool.submit(spec)
        pool.kill()
        done, deadline = [], time.monotonic() + 60
        while not done and time.monotonic() < deadline:
            done = pool.poll(0.25)
        assert [(d[0], d[1]["status"], d[1]["index"]) for d in done] == [(spec, "died", 7)]
        assert not pool.busy()
    finally:
        pool.close()


@pytest.mark.parametrize("integrator", ["euler", "heun", "adaptive", "rkc"])
def test_calibration_of_every_integrator(warm, integrator):
    """The dry run's calibration: a fixed-step scheme's step is one tick and EVALUATIONS_PER_STEP
    evaluations (Euler one, Heun two); a controlled one's covers several ticks and costs at
    least two evaluations (adaptive: Heun's two; RKC: two stages at least)."""
    from sheargear.config import load_config
    from sheargear.sweep.estimate import calibrate
    cfg = load_config({"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 32,
                       "phi": 0.5, "gamma_dot": 1e-3, "strain": 1.0, "integrator": integrator})
    cal = calibrate(cfg, steps=20)
    assert 0 < cal.step_rate < float("inf")
    if integrator in ("euler", "heun"):
        assert cal.ticks_per_step == 1.0
        assert cal.evaluations_per_step == {"euler": 1, "heun": 2}[integrator]
    else:
        assert cal.ticks_per_step > 1.0 and cal.evaluations_per_step >= 2.0
