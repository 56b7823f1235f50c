"""one reader of a run file in Python: config, time series, snapshots, summary, boxes.

    >>> import sheargear
    >>> run = sheargear.open("demo.h5")
    >>> run.config.phi, run.summary["pressure"]
    >>> df = run.to_pandas()                       # the time series, indexed by strain
    >>> snaps = run.snapshots                      # pos (M, N, 3), strain, time, box_strain
    >>> box = freud.Box.from_box(run.box(-1))      # the Lees-Edwards box of the last snapshot
    >>> frames = run.frames()                      # [(pos, box_strain)] after the transient
    >>> run.analysis["g_x"]                        # what `sheargear analyze` wrote
    >>> F, z = snaps.force, snaps.z                # with snapshot_fields: [forces] (else None)
    >>> c = run.contacts(-1)                       # with [contacts]: the last one's contact list

The one reader of run files: `sheargear analyze`, plot's run figures and export read
through it (output.py holds the layout and its low-level readers). Everything is read once,
when asked for, and only the committed rows (up to the file's last checkpoint:
output.read_timeseries, output.read_snapshots), so a file being written reads as a
consistent run. Files written before the snapshots stored their time and box strain get
both from the step counter, exactly as the kernels computed them (box.box_strain).
"""

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np
import yaml

from . import fields, metadata, output

__all__ = ["Box", "RunFile", "Snapshots", "open"]


class Box(NamedTuple):
    """A 2D Lees-Edwards box as a triclinic one: side Lx = Ly = L [D] and tilt xy = the box
    strain, so that the image row above sits at +(xy Ly, Ly), the convention of freud's
    Box(Lx=, Ly=, xy=) and of GSD/HOOMD boxes. `freud.Box.from_box(box)` reads it (a 2D box:
    it has no Lz); `Lx, Ly, xy = box` unpacks it."""

    Lx: float
    Ly: float
    xy: float

    dimensions = 2


@dataclass(frozen=True)
class Snapshots:
    """The committed snapshots of a run.

    pos: (M, N, 3) [D, D, rad] x, y in [0, L), theta in [-pi, pi); strain: (M,) total strain
    gamma (0 in a relaxation); time: (M,) [t0]; step: (M,) int64 the run's clock (integration
    steps, or ticks of the adaptive scheme); box_strain: (M,) gamma mod 1 in [-1/2, 1/2), the
    tilt of the Lees-Edwards box; L: [D] box side, so that box_strain L is the offset [D].
    With snapshot_fields "forces" (else None): force (M, N, 2) [k_e/D], torque (M, N) [k_e]
    and z (M, N) int32 contact numbers at each snapshot (fields.py).
    """

    pos: np.ndarray
    strain: np.ndarray
    time: np.ndarray
    step: np.ndarray
    box_strain: np.ndarray
    L: float
    force: np.ndarray | None = None
    torque: np.ndarray | None = None
    z: np.ndarray | None = None

    def __len__(self):
        return len(self.step)

    @property
    def box_offset(self):
        """(M,) [D] the Lees-Edwards offset of the image row above, box_strain L."""
        return self.box_strain * self.L


class RunFile:
    """A run file read through output.py's readers (make it with `open`).

    Attributes: path; attrs (the root attributes); config (the run's RunConfig, every
    default resolved); config_dict (the config as stored, a dict); shape_attrs (the /shape
    group's attributes: name, params, area, inertia, C, ...); L [D]; D (N,) [D] widths; arms
    (n_arms, 4) [D] the shape's spines at width 1; status ("running", "interrupted",
    "complete", "failed").
    """

    def __init__(self, path):
        self.path = str(path)
        output.check_run_file(self.path)
        self.attrs = output.read_attrs(self.path)
        with output.open_run(self.path) as f:
            self.D = f["particles/D"][...]
            self.arms = f["shape/arms"][...]
        self.L = float(self.attrs["L"])

    def __repr__(self):
        return (f"<sheargear run {self.path!r}: {self.status}, N = {len(self.D)}, "
                f"{len(self.snapshots)} snapshots>")

    @property
    def status(self):
        return str(self.attrs.get("status", ""))

    @cached_property
    def config(self):
        from sheargear.config import load_config
        return load_config(yaml.safe_load(self.attrs["config"]))

    @cached_property
    def config_dict(self):
        """The run's config as the file stores it (its root attribute config, a YAML
        mapping), as a dict: RunConfig.to_dict, every key explicit."""
        return yaml.safe_load(self.attrs["config"])

    @cached_property
    def shape_attrs(self):
        """The /shape group's attributes: name, params (YAML), area [D^2], inertia,
        delta_inertia, C = delta_inertia / inertia, c2, s2, area_env, convexity, radius [D]."""
        with output.open_run(self.path) as f:
            return {k: _scalar(v) for k, v in f["shape"].attrs.items()}

    @cached_property
    def _strain_per_step(self):
        """gamma_dot times the clock's step [t0] (the kernels' strain per step)."""
        cfg = self.config
        return cfg.gamma_dot * cfg.tick

    @cached_property
    def _series(self):
        """The committed time series as a dict of (n_samples,) arrays, with time [t0]."""
        ts = output.read_timeseries(self.path)
        if "time" not in ts:
            ts["time"] = ts["step"].astype(np.float64) * self.config.tick
        return ts

    @property
    def series(self):
        """The committed time series as a dict of (n_samples,) NumPy arrays, one per
        /timeseries dataset, with time [t0] (the form plots and summaries read)."""
        return dict(self._series)

    @property
    def timeseries(self):
        """The time series: an xarray Dataset over the run's clock (strain, or time for a
        relaxation) with step and time (strain) as coordinates when xarray is installed,
        else a dict of (n_samples,) arrays. Units in each variable's "units" attribute."""
        try:
            import xarray as xr
        except ImportError:
            return dict(self._series)
        clock = self.config.clock
        ts = self._series
        coords = {k: ((clock,), ts[k]) for k in ("strain", "time", "step")}
        data = {k: ((clock,), v) for k, v in ts.items() if k not in coords}
        ds = xr.Dataset(data, coords=coords)
        for k in ds.variables:
            if k in output.UNITS:
                ds[k].attrs["units"] = output.UNITS[k]
        ds["time"].attrs["units"] = "t0"
        return ds

    def to_pandas(self):
        """The time series as a pandas DataFrame indexed by the run's clock (strain, or time
        for a relaxation)."""
        import pandas as pd
        ts = self._series
        clock = self.config.clock
        return pd.DataFrame({k: v for k, v in ts.items() if k != clock},
                            index=pd.Index(ts[clock], name=clock))

    @cached_property
    def snapshots(self):
        """The committed Snapshots."""
        pos, strain, step = output.read_snapshots(self.path)
        n = len(step)
        extra = output.read_snapshot_clock(self.path, n)
        if extra is None:
            time = step.astype(np.float64) * self.config.tick
            box_strain = metadata.box_strain_at(step, self._strain_per_step)
        else:
            time, box_strain = extra
        with output.open_run(self.path) as f:
            extra = fields.read(f, n)
        return Snapshots(np.asarray(pos), np.asarray(strain, dtype=np.float64), time,
                         np.asarray(step), box_strain, self.L, **extra)

    @property
    def fields(self):
        """The snapshot_fields the file stores: a tuple of "forces", "contacts"."""
        with output.open_run(self.path) as f:
            return fields.stored(f)

    def contacts(self, frame=-1):
        """The contact list of snapshot `frame` (Python indexing) as a probe.Contacts
        (point relative to particle i's centre, force on i); None for a file without
        snapshot_fields "contacts"."""
        n = len(self.snapshots)
        k = frame + n if frame < 0 else frame
        with output.open_run(self.path) as f:
            return fields.read_contacts(f, k, n)

    def frames(self, transient=None):
        """[(pos (N, 3) [D, D, rad], box_strain)] of the snapshots at strain >= transient
        (to 1e-12, so that a snapshot at the transient counts; default: the run's transient;
        every snapshot of a relaxation, whose strain is 0),
        the frames that analysis.correlations.analyze_frames takes. Their box strain is the
        stored strain mod 1 in [-1/2, 1/2); snapshots.box_strain, from the step counter as
        the kernels compute it, agrees with it to the rounding of the strain."""
        s = self.snapshots
        t = self.config.transient if transient is None else transient
        if self.config.gamma_dot == 0:
            t = -np.inf   # a relaxation has no strain: every snapshot counts
        keep = s.strain >= t - 1e-12
        return [(s.pos[k], float(s.strain[k] - np.floor(s.strain[k] + 0.5)))
                for k in np.nonzero(keep)[0]]

    def box(self, frame=-1):
        """The Box (Lx, Ly, xy) of snapshot `frame` (Python indexing)."""
        return Box(self.L, self.L, float(self.snapshots.box_strain[frame]))

    @property
    def origin(self):
        """Where the run's step-0 state came from, for a run started from another run's state
        (`sheargear run --from`; root attributes from.*): path, frame ("checkpoint" or a
        snapshot index), step, strain, box_strain and phi there, sheargear_version that wrote
        it. None for a run started from a placement."""
        out = {k.removeprefix("from."): _scalar(v) for k, v in self.attrs.items()
               if k.startswith("from.")}
        return out or None

    @property
    def last_state(self):
        """(pos (N, 3) [D, D, rad], step) of the last checkpoint, exactly: the state the run
        ended or stopped at, and its clock tick; None before its first checkpoint. Raises
        output.CorruptCheckpoint when the checkpoint cannot be read."""
        ck = output.read_checkpoint(self.path)
        return None if ck is None else (ck["pos"], int(ck["step"]))

    @property
    def summary(self):
        """The steady-state summary (/summary's values as Python scalars; empty until the
        run is complete)."""
        with output.open_run(self.path) as f:
            return {k: _scalar(v) for k, v in f["summary"].attrs.items()}

    @property
    def analysis(self):
        """What `sheargear analyze` wrote (runs/analyze.py): the /analysis group's datasets
        as arrays and its attributes (n_frames, transient, the scalar features, units: the
        scalars' units as YAML) as Python scalars, in one dict of analyze_frames' names;
        empty when the file has no analysis. Each array's unit: analyze.analysis_units."""
        with output.open_run(self.path) as f:
            if "analysis" not in f:
                return {}
            g = f["analysis"]
            out = {k: g[k][...] for k in g}
            out.update({k: _scalar(v) for k, v in g.attrs.items()})
            return out


def _scalar(value):
    """An HDF5 attribute's value, NumPy scalars as Python ones."""
    return value.item() if isinstance(value, np.generic) else value


def open(path):
    """The run file at path as a RunFile. Raises output.NotARun (a ValueError) with one line
    when path is not a sheargear run file."""
    return RunFile(path)
