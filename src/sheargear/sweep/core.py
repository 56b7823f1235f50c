"""sweep: many runs from one sweep file, on a local process pool or a Dask cluster.

Sweeps
------
``sheargear sweep sweep.yaml`` runs every point of a parameter grid (or of a few axes zipped
together), one HDF5 run file per point, and collects their summary rows in one CSV. Running
it again picks up where it stopped; ``--dry-run`` shows the points and what they will cost.

Sweep file reference::

    base: cross_beta0.5.yaml     # a run config file (relative to this sweep file), or the
                                 # run config inline as a mapping; its `output` and `threads`
                                 # are ignored (the sweep sets them)
    axes:                        # config key (dotted, as for --set) -> its values
      phi: [0.70, 0.72, 0.74]                     # a list
      gamma_dot: {geom: [1.0e-3, 1.0e-5, 3]}      # geomspace: 1e-3, 1e-4, 1e-5
      shape.beta: {start: 0.25, stop: 1.0, num: 4}  # linspace, both ends included
      seed: {start: 1, stop: 4, step: 1}          # start, start + step, ... up to stop
                                                  # (included when it lies on the grid)
    combine: grid                # grid: every combination, the first axis varying slowest;
                                 # zip: axes of equal length taken side by side
    ladder: null                 # one axis name: its points run in sequence (see Ladders)
    output_dir: sweep            # relative to the current directory, like a run's `output`;
                                 # default: the sweep file's name without .yaml
    workers: null                # local worker processes; default cores // threads_per_worker
    threads_per_worker: 1        # numba threads of each point
    retries: 1                   # extra attempts for a point that failed for a passing reason

Values made from a range are rounded to 12 significant digits, so that a linspace gives 0.725
and not 0.7250000000000001. Each point is the base with its axis values set, checked like a
run config; a point whose values are not allowed (a box too small at this phi, say) fails
alone. ``workers``, ``threads_per_worker``, ``retries`` and ``output_dir`` can also be given on
the command line (``--workers 4`` ...), which wins over the file.

Outputs, in output_dir: one run file per point named from its axis values in the order of
``axes``, e.g. ``phi=0.72_gamma_dot=1e-05_shape.beta=0.5.h5`` (numbers written with 12
significant digits, only the characters ``A-Z a-z 0-9 . _ = -``), with the run's own
``.summary.csv`` beside it; ``summary.csv``, one row per finished point (the point's name,
its axis values, then the run's summary row), rewritten atomically whenever a point finishes;
``manifest.yaml``, human-readable: each point's parameters, file, status (pending, running,
done, failed, interrupted), attempts, wall seconds, host and error; ``sweep.log``, a line per
event (start, resume, done, failure, retry) with its time.

Ladders. ``ladder: gamma_dot`` runs the values of gamma_dot in the order listed within each
combination of the other axes, each point starting from the final state (the last
checkpoint) of the one before instead of a random placement: a rate ladder at fixed phi, say
1e-3, 1e-4, 1e-5, where each rate starts from a state already near its steady state. With
``ladder: phi`` the box changes size between points: positions are rescaled affinely by
L_new / L_old = sqrt(phi_old / phi_new), angles kept. This is sound in the quasistatic limit
and for small steps in phi: the affine compression of a steady state is close to the state
the slow flow would reach, and the new point's transient relaxes the rest. It is not sound
for large steps (the affine map creates overlaps of order (L_old / L_new - 1) times the
particle size, large forces and possibly an unstable dt), nor for quenches across jamming
where the history is the physics you want to see. A ladder that would hand positions on
across a change of N, shape or mixture (different particles) is refused, and so is one along
seed (a handed-on state does not use the seed). Also make each point's strain an integer:
the next point starts at strain 0, so the Lees-Edwards offset of the box, (strain mod 1) L,
is reset to 0 and particles near the top and bottom edges would otherwise slip by it; the
sweep warns (manifest note, sweep.log) when that happens. With ``combine: zip`` the whole
zipped sequence is one ladder. A rerun point of a ladder (its file lost) starts again from
its predecessor's final state; since runs are bit-for-bit deterministic it reproduces the
same trajectory, so the points after it stay valid.

Local runs (the default). ``workers`` processes each run one point at a time with
``threads_per_worker`` numba threads (NUMBA_NUM_THREADS is set in each worker before numba
loads); workers x threads_per_worker must not exceed the cores this process may use
(os.sched_getaffinity). A progress bar counts points done and estimates the time left.
Ctrl-C (or SIGTERM) stops the sweep: every running point writes its checkpoint and is marked
interrupted; a second Ctrl-C kills the workers at once (their files keep the last
checkpoint). Run the same command again to continue.

Clusters. ``--scheduler tcp://host:8786`` (or ``--scheduler-file scheduler.json``) sends the
points to a running Dask distributed scheduler instead (``pip install "sheargear[sweep]"``).
Every worker must have sheargear installed, and **output_dir must be on a filesystem shared
by this machine and every worker, mounted at the same path** (the workers write the run files
and sweep.log there; this machine writes the manifest and the summary and reads the run files
back). Each point runs in a fresh child process of its Dask worker, with NUMBA_NUM_THREADS =
threads_per_worker, so give each Dask worker one thread (one point at a time) and a budget of
threads_per_worker cores. On a workstation with 4 cores and threads_per_worker: 2::

    dask scheduler                                   # prints tcp://192.168.1.5:8786
    dask worker tcp://192.168.1.5:8786 --nworkers 2 --nthreads 1
    sheargear sweep sweep.yaml --scheduler tcp://192.168.1.5:8786

On a SLURM cluster, with dask-jobqueue, from a login node (in tmux or screen: the sweep
lives as long as this script)::

    from dask_jobqueue import SLURMCluster
    from .core import load_sweep, run_sweep

    # 8 points per job, each with threads_per_worker = 2 numba threads: 16 cores per job
    cluster = SLURMCluster(cores=8, processes=8, job_cpu=16, memory="32GB",
                           walltime="2-00:00:00",
                           job_script_prologue=["source ~/venvs/sheargear/bin/activate"])
    cluster.scale(jobs=4)
    raise SystemExit(run_sweep(load_sweep("sweep.yaml"),
                               scheduler=cluster.scheduler_address))

A point whose worker dies (node failure, preemption, walltime) is retried up to ``retries``
times, resuming from its last checkpoint; one failing point never stops the others, and the
failures are listed at the end. Points that fail for a reason that would repeat (a config
value not allowed, an unstable integration) are not retried. Ctrl-C asks every running point
to checkpoint and stop, as locally.

Resume. Running a sweep again skips the points whose file is complete with the same config
(RunConfig.result_key: output, threads and checkpoint settings do not count), resumes the
interrupted ones from their checkpoints, and reruns the failed, missing or unreadable ones (an
unreadable file is kept as ``<name>.h5.corrupt``). A point whose file holds another config,
or whose results the last run recorded in manifest.yaml says would change (its stored base
with the point's values gives another config, or the point's initial state changed: a ladder
added, removed or reordered), is refused with exit code 2 and one line naming what changed;
``--force`` reruns those points from scratch (points that still match are kept).

Dry run. ``sheargear sweep sweep.yaml --dry-run`` prints the table of points, their files,
what a run would do with each (new, skip, resume, rerun, or changed: refused without
--force), the particle-steps (N times the point's clock: its steps, or for the adaptive
scheme its ticks of dt_max / 4096), and a wall time estimated from a short calibration run of
the first point in this process (``--calibration-steps`` integration steps, 0 to skip) at
threads_per_worker threads: particle-steps to run / (particle-steps per second x workers), or
the longest ladder if that takes longer, the calibration's rate counted in the same clock.
The calibration runs from the random initial state, whose contact count differs from the
steady state's (and whose adaptive steps are shorter: the estimate errs long for adaptive
points), and the first point stands for all: treat the estimate as a factor-of-two guide.

Exit codes: 0 every point is done, 1 some point failed, 2 a bad sweep file or a refused
change (one line naming the key), 130 stopped by Ctrl-C, 143 stopped by SIGTERM.
"""

from __future__ import annotations

import csv
import difflib
import io
import itertools
import json
import math
import numbers
import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

import click

__all__ = ["Sweep", "Point", "load_sweep", "sweep_points", "run_sweep", "dry_run",
           "point_name", "format_value", "SWEEP_KEYS"]

SWEEP_KEYS = ("base", "axes", "combine", "ladder", "output_dir", "workers",
              "threads_per_worker", "retries")
COMBINE = ("grid", "zip")
DEFAULT_RETRIES = 1
DEFAULT_THREADS = 1
MANIFEST, SUMMARY, LOG, LOCK = "manifest.yaml", "summary.csv", "sweep.log", ".sweep.lock"
# A range is rounded to this many significant digits, and file names write numbers with it.
DIGITS = 12
# Keys a ladder must keep fixed: a handed-on state belongs to these particles, and a seed
# only chooses a random placement, which a handed-on state replaces.
LADDER_FIXED = ("N", "shape", "mixture", "seed")
# Keys the sweep sets itself on every point.
SWEEP_SET = ("output", "threads")
MAX_NAME = 200          # file names stay well below the usual 255-byte limit
MAX_POINTS_PER_AXIS = 100_000
# Manifest statuses.
PENDING, RUNNING, DONE, FAILED, INTERRUPTED = ("pending", "running", "done", "failed",
                                               "interrupted")
RESULT_MARK = "SHEARGEAR-POINT-RESULT "
EXIT_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143}


def _config():
    from sheargear.run import config  # numba comes with it: imported only when a sweep is really used
    return config


def _error(key, value, allowed):
    return _config().ConfigError(key, value, allowed)


# ----------------------------------------------------------------------------------------------
# The sweep file
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Sweep:
    """A checked sweep file (make it with load_sweep).

    base: the run config mapping as given (read from base_file when that is set);
    axes: ((dotted_key, (value, ...)), ...) in file order; combine: "grid" or "zip";
    ladder: an axis key or None; output_dir: absolute path; workers: int or None (local
    default cores // threads_per_worker); threads_per_worker, retries: ints; path: the
    sweep file (None when given as a mapping).
    """

    base: Mapping
    axes: tuple
    combine: str = "grid"
    ladder: str | None = None
    output_dir: str = ""
    workers: int | None = None
    threads_per_worker: int = DEFAULT_THREADS
    retries: int = DEFAULT_RETRIES
    path: str | None = None
    base_file: str | None = None

    @property
    def axis_keys(self):
        return tuple(k for k, _ in self.axes)


@dataclass(frozen=True)
class Point:
    """One run of a sweep.

    index: position in the sweep; name: file stem from the axis values; params: read-only
    {axis key: value}; file: absolute HDF5 path; config: its RunConfig, or None when its
    values are not allowed (error says why); prev: index of its ladder predecessor or None;
    scale: L_new / L_old for positions handed on by a phi ladder (1.0 otherwise); note: a
    warning about the hand-over, or None.
    """

    index: int
    name: str
    params: Mapping
    file: str
    config: object = None
    error: str | None = None
    prev: int | None = None
    scale: float = 1.0
    note: str | None = None

    @property
    def overrides(self):
        return list(self.params.items())


def format_value(value) -> str:
    """An axis value as it appears in a file name: 1e-05, 0.72, 512, cross (stable, exact to
    DIGITS significant digits)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return format(float(value), f".{DIGITS}g").replace("+", "")
    if isinstance(value, str):
        return value
    return json.dumps(value, separators=(",", ":"), sort_keys=True)


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]", "-", text)


def point_name(params: Mapping) -> str:
    """'phi=0.72_gamma_dot=1e-05_shape.beta=0.5' from {axis key: value}, in the given order."""
    parts = []
    for key, value in params.items():
        k = _safe(key.replace("[", ".").replace("]", ""))
        parts.append(f"{k}={_safe(format_value(value))}")
    return "_".join(parts)


def _round(x: float):
    return float(format(float(x), f".{DIGITS}g"))


def _number(key, value, what):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise _error(key, value, f"must be {what}")
    return value


def _count(key, value):
    if (isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1
            or value > MAX_POINTS_PER_AXIS):
        raise _error(key, value, f"must be an integer in [1, {MAX_POINTS_PER_AXIS}]")
    return int(value)


def _integral(*values):
    return all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in values)


RANGE_HELP = ("must be a non-empty list, {start, stop, num} (linspace), {start, stop, step} "
              "or {geom: [start, stop, num]} (geomspace)")


def axis_values(key: str, spec) -> tuple:
    """The values of one axis from its spec (see the module docstring)."""
    import numpy as np
    where = f"axes.{key}"
    if isinstance(spec, (list, tuple)):
        if not spec:
            raise _error(where, spec, RANGE_HELP)
        return tuple(spec)
    if not isinstance(spec, Mapping):
        raise _error(where, spec, RANGE_HELP)
    keys = set(spec)
    if keys == {"geom"}:
        g = spec["geom"]
        if not isinstance(g, (list, tuple)) or len(g) != 3:
            raise _error(f"{where}.geom", g, "must be [start, stop, num]")
        start = _number(f"{where}.geom", g[0], "[start, stop, num] with start, stop non-zero "
                                                "and of one sign")
        stop = _number(f"{where}.geom", g[1], "[start, stop, num] with start, stop non-zero "
                                               "and of one sign")
        if start == 0 or stop == 0 or (start > 0) != (stop > 0):
            raise _error(f"{where}.geom", g, "must have start and stop non-zero and of one sign")
        num = _count(f"{where}.geom", g[2])
        return tuple(_round(v) for v in np.geomspace(start, stop, num))
    if keys == {"start", "stop", "num"}:
        start = _number(f"{where}.start", spec["start"], "a finite number")
        stop = _number(f"{where}.stop", spec["stop"], "a finite number")
        num = _count(f"{where}.num", spec["num"])
        values = [_round(v) for v in np.linspace(start, stop, num)]
        if _integral(start, stop) and all(v.is_integer() for v in values):
            values = [int(v) for v in values]
        return tuple(values)
    if keys == {"start", "stop", "step"}:
        start = _number(f"{where}.start", spec["start"], "a finite number")
        stop = _number(f"{where}.stop", spec["stop"], "a finite number")
        step = _number(f"{where}.step", spec["step"], "a finite non-zero number")
        if step == 0 or (stop - start) * step < 0:
            raise _error(f"{where}.step", step, f"must be non-zero and lead from {start} to "
                                                f"{stop}")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        _count(where, n)
        if _integral(start, stop, step):
            return tuple(int(start + i * step) for i in range(n))
        return tuple(_round(start + i * step) for i in range(n))
    raise _error(where, dict(spec), RANGE_HELP)


def _closest(word, allowed):
    close = difflib.get_close_matches(str(word), list(allowed), n=1, cutoff=0.6)
    return f"did you mean {close[0]!r}?" if close else "allowed: " + ", ".join(allowed)


def _positive_int(key, value, allow_zero=False):
    low = 0 if allow_zero else 1
    if (isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low):
        raise _error(key, value, f"must be an integer >= {low}")
    return int(value)


def load_sweep(source, *, output_dir=None, workers=None, threads_per_worker=None,
               retries=None) -> Sweep:
    """Read and check a sweep file (path) or mapping; keyword arguments override its keys.

    Raises config.ConfigError naming the key (``axes.phi``, ``ladder``, ``base.N`` ...).
    """
    cfg = _config()
    if isinstance(source, (str, Path)):
        path = Path(source)
        raw = cfg.read_yaml(path)
        here = path.resolve().parent
        sweep_path = str(path.resolve())
    else:
        raw, here, sweep_path = source, Path.cwd(), None
    if not isinstance(raw, Mapping):
        raise _error("<top level>", raw, "a sweep file must be a mapping with keys "
                                          + ", ".join(SWEEP_KEYS))
    for k in raw:
        if k not in SWEEP_KEYS:
            raise _error(k, raw[k], f"is not a key of a sweep file; {_closest(k, SWEEP_KEYS)}")

    if "base" not in raw:
        raise _error("base", None, "is required: a run config file or an inline mapping")
    base, base_file = raw["base"], None
    if isinstance(base, str):
        base_path = Path(base)
        if not base_path.is_absolute():
            base_path = here / base_path
        base_file = str(base_path)
        base = cfg.read_yaml(base_path)
    if not isinstance(base, Mapping):
        raise _error("base", base, "must be a run config mapping or the path of a run config "
                                   "file")

    axes_raw = raw.get("axes")
    if not isinstance(axes_raw, Mapping) or not axes_raw:
        raise _error("axes", axes_raw, "is required: a mapping from config key to values, "
                                       "e.g. {phi: [0.70, 0.72]}")
    axes = []
    for key, spec in axes_raw.items():
        path_ = cfg.split_key(key) if isinstance(key, str) else None
        if path_ is None:
            raise _error(f"axes.{key}", spec, "must be a dotted config key such as phi or "
                                              "shape.beta")
        if path_[0] not in cfg.TOP_KEYS:
            raise _error(f"axes.{key}", spec, f"is not a run config key; "
                                              f"{_closest(path_[0], cfg.TOP_KEYS)}")
        if path_[0] in SWEEP_SET:
            raise _error(f"axes.{key}", spec, "is set by the sweep itself (output from the "
                                              "point's name, threads from threads_per_worker)")
        values = axis_values(key, spec)
        names = [format_value(v) for v in values]
        dup = [n for n in names if names.count(n) > 1]
        if dup:
            raise _error(f"axes.{key}", list(values), f"has the value {dup[0]} twice (to "
                                                      f"{DIGITS} significant digits)")
        axes.append((key, values))

    combine = raw.get("combine", "grid")
    if combine not in COMBINE:
        raise _error("combine", combine, "must be grid or zip")
    if combine == "zip":
        lengths = {k: len(v) for k, v in axes}
        if len(set(lengths.values())) > 1:
            raise _error("combine", combine, "zip needs axes of equal length; got " +
                         ", ".join(f"{k}: {n}" for k, n in lengths.items()))
    ladder = raw.get("ladder")
    if ladder is not None:
        keys = [k for k, _ in axes]
        if ladder not in keys:
            raise _error("ladder", ladder, f"must be one of the axes ({', '.join(keys)})")
        moving = keys if combine == "zip" else [ladder]
        for k in moving:
            top = cfg.split_key(k)[0]
            if top in LADDER_FIXED:
                why = ("a handed-on state does not use the seed" if top == "seed" else
                       "a ladder hands positions on, which needs the same particles")
                raise _error("ladder", ladder, f"would change {k} along the ladder; {why}")

    out = output_dir if output_dir is not None else raw.get("output_dir")
    if out is None:
        out = Path(sweep_path).stem if sweep_path else "sweep"
    if not isinstance(out, (str, Path)) or not str(out).strip():
        raise _error("output_dir", out, "must be a non-empty directory path")
    workers = workers if workers is not None else raw.get("workers")
    if workers is not None:
        workers = _positive_int("workers", workers)
    threads = threads_per_worker if threads_per_worker is not None else \
        raw.get("threads_per_worker", DEFAULT_THREADS)
    threads = _positive_int("threads_per_worker", threads)
    retries = retries if retries is not None else raw.get("retries", DEFAULT_RETRIES)
    retries = _positive_int("retries", retries, allow_zero=True)
    return Sweep(base=MappingProxyType(dict(base)), axes=tuple(axes), combine=combine,
                 ladder=ladder, output_dir=os.path.abspath(str(out)), workers=workers,
                 threads_per_worker=threads, retries=retries, path=sweep_path,
                 base_file=base_file)


def _combinations(sw: Sweep):
    """[(params dict, chain id)], in sweep order."""
    keys = sw.axis_keys
    if sw.combine == "zip":
        rows = list(zip(*(v for _, v in sw.axes)))
    else:
        rows = list(itertools.product(*(v for _, v in sw.axes)))
    out = []
    for row in rows:
        params = dict(zip(keys, row))
        if sw.ladder is None:
            chain = len(out)
        elif sw.combine == "zip":
            chain = 0
        else:
            chain = tuple(v for k, v in params.items() if k != sw.ladder)
        out.append((params, chain))
    return out


def _box_strain(cfg):
    """The Lees-Edwards box strain (strain mod 1 in [-1/2, 1/2)) at the end of a run."""
    if cfg.gamma_dot <= 0.0:
        return 0.0
    g = cfg.n_steps * (cfg.gamma_dot * cfg.dt)
    return g - math.floor(g + 0.5)


def sweep_points(sw: Sweep) -> list:
    """Every Point of the sweep, each checked like a run config (invalid ones keep the error).

    Raises ConfigError when two points share a file name or a ladder would hand positions on
    between different particles.
    """
    cfg_mod = _config()
    points, names, last_of_chain = [], {}, {}
    for index, (params, chain) in enumerate(_combinations(sw)):
        name = point_name(params)
        if name in names:
            raise _error("axes", name, f"gives two points the same file name (points "
                                       f"{names[name]} and {index})")
        if len(name) > MAX_NAME:
            raise _error("axes", name, f"gives a file name longer than {MAX_NAME} characters; "
                                       "use fewer or shorter axes")
        names[name] = index
        file = os.path.join(sw.output_dir, name + ".h5")
        try:
            cfg = cfg_mod.load_config(dict(sw.base), list(params.items()) + [
                ("output", file), ("threads", sw.threads_per_worker)])
            error = None
        except cfg_mod.ConfigError as e:
            cfg, error = None, str(e)
        prev = last_of_chain.get(chain) if sw.ladder is not None else None
        scale, note = 1.0, None
        if prev is not None:
            a = points[prev].config
            if a is not None and cfg is not None:
                for key in LADDER_FIXED:
                    if getattr(a, key) != getattr(cfg, key):
                        raise _error("ladder", sw.ladder,
                                     f"would hand positions from {points[prev].name} to {name}, "
                                     f"which have different {key}")
                scale = math.sqrt(a.phi / cfg.phi)
                offset = _box_strain(a)
                if abs(offset) > 1e-9:
                    note = (f"handed on at strain {a.total:g} of {points[prev].name}: its "
                            f"Lees-Edwards offset {offset:+.4g} L is reset to 0 (use integer "
                            "strains)")
        last_of_chain[chain] = index
        points.append(Point(index=index, name=name, params=MappingProxyType(params), file=file,
                            config=cfg, error=error, prev=prev, scale=scale, note=note))
    return points


# ----------------------------------------------------------------------------------------------
# What is on disk: plan each point
# ----------------------------------------------------------------------------------------------

def _flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flat(v, key + "."))
        else:
            out[key] = v
    return out


def _diff(old: Mapping, new: Mapping):
    """'dt: 0.02 there, 0.01 here' style list of (key, old, new) between two result keys."""
    a, b = _flat(old), _flat(new)
    return [(k, a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]


def _diff_text(diff, there="there", here="here", limit=3):
    parts = [f"{k}: {o!r} {there}, {n!r} {here}" for k, o, n in diff[:limit]]
    if len(diff) > limit:
        parts.append(f"{len(diff) - limit} more")
    return "; ".join(parts)


def inspect_file(point: Point):
    """(state, detail) of a point's file: missing, corrupt, complete, resumable, failed, or
    conflict (detail: the list of differing keys). Reads only."""
    import yaml
    from sheargear.run import output
    cfg_mod = _config()
    path = point.file
    if not os.path.exists(path):
        return "missing", None
    try:
        attrs = output.read_attrs(path)
        if "sheargear_version" not in attrs:
            return "corrupt", "not a sheargear run file"
        stored = yaml.safe_load(attrs["config"])
        old = cfg_mod.load_config(stored).result_key()
    except (OSError, KeyError, ValueError, yaml.YAMLError) as e:
        return "corrupt", f"{type(e).__name__}: {e}"
    diff = _diff(old, point.config.result_key())
    if diff:
        return "conflict", diff
    status = attrs.get("status", "")
    try:
        ck = output.read_checkpoint(path)
    except output.CorruptCheckpoint as e:
        return "corrupt", str(e)
    if status == "complete":
        if ck is None:
            return "corrupt", "complete but without a checkpoint"
        try:
            output.read_timeseries(path)
        except (OSError, KeyError, ValueError) as e:
            return "corrupt", f"{type(e).__name__}: {e}"
        return "complete", None
    if status in ("running", "interrupted"):
        return "resumable", None
    return "failed", status


# state -> what a run does with the point
ACTION = {"missing": "new", "corrupt": "rerun", "complete": "skip", "resumable": "resume",
          "failed": "rerun", "conflict": "changed"}


# ----------------------------------------------------------------------------------------------
# Manifest, summary, log
# ----------------------------------------------------------------------------------------------

@dataclass
class _State:
    status: str = PENDING
    attempts: int = 0
    wall: float | None = None
    host: str | None = None
    error: str | None = None
    row: dict | None = None
    tries_now: int = 0      # attempts in this invocation (the retry budget)
    action: str = "new"


def _now():
    return time.strftime("%Y-%m-%dT%H:%M:%S")


def _log(path, message):
    """One timestamped line appended to sweep.log (a single write: lines do not interleave)."""
    line = f"{_now()} {message}\n".encode()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)


def _atomic_write(path, text):
    tmp = f"{path}.tmp.{os.getpid()}"
    with open(tmp, "w", newline="") as fh:
        fh.write(text)
    os.replace(tmp, path)


def _plain(v):
    if isinstance(v, Mapping):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def write_manifest(sw: Sweep, points, states):
    import yaml
    from sheargear._version import __version__
    doc = {
        "sweep": sw.path,
        "sheargear_version": __version__,
        "updated": _now(),
        "base_file": sw.base_file,
        "base": _plain(sw.base),
        "axes": {k: list(v) for k, v in sw.axes},
        "combine": sw.combine,
        "ladder": sw.ladder,
        "points": [],
    }
    for p in points:
        s = states[p.index]
        entry = {"name": p.name, "params": dict(p.params), "file": os.path.basename(p.file),
                 "status": s.status, "attempts": s.attempts,
                 "wall_seconds": None if s.wall is None else round(s.wall, 3),
                 "host": s.host, "error": s.error}
        if p.prev is not None:
            entry["initial_from"] = os.path.basename(points[p.prev].file)
        if p.note:
            entry["note"] = p.note
        doc["points"].append(entry)
    head = ("# sheargear sweep manifest, rewritten by `sheargear sweep` as points finish.\n"
            "# The run files are the record; this file says what happened to each point.\n")
    _atomic_write(os.path.join(sw.output_dir, MANIFEST),
                  head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None,
                                        width=100))


def read_manifest(output_dir):
    """The manifest's document, or None when there is none (or it cannot be read)."""
    import yaml
    path = os.path.join(output_dir, MANIFEST)
    try:
        with open(path) as fh:
            doc = yaml.load(fh, Loader=_config().Loader)
    except FileNotFoundError:
        return None
    except (OSError, yaml.YAMLError):
        return None
    return doc if isinstance(doc, dict) else None


def write_summary(sw: Sweep, points, states):
    """summary.csv: the finished points' rows (point name, axis values, run summary), in sweep
    order; columns are the union of the rows' keys in first-seen order."""
    from sheargear.analysis import summary
    rows = []
    for p in points:
        r = states[p.index].row
        if states[p.index].status == DONE and r is not None:
            out = {"point": p.name}
            out.update(p.params)
            out.update(r)  # the summary's own value wins where a column is both (phi, N)
            for k in summary.FILE_ONLY:   # as in the runs' own CSVs
                out.pop(k, None)
            rows.append(out)
    path = os.path.join(sw.output_dir, SUMMARY)
    if not rows:
        if os.path.exists(path):   # e.g. --force reruns every point: no finished row yet
            os.remove(path)
        return
    fields = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, restval="")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    _atomic_write(path, buf.getvalue())


def _stored_row(point: Point):
    """The summary row of a complete file: its .summary.csv, or recomputed from the file."""
    from sheargear.run import driver, output
    from sheargear.analysis import summary
    try:
        with open(driver.summary_path(point.file), newline="") as fh:
            rows = list(csv.DictReader(fh))
        if len(rows) == 1:
            return rows[0]
    except OSError:
        pass
    cfg = point.config
    row = summary.summarize(output.read_timeseries(point.file), cfg.to_dict(),
                            cfg.transient if cfg.gamma_dot > 0 else 0.0)
    with output.open_run(point.file) as f:
        row["wall_seconds"] = f["summary"].attrs.get("wall_seconds", float("nan"))
    return {k: v for k, v in row.items() if k not in summary.FILE_ONLY}


# ----------------------------------------------------------------------------------------------
# Running one point (in a worker)
# ----------------------------------------------------------------------------------------------

_STOP = False   # set in a worker by SIGINT/SIGTERM outside a run: start no more points


def _note_stop(signum, frame):
    global _STOP
    _STOP = True


def _result(spec, status, **kw):
    out = {"index": spec["index"], "status": status, "host": socket.gethostname(),
           "pid": os.getpid(), "wall": 0.0, "summary": None, "steps": 0, "error": None,
           "kind": None}
    out.update(kw)
    return out


def execute_point(spec):
    """Run one point from its spec (a plain dict; see _spec) in this process; return a result
    dict (status complete, interrupted, not_started or failed; kind config, unstable or error
    for failures). Never raises."""
    global _STOP
    t0 = time.monotonic()
    name, log_path = spec["name"], spec["log"]
    if _STOP:
        return _result(spec, "not_started")
    try:
        _log(log_path, f"{name}: started on {socket.gethostname()} (pid {os.getpid()}), "
                       f"attempt {spec['attempt']}, {spec['mode']}")
        import numpy as np
        cfg_mod = _config()
        from sheargear.run import driver, output
        cfg = cfg_mod.load_config(spec["config"])
        initial = None
        if spec["mode"] != "resume" and spec.get("initial_from"):
            ck = output.read_checkpoint(spec["initial_from"])
            if ck is None:
                raise RuntimeError(f"{spec['initial_from']} has no checkpoint to start from")
            initial = ck["pos"].copy()
            if spec["scale"] != 1.0:  # phi ladder: affine map onto the new box, angles kept
                L = cfg.system().L
                xy = initial[:, :2] * spec["scale"]
                xy -= np.floor(xy / L) * L   # the offset is 0 at step 0: a plain wrap
                xy[xy >= L] = 0.0
                initial[:, :2] = xy
        res = driver.run(cfg, resume=spec["mode"] == "resume", force=spec["mode"] == "force",
                         quiet=True, log=lambda m: _log(log_path, f"{name}: {m}"),
                         initial_pos=initial)
    except Exception as e:  # noqa: BLE001 - a point's failure is reported, never raised
        from sheargear.run.driver import RunError
        kind = ("config" if isinstance(e, _config().ConfigError) else
                "unstable" if isinstance(e, RunError) else "error")
        msg = str(e) if kind != "error" else f"{type(e).__name__}: {e}"
        return _result(spec, "failed", kind=kind, error=" ".join(msg.split()),
                       wall=time.monotonic() - t0)
    if res.status == "interrupted":
        _STOP = True
        return _result(spec, "interrupted", wall=res.wall, steps=res.steps)
    return _result(spec, "complete", wall=res.wall, steps=res.steps, summary=res.summary)


def _die_with_parent(parent):
    """Linux: SIGTERM this worker when the sweep process dies, so that its run checkpoints
    and stops instead of running on unwatched."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:   # it died before prctl
        sys.exit(0)


def _worker_loop(conn, threads, parent):
    """A local worker: run the specs that arrive on conn, one at a time, in this main thread
    (so that the run driver's SIGINT/SIGTERM handlers, which checkpoint, are installed)."""
    os.environ["NUMBA_NUM_THREADS"] = str(threads)   # before numba loads in this process
    signal.signal(signal.SIGINT, _note_stop)
    signal.signal(signal.SIGTERM, _note_stop)
    _die_with_parent(parent)
    while True:
        try:
            spec = conn.recv()
        except (EOFError, OSError):
            return
        if spec is None:
            return
        conn.send(execute_point(spec))


def point_main():
    """`python -m sheargear.sweep`: run the spec read from stdin, print the result (the child
    process of a Dask task)."""
    signal.signal(signal.SIGINT, _note_stop)
    signal.signal(signal.SIGTERM, _note_stop)
    spec = json.loads(sys.stdin.read())
    res = execute_point(spec)
    sys.stdout.write(RESULT_MARK + json.dumps(res) + "\n")
    sys.stdout.flush()
    return 0


def _dask_task(spec, stop_name):
    """A Dask task: run the point in a child process (its main thread gets the signals that
    make the driver checkpoint; a crash cannot take the Dask worker down), stopping it with
    SIGTERM when the sweep's stop event is set."""
    from dask.distributed import Event
    stop = Event(stop_name)
    if stop.is_set():
        return _result(spec, "not_started")
    env = dict(os.environ, NUMBA_NUM_THREADS=str(spec["threads"]))
    proc = subprocess.Popen([sys.executable, "-m", "sheargear.sweep"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    payload, signalled = json.dumps(spec), None
    while True:
        try:
            out, err = proc.communicate(payload, timeout=0.5)
            break
        except subprocess.TimeoutExpired:
            payload = None
            # resend now and then: a signal that lands before the driver's handler only
            # stops the next point
            if stop.is_set() and (signalled is None or time.monotonic() - signalled > 2.0):
                proc.send_signal(signal.SIGTERM)
                signalled = time.monotonic()
    for line in reversed(out.splitlines()):
        if line.startswith(RESULT_MARK):
            return json.loads(line[len(RESULT_MARK):])
    tail = " | ".join(err.strip().splitlines()[-3:])
    status = "interrupted" if signalled is not None and os.path.exists(spec["config"]["output"]) \
        else "failed"
    return _result(spec, status, kind="error",
                   error=f"the point's process exited with code {proc.returncode}: {tail}")


# ----------------------------------------------------------------------------------------------
# Where points run
# ----------------------------------------------------------------------------------------------

def available_cores():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class _Slot:
    def __init__(self, proc, conn):
        self.proc, self.conn, self.spec = proc, conn, None


class LocalPool:
    """`workers` spawned processes, each fed one point at a time through its own pipe.

    Not concurrent.futures.ProcessPoolExecutor: a worker that dies there breaks the whole pool
    and fails every point in flight, and tasks are queued ahead into workers; here a dead
    worker fails only the point it held (and is replaced), and the pool knows which process
    runs which point, so that a stop can be forwarded to exactly those. Not dask's
    LocalCluster: Dask runs tasks in worker threads, where the driver cannot install the
    signal handlers that make a run checkpoint on Ctrl-C, and local runs should not need dask.
    """

    kind = "local pool"

    def __init__(self, workers, threads):
        import multiprocessing
        self._ctx = multiprocessing.get_context("spawn")
        self.threads = threads
        self.slots = [self._spawn() for _ in range(workers)]
        self.stopping = False

    def _spawn(self):
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(target=_worker_loop, args=(child, self.threads, os.getpid()),
                                 daemon=True, name="sheargear-sweep-worker")
        proc.start()
        child.close()
        return _Slot(proc, parent)

    def has_room(self):
        return any(s.spec is None for s in self.slots)

    def busy(self):
        return any(s.spec is not None for s in self.slots)

    def submit(self, spec):
        slot = next(s for s in self.slots if s.spec is None)
        slot.conn.send(spec)
        slot.spec = spec

    def poll(self, timeout):
        from multiprocessing.connection import wait
        busy = [s for s in self.slots if s.spec is not None]
        if not busy:
            time.sleep(timeout)
            return []
        ready = set(wait([s.conn for s in busy] + [s.proc.sentinel for s in busy], timeout))
        done = []
        for s in busy:
            res = None
            if s.conn in ready or s.proc.sentinel in ready:
                try:
                    if s.conn.poll():
                        res = s.conn.recv()
                except (EOFError, OSError):
                    res = None
                if res is None and s.proc.is_alive():
                    continue
                if res is None:  # the process died holding the point
                    s.proc.join(1.0)
                    res = _result(s.spec, "died", kind="error",
                                  error=f"worker process died (exit code {s.proc.exitcode})")
                    i = self.slots.index(s)
                    if not self.stopping:
                        self.slots[i] = self._spawn()
                    else:
                        self.slots[i].spec = None
                done.append((s.spec, res))
                s.spec = None
        return done

    def interrupt(self):
        """Forward SIGINT to every worker: a running point checkpoints and returns."""
        self.stopping = True
        for s in self.slots:
            if s.proc.is_alive():
                try:
                    os.kill(s.proc.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass

    def kill(self):
        self.stopping = True
        for s in self.slots:
            if s.proc.is_alive():
                s.proc.kill()

    def close(self):
        for s in self.slots:
            try:
                s.conn.send(None)
            except (OSError, ValueError):
                pass
        deadline = time.monotonic() + 10.0
        for s in self.slots:
            s.proc.join(max(0.1, deadline - time.monotonic()))
            if s.proc.is_alive():
                s.proc.kill()
                s.proc.join(1.0)


class DaskPool:
    """Points sent to a running Dask distributed scheduler (see the module docstring)."""

    kind = "dask"

    def __init__(self, address=None, scheduler_file=None):
        import uuid
        key, value = ("--scheduler-file", scheduler_file) if scheduler_file else \
            ("--scheduler", address)
        try:
            from dask.distributed import Client, Event
        except ImportError:
            raise _error(key, value, "needs dask distributed: pip install "
                                     "'sheargear[sweep]'") from None
        try:
            self.client = (Client(scheduler_file=scheduler_file, timeout=30)
                           if scheduler_file else Client(address, timeout=30))
        except (OSError, ValueError) as e:   # TimeoutError is an OSError
            raise _error(key, value, f"cannot connect to the scheduler "
                                     f"({type(e).__name__}: {e})") from None
        self.kind = f"dask scheduler {self.client.scheduler.address}"
        self.stop_name = f"sheargear-sweep-stop-{uuid.uuid4().hex}"
        self.stop = Event(self.stop_name, client=self.client)
        self.futures = {}
        self._uuid = uuid.uuid4().hex[:8]

    def n_workers(self):
        return len(self.client.scheduler_info().get("workers", {}))

    def has_room(self):
        return True      # the scheduler queues them

    def busy(self):
        return bool(self.futures)

    def submit(self, spec):
        key = f"sheargear-{spec['name']}-{spec['attempt']}-{self._uuid}"
        fut = self.client.submit(_dask_task, spec, self.stop_name, key=key, pure=False)
        self.futures[key] = (spec, fut)

    def poll(self, timeout):
        deadline = time.monotonic() + timeout
        while True:
            done = [k for k, (_, f) in self.futures.items() if f.done()]
            if done or time.monotonic() >= deadline:
                break
            time.sleep(0.05)
        out = []
        for k in done:
            spec, fut = self.futures.pop(k)
            if fut.status == "finished":
                res = fut.result()
            elif fut.status == "cancelled":
                res = _result(spec, "died", kind="error", error="cancelled")
            else:
                exc = fut.exception()
                res = _result(spec, "died", kind="error", error=f"{type(exc).__name__}: {exc}")
            out.append((spec, res))
        return out

    def interrupt(self):
        self.stop.set()

    def kill(self):
        self.client.cancel([f for _, f in self.futures.values()], force=True)

    def close(self):
        try:
            self.client.close()
        except Exception:  # noqa: BLE001 - closing a lost connection
            pass


# ----------------------------------------------------------------------------------------------
# The sweep loop
# ----------------------------------------------------------------------------------------------

class _Signals:
    """SIGINT/SIGTERM in the main thread -> counted, the first one remembered."""

    def __init__(self):
        self.count, self.first, self._old = 0, None, {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: no signal handling
                pass
        return self

    def _handle(self, signum, frame):
        self.count += 1
        self.first = self.first or signum

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)


class _Lock:
    """An exclusive lock on output_dir/.sweep.lock (lock.PathLock, as every run file has), so
    that two sweeps never share a directory (free again when this process dies)."""

    def __init__(self, output_dir):
        from sheargear.run.lock import PathLock
        self.lock = PathLock(os.path.join(output_dir, LOCK))

    def __enter__(self):
        from sheargear.run.lock import Busy, describe
        try:
            self.lock.acquire()
        except Busy as e:
            raise _error("output_dir", os.path.dirname(self.lock.path),
                         f"is in use by another running sweep ({describe(e.owner)})") from None
        return self

    def __exit__(self, *exc):
        self.lock.release()


def _check_base(sw: Sweep, points, manifest):
    """Points whose results would change against the last run recorded in the manifest (its
    base with the point's values, and where its initial state came from): [(point, diff)]."""
    cfg_mod = _config()
    if not manifest or not isinstance(manifest.get("base"), Mapping):
        return []
    old_base = manifest["base"]
    known = {e["name"]: e for e in manifest.get("points", [])
             if isinstance(e, Mapping) and "name" in e}
    out = []
    for p in points:
        if p.config is None or p.name not in known:
            continue
        try:
            old = cfg_mod.load_config(dict(old_base), p.overrides).result_key()
        except cfg_mod.ConfigError:
            continue
        diff = _diff(old, p.config.result_key())
        before = known[p.name].get("initial_from")
        now = os.path.basename(points[p.prev].file) if p.prev is not None else None
        if before != now:
            diff.append(("initial state", before or "random placement",
                         now or "random placement"))
        if diff:
            out.append((p, diff))
    return out


def plan(sw: Sweep, points, force=False, manifest=None):
    """{index: (state, detail)} for every valid point (see inspect_file), after refusing
    changed points.

    A point has changed when its file holds another config, or when the manifest's last run
    gives it another config (its base with the point's values) or another initial state (a
    ladder added, removed or reordered). Raises ConfigError (exit 2) naming the change, unless
    force: then the changed points are marked "conflict" and rerun from scratch.
    """
    states = {p.index: inspect_file(p) for p in points if p.config is not None}
    conflicts = [(p, states[p.index][1]) for p in points
                 if p.config is not None and states[p.index][0] == "conflict"]
    changed = _check_base(sw, points, manifest)
    if not force and conflicts:
        p, diff = conflicts[0]
        more = f"; {len(conflicts) - 1} more points differ" if len(conflicts) > 1 else ""
        raise _error("output_dir", os.path.basename(p.file),
                     f"holds a run of another config ({_diff_text(diff)}){more}; use --force "
                     "to rerun the points that changed")
    if not force and changed:
        p, diff = changed[0]
        raise _error("base", sw.base_file or "(inline)",
                     f"changed since the last run of this sweep in a way that changes results "
                     f"({_diff_text(diff, 'then', 'now')}; {len(changed)} of "
                     f"{len(points)} points); use --force to rerun them")
    for p, diff in changed:
        if states[p.index][0] in ("complete", "resumable", "failed"):
            states[p.index] = ("conflict", diff)
    return states


def _root(points, i):
    """The first point of i's ladder (i itself outside ladders)."""
    while points[i].prev is not None:
        i = points[i].prev
    return i


def _spec(sw, p, points, mode, attempt):
    return {"index": p.index, "name": p.name, "config": p.config.to_dict(), "mode": mode,
            "attempt": attempt, "threads": sw.threads_per_worker,
            "log": os.path.join(sw.output_dir, LOG),
            "initial_from": points[p.prev].file if p.prev is not None else None,
            "scale": p.scale}


def _echo(msg, quiet=False):
    if not quiet:
        from tqdm import tqdm
        tqdm.write(msg, file=sys.stderr)


def run_sweep(sw: Sweep, *, scheduler=None, scheduler_file=None, force=False, quiet=False,
              pool=None) -> int:
    """Run every point of the sweep that is not done; return the exit code (module docstring).

    scheduler / scheduler_file: a Dask scheduler's address or scheduler file (default: the
    local pool). pool: an object with the LocalPool interface (tests), closed at the end.
    Raises ConfigError for a bad sweep, an unreachable scheduler or a refused change (exit
    code 2: nothing is run).
    """
    points = sweep_points(sw)
    valid = [p for p in points if p.config is not None]
    if not valid:
        raise _error("axes", points[0].name, f"no point of the sweep is a valid run config; "
                                             f"the first says: {points[0].error}")
    local = pool is None and scheduler is None and scheduler_file is None
    cores = available_cores()
    workers = sw.workers or max(1, cores // sw.threads_per_worker)
    if local and workers * sw.threads_per_worker > cores:
        raise _error("workers", workers, f"times threads_per_worker = {sw.threads_per_worker} "
                                         f"must be at most the {cores} cores available")
    if pool is None and (scheduler or scheduler_file):
        pool = DaskPool(scheduler, scheduler_file)   # connected before anything is written
    try:
        try:
            os.makedirs(sw.output_dir, exist_ok=True)
            probe = os.path.join(sw.output_dir, f".sweep-probe-{os.getpid()}")
            open(probe, "w").close()
            os.remove(probe)
        except OSError as e:
            raise _error("output_dir", sw.output_dir,
                         f"cannot be written ({e.strerror})") from None
        with _Lock(sw.output_dir):
            return _run_locked(sw, points, force, quiet, pool, workers)
    finally:
        if pool is not None:
            pool.close()


def _run_locked(sw, points, force, quiet, pool, workers):
    manifest = read_manifest(sw.output_dir)
    on_disk = plan(sw, points, force, manifest)
    log_path = os.path.join(sw.output_dir, LOG)
    old = {}
    if manifest:
        old = {e["name"]: e for e in manifest.get("points", [])
               if isinstance(e, Mapping) and "name" in e}
    states = {}
    for p in points:
        s = _State(attempts=int(old.get(p.name, {}).get("attempts") or 0))
        if p.config is None:
            s.status, s.error = FAILED, p.error
        else:
            state, detail = on_disk[p.index]
            s.action = ACTION[state]
            if state == "complete":
                s.status = DONE
                e = old.get(p.name, {})
                s.wall, s.host = e.get("wall_seconds"), e.get("host")
                try:
                    s.row = _stored_row(p)
                except Exception as err:  # noqa: BLE001 - unreadable after all: rerun it
                    s.action, s.status = "rerun", PENDING
                    _log(log_path, f"{p.name}: complete file has no readable summary ({err}); "
                                   "rerunning")
        states[p.index] = s

    successors = {p.prev: p.index for p in points if p.prev is not None}

    def block_successors(i, why):
        """Fail the ladder points after i that needed its final state; return how many."""
        j, n = successors.get(i), 0
        while j is not None:
            sj = states[j]
            if sj.status == PENDING and sj.action != "resume":
                sj.status, sj.error = FAILED, why
                n += 1
            else:
                break
            j = successors.get(j)
        return n

    for p in points:
        if states[p.index].status == FAILED:
            block_successors(p.index, f"not run: its ladder predecessor {p.name} failed")

    todo = [p.index for p in points if states[p.index].status == PENDING]
    ready = deque(i for i in todo if points[i].prev is None
                  or states[i].action == "resume" or states[points[i].prev].status == DONE)
    n_done_before = sum(states[p.index].status == DONE for p in points)
    write_manifest(sw, points, states)
    write_summary(sw, points, states)
    for p in points:
        if p.note and states[p.index].status == PENDING:
            _log(log_path, f"{p.name}: warning: {p.note}")
            _echo(f"warning: {p.name}: {p.note}", quiet)

    exit_signal = None
    if todo:
        own = pool is None
        if own:   # a ladder runs its points one after the other: one worker per ladder
            lanes = len({_root(points, i) for i in todo})
            pool = LocalPool(min(workers, lanes), sw.threads_per_worker)
        where = pool.kind if not isinstance(pool, LocalPool) else \
            f"local pool of {len(pool.slots)} workers x {sw.threads_per_worker} threads"
        _log(log_path, f"sweep {sw.path or '(mapping)'}: {len(points)} points, {len(todo)} to "
                       f"run, {n_done_before} done before; {where}")
        try:
            exit_signal = _loop(sw, points, states, ready, todo, pool, quiet, log_path,
                                block_successors, successors)
        finally:
            if own:
                pool.close()
            write_manifest(sw, points, states)
            write_summary(sw, points, states)

    n = {k: sum(s.status == k for s in states.values())
         for k in (DONE, FAILED, INTERRUPTED, PENDING, RUNNING)}
    line = (f"sweep: {len(points)} points: {n[DONE]} done ({n_done_before} before), "
            f"{n[FAILED]} failed, {n[INTERRUPTED]} interrupted, {n[PENDING]} pending; "
            f"{os.path.join(sw.output_dir, SUMMARY)}")
    _log(log_path, line)
    if not quiet:
        click.echo(line, err=True)
        for p in points:
            s = states[p.index]
            if s.status == FAILED:
                click.echo(f"  failed: {p.name}: {s.error}", err=True)
    if exit_signal is not None:
        return EXIT_SIGNAL.get(exit_signal, 1)
    return 0 if n[DONE] == len(points) else 1


def _loop(sw, points, states, ready, todo, pool, quiet, log_path, block_successors,
          successors):
    from tqdm import tqdm
    bar = tqdm(total=len(todo), unit="point", dynamic_ncols=True, file=sys.stderr,
               disable=quiet or not sys.stderr.isatty(), desc="sweep")
    running = {}
    forwarded_at = None
    sigs = _Signals()
    with sigs:
        while True:
            if sigs.count == 0:
                submitted = False
                while ready and pool.has_room():
                    i = ready.popleft()
                    p, s = points[i], states[i]
                    mode = _prepare(p, log_path, changed=s.action == "changed")
                    s.action = "retry"   # a further attempt goes by what its file holds
                    if mode == "skip":  # its file was completed after all (a lost result)
                        _finish(sw, points, states, i, {"status": "complete", "wall": 0.0,
                                "steps": 0, "summary": _stored_row(p), "host": s.host},
                                ready, bar, log_path, quiet, False, block_successors,
                                successors)
                        continue
                    s.attempts += 1
                    s.tries_now += 1
                    s.status, s.error = RUNNING, None
                    pool.submit(_spec(sw, p, points, mode, s.attempts))
                    running[i] = time.monotonic()
                    submitted = True
                if submitted:
                    write_manifest(sw, points, states)
            finished = pool.poll(0.25)
            for spec, res in finished:
                i = spec["index"]
                running.pop(i, None)
                _finish(sw, points, states, i, res, ready, bar, log_path, quiet,
                        stopping=sigs.count > 0, block_successors=block_successors,
                        successors=successors)
            if finished:
                write_manifest(sw, points, states)
                write_summary(sw, points, states)
            if sigs.count:
                if forwarded_at is None:
                    name = signal.Signals(sigs.first).name
                    _log(log_path, f"{name}: stopping; {len(running)} running points write "
                                   "their checkpoints")
                    _echo(f"{name}: stopping; waiting for {len(running)} running points to "
                          "write their checkpoints (Ctrl-C again to kill them)", quiet)
                    ready.clear()
                    pool.interrupt()
                    forwarded_at = time.monotonic()
                elif sigs.count >= 2:
                    pool.kill()
                elif time.monotonic() - forwarded_at > 2.0:
                    # a signal that landed before a run installed its handler is repeated
                    pool.interrupt()
                    forwarded_at = time.monotonic()
            if not pool.busy() and (not ready or sigs.count):
                break
    bar.close()
    return sigs.first if sigs.count else None


def _prepare(p, log_path, changed=False):
    """The driver mode of the point's next attempt (new, resume, force) from what its file
    holds now, or skip when it is complete; changed: start over whatever the file holds."""
    state, detail = inspect_file(p)
    if changed and state != "corrupt":
        return "force" if state != "missing" else "new"
    if state == "corrupt":
        os.replace(p.file, p.file + ".corrupt")
        _log(log_path, f"{p.name}: unreadable file ({detail}); kept as "
                       f"{os.path.basename(p.file)}.corrupt, rerunning")
        return "new"
    return {"missing": "new", "resumable": "resume", "complete": "skip"}.get(state, "force")


def _finish(sw, points, states, i, res, ready, bar, log_path, quiet, stopping,
            block_successors, successors):
    p, s = points[i], states[i]
    s.host = res.get("host")
    status = res["status"]
    if status == "complete":
        s.status, s.wall, s.row, s.error = DONE, res["wall"], res["summary"], None
        rate = res["steps"] * p.config.N / max(res["wall"], 1e-9)
        _log(log_path, f"{p.name}: done in {res['wall']:.1f} s on {s.host} ({res['steps']} "
                       f"steps, {rate:.3g} particle-steps/s)")
        bar.update(1)
        j = successors.get(i)
        if j is not None and states[j].status == PENDING and not stopping and j not in ready:
            ready.append(j)
        return
    if status == "not_started":   # the stop reached its worker first
        s.attempts -= 1
        s.tries_now -= 1
        s.status = PENDING
        return
    if status == "interrupted" or (status == "died" and stopping):
        # stopped with its checkpoint written (or killed: the file keeps the last one)
        s.status = INTERRUPTED if os.path.exists(p.file) else PENDING
        _log(log_path, f"{p.name}: {s.status}" + (f" ({res['error']})" if res.get("error")
                                                   else ""))
        return
    s.error = res.get("error") or "failed"
    s.wall = res.get("wall")
    retry = (res.get("kind") == "error" and s.tries_now <= sw.retries and not stopping)
    if retry:
        s.status = PENDING
        _log(log_path, f"{p.name}: failed (attempt {s.tries_now} of {sw.retries + 1}): "
                       f"{s.error}; retrying")
        ready.appendleft(i)
        return
    s.status = FAILED
    _log(log_path, f"{p.name}: failed: {s.error}")
    _echo(f"failed: {p.name}: {s.error}", quiet)
    bar.update(1 + block_successors(i, f"not run: its ladder predecessor {p.name} failed"))


# ----------------------------------------------------------------------------------------------
# Dry run
# ----------------------------------------------------------------------------------------------

def _duration(seconds):
    if not math.isfinite(seconds):
        return "unknown"
    for unit, size in (("days", 86400), ("h", 3600), ("min", 60)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def calibrate(cfg, steps=300, threads=1):
    """(particle clock units per second, particle-steps per second) of cfg's system at
    `threads` numba threads: a warm-up call (compilation or cache load), then `steps` timed
    integration steps from the point's initial state. The clock unit is a step for fixed-step
    schemes and a tick (config.clock_quantum) for the adaptive one, whose steps grow from
    dt_max / 16 and cover many ticks each: the first rate is what a point's clock (its
    n_steps) costs, the second what its steps do."""
    import numba
    from sheargear.model.preparation import prepare_state
    from sheargear.model.simulation import Simulation
    before = numba.get_num_threads()
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    try:
        system = cfg.system()
        sim = Simulation(system, gamma_dot=cfg.gamma_dot, dt=cfg.dt,
                         integrator=cfg.integrator, pos=prepare_state(system, cfg.seed),
                         skin=cfg.skin, pair_kernel=cfg.pair_kernel,
                         tick=cfg.tick if cfg.integrator == "adaptive" else None)
        sim.run(5)
        clock0, steps0 = sim.step_count, sim.steps_taken
        tic = time.perf_counter()
        if sim.adaptive:
            while sim.steps_taken - steps0 < steps:
                sim.run(sim.max_ticks)   # at most dt_max of clock: a step or more per call
        else:
            sim.run(steps)
        wall = max(time.perf_counter() - tic, 1e-9)
        return (cfg.N * (sim.step_count - clock0) / wall,
                cfg.N * (sim.steps_taken - steps0) / wall)
    finally:
        numba.set_num_threads(before)


def dry_run(sw: Sweep, *, force=False, calibration_steps=300, scheduler=None,
            scheduler_file=None, out=None) -> int:
    """Print the points, their files, the planned action, the particle-steps and a wall time
    estimate; write nothing. Returns the exit code a real run would start with (0, or 2 when
    it would refuse a changed config)."""
    echo = out or (lambda m: click.echo(m))
    points = sweep_points(sw)
    manifest = read_manifest(sw.output_dir)
    refusal = None
    try:
        on_disk = plan(sw, points, force, manifest)
    except _config().ConfigError as e:
        refusal = str(e)
        on_disk = plan(sw, points, True, manifest)   # the changed points marked
    keys = sw.axis_keys
    rows, total, to_run = [], 0, 0
    chain_cost = {}
    for p in points:
        if p.config is None:
            action, ps = "invalid", 0
        else:
            state, _ = on_disk[p.index]
            action, ps = ACTION[state], p.config.N * p.config.n_steps
            total += ps
            if action != "skip":
                to_run += ps
                root = _root(points, p.index)
                chain_cost[root] = chain_cost.get(root, 0) + ps
        rows.append([str(p.index)] + [format_value(p.params[k]) for k in keys]
                    + [os.path.basename(p.file), action, f"{ps:.3g}"])
    head = ["#"] + list(keys) + ["file", "action", "particle_steps"]
    widths = [max(len(r[c]) for r in rows + [head]) for c in range(len(head))]
    echo(f"sweep {sw.path or '(mapping)'}: {len(points)} points ({sw.combine}"
         f"{', ladder ' + sw.ladder if sw.ladder else ''}), output in {sw.output_dir}")
    for r in [head] + rows:
        echo("  " + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    for p in points:
        if p.config is None:
            echo(f"invalid: {p.name}: {p.error}")
        elif p.note:
            echo(f"warning: {p.name}: {p.note}")
    n_run = sum(r[-2] not in ("skip", "invalid") for r in rows)
    echo(f"total: {total:.4g} particle-steps; to run: {n_run} points, {to_run:.4g} "
         "particle-steps")
    if scheduler or scheduler_file:
        pool = DaskPool(scheduler, scheduler_file)
        workers = max(1, pool.n_workers())
        pool.close()
        where = f"{workers} dask workers"
    else:
        workers = sw.workers or max(1, available_cores() // sw.threads_per_worker)
        where = f"{workers} local workers"
    first = next((p for p in points if p.config is not None), None)
    if calibration_steps > 0 and first is not None and to_run > 0:
        try:
            rate, step_rate = calibrate(first.config, calibration_steps,
                                        sw.threads_per_worker)
        except Exception as e:  # noqa: BLE001 - no estimate, but the table stands
            echo(f"calibration failed ({type(e).__name__}: {e}); no wall time estimate")
        else:
            wall = max(to_run / (rate * workers), max(chain_cost.values()) / rate)
            echo(f"calibration: {calibration_steps} steps of {first.name} (N = {first.config.N}) "
                 f"at {sw.threads_per_worker} thread(s): {step_rate:.3g} particle-steps/s")
            echo(f"estimated wall time: {_duration(wall)} on {where}")
    if refusal:
        echo(f"error: {refusal}")
        return 2
    return 0
