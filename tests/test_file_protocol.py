"""the run file loses nothing, whatever happens to the process, the disk or the path.

Real processes, killed (SIGKILL) at chosen points of every write transaction (kill_at.py), a
tmpfs that fills up, two writers on one path, a file moved or deleted under a running run,
Ctrl-C while the command line starts. After each, the readers work and a resumed run equals an
uninterrupted run of the same config bit for bit (conftest.assert_same_run).
"""

import csv
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numba
import numpy as np
import pytest
from conftest import assert_same_run, wait_for_checkpoint

from sheargear.config import load_config
from sheargear.runs import driver, output, superblock
from sheargear.runs.lock import PathLock

HERE = os.path.dirname(__file__)

# ~1 s of adaptive run on one thread, a checkpoint every 0.05 of strain (30 in all)
RUN = {"shape": {"name": "rod", "alpha": 4.0}, "N": 48, "phi": 0.8, "gamma_dot": 0.01,
       "strain": 1.5, "transient": 0.5, "sample_interval": 0.01, "snapshot_interval": 0.25,
       "checkpoint": {"strain": 0.05}, "seed": 3}


def _config(path, **changes):
    return load_config(dict(RUN, output=str(path), **changes))


def _write(d, path, name="run.yaml", **changes):
    cfg = d / name
    cfg.write_text(_config(path, **changes).to_yaml())
    return cfg


@pytest.fixture(scope="module")
def reference(warm, tmp_path_factory):
    """The file of an uninterrupted one-thread run of RUN (made once)."""
    path = tmp_path_factory.mktemp("reference") / "ref.h5"
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        driver.run(_config(path), quiet=True)
    finally:
        numba.set_num_threads(threads)
    return path


def _env():
    return dict(os.environ, PYTHONUNBUFFERED="1", NUMBA_NUM_THREADS="1")


def _spawn(*args, kill=None):
    """`sheargear run|analyze ARGS` as a process; kill=(point, n): kill_at.py's SIGKILL."""
    pre = ([os.path.join(HERE, "kill_at.py"), kill[0], str(kill[1])] if kill
           else ["-m", "sheargear.cli"])
    return subprocess.Popen([sys.executable, *pre, *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env())


def _sheargear(*args, kill=None, timeout=300):
    proc = _spawn(*args, kill=kill)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        # killed rather than left running into the next test, with what it said so far
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f"sheargear {' '.join(map(str, args))} ran over {timeout} s: "
                             f"{err[-2000:]}") from None
    return proc.returncode, out, err


def _one_line(err):
    """stderr of a command that failed as documented: one line, no traceback."""
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _resume_to_the_end(cfg, path, reference):
    rc, _, err = _sheargear("run", cfg, "-q", "--resume")
    assert rc == 0, err
    assert output.read_attrs(path)["status"] == "complete"
    assert os.path.exists(driver.summary_path(path))
    assert_same_run(path, reference)
    return err


def _flags(path):
    return superblock.flags(path)


def _killed_holding_it_open(path):
    """A process that opens path with h5py.File(path, "a") (outside SWMR mode) and dies."""
    code = f"import h5py, os; f = h5py.File({str(path)!r}, 'a', libver='latest'); os._exit(9)"
    subprocess.run([sys.executable, "-c", code], check=False)


# ----------------------------------------------------------------------------------------------
# The superblock's flags
# ----------------------------------------------------------------------------------------------

def test_lookup3_known_values():
    # the self-test values of Bob Jenkins' lookup3.c (driver5: hashlittle)
    assert superblock.lookup3(b"") == 0xDEADBEEF
    assert superblock.lookup3(b"", 0xDEADBEEF) == 0xBD5B7DDE
    assert superblock.lookup3(b"Four score and seven years ago") == 0x17770551
    assert superblock.lookup3(b"Four score and seven years ago", 1) == 0xCD628161


@pytest.mark.parametrize("userblock", [0, 512, 2048])
@pytest.mark.parametrize("libver", ["latest", "v110"])
def test_the_superblock_checksum_is_hdf5s(tmp_path, libver, userblock):
    """Where HDF5 wrote the superblock, its checksum is what lookup3 gives; a file left
    flagged by a killed writer opens for writing after clear(), as HDF5 checks the checksum."""
    path = tmp_path / "a.h5"
    with h5py.File(path, "w", libver=libver, userblock_size=userblock) as f:
        f["x"] = np.arange(3)
    assert superblock.flags(path) == 0    # None would be a checksum that does not match
    _killed_holding_it_open(path)
    assert superblock.flags(path) == superblock.WRITE_ACCESS
    with pytest.raises(OSError):
        h5py.File(path, "a").close()
    with h5py.File(superblock.cleared_view(path), "r") as f:   # reads, changes nothing
        assert f["x"][...].tolist() == [0, 1, 2]
    assert superblock.flags(path) == superblock.WRITE_ACCESS
    assert superblock.clear(path) == superblock.WRITE_ACCESS
    assert superblock.flags(path) == 0
    with h5py.File(path, "a") as f:
        assert f["x"][...].tolist() == [0, 1, 2]


# ----------------------------------------------------------------------------------------------
# Killed at chosen points of a transaction
# ----------------------------------------------------------------------------------------------

def _killed_run(tmp_path, point, n, *extra):
    path = tmp_path / "run.h5"
    cfg = _write(tmp_path, path)
    rc, _, err = _sheargear("run", cfg, "-q", *extra, kill=(point, n))
    assert rc == -signal.SIGKILL, err
    return cfg, path


@pytest.mark.parametrize("point,n", [("open:checkpoint", 3), ("append", 60),
                                     ("written:checkpoint", 5), ("open:status", 1),
                                     ("written:status", 1)])
def test_killed_inside_a_transaction(reference, tmp_path, point, n):
    """SIGKILL inside a checkpoint (just opened, rows half appended, all written but not
    closed) or inside the status transaction at the end (after the CSV): the readers open the
    file, --resume clears the flag and ends the run, bit for bit the uninterrupted one."""
    cfg, path = _killed_run(tmp_path, point, n)
    assert _flags(path) != 0                      # left open for writing, as killed
    assert output.read_checkpoint(path) is not None
    output.read_timeseries(path)
    if output.read_attrs(path)["status"] == "complete":   # the kill came after the status
        rc, _, err = _sheargear("run", cfg, "-q", "--resume")
        assert rc == 2 and "holds a complete run" in _one_line(err)
        assert_same_run(path, reference)
        return
    err = _resume_to_the_end(cfg, path, reference)
    assert "cleared HDF5's 'open for writing' flag" in err
    assert _flags(path) == 0


def test_killed_in_the_status_transaction_of_a_sigterm_stop(reference, tmp_path):
    path = tmp_path / "run.h5"
    cfg = _write(tmp_path, path)
    proc = _spawn("run", cfg, "-q", kill=("open:status", 1))
    wait_for_checkpoint(path, 1, proc)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    _resume_to_the_end(cfg, path, reference)


def test_a_file_killed_outside_swmr_mode_is_recovered(reference, tmp_path):
    """A program that held the run file open outside SWMR mode and died (the h5py.File(path,
    "a") window of earlier sheargears): nothing opened it then; now the readers read it
    unchanged, and --resume clears the flag and goes on bit for bit."""
    path = tmp_path / "run.h5"
    cfg = _write(tmp_path, path)
    proc = _spawn("run", cfg, "-q")
    wait_for_checkpoint(path, 1, proc)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 0
    _killed_holding_it_open(path)
    assert _flags(path) == superblock.WRITE_ACCESS
    before = path.read_bytes()
    assert output.read_checkpoint(path)["step"] > 0
    assert output.read_attrs(path)["status"] == "interrupted"
    assert path.read_bytes() == before            # reading changed nothing
    err = _resume_to_the_end(cfg, path, reference)
    assert "cleared" in err


def test_a_killed_analysis(reference, tmp_path):
    """`sheargear analyze` writes outside SWMR mode (it creates groups); killed there, the file
    is read as it was, analysed again, resumed bit for bit, or overwritten with --force."""
    path = tmp_path / "run.h5"
    cfg = _write(tmp_path, path)
    proc = _spawn("run", cfg, "-q")
    # past the transient (0.5 of 1.5): snapshots to analyse
    wait_for_checkpoint(path, int(_config(path).n_steps * 0.6 / 1.5), proc)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 0
    for point in ("open:analysis", "written:analysis"):
        rc, _, err = _sheargear("analyze", path, kill=(point, 1))
        assert rc == -signal.SIGKILL, err
        assert _flags(path) & superblock.WRITE_ACCESS
        assert output.read_checkpoint(path)["step"] > 0
    rc, out, err = _sheargear("analyze", path)
    assert rc == 0 and "cleared" in err and "wrote /analysis" in out, err
    shutil.copy(path, tmp_path / "copy.h5")
    err = _resume_to_the_end(cfg, path, reference)
    assert "dropped the analysis of the partial run" in err
    with h5py.File(path, "r") as f:
        assert "analysis" not in f
        assert not [k for k in f["summary"].attrs if k.startswith("analysis_")]
    # the same file killed in its analysis, then started over
    rc, _, _ = _sheargear("analyze", tmp_path / "copy.h5", kill=("open:analysis", 1))
    assert rc == -signal.SIGKILL
    cfg2 = _write(tmp_path, tmp_path / "copy.h5", name="copy.yaml")
    rc, _, err = _sheargear("run", cfg2, "-q", "--force")
    assert rc == 0, err
    assert_same_run(tmp_path / "copy.h5", reference)


# ----------------------------------------------------------------------------------------------
# The summary CSV
# ----------------------------------------------------------------------------------------------

def _csv_rows(path):
    with open(driver.summary_path(path), newline="") as fh:
        return list(csv.DictReader(fh))


def test_a_complete_file_without_its_csv_gets_it_back(reference, tmp_path):
    path = tmp_path / "ref.h5"
    shutil.copy(reference, path)
    cfg = _write(tmp_path, path)
    rc, _, err = _sheargear("run", cfg, "-q", "--resume")
    assert rc == 0, err
    assert "summary CSV was missing: wrote" in _one_line(err)
    # the same row as the run wrote (its wall time is the run's, from /summary), but for the
    # path of the file it describes
    (row,), (ref,) = _csv_rows(path), _csv_rows(reference)
    assert row.pop("output_path") == str(path) and ref.pop("output_path") == str(reference)
    assert row == ref
    rc, _, err = _sheargear("run", cfg, "-q", "--resume")   # whole now: nothing to resume
    assert rc == 2 and "holds a complete run" in _one_line(err)


def test_a_file_is_marked_complete_only_with_its_csv(reference, tmp_path):
    """Killed at the status transaction of the end: the CSV is there, the file not marked
    complete, and --resume ends it."""
    cfg, path = _killed_run(tmp_path, "open:status", 1)
    assert output.read_attrs(path)["status"] == "running"
    assert os.path.exists(driver.summary_path(path))
    _resume_to_the_end(cfg, path, reference)


def test_csv_names_never_collide(warm, tmp_path):
    """run.h5 and run.hdf5 each keep their own summary."""
    for ext, seed in (("h5", 3), ("hdf5", 4)):
        driver.run(_config(tmp_path / f"run.{ext}", seed=seed, strain=0.3, transient=0.1),
                   quiet=True)
    a, b = _csv_rows(tmp_path / "run.h5"), _csv_rows(tmp_path / "run.hdf5")
    assert (a[0]["seed"], b[0]["seed"]) == ("3", "4")
    assert a[0]["pressure"] != b[0]["pressure"]


# ----------------------------------------------------------------------------------------------
# A full disk
# ----------------------------------------------------------------------------------------------

@pytest.fixture
def small_disk(tmp_path):
    """A 4 MiB tmpfs (root only; skipped where mounting is not allowed)."""
    d = tmp_path / "disk"
    d.mkdir()
    if not shutil.which("mount") or os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4096k", "tmpfs", str(d)],
                       capture_output=True, text=True, check=False)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        yield d
    finally:
        subprocess.run(["umount", "-l", str(d)], check=False)


def _fill(d, leave):
    """Fill the file system of d up to leave bytes free (a file d/filler)."""
    st = os.statvfs(d)
    todo = max(0, st.f_bavail * st.f_frsize - leave)
    # unbuffered, so that closing has nothing left to flush: the run writes meanwhile, and the
    # disk may fill before the last byte, which is full all the same
    with open(d / "filler", "wb", buffering=0) as fh:
        while todo > 0:
            try:
                n = fh.write(b"\0" * min(todo, 1 << 20))
            except OSError:
                break
            if not n:
                break
            todo -= n


@pytest.mark.parametrize("how", ["checked", "met inside HDF5"])
def test_a_full_disk_stops_the_run_and_resumes(reference, tmp_path, small_disk, how):
    """The disk fills up under a running run: it stops at its next checkpoint with one line
    (exit 1), the file keeps its last checkpoint; with space again, --resume ends it bit for
    bit. "met inside HDF5": the free-space check turned off, so that a write meets ENOSPC."""
    path = small_disk / "run.h5"
    cfg = _write(tmp_path, path)
    kill = ("nospacecheck", 0) if how != "checked" else None
    proc = _spawn("run", cfg, "-q", kill=kill)
    wait_for_checkpoint(path, 1, proc)
    _fill(small_disk, 200 * 1024 if how == "checked" else 0)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err   # not 139: no crash
    line = _one_line(err)
    assert ("no space left" in line if how == "checked" else "No space left on device" in line)
    assert "stopped at" in line
    assert output.read_checkpoint(path)["step"] > 0
    os.remove(small_disk / "filler")
    _resume_to_the_end(cfg, path, reference)


@pytest.mark.parametrize("how", ["checked", "met inside HDF5"])
def test_a_full_disk_at_creation(warm, tmp_path, small_disk, how):
    path = small_disk / "run.h5"
    cfg = _write(tmp_path, path)
    _fill(small_disk, 0)
    kill = ("nospacecheck", 0) if how != "checked" else None
    rc, _, err = _sheargear("run", cfg, "-q", kill=kill)
    assert rc == 1, err
    assert "new run file" in _one_line(err) or "cannot create" in _one_line(err)
    assert sorted(os.listdir(small_disk)) == ["filler"]   # nothing left behind


# ----------------------------------------------------------------------------------------------
# Two writers
# ----------------------------------------------------------------------------------------------

def test_a_second_writer_is_refused(reference, tmp_path):
    """While a run writes the file, a second run, --force or --resume on the same path exits 2
    naming the owner; the first ends as if alone."""
    path = tmp_path / "run.h5"
    cfg = _write(tmp_path, path)
    first = _spawn("run", cfg, "-q", kill=("sleep:checkpoint", 1))   # ~3 s longer
    wait_for_checkpoint(path, 1, first)
    others = [_spawn("run", cfg, "-q", *extra) for extra in ([], ["--force"], ["--resume"])]
    for proc in others:
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 2, err
        line = _one_line(err)
        assert "being written by another sheargear process" in line
        assert f"pid {first.pid} on host" in line
    _, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert_same_run(path, reference)
    assert not os.path.exists(output.lock_path(path))   # released


def test_two_runs_started_together(reference, tmp_path):
    path = tmp_path / "run.h5"
    cfg = _write(tmp_path, path)
    procs = [_spawn("run", cfg, "-q", kill=("sleep:checkpoint", 1)) for _ in range(2)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    assert sorted(rc for rc, _ in results) == [0, 2], results
    assert_same_run(path, reference)


def test_a_lock_held_elsewhere_and_a_stale_one(warm, tmp_path):
    """A lock held by another process (here: this one) refuses; a lock file left by a dead
    process is taken over."""
    path = tmp_path / "run.h5"
    cfg = _write(tmp_path, path, strain=0.2, transient=0.1, snapshot_interval=0.1)
    with PathLock(output.lock_path(path)):
        rc, _, err = _sheargear("run", cfg, "-q")
        assert rc == 2 and f"pid {os.getpid()}" in _one_line(err)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()   # its pid, now free
    with open(output.lock_path(path), "w") as fh:
        json.dump({"pid": dead.pid, "host": "h", "since": "then"}, fh)
    rc, _, err = _sheargear("run", cfg, "-q")
    assert rc == 0, err
    assert f"took over the lock left by pid {dead.pid}" in err


# ----------------------------------------------------------------------------------------------
# The path
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("how", ["deleted", "moved"])
def test_a_file_moved_or_deleted_under_a_run(reference, tmp_path, how):
    path = tmp_path / "run.h5"
    cfg = _write(tmp_path, path)
    # 0.3 s more in every checkpoint: after the first, the run has 9 s to go, however slow
    # this process is to move the file (a run that ends first would exit 0)
    proc = _spawn("run", cfg, "-q", kill=("sleep:checkpoint", 3))
    wait_for_checkpoint(path, 1, proc)
    if how == "deleted":
        os.remove(path)
    else:
        os.rename(path, tmp_path / "moved.h5")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "was deleted or moved away while the run was writing it" in _one_line(err)
    assert not path.exists()                     # and no empty file made in its place
    if how == "moved":
        os.rename(tmp_path / "moved.h5", path)
        _resume_to_the_end(cfg, path, reference)


@pytest.mark.parametrize("how", ["deleted", "moved"])
def test_a_file_that_goes_as_a_transaction_opens_it(tmp_path, monkeypatch, how):
    """The path goes between HDF5's open and the writer's check that it still names the file
    (a window that a loaded machine can hold open): the same one-line WriteFailed as at any
    other moment, never a bare FileNotFoundError; the moved file is intact."""
    from sheargear.runs import transaction as tx
    path = tmp_path / "run.h5"
    with h5py.File(path, "w", libver="latest") as f:
        f["x"] = np.arange(3)
    ident = tx.identity(path)
    real_open = h5py.h5f.open

    def open_then_lose(*args):
        fid = real_open(*args)
        if how == "deleted":
            os.remove(path)
        else:
            os.rename(path, tmp_path / "moved.h5")
        return fid
    monkeypatch.setattr(h5py.h5f, "open", open_then_lose)
    with pytest.raises(tx.WriteFailed, match="was deleted or moved away while the run"):
        tx.open_for_writing(path, ident=ident)
    monkeypatch.undo()
    assert not path.exists()
    if how == "moved":
        with h5py.File(tmp_path / "moved.h5", "r") as f:
            assert f["x"][...].tolist() == [0, 1, 2]


def test_a_file_that_goes_after_the_last_checkpoint(reference, tmp_path, monkeypatch):
    """Moved after the last checkpoint, before the summary reads it (the run's end on a
    loaded machine): the run stops with the same 'deleted or moved away' RunError as at any
    other moment, writes no CSV, and the file moved back ends by --resume bit for bit."""
    path = tmp_path / "run.h5"
    cfg = _write(tmp_path, path)
    real = driver._summarise

    def moved_first(config, p, *args):
        os.rename(p, tmp_path / "moved.h5")
        return real(config, p, *args)
    monkeypatch.setattr(driver, "_summarise", moved_first)
    with pytest.raises(driver.RunError, match="was deleted or moved away while the run"):
        driver.run(load_config(str(cfg)), quiet=True)
    monkeypatch.undo()
    assert not path.exists() and not os.path.exists(driver.summary_path(path))
    os.rename(tmp_path / "moved.h5", path)
    _resume_to_the_end(cfg, path, reference)


def test_resume_of_a_mistyped_path(warm, tmp_path):
    cfg = _write(tmp_path, tmp_path / "typo.h5")
    rc, _, err = _sheargear("run", cfg, "-q", "--resume")
    assert rc == 2 and "nothing to resume there" in _one_line(err)
    assert sorted(os.listdir(tmp_path)) == ["run.yaml"]


def _interrupted(tmp_path, path):
    cfg = _write(tmp_path, path)
    proc = _spawn("run", cfg, "-q")
    wait_for_checkpoint(path, 1, proc)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 0
    return cfg


def test_resume_of_a_file_that_cannot_be_written(warm, tmp_path):
    path = tmp_path / "run.h5"
    cfg = _interrupted(tmp_path, path)
    before = path.read_bytes()
    chattr = shutil.which("chattr")
    if os.geteuid() == 0:
        if not chattr or subprocess.run([chattr, "+i", str(path)], check=False).returncode:
            pytest.skip("root, and no immutable attribute here")
        undo = [chattr, "-i", str(path)]
    else:
        path.chmod(0o444)
        undo = ["chmod", "644", str(path)]
    try:
        rc, _, err = _sheargear("run", cfg, "-q", "--resume")
    finally:
        subprocess.run(undo, check=True)
    assert rc == 2 and "cannot be written" in _one_line(err)
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["run.h5", "run.yaml"]   # no .repair.tmp, no lock


@pytest.mark.parametrize("dataset", ["timeseries/pxy", "timeseries/step", "snapshots/pos"])
def test_a_deleted_dataset_is_a_corrupted_file(warm, tmp_path, dataset):
    path = tmp_path / "run.h5"
    cfg = _interrupted(tmp_path, path)
    with h5py.File(path, "a") as f:
        del f[dataset]
    for read in (output.read_checkpoint, output.read_timeseries, output.read_snapshots):
        with pytest.raises(output.CorruptCheckpoint, match=f"/{dataset} is missing"):
            read(path)
    for args in (("run", cfg, "-q", "--resume"), ("analyze", path)):
        rc, _, err = _sheargear(*args)
        assert rc == 2 and "missing" in _one_line(err), (args, err)


# ----------------------------------------------------------------------------------------------
# Ctrl-C while the command line starts
# ----------------------------------------------------------------------------------------------

def _started(*args):
    """`sheargear ARGS` as a process, returned once the interpreter has imported the sheargear
    package (the line `-X importtime` prints for it), whose first lines install the command
    line's SIGINT handler. Before, Python itself is still starting (~20-30 ms): SIGINT there
    kills it without a word (what a shell shows as exit 130) or Python says that it could not
    start; no sheargear code has run."""
    proc = subprocess.Popen([sys.executable, "-X", "importtime", "-m", "sheargear.cli",
                             *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=_env())
    for line in proc.stderr:
        if line.rstrip().endswith("| sheargear"):
            return proc
    raise AssertionError(f"sheargear was never imported (exit {proc.wait()})")


def test_ctrl_c_at_any_early_moment(warm, tmp_path):
    """SIGINT at moments from the first line of the command line on, through the imports, the
    checks, the start of the run: exit 130, one line, never a traceback or Aborted!."""
    path = tmp_path / "run.h5"
    cfg = _write(tmp_path, path)
    for delay in (0.0, 0.001, 0.01, 0.05, 0.1, 0.2, 0.3, 0.6, 1.0, 1.5):
        proc = _started("run", cfg, "-q", "--force")
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        err = "".join(line for line in err.splitlines(True) if "import time:" not in line)
        if proc.returncode == 0 and delay >= 0.6:   # the run (~1 s) ended first
            assert output.read_attrs(path)["status"] == "complete" and err == ""
            break
        assert proc.returncode == 130, (delay, err)
        assert "SIGINT" in _one_line(err), (delay, err)
        assert not glob.glob(str(tmp_path / "*.creating"))
        if path.exists():   # stopped after the start: a whole file to go on from
            output.read_attrs(path)


# ----------------------------------------------------------------------------------------------
# Many kills (slow: -m slow)
# ----------------------------------------------------------------------------------------------

@pytest.mark.slow
def test_killed_at_many_random_moments(reference, tmp_path):
    """20 SIGKILLs at random moments over a few runs (each resumed after every kill, then to the
    end): every run equals the uninterrupted one. Prints how many kills landed inside a
    transaction (the file left flagged)."""
    rng = np.random.default_rng(11)
    kills = flagged = runs = 0
    while kills < 20:
        path = tmp_path / f"run{runs}.h5"
        cfg = _write(tmp_path, path, name=f"run{runs}.yaml")
        runs += 1
        last = -1
        for attempt in range(8):
            if kills == 20 or last == _config(path).n_steps:   # killed at its very end
                break
            proc = _spawn("run", cfg, "-q", *(["--resume"] if attempt else []))
            wait_for_checkpoint(path, last + 1, proc)
            time.sleep(rng.uniform(0.0, 0.1))
            proc.kill()
            proc.communicate(timeout=60)
            if proc.returncode == 0:
                break
            kills += 1
            flagged += _flags(path) != 0
            last = output.read_checkpoint(path)["step"]   # the readers open it, always
        if output.read_attrs(path)["status"] != "complete":
            _resume_to_the_end(cfg, path, reference)
        assert_same_run(path, reference)
    print(f"\n{kills} kills ({flagged} inside a transaction) over {runs} runs, each "
          "identical to the uninterrupted run")


POINTS = ["open:checkpoint", "append", "written:checkpoint", "open:status", "written:status"]


@pytest.mark.slow
def test_killed_at_many_chosen_points(reference, tmp_path):
    """20 runs, each killed at a random transaction point (and a random occurrence of it),
    then resumed to the end: all equal the uninterrupted run."""
    rng = np.random.default_rng(12)
    done = {}
    for k in range(20):
        point = POINTS[k % len(POINTS)]
        n = 1 if "status" in point else int(rng.integers(1, 30 if "checkpoint" in point else 600))
        d = tmp_path / str(k)
        d.mkdir()
        cfg, path = _killed_run(d, point, n)
        if output.read_attrs(path)["status"] != "complete":
            _resume_to_the_end(cfg, path, reference)
        assert_same_run(path, reference)
        done[point] = done.get(point, 0) + 1
    print(f"\nidentical after a kill at: {done}")
