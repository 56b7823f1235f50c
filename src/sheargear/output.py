"""the run's HDF5 file: layout, crash-safe appends, checkpoints, and reading it back.

Layout (all datasets readable with plain h5py; units in each dataset's "units" attribute):

    /                    attrs: sheargear_version, config (YAML text), config.<key> (flattened),
                         units (YAML text), status ("running" | "interrupted" | "complete"),
                         n_steps (planned)
    /shape               attrs: name, params (YAML), area, inertia, delta_inertia, C, c2, s2,
                         area_env, convexity, radius; dataset arms (n_arms, 4) [D]
    /particles/D         (N,) [D] particle widths
    /timeseries/<field>  (n_samples,) one per observables.SAMPLE_FIELDS, plus step (int64)
    /snapshots/pos       (n_snapshots, N, 3) [D, D, rad] x, y in [0, L), theta in [-pi, pi)
    /snapshots/strain    (n_snapshots,), /snapshots/step (n_snapshots,) int64
    /checkpoint/slot0|1  pos (N, 3) the state at the checkpoint's clock, turns (N,) int64 its
                         whole turns of theta (theta + 2 pi turns: unwrapped); base_pos,
                         base_turns and
                         meta (8,) int64: step, n_samples, n_snapshots, rebuilds, base_step,
                         controller, force_evaluations, rejected_steps: the integrator's state
                         (simulation.IntegratorState; base_* is its trajectory, from which the
                         adaptive scheme reached pos exactly); Fletcher-32 checksummed, so a
                         damaged checkpoint fails to read
    /checkpoint/current  (1,) int64: the slot holding the last complete checkpoint (-1: none)
    /summary             attrs: steady-state means and errors (when status is complete)
    /analysis            written by `sheargear analyze`

Crash safety. The file is open only during a checkpoint transaction and closed in between.
A transaction appends the buffered samples and snapshots and writes the new state into the slot
not in use, flushes, and only then switches /checkpoint/current: a checkpoint is either whole
or not there. Transactions run in HDF5's SWMR mode (libver "latest"), whose ordered metadata
writes keep the file structurally valid at every instant. Killed between transactions (nearly
always), the file is closed and opens with plain h5py. Killed during the milliseconds of a
transaction, the file is still valid but keeps HDF5's "open for writing" flag: open it with
`h5py.File(path, "r", swmr=True)` (what sheargear's readers do); `--resume` repairs it by
rewriting its committed content. Rows past the current checkpoint's counts were written after
it and are dropped on resume.

Readers and a running writer. A program holding the file open with HDF5's default file lock
(a plain `h5py.File(path)`) makes opening it for writing fail at once; sheargear's readers open
it without the lock (`locking=False`: SWMR's ordered writes keep what they read valid), and a
transaction that finds a foreign lock waits for it (up to LOCK_WAIT) instead of failing the run.
"""

import errno
import os
import time

import h5py
import numpy as np
import yaml

from . import __version__
from .observables import SAMPLE_FIELDS

UNITS = {
    "strain": "1", "step": "1", "pxx": "k_e/D^2", "pxy": "k_e/D^2", "pyx": "k_e/D^2",
    "pyy": "k_e/D^2", "pressure": "k_e/D^2", "energy": "k_e (per particle)",
    "n_contacts": "1", "n_side": "1", "Z": "1", "theta_dot": "1 (theta_dot / gamma_dot)",
    "cos2": "1", "sin2": "1", "S2": "1", "theta2": "rad", "cos4": "1", "sin4": "1",
    "S4": "1", "theta4": "rad", "theta_unwrapped": "rad", "pos": "D, D, rad", "D": "D",
}
UNIT_SYSTEM = "lengths in D (small particle width), energies in k_e, times in t0 = D^2 k_d/k_e"
CHUNK = 1024
N_META = 8  # checkpoint meta entries (module docstring)
LOCK_WAIT = 60.0  # [s] how long a transaction waits for another program to release the file


class CorruptCheckpoint(ValueError):
    """The output's checkpoint cannot be read."""


def _flat(prefix, value, out):
    if isinstance(value, dict):
        for k, v in value.items():
            _flat(f"{prefix}.{k}", v, out)
    elif isinstance(value, (list, tuple)):
        out[prefix] = yaml.safe_dump(value, default_flow_style=True).strip()
    elif value is None:
        out[prefix] = "null"
    else:
        out[prefix] = value


def create(path, config_dict, system, n_steps):
    """A new run file at path with every dataset created empty (SWMR allows no new objects)."""
    shape = system.shape
    N = system.N
    with h5py.File(path, "w", libver="latest") as f:
        f.attrs["sheargear_version"] = __version__
        f.attrs["config"] = yaml.safe_dump(config_dict, sort_keys=False)
        flat = {}
        _flat("config", config_dict, flat)
        for k, v in flat.items():
            f.attrs[k] = v
        f.attrs["units"] = UNIT_SYSTEM
        f.attrs["status"] = "running"
        f.attrs["n_steps"] = int(n_steps)
        f.attrs["L"] = system.L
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
        sn = f.create_group("snapshots")
        sn.create_dataset("pos", shape=(0, N, 3), maxshape=(None, N, 3), dtype="f8",
                          chunks=(1, N, 3)).attrs["units"] = UNITS["pos"]
        sn.create_dataset("strain", shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
        sn.create_dataset("step", shape=(0,), maxshape=(None,), dtype="i8", chunks=(256,))
        ck = f.create_group("checkpoint")
        for slot in ("slot0", "slot1"):
            # one checksummed chunk each: damaged bytes fail the read instead of resuming
            # from plausible garbage
            for name in ("pos", "base_pos"):
                ck.create_dataset(f"{slot}/{name}", shape=(N, 3), dtype="f8", chunks=(N, 3),
                                  fletcher32=True)
            for name in ("turns", "base_turns"):
                ck.create_dataset(f"{slot}/{name}", shape=(N,), dtype="i8", chunks=(N,),
                                  fletcher32=True)
            ck.create_dataset(f"{slot}/meta", shape=(N_META,), dtype="i8", chunks=(N_META,),
                              fletcher32=True)
        ck.create_dataset("current", data=np.array([-1], dtype=np.int64))
        f.create_group("summary")


def open_for_writing(path):
    """h5py.File(path, "a"), waiting while another program holds the file locked."""
    t0 = time.monotonic()
    delay = 0.005
    while True:
        try:
            return h5py.File(path, "a", libver="latest")
        except BlockingIOError:
            if time.monotonic() - t0 > LOCK_WAIT:
                raise BlockingIOError(
                    errno.EAGAIN, f"{path} stayed locked by another program for {LOCK_WAIT:.0f} "
                    "s; close it there, or open it with h5py.File(path, 'r', swmr=True, "
                    "locking=False)") from None
            time.sleep(delay)
            delay = min(2.0 * delay, 0.5)


def _append(ds, n0, values):
    values = np.asarray(values)
    ds.resize(n0 + len(values), axis=0)
    if len(values):
        ds[n0:] = values


def commit(path, samples, snapshots, pos, turns, state, rebuilds):
    """One checkpoint transaction: append samples (list of dicts) and snapshots (list of
    (step, strain, pos)), then the state (pos and turns (N,) at state.shown_step, and the
    integrator's simulation.IntegratorState), then switch the checkpoint pointer."""
    with open_for_writing(path) as f:
        f.swmr_mode = True
        ck = f["checkpoint"]
        cur = int(ck["current"][0])
        if cur >= 0:
            n_s, n_p = (int(v) for v in ck[f"slot{cur}/meta"][1:3])
        else:
            n_s = n_p = 0
        ts = f["timeseries"]
        for name in SAMPLE_FIELDS:
            _append(ts[name], n_s, [row[name] for row in samples])
        _append(ts["step"], n_s, [row["step"] for row in samples])
        sn = f["snapshots"]
        _append(sn["step"], n_p, [s[0] for s in snapshots])
        _append(sn["strain"], n_p, [s[1] for s in snapshots])
        if snapshots:
            _append(sn["pos"], n_p, np.stack([s[2] for s in snapshots]))
        else:
            sn["pos"].resize(n_p, axis=0)
        new = 1 - cur if cur >= 0 else 0
        ck[f"slot{new}/pos"][...] = pos
        ck[f"slot{new}/base_pos"][...] = state.pos
        ck[f"slot{new}/turns"][...] = turns
        ck[f"slot{new}/base_turns"][...] = state.turns
        ck[f"slot{new}/meta"][...] = np.array(
            [state.shown_step, n_s + len(samples), n_p + len(snapshots), rebuilds, state.step,
             state.controller, state.force_evaluations, state.rejected_steps], dtype=np.int64)
        f.flush()
        ck["current"][0] = new
        f.flush()


def set_status(path, status, summary=None):
    """Mark the run (and attach the summary's scalars) outside SWMR mode."""
    with open_for_writing(path) as f:
        f.attrs["status"] = status
        if summary is not None:
            g = f["summary"]
            for k, v in summary.items():
                g.attrs[k] = v


def open_run(path):
    """Open a run file for reading, also one whose writer was killed mid-transaction."""
    return h5py.File(path, "r", swmr=True, locking=False)


def read_checkpoint(path):
    """The last checkpoint as a dict, or None: 'pos' (N, 3) the state at clock 'step',
    'n_samples', 'n_snapshots' (rows it covers), 'rebuilds', and 'state', the
    simulation.IntegratorState to continue from.

    Raises CorruptCheckpoint when the file or its checkpoint cannot be read.
    """
    from .simulation import IntegratorState
    try:
        with open_run(path) as f:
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
            stored = (f["timeseries/step"].shape[0], f["snapshots/step"].shape[0])
    except (OSError, RuntimeError, KeyError, ValueError) as e:
        raise CorruptCheckpoint(f"{path}: cannot read its checkpoint ({e})") from None
    if (pos.ndim != 2 or pos.shape[1:] != (3,) or base.shape != pos.shape
            or meta.shape != (N_META,) or turns.shape != pos.shape[:1]
            or base_turns.shape != turns.shape):
        raise CorruptCheckpoint(f"{path}: its checkpoint has datasets of the wrong shape")
    step, n_s, n_p, rebuilds, base_step, controller, evals, rejected = (int(v) for v in meta)
    if (not (np.all(np.isfinite(pos)) and np.all(np.isfinite(base)))
            or min(step, n_s, n_p, base_step, controller, evals, rejected) < 0
            or base_step > step):
        raise CorruptCheckpoint(f"{path}: its checkpoint holds invalid values")
    if n_s > stored[0] or n_p > stored[1]:
        raise CorruptCheckpoint(f"{path}: its checkpoint counts {n_s} samples and {n_p} "
                                f"snapshots, the file holds {stored[0]} and {stored[1]}")
    state = IntegratorState(pos=base, step=base_step, shown_step=step, controller=controller,
                            force_evaluations=evals, rejected_steps=rejected, turns=base_turns)
    return {"pos": pos, "turns": turns, "step": step, "n_samples": n_s, "n_snapshots": n_p,
            "rebuilds": rebuilds, "state": state}


def read_attrs(path):
    with open_run(path) as f:
        return dict(f.attrs)


def read_timeseries(path):
    """The committed time series as a dict of arrays (rows up to the last checkpoint)."""
    ck = read_checkpoint(path)
    n = 0 if ck is None else ck["n_samples"]
    with open_run(path) as f:
        ts = f["timeseries"]
        return {k: ts[k][:n] for k in ts}


def read_snapshots(path):
    """(pos (M, N, 3), strain (M,), step (M,)) of the committed snapshots."""
    ck = read_checkpoint(path)
    n = 0 if ck is None else ck["n_snapshots"]
    with open_run(path) as f:
        sn = f["snapshots"]
        return sn["pos"][:n], sn["strain"][:n], sn["step"][:n]


def is_writable(path):
    """Can the file be opened for appending (False after a kill mid-transaction)?"""
    try:
        with open_for_writing(path):
            return True
    except OSError:
        return False


def repair(path):
    """Rewrite a file left flagged by a kill mid-transaction, keeping its committed content.

    Written to a temporary file beside it, fsynced, then renamed over the original.
    """
    tmp = f"{path}.repair.tmp"
    ck = read_checkpoint(path)
    n_s = 0 if ck is None else ck["n_samples"]
    n_p = 0 if ck is None else ck["n_snapshots"]
    with open_run(path) as src, h5py.File(tmp, "w", libver="latest") as dst:
        for k, v in src.attrs.items():
            dst.attrs[k] = v

        def copy(name, obj):
            if isinstance(obj, h5py.Group):
                g = dst.require_group(name)
                for k, v in obj.attrs.items():
                    g.attrs[k] = v
                return
            data = obj[...]
            if name.startswith("timeseries/"):
                data = data[:n_s]
            elif name.startswith("snapshots/"):
                data = data[:n_p]
            kw = {}
            if obj.chunks is not None:  # resizable or checksummed: keep its layout
                kw = dict(maxshape=obj.maxshape, chunks=obj.chunks, fletcher32=obj.fletcher32)
            d = dst.create_dataset(name, data=data, **kw)
            for k, v in obj.attrs.items():
                d.attrs[k] = v

        src.visititems(copy)
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
