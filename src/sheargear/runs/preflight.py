"""what a run checks before it writes: the output path, its lock, the file there, the state.

Every check raises ConfigError (one line naming the key, the value and what to do) and
writes nothing; run/driver.py calls them in this order: check_dir, take_lock (the lock is
then held for the whole run), check_output, checkpoint_to_resume or start_state.
"""

import errno
import os
import tempfile

import numpy as np

from sheargear.config import ConfigError
from sheargear.kernels import rkc
from sheargear.kernels.layout import TICKED

from . import output, transaction

# What h5py raises for a file that is not HDF5, truncated or corrupted.
_UNREADABLE = (OSError, RuntimeError, KeyError, ValueError)


def _can_create_in(d):
    """Can a file be created in directory d? Tried, not asked: os.access answers yes to root
    in a read-only directory and for pseudo file systems such as /proc."""
    if not os.access(d, os.W_OK | os.X_OK):
        return False
    try:
        fd, probe = tempfile.mkstemp(prefix=".sheargear-probe-", dir=d)
    except OSError:
        return False
    os.close(fd)
    os.unlink(probe)
    return True


def check_dir(path, csv_path):
    """ConfigError unless a run file can be written at path and its summary CSV at csv_path
    (checked before its lock is taken)."""
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise ConfigError("output", path, f"the directory {d} does not exist")
    if not _can_create_in(d):
        raise ConfigError("output", path, f"the directory {d} is not writable")
    if os.path.isdir(path):
        raise ConfigError("output", path, "is a directory; give a file path such as run.h5")
    if os.path.isdir(csv_path):
        raise ConfigError("output", path, f"its summary CSV {csv_path} would "
                          "overwrite a directory; choose another output")


def take_lock(path):
    """The output's lock (transaction.lock), or ConfigError naming the process that holds it."""
    from sheargear.runs.lock import Busy, describe
    try:
        held = transaction.lock(path).acquire()
    except Busy as e:
        raise ConfigError("output", path, f"is being written by another sheargear process "
                          f"({describe(e.owner)}); wait for it to end or stop it (two writers "
                          "would mix their samples)") from None
    except OSError as e:
        raise ConfigError("output", path, f"its lock file {transaction.lock_path(path)} cannot "
                          f"be created ({e.strerror}); remove what is there") from None
    return held
def check_output(config, resume, force, csv_path, extend=False):
    """What to do with the output path (its lock held): 'new', 'resume', 'csv' (a complete
    run whose summary CSV is missing: write it) or, with extend, 'extend' (a complete run of
    this config to a smaller total: go on to the config's; check_extend); raise ConfigError
    otherwise."""
    path = str(config.output)
    if not os.path.exists(path):
        if extend:
            raise ConfigError("output", path, "nothing to extend there (no such file); check "
                              "the path (--extend-to continues the complete run at the output)")
        if resume:
            raise ConfigError("output", path, "nothing to resume there (no such file); check "
                              "the path, or leave out --resume to start a new run")
        return "new"
    try:
        attrs = output.read_attrs(path)
    except OSError as e:
        if e.errno == errno.EBUSY:   # another program writes it (output.open_run)
            raise ConfigError("output", path, f"{e.strerror}; close it there first") from None
        attrs = None
    except _UNREADABLE:
        attrs = None
    if attrs is None:
        raise ConfigError("output", path, "exists and cannot be read as a sheargear HDF5 file "
                          "(another file, or a corrupted one); choose another output (it is "
                          "never overwritten)")
    if "sheargear_version" not in attrs:
        raise ConfigError("output", path, "exists and is not a sheargear run file; "
                          "choose another output (it is never overwritten)")
    status = attrs.get("status", "")
    if extend:
        return check_extend(config, attrs, path)
    if force:
        return "new"
    if resume and status == output.COMPLETE and not os.path.exists(csv_path):
        _check_same_config(config, attrs, path)
        return "csv"
    if resume and status != output.COMPLETE:
        try:   # tried, not asked: root passes os.access on an immutable file
            open(path, "r+b").close()
        except OSError as e:
            raise ConfigError("output", path, f"cannot be written ({e.strerror}); make it "
                              "writable to resume it (it is left as it is)") from None
        _check_same_config(config, attrs, path)
        return "resume"
    if status == output.COMPLETE:
        raise ConfigError("output", path, "holds a complete run; use --force to overwrite it "
                          "or choose another output")
    raise ConfigError("output", path, f"holds an unfinished run (status {status!r}); use "
                      "--resume to continue it or --force to start over")


# The keys in which an extended run may differ from the run it goes on from: its length, and
# the transient, which the summary skips but the trajectory never reads.
LENGTH_KEYS = ("strain", "time", "transient")


def _stored_config(attrs, path):
    """The RunConfig stored in a run file's attributes, or ConfigError (corrupted)."""
    import yaml

    from sheargear.config import load_config
    try:
        return load_config(yaml.safe_load(attrs["config"]))
    except (KeyError, TypeError, yaml.YAMLError, ConfigError) as e:
        raise ConfigError("output", path, f"corrupted: its stored config cannot be read "
                          f"({' '.join(str(e).split())}); use --force to start over") from None


def check_extend(config, attrs, path):
    """'extend' when the file holds a complete run of this config (but for LENGTH_KEYS) to a
    smaller total; 'resume' when it holds an unfinished extension to this very total (the
    same config: _check_same_config); else ConfigError saying what differs."""
    old = _stored_config(attrs, path)
    clock, total = config.clock, config.total
    if attrs.get("status", "") != output.COMPLETE:
        if old.total == total:
            _check_same_config(config, attrs, path)
            return "resume"
        raise ConfigError("output", path, f"holds an unfinished run to {clock} {old.total:g}; "
                          "finish it with --resume first, then extend it")
    if total <= old.total:
        raise ConfigError("--extend-to", total, f"must be larger than the {clock} of the "
                          f"complete run at {path} ({old.total:g})")
    _check_same_config(config, attrs, path, ignore=LENGTH_KEYS)
    return "extend"


def _as_yaml(value):
    """value as a --set option writes it (JSON is YAML)."""
    import json
    return json.dumps(value)


def _check_same_config(config, attrs, path, ignore=()):
    old = {k: v for k, v in _stored_config(attrs, path).result_key().items()
           if k not in ignore}
    new = {k: v for k, v in config.result_key().items() if k not in ignore}
    diff = [k for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
    if diff and ignore:
        # a key the stored config leaves out (to_dict: pair_kernel, snapshot_fields,
        # rkc_damping, stability) had its default there: null gives it back
        sets = " ".join(f"--set {k}={_as_yaml(old.get(k))}" for k in diff)
        raise ConfigError("output", path, "holds a run of another config ("
                          + ", ".join(f"{k}: {old.get(k)!r} there, {new.get(k)!r} here"
                                      for k in diff)
                          + f"); to extend it, give its values: {sets}")
    if diff:
        what = ", ".join(f"{k}: {old.get(k)!r} there, {new.get(k)!r} here" for k in diff)
        raise ConfigError("output", path, f"its checkpoint is from another config ({what}); "
                          "use --force to start over or choose another output")



def checkpoint_to_resume(config, system, path):
    """The output's last checkpoint (None if it has none), checked against the run before
    anything is written: ConfigError when it cannot be read or cannot be this run's."""
    def corrupted(why):
        return ConfigError("output", path, f"corrupted checkpoint: {why}; use --force to "
                           "start over")
    try:
        ck = output.read_checkpoint(path)
    except output.CorruptCheckpoint as e:
        raise corrupted(str(e).removeprefix(f"{path}: ")) from None
    if ck is None:
        return None
    pos, step = ck["pos"], ck["step"]
    if pos.shape != (system.N, 3):
        raise corrupted(f"positions of shape {pos.shape}, not ({system.N}, 3)")
    # outside the box the cell lists of the kernels would index out of bounds
    if not (np.all(pos[:, :2] >= 0.0) and np.all(pos[:, :2] <= system.L)):
        raise corrupted(f"positions outside the box [0, {system.L:.6g}]^2")
    if step > config.n_steps:
        raise corrupted(f"step {step} is beyond the run's {config.n_steps} steps")
    largest = int(config.dt // config.tick)   # Simulation.max_ticks
    k = ck["state"].controller
    if config.integrator == "rkc" or config.stability == "measured":
        k = int(rkc.unpack(k)[0])   # the step is one field of the RKC controller's word
    if config.integrator in TICKED and not 1 <= k <= largest:
        raise corrupted(f"an adaptive step of {k} ticks, outside [1, {largest}]")
    # a checkpoint at step s holds every sample and snapshot of the steps 0..s
    snap = config.snapshot_steps
    expected = (step // config.sample_steps + 1, step // snap + 1 if snap else 0)
    if (ck["n_samples"], ck["n_snapshots"]) != expected:
        raise corrupted(f"{ck['n_samples']} samples and {ck['n_snapshots']} snapshots at step "
                        f"{step}, where the run takes {expected[0]} and {expected[1]}")
    return ck


def start_state(pos, system):
    """A run's initial_pos as a float array, or ConfigError when it cannot be this system's."""
    pos = np.asarray(pos, dtype=np.float64)
    if (pos.shape != (system.N, 3) or not np.all(np.isfinite(pos))
            or not (np.all(pos[:, :2] >= 0.0) and np.all(pos[:, :2] <= system.L))):
        raise ConfigError("initial_pos", f"array of shape {pos.shape}",
                          f"must be finite ({system.N}, 3) positions inside the box "
                          f"[0, {system.L:.6g}]^2")
    return pos

