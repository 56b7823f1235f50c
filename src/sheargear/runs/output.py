"""the run's HDF5 file: layout, crash-safe appends, checkpoints, and reading it back.

Layout (all datasets readable with plain h5py; units in each dataset's "units" attribute):

    /                    attrs: sheargear_version, config (YAML text, as given), config.<key>
                         (flattened, every default resolved to the value the run used:
                         metadata.resolved_settings), units (text), status ("running" |
                         "interrupted" | "complete"), n_steps (planned), L [D], clock
                         ("strain" | "time"), tick [t0] and strain_per_tick (what step
                         counts), provenance.* (versions, host, started, ended, command)
    /shape               attrs: name, params (YAML), area, inertia, delta_inertia, C, c2, s2,
                         area_env, convexity, radius; dataset arms (n_arms, 4) [D]
    /particles/D         (N,) [D] particle widths
    /timeseries/<field>  (n_samples,) one per observables.SAMPLE_FIELDS, plus step (int64)
                         and time [t0]
    /snapshots/pos       (n_snapshots, N, 3) [D, D, rad] x, y in [0, L), theta in [-pi, pi)
    /snapshots/strain    (n_snapshots,), step (n_snapshots,) int64, time [t0], box_strain
                         (gamma mod 1 in [-1/2, 1/2)) and box_offset [D] (box_strain L);
                         particle (N,) and coordinate (3,) ("x", "y", "theta"): pos's axes
    /snapshots/force, torque, z and /contacts: with snapshot_fields only (fields.py)
    The run's clock (strain, or time for a relaxation) is an HDF5 dimension scale of every
    time series and snapshot dataset, the other clock datasets their CF "coordinates"
    (metadata.attach_clock), so xarray's h5netcdf engine reads them as coordinates.
    /checkpoint/slot0|1  pos (N, 3) the state at the checkpoint's clock, turns (N,) int64 its
                         whole turns of theta (theta + 2 pi turns: unwrapped); base_pos,
                         base_turns and
                         meta (10,) int64: step, n_samples, n_snapshots, rebuilds, base_step,
                         controller, force_evaluations, rejected_steps, integration_steps:
                         the integrator's state, and wall_ms: the run loop's wall time over
                         all its starts up to this checkpoint [ms] (older files hold the
                         first 8 or 9)
                         (simulation.IntegratorState; base_* is its trajectory, from which the
                         adaptive scheme reached pos exactly); Fletcher-32 checksummed, so a
                         damaged checkpoint fails to read
    /checkpoint/current  (1,) int64: the slot holding the last complete checkpoint (-1: none)
    /summary             attrs: steady-state means and errors (when status is complete)
    /analysis            written by `sheargear analyze` (units: analyze.analysis_units)

Crash safety. Every write (commit, set_status, begin_resume) is one transaction
(transaction.py): the file is open only during it, in HDF5's SWMR-write mode, and a transaction
that cannot be written (no space, the file moved or deleted, an I/O error) raises WriteFailed,
the file keeping its last checkpoint. A checkpoint transaction appends the buffered samples
and snapshots and writes the new state into the slot not in use, flushes, and only then
switches /checkpoint/current: a checkpoint is either whole or not there. Rows past the
checkpoint's counts were written after it and are overwritten on resume. Readers (open_run)
read a file whose writer is running or was killed.
"""

import errno
import os

import h5py
import numpy as np
import yaml

from sheargear._version import __version__
from sheargear.analysis.observables import SAMPLE_FIELDS

from . import fields, metadata, superblock
from .lock import describe, holder
from .transaction import (
    WriteFailed,
    hdf5_in_use,
    lock,  # noqa: F401 - the run file's lock, named here by its callers
    lock_path,
    note,
    transaction,
)
from .transaction import abandon as _abandon  # the names create calls them by
from .transaction import check_space as _check_space
from .transaction import reason as _reason

UNITS = {
    "strain": "1", "step": "1", "pxx": "k_e/D^2", "pxy": "k_e/D^2", "pyx": "k_e/D^2",
    "pyy": "k_e/D^2", "pressure": "k_e/D^2", "energy": "k_e (per particle)",
    "n_contacts": "1", "n_side": "1", "Z": "1", "theta_dot": "1 (theta_dot / gamma_dot)",
    "cos2": "1", "sin2": "1", "S2": "1", "theta2": "rad", "cos4": "1", "sin4": "1",
    "S4": "1", "theta4": "rad", "theta_unwrapped": "rad", "pos": "D, D, rad", "D": "D",
    "time": "t0", "box_strain": "1", "box_offset": "D", "particle": "1", "coordinate": "1",
}

UNIT_SYSTEM = "lengths in D (small particle width), energies in k_e, times in t0 = D^2 k_d/k_e"
CHUNK = 1024
N_META = 10  # checkpoint meta entries (module docstring); older files hold the first 8 or 9
# the status attribute of a run file that no longer runs (it is "running" while one does)
COMPLETE, INTERRUPTED, FAILED = "complete", "interrupted", "failed"


class CorruptCheckpoint(ValueError):
    """The output's checkpoint cannot be read."""


def create_bytes(N):
    """About what a new run file of N particles takes [bytes]: its fixed metadata, the
    particle table and the two checkpoint slots."""
    return 64 * 1024 + 16 * N + 2 * (2 * N * 24 + 8 * N_META)


def create(path, config_dict, system, n_steps, origin=None):
    """A new run file at path with every dataset created empty (SWMR allows no new objects),
    origin's items (start.Start.attrs: where its state came from) among its root attributes.

    Raises WriteFailed when the file system has no room for it or a write fails (the caller
    removes what is at path then)."""
    _check_space(path, create_bytes(system.N), "a new run file")
    try:
        f = h5py.File(path, "w", libver="latest")
    except OSError as e:
        raise WriteFailed(f"cannot create {path} ({_reason(e)})") from None
    try:
        _layout(f, config_dict, system, n_steps)
        for k, v in (origin or {}).items():
            f.attrs[k] = v
        f.close()
    except (OSError, RuntimeError) as e:
        _abandon(f)
        raise WriteFailed(f"cannot create {path} ({_reason(e)})") from None
    except BaseException:
        _abandon(f)
        raise


def _layout(f, config_dict, system, n_steps):
    """Every group and dataset of a new run file (the module docstring's layout), with units
    on each dataset, the resolved value of every setting, the clock as HDF5 dimension scales
    and the provenance (metadata.py)."""
    shape = system.shape
    N = system.N
    config = metadata.run_config(config_dict)
    f.attrs["sheargear_version"] = __version__
    metadata.config_attrs(f, config_dict, system, n_steps)
    f.attrs["units"] = UNIT_SYSTEM
    f.attrs["status"] = "running"
    f.attrs["L"] = system.L
    for k, v in metadata.provenance().items():
        f.attrs[f"provenance.{k}"] = v
    # rewritten by every checkpoint: fixed-length, so that it is overwritten in place (a
    # variable-length string would take new heap space in the file each time)
    f.attrs.create("provenance.ended", metadata.now(), dtype=metadata.ENDED_DTYPE)
    g = f.create_group("shape")
    g.attrs["name"] = shape.name
    g.attrs["params"] = yaml.safe_dump(
        {k: (list(map(list, v)) if k == "arms" else v) for k, v in shape.params.items()},
        default_flow_style=True).strip()
    for k in ("area", "inertia", "delta_inertia", "C", "c2", "s2", "area_env",
              "convexity", "radius"):
        g.attrs[k] = float(getattr(shape, k))
    g.create_dataset("arms", data=np.asarray(shape.arms)).attrs["units"] = "D"
    f.create_dataset("particles/D", data=system.D).attrs["units"] = "D"
    ts = f.create_group("timeseries")
    for name in SAMPLE_FIELDS:
        ts.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8",
                          chunks=(CHUNK,)).attrs["units"] = UNITS[name]
    ts.create_dataset("step", shape=(0,), maxshape=(None,), dtype="i8",
                      chunks=(CHUNK,)).attrs["units"] = "1"
    ts.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8",
                      chunks=(CHUNK,)).attrs["units"] = UNITS["time"]
    sn = f.create_group("snapshots")
    sn.create_dataset("pos", shape=(0, N, 3), maxshape=(None, N, 3), dtype="f8",
                      chunks=(1, N, 3)).attrs["units"] = UNITS["pos"]
    sn.create_dataset("strain", shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
    sn.create_dataset("step", shape=(0,), maxshape=(None,), dtype="i8", chunks=(256,))
    for name in metadata.SNAPSHOT_CLOCK:
        sn.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
    sn.create_dataset("particle", data=np.arange(N, dtype=np.int64))
    sn.create_dataset("coordinate", data=np.array([b"x", b"y", b"theta"], dtype="S5"))
    for name in ("strain", "step", *metadata.SNAPSHOT_CLOCK, "particle", "coordinate"):
        sn[name].attrs["units"] = UNITS[name]
    for group in (ts, sn):
        group["step"].attrs["long_name"] = metadata.STEP_MEANING
    clock = "time" if config is not None and config.gamma_dot == 0 else "strain"
    metadata.attach_clock(ts, sn, clock)
    if config is not None and config.snapshot_fields:
        fields.create(f, config.snapshot_fields, N, clock)
    ck = f.create_group("checkpoint")
    for slot in ("slot0", "slot1"):
        # one checksummed chunk each: damaged bytes fail the read instead of resuming
        # from plausible garbage
        for name in ("turns", "base_turns"):
            ck.create_dataset(f"{slot}/{name}", shape=(N,), dtype="i8", chunks=(N,),
                              fletcher32=True).attrs["units"] = "1 (whole turns of theta)"
        for name in ("pos", "base_pos"):
            ck.create_dataset(f"{slot}/{name}", shape=(N, 3), dtype="f8", chunks=(N, 3),
                              fletcher32=True).attrs["units"] = UNITS["pos"]
        ck.create_dataset(f"{slot}/meta", shape=(N_META,), dtype="i8", chunks=(N_META,),
                          fletcher32=True).attrs["units"] = "1"
    ck.create_dataset("current", data=np.array([-1], dtype=np.int64)).attrs["units"] = "1"
    f.create_group("summary")


def begin_extend(path, config_dict, system, n_steps, ident=None, say=note):
    """Make the complete run file at path the start of a longer run: its config attributes
    rewritten for config_dict (the same run to a larger total; n_steps its ticks), the
    summary's values dropped (the longer run writes its own when it is complete). Then
    begin_resume, as for any run that goes on from its checkpoint."""
    with transaction(path, 0, "the run's config", ident=ident, say=say) as f:
        for k in [k for k in f.attrs if k.startswith("config.")]:
            del f.attrs[k]
        metadata.config_attrs(f, config_dict, system, n_steps)
        g = f["summary"]
        for k in list(g.attrs):
            del g.attrs[k]


def _append(ds, n0, values):
    values = np.asarray(values)
    ds.resize(n0 + len(values), axis=0)
    if len(values):
        ds[n0:] = values


def commit_bytes(n_samples, n_snapshots, N, field_bytes=0):
    """An upper bound on what a commit of n_samples rows and n_snapshots snapshots of N
    particles adds to the file [bytes]: the time series' new chunks (one more at each end),
    the snapshots and their fields (field_bytes: fields.nbytes), and both checkpoint slots
    (a rewritten checksummed chunk can move)."""
    series = (n_samples // CHUNK + 2) * CHUNK * 8 * (len(SAMPLE_FIELDS) + 2)
    snapshots = n_snapshots * (N * 24 + 16 + 8 * len(metadata.SNAPSHOT_CLOCK)) + field_bytes
    return series + snapshots + 2 * (2 * N * 40 + 8 * N_META)


def commit(path, samples, snapshots, pos, turns, state, rebuilds, ident=None, say=note,
           wall=0.0):
    """One checkpoint transaction: append samples (list of dicts) and snapshots (list of
    (step, strain, pos) or (step, strain, pos, fields.measure's dict)), then the state (pos
    and turns (N,) at state.shown_step, the integrator's simulation.IntegratorState, and wall,
    the run loop's seconds over all its starts so far), then switch the checkpoint pointer. Raises
    WriteFailed (the last checkpoint kept) when it cannot; the caller holds the file's lock."""
    records = [s[3] if len(s) > 3 else None for s in snapshots]
    need = commit_bytes(len(samples), len(snapshots), len(pos), fields.nbytes(records, len(pos)))
    with transaction(path, need, "a checkpoint", ident=ident, say=say) as f:
        # every dataset held open to the end: HDF5 writes a dataset's cached chunks when it is
        # closed, and a write that fails there (a full disk) can only be printed, never raised
        ck = f["checkpoint"]
        current = ck["current"]
        cur = int(current[0])
        if cur >= 0:
            n_s, n_p = (int(v) for v in ck[f"slot{cur}/meta"][1:3])
        else:
            n_s = n_p = 0
        ts = {name: f[f"timeseries/{name}"] for name in (*SAMPLE_FIELDS, "step")}
        sn = {name: f[f"snapshots/{name}"] for name in ("step", "strain", "pos")}
        new = 1 - cur if cur >= 0 else 0
        slot = {name: ck[f"slot{new}/{name}"]
                for name in ("pos", "base_pos", "turns", "base_turns", "meta")}
        series, clock = metadata.clock_rows(f, [row["step"] for row in samples],
                                    [s[0] for s in snapshots])
        for name, ds in ts.items():
            _append(ds, n_s, [row[name] for row in samples])
        _append(sn["step"], n_p, [s[0] for s in snapshots])
        _append(sn["strain"], n_p, [s[1] for s in snapshots])
        for ds, values in series:
            _append(ds, n_s, values)
        for ds, values in clock:
            _append(ds, n_p, values)
        if snapshots:
            _append(sn["pos"], n_p, np.stack([s[2] for s in snapshots]))
        else:
            sn["pos"].resize(n_p, axis=0)
        fields.append(f, n_p, records)
        slot["pos"][...] = pos
        slot["base_pos"][...] = state.pos
        slot["turns"][...] = turns
        slot["base_turns"][...] = state.turns
        meta = np.array(
            [state.shown_step, n_s + len(samples), n_p + len(snapshots), rebuilds, state.step,
             state.controller, state.force_evaluations, state.rejected_steps,
             state.integration_steps, round(1000.0 * wall)], dtype=np.int64)
        slot["meta"][...] = meta[:slot["meta"].shape[0]]
        if "provenance.ended" in f.attrs:
            f.attrs.modify("provenance.ended",
                           np.array(metadata.now(), dtype=metadata.ENDED_DTYPE))
        f.flush()   # raises if a write fails: the pointer below is then never switched
        current[0] = new
        f.flush()


def set_status(path, status, summary=None, ident=None, say=note):
    """Mark the run (and attach the summary's scalars), in SWMR mode as every transaction."""
    with transaction(path, 0, "the run's status", ident=ident, say=say) as f:
        f.attrs["status"] = status
        if summary is not None:
            g = f["summary"]
            for k, v in summary.items():
                g.attrs[k] = v


def begin_resume(path, ident=None, say=note):
    """Mark a run file that is resumed "running" and drop what `sheargear analyze` wrote into
    it (/analysis and the summary's analysis_* values: they describe the partial run); True if
    there was an analysis. The first transaction of a resumed run: a flag left by a dead
    writer is cleared here (transaction.open_for_writing)."""
    with transaction(path, 0, "the run's status", ident=ident, say=say) as f:
        f.attrs["status"] = "running"
        had = "analysis" in f
        if had:
            del f["analysis"]
        g = f["summary"]
        for k in [k for k in g.attrs if k.startswith("analysis_")]:
            del g.attrs[k]
            had = True
    return had


def open_run(path):
    """Open a run file for reading, also one whose writer is running (SWMR) or was killed.

    A file left flagged by a writer outside SWMR mode that died (a killed `sheargear analyze`,
    a program's h5py.File(path, "a")) is read through a view in which its flags are cleared,
    without changing it; OSError while such a writer is alive."""
    try:
        return h5py.File(path, "r", swmr=True, locking=False)
    except OSError as e:
        if any(words in str(e) for words in _OPEN_WITH_OTHER_FLAGS):
            return _open_like_the_open_handle(path)
        try:
            flags = superblock.flags(path)
        except OSError:
            flags = None
        if not flags:
            raise
    owner = holder(lock_path(path))
    if owner is not None and owner.get("pid") == os.getpid():
        owner = None   # this process holds the lock: it is not writing while it reads
    if owner is not None or hdf5_in_use(path):
        raise OSError(errno.EBUSY, f"{path} is being written outside SWMR mode by "
                      f"{describe(owner) if owner is not None else 'another program'}; read "
                      "it when that is done") from None
    return h5py.File(superblock.cleared_view(path), "r")


# what HDF5 says when this process holds the file open already with other flags
_OPEN_WITH_OTHER_FLAGS = ("SWMR read access flag not the same",
                          "file locking flag values don't match")


def _open_like_the_open_handle(path):
    """path opened for reading with the flags of a handle this process already holds (an
    xarray dataset's cached file, a user's h5py.File): HDF5 opens a file a second time only
    with the same SWMR and locking flags."""
    err = None
    for kw in ({}, {"locking": False}, {"swmr": True}):
        try:
            return h5py.File(path, "r", **kw)
        except OSError as e:
            err = e
    raise err


# every dataset a run file has from its creation (create): a reader checks them all, so that a
# missing one is reported as a corrupted file instead of failing later
REQUIRED = (*(f"timeseries/{k}" for k in (*SAMPLE_FIELDS, "step")), "snapshots/pos",
            "snapshots/strain", "snapshots/step", "checkpoint/current")


def read_checkpoint(path):
    """The last checkpoint as a dict, or None: 'pos' (N, 3) the state at clock 'step',
    'n_samples', 'n_snapshots' (rows it covers), 'rebuilds', 'state', the
    simulation.IntegratorState to continue from, and 'wall', the run loop's seconds over all
    its starts up to this checkpoint (0 before it for a file of an older sheargear).

    Raises CorruptCheckpoint when the file or its checkpoint cannot be read, or a dataset of
    the layout is missing.
    """
    from sheargear.model.simulation import IntegratorState
    try:
        with open_run(path) as f:
            missing = [name for name in REQUIRED if name not in f]
            if missing:
                raise CorruptCheckpoint(f"{path}: its dataset /{missing[0]} is missing"
                                        + (f" ({len(missing) - 1} more)" if len(missing) > 1
                                           else ""))
            cur = int(f["checkpoint/current"][0])
            if cur < 0:
                return None
            slot = f[f"checkpoint/slot{cur}"]
            if "base_pos" not in slot:
                raise CorruptCheckpoint(
                    f"{path}: its checkpoint is of an older sheargear (no integrator state), "
                    "which cannot be continued exactly")
            pos, base, meta = slot["pos"][...], slot["base_pos"][...], slot["meta"][...]
            turns, base_turns = slot["turns"][...], slot["base_turns"][...]
            stored = (min(f[name].shape[0] for name in REQUIRED[:-4]),
                      min(f[name].shape[0] for name in REQUIRED[-4:-1]))
    except (OSError, RuntimeError, KeyError, ValueError) as e:
        if isinstance(e, CorruptCheckpoint):
            raise
        raise CorruptCheckpoint(f"{path}: cannot read its checkpoint ({e})") from None
    if (pos.ndim != 2 or pos.shape[1:] != (3,) or base.shape != pos.shape
            or meta.shape not in ((N_META,), (N_META - 1,), (N_META - 2,)) or turns.shape != pos.shape[:1]
            or base_turns.shape != turns.shape):
        raise CorruptCheckpoint(f"{path}: its checkpoint has datasets of the wrong shape")
    step, n_s, n_p, rebuilds, base_step, controller, evals, rejected = (int(v) for v in meta[:8])
    taken = int(meta[8]) if len(meta) > 8 else -1
    wall_ms = int(meta[9]) if len(meta) > 9 else 0   # an older file: from its next start on
    if (not (np.all(np.isfinite(pos)) and np.all(np.isfinite(base)))
            or min(step, n_s, n_p, base_step, controller, evals, rejected, wall_ms) < 0
            or base_step > step):
        raise CorruptCheckpoint(f"{path}: its checkpoint holds invalid values")
    if n_s > stored[0] or n_p > stored[1]:
        raise CorruptCheckpoint(f"{path}: its checkpoint counts {n_s} samples and {n_p} "
                                f"snapshots, the file holds {stored[0]} and {stored[1]}")
    state = IntegratorState(pos=base, step=base_step, shown_step=step, controller=controller,
                            force_evaluations=evals, rejected_steps=rejected, turns=base_turns,
                            integration_steps=taken)
    return {"pos": pos, "turns": turns, "step": step, "n_samples": n_s, "n_snapshots": n_p,
            "rebuilds": rebuilds, "state": state, "wall": wall_ms / 1000.0}


def read_attrs(path):
    with open_run(path) as f:
        return dict(f.attrs)


class NotARun(ValueError):
    """A path that is not a sheargear run file (a CSV, a text file, another program's HDF5);
    the message is one line naming the path and what it is."""


def check_run_file(path, key="RUN"):
    """NotARun unless path is a sheargear run file (an HDF5 file with sheargear's root
    attributes); OSError (EBUSY) while a program writes it outside SWMR mode (open_run)."""
    path = str(path)
    if not os.path.exists(path):
        raise NotARun(f"{key} = {path!r}: no such file")
    if os.path.isdir(path):
        raise NotARun(f"{key} = {path!r}: is a directory, not a sheargear run file (.h5)")
    try:
        hdf5 = h5py.is_hdf5(path)
    except OSError as e:
        raise NotARun(f"{key} = {path!r}: cannot be read ({e.strerror or e})") from None
    if not hdf5:
        raise NotARun(f"{key} = {path!r}: not a sheargear run file (not an HDF5 file; a run "
                      "file is what `sheargear run` writes, e.g. run.h5)")
    try:
        attrs = read_attrs(path)
    except OSError as e:
        if e.errno == errno.EBUSY:
            raise
        raise NotARun(f"{key} = {path!r}: an HDF5 file that cannot be read "
                      f"({' '.join(str(e).split())[:160]})") from None
    if "sheargear_version" not in attrs or "config" not in attrs:
        raise NotARun(f"{key} = {path!r}: an HDF5 file that is not a sheargear run file (no "
                      "sheargear_version and config attributes)")


def read_snapshot_clock(path, n):
    """(time (n,) [t0], box_strain (n,)) of the first n snapshots, or None for a file written
    before snapshots stored them."""
    with open_run(path) as f:
        sn = f["snapshots"]
        if "time" not in sn or "box_strain" not in sn:
            return None
        return sn["time"][:n], sn["box_strain"][:n]


def read_timeseries(path):
    """The committed time series as a dict of arrays (rows up to the last checkpoint).
    Raises CorruptCheckpoint as read_checkpoint."""
    ck = read_checkpoint(path)
    n = 0 if ck is None else ck["n_samples"]
    with open_run(path) as f:
        ts = f["timeseries"]
        return {k: ts[k][:n] for k in ts}


def read_snapshots(path):
    """(pos (M, N, 3), strain (M,), step (M,)) of the committed snapshots.
    Raises CorruptCheckpoint as read_checkpoint."""
    ck = read_checkpoint(path)
    n = 0 if ck is None else ck["n_snapshots"]
    with open_run(path) as f:
        sn = f["snapshots"]
        return sn["pos"][:n], sn["strain"][:n], sn["step"][:n]