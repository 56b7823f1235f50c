"""the sweep file: its keys, the values of each axis, a point's name, checked once into a Sweep."""

from __future__ import annotations

import difflib
import json
import math
import numbers
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

from sheargear.config import TOP_KEYS, ConfigError, parse_set_option, read_yaml

__all__ = [
    "SWEEP_KEYS",
    "Point",
    "Sweep",
    "axis_values",
    "format_value",
    "load_sweep",
    "point_name",
    "top_key",
]

SWEEP_KEYS = ("base", "axes", "combine", "ladder", "output_dir", "workers",
              "threads_per_worker", "retries")
COMBINE = ("grid", "zip")
DEFAULT_RETRIES = 1
DEFAULT_THREADS = 1
# A range is rounded to this many significant digits, and file names write numbers with it.
DIGITS = 12
# Keys a ladder must keep fixed: a handed-on state belongs to these particles, and a seed
# only chooses a random placement, which a handed-on state replaces.
LADDER_FIXED = ("N", "shape", "mixture", "seed")
# Keys the sweep sets itself on every point.
SWEEP_SET = ("output", "threads")
MAX_POINTS_PER_AXIS = 100_000
RANGE_HELP = ("must be a non-empty list, {start, stop, num} (linspace), {start, stop, step} "
              "or {geom: [start, stop, num]} (geomspace)")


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


# ----------------------------------------------------------------------------------------------
# Names
# ----------------------------------------------------------------------------------------------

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


def top_key(dotted) -> str | None:
    """The run config key a dotted key starts with ('shape' of 'shape.beta', 'mixture' of
    'mixture[1].D'), or None when it is not a key --set accepts."""
    if not isinstance(dotted, str) or "=" in dotted or dotted != dotted.strip():
        return None
    try:
        parse_set_option(f"{dotted}=")
    except ConfigError:
        return None
    return re.split(r"[.\[]", dotted, maxsplit=1)[0]


# ----------------------------------------------------------------------------------------------
# Axis values
# ----------------------------------------------------------------------------------------------

def _round(x: float):
    return float(format(float(x), f".{DIGITS}g"))


def _number(key, value, what):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ConfigError(key, value, f"must be {what}")
    return value


def _count(key, value):
    if (isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1
            or value > MAX_POINTS_PER_AXIS):
        raise ConfigError(key, value, f"must be an integer in [1, {MAX_POINTS_PER_AXIS}]")
    return int(value)


def _integral(*values):
    return all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in values)


def _geom(where, g):
    import numpy as np
    if not isinstance(g, (list, tuple)) or len(g) != 3:
        raise ConfigError(where, g, "must be [start, stop, num]")
    what = "[start, stop, num] with start, stop non-zero and of one sign"
    start, stop = _number(where, g[0], what), _number(where, g[1], what)
    if start == 0 or stop == 0 or (start > 0) != (stop > 0):
        raise ConfigError(where, g, "must have start and stop non-zero and of one sign")
    num = _count(where, g[2])
    return tuple(_round(v) for v in np.geomspace(start, stop, num))


def _linspace(where, spec):
    import numpy as np
    start = _number(f"{where}.start", spec["start"], "a finite number")
    stop = _number(f"{where}.stop", spec["stop"], "a finite number")
    num = _count(f"{where}.num", spec["num"])
    values = [_round(v) for v in np.linspace(start, stop, num)]
    if _integral(start, stop) and all(v.is_integer() for v in values):
        values = [int(v) for v in values]
    return tuple(values)


def _steps(where, spec):
    start = _number(f"{where}.start", spec["start"], "a finite number")
    stop = _number(f"{where}.stop", spec["stop"], "a finite number")
    step = _number(f"{where}.step", spec["step"], "a finite non-zero number")
    if step == 0 or (stop - start) * step < 0:
        raise ConfigError(f"{where}.step", step, f"must be non-zero and lead from {start} to "
                                                 f"{stop}")
    n = math.floor((stop - start) / step + 1e-9) + 1
    _count(where, n)
    if _integral(start, stop, step):
        return tuple(int(start + i * step) for i in range(n))
    return tuple(_round(start + i * step) for i in range(n))


def axis_values(key: str, spec) -> tuple:
    """The values of one axis from its spec (see the package docstring)."""
    where = f"axes.{key}"
    if isinstance(spec, (list, tuple)):
        if not spec:
            raise ConfigError(where, spec, RANGE_HELP)
        return tuple(spec)
    if not isinstance(spec, Mapping):
        raise ConfigError(where, spec, RANGE_HELP)
    keys = set(spec)
    if keys == {"geom"}:
        return _geom(f"{where}.geom", spec["geom"])
    if keys == {"start", "stop", "num"}:
        return _linspace(where, spec)
    if keys == {"start", "stop", "step"}:
        return _steps(where, spec)
    raise ConfigError(where, dict(spec), RANGE_HELP)


# ----------------------------------------------------------------------------------------------
# The sweep file
# ----------------------------------------------------------------------------------------------

def _closest(word, allowed):
    close = difflib.get_close_matches(str(word), list(allowed), n=1, cutoff=0.6)
    return f"did you mean {close[0]!r}?" if close else "allowed: " + ", ".join(allowed)


def _positive_int(key, value, allow_zero=False):
    low = 0 if allow_zero else 1
    if (isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low):
        raise ConfigError(key, value, f"must be an integer >= {low}")
    return int(value)


def _read_top(source):
    """(raw mapping, directory a base file is relative to, sweep file path or None)."""
    if isinstance(source, (str, Path)):
        path = Path(source)
        raw, here, sweep_path = read_yaml(path), path.resolve().parent, str(path.resolve())
    else:
        raw, here, sweep_path = source, Path.cwd(), None
    if not isinstance(raw, Mapping):
        raise ConfigError("<top level>", raw, "a sweep file must be a mapping with keys "
                                              + ", ".join(SWEEP_KEYS))
    for k in raw:
        if k not in SWEEP_KEYS:
            raise ConfigError(k, raw[k], f"is not a key of a sweep file; "
                                         f"{_closest(k, SWEEP_KEYS)}")
    return raw, here, sweep_path


def _read_base(raw, here):
    """(base mapping, its file or None)."""
    if "base" not in raw:
        raise ConfigError("base", None, "is required: a run config file or an inline mapping")
    base, base_file = raw["base"], None
    if isinstance(base, str):
        base_path = Path(base)
        if not base_path.is_absolute():
            base_path = here / base_path
        base_file = str(base_path)
        base = read_yaml(base_path)
    if not isinstance(base, Mapping):
        raise ConfigError("base", base, "must be a run config mapping or the path of a run "
                                        "config file")
    return base, base_file


def _read_axes(raw):
    """((key, values), ...) in file order, each key a run config key the sweep does not set."""
    axes_raw = raw.get("axes")
    if not isinstance(axes_raw, Mapping) or not axes_raw:
        raise ConfigError("axes", axes_raw, "is required: a mapping from config key to values, "
                                            "e.g. {phi: [0.70, 0.72]}")
    axes = []
    for key, spec in axes_raw.items():
        top = top_key(key)
        if top is None:
            raise ConfigError(f"axes.{key}", spec, "must be a dotted config key such as phi or "
                                                   "shape.beta")
        if top not in TOP_KEYS:
            raise ConfigError(f"axes.{key}", spec, f"is not a run config key; "
                                                   f"{_closest(top, TOP_KEYS)}")
        if top in SWEEP_SET:
            raise ConfigError(f"axes.{key}", spec, "is set by the sweep itself (output from "
                                                   "the point's name, threads from "
                                                   "threads_per_worker)")
        values = axis_values(key, spec)
        names = [format_value(v) for v in values]
        dup = [n for n in names if names.count(n) > 1]
        if dup:
            raise ConfigError(f"axes.{key}", list(values), f"has the value {dup[0]} twice (to "
                                                           f"{DIGITS} significant digits)")
        axes.append((key, values))
    return tuple(axes)


def _read_combine(raw, axes):
    combine = raw.get("combine", "grid")
    if combine not in COMBINE:
        raise ConfigError("combine", combine, "must be grid or zip")
    if combine == "zip":
        lengths = {k: len(v) for k, v in axes}
        if len(set(lengths.values())) > 1:
            raise ConfigError("combine", combine, "zip needs axes of equal length; got " +
                              ", ".join(f"{k}: {n}" for k, n in lengths.items()))
    return combine


def _read_ladder(raw, axes, combine):
    """The ladder axis or None; refused when the keys it moves must stay fixed."""
    ladder = raw.get("ladder")
    if ladder is None:
        return None
    keys = [k for k, _ in axes]
    if ladder not in keys:
        raise ConfigError("ladder", ladder, f"must be one of the axes ({', '.join(keys)})")
    for k in keys if combine == "zip" else [ladder]:
        top = top_key(k)
        if top in LADDER_FIXED:
            why = ("a handed-on state does not use the seed" if top == "seed" else
                   "a ladder hands positions on, which needs the same particles")
            raise ConfigError("ladder", ladder, f"would change {k} along the ladder; {why}")
    return ladder


def _read_running(raw, sweep_path, output_dir, workers, threads_per_worker, retries):
    """output_dir, workers, threads_per_worker, retries: the argument if given, else the
    file's key, else the default."""
    out = output_dir if output_dir is not None else raw.get("output_dir")
    if out is None:
        out = Path(sweep_path).stem if sweep_path else "sweep"
    if not isinstance(out, (str, Path)) or not str(out).strip():
        raise ConfigError("output_dir", out, "must be a non-empty directory path")
    workers = workers if workers is not None else raw.get("workers")
    if workers is not None:
        workers = _positive_int("workers", workers)
    threads = threads_per_worker if threads_per_worker is not None else \
        raw.get("threads_per_worker", DEFAULT_THREADS)
    retries = retries if retries is not None else raw.get("retries", DEFAULT_RETRIES)
    return {"output_dir": os.path.abspath(str(out)), "workers": workers,
            "threads_per_worker": _positive_int("threads_per_worker", threads),
            "retries": _positive_int("retries", retries, allow_zero=True)}


def load_sweep(source, *, output_dir=None, workers=None, threads_per_worker=None,
               retries=None) -> Sweep:
    """Read and check a sweep file (path) or mapping; keyword arguments override its keys.

    Raises config.ConfigError naming the key (``axes.phi``, ``ladder``, ``base.N`` ...).
    """
    raw, here, sweep_path = _read_top(source)
    base, base_file = _read_base(raw, here)
    axes = _read_axes(raw)
    combine = _read_combine(raw, axes)
    ladder = _read_ladder(raw, axes, combine)
    running = _read_running(raw, sweep_path, output_dir, workers, threads_per_worker, retries)
    return Sweep(base=MappingProxyType(dict(base)), axes=axes, combine=combine, ladder=ladder,
                 path=sweep_path, base_file=base_file, **running)
