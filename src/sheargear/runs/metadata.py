"""what a run file says about itself beyond its data: its config (as given, and flattened
into root attributes config.<key>), the value of every setting the run used (defaults
resolved as the engine resolves them), the clock (time and box strain of each row from its
step), where the file came from, and the clock as HDF5 dimension scales that netCDF readers
(xarray's h5netcdf engine) read as coordinates.

Conventions followed: CF's "units", "long_name" and "coordinates" attributes; netCDF-4's
dimension scales (one per axis: the run's clock along the rows, the particle index and the
coordinate name along the snapshots' other axes); H5MD's provenance in spirit (program
versions, host, dates, command line) as root attributes "provenance.*".
"""

import sys

import h5py
import numpy as np
import yaml

from sheargear._version import __version__

# what the clock counter `step` counts, stored with it
STEP_MEANING = ("the run's integer clock: integration steps of dt (heun, euler), or ticks of "
                "the root attribute tick [t0] (adaptive and rkc, whose steps are whole numbers "
                "of ticks)")
# per-snapshot datasets beside pos, and the clock datasets of the time series, that a file
# created by an older sheargear lacks (its rows are then derived from step: reader.py)
SNAPSHOT_CLOCK = ("time", "box_strain", "box_offset")
# provenance.ended: the date of the last checkpoint (the run's end once it is complete)
ENDED_DTYPE = "S32"


def resolved_settings(config, system):
    """The value the engine uses for each setting whose config value is a default (null):
    skin [D] (Simulation: DEFAULT_SKIN, at most 0.999 (L/2 - 2 R_max)), pair_kernel (the
    kernel the engine picks: "branched", or "unbranched" for large N), tol [D] and
    error_norm (adaptive and rkc only; "not used (...)" otherwise), rkc_damping (rkc only:
    layout.RKC_DAMPING by default), stability (adaptive only: layout.DEFAULT_STABILITY by
    default), snapshot_interval ("none" when
    the run takes no snapshots), and defaults_resolved, the keys whose value was a default."""
    from sheargear.kernels import layout
    from sheargear.kernels.contacts import pair_kind
    free = 0.5 * system.L - 2.0 * system.R_max
    kind = pair_kind(system.body, system.n_arms, config.pair_kernel or "auto")
    out = {"skin": float(min(layout.DEFAULT_SKIN if config.skin is None else config.skin,
                             0.999 * free)),
           "pair_kernel": "unbranched" if kind == layout.KIND_LARGE else "branched"}
    if config.integrator in layout.TICKED:
        out["tol"] = float(layout.DEFAULT_TOL if config.tol is None else config.tol)
        out["error_norm"] = config.error_norm or layout.DEFAULT_NORM
    else:
        out["tol"] = out["error_norm"] = f"not used (integrator: {config.integrator})"
    out["rkc_damping"] = (float(layout.RKC_DAMPING if config.rkc_damping is None
                                else config.rkc_damping) if config.integrator == "rkc"
                          else f"not used (integrator: {config.integrator})")
    out["stability"] = ((config.stability or layout.DEFAULT_STABILITY)
                        if config.integrator == "adaptive"
                        else f"not used (integrator: {config.integrator})")
    if config.snapshot_interval is None:
        out["snapshot_interval"] = "none (no snapshots)"
    defaults = [k for k in ("skin", "pair_kernel", "tol", "error_norm", "rkc_damping",
                          "stability")
                if getattr(config, k) is None and not str(out[k]).startswith("not used")]
    out["defaults_resolved"] = ", ".join(defaults) or "none"
    return out


def clock_attrs(config):
    """Root attributes that turn the clock counter into time and box strain: tick [t0] (the
    time of one step, or of one tick of the adaptive scheme), strain_per_tick (gamma_dot
    tick, what the kernels multiply the counter by: box.box_strain) and clock."""
    if config is None:
        return {}
    return {"tick": float(config.tick), "strain_per_tick": config.gamma_dot * config.tick,
            "clock": config.clock, "step_meaning": STEP_MEANING}


def run_config(config_dict):
    """The RunConfig of a config dict (RunConfig.to_dict), or None for a partial one."""
    from sheargear.config import ConfigError, load_config
    try:
        return load_config(config_dict)
    except (ConfigError, TypeError, ValueError):
        return None


def config_attrs(f, config_dict, system, n_steps):
    """The root attributes that describe the run's config: config (YAML), config.<key>
    (flattened and resolved), n_steps (planned) and the clock's (clock_attrs)."""
    config = run_config(config_dict)
    f.attrs["config"] = yaml.safe_dump(config_dict, sort_keys=False)
    flat = {}
    _flat("config", config_dict, flat)
    settings = resolved_settings(config, system) if config is not None else {}
    for k, v in settings.items():
        flat[f"config.{k}"] = v
    for k, v in flat.items():
        f.attrs[k] = "none" if v == "null" else v
    f.attrs["n_steps"] = int(n_steps)
    for k, v in clock_attrs(config).items():
        f.attrs[k] = v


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


def provenance():
    """What made the file: versions of sheargear, Python, numba, numpy, h5py and HDF5, the
    host, the start date (UTC, ISO 8601) and the command line. (provenance.ended, the date of
    the last checkpoint, is written by every commit.)"""
    import datetime
    import platform
    import shlex
    from importlib import metadata

    def version(name):
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            return "not installed"
    return {"sheargear_version": __version__, "python_version": platform.python_version(),
            "numba_version": version("numba"), "numpy_version": np.__version__,
            "h5py_version": h5py.__version__, "hdf5_version": h5py.version.hdf5_version,
            "host": platform.node(),
            "started": datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec="seconds"),
            "command": shlex.join(sys.argv)}


def attach_clock(ts, sn, clock):
    """The clock datasets as HDF5 dimension scales (what netCDF readers such as xarray's
    h5netcdf engine read as coordinates): the run's clock (strain, or time for a relaxation)
    along the rows of every time series and snapshot dataset, the particle index and the
    coordinate name along pos's other axes; the other clock datasets (step, time or strain,
    box strain and offset) are named as auxiliary coordinates in each dataset's
    "coordinates" attribute (the CF convention)."""
    aux = {"timeseries": [k for k in ("strain", "time", "step") if k != clock],
           "snapshots": [k for k in ("strain", "time", "step", "box_strain", "box_offset")
                         if k != clock]}
    for group in (ts, sn):
        scale = group[clock]
        scale.make_scale(clock)
        names = aux[group.name.strip("/")]
        for name, ds in group.items():
            if name == clock or name in ("particle", "coordinate"):
                continue
            ds.dims[0].attach_scale(scale)
            if name not in names:
                ds.attrs["coordinates"] = " ".join(names)
    sn["particle"].make_scale("particle")
    sn["coordinate"].make_scale("coordinate")
    sn["pos"].dims[1].attach_scale(sn["particle"])
    sn["pos"].dims[2].attach_scale(sn["coordinate"])


def now():
    """The date now, UTC, ISO 8601 to the second."""
    import datetime
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def box_strain_at(step, strain_per_tick):
    """Box strain gamma mod 1 in [-1/2, 1/2) at integer clock values step (M,), as the
    kernels compute it (box.box_strain: from the counter, never a running sum)."""
    g = np.asarray(step, dtype=np.int64).astype(np.float64) * float(strain_per_tick)
    return g - np.floor(g + 0.5)


def clock_rows(f, sample_steps, snapshot_steps):
    """([(dataset, values)] of the time series, [(dataset, values)] of the snapshots): the
    clock datasets that a commit appends, time [t0] of the samples, time, box strain and
    offset [D] of the snapshots, from their steps and the root attributes tick and
    strain_per_tick (a file from an older sheargear has none of these datasets)."""
    tick = float(f.attrs.get("tick", np.nan))
    spt = float(f.attrs.get("strain_per_tick", np.nan))
    ts, sn = f["timeseries"], f["snapshots"]
    series, snaps = [], []
    if "time" in ts:
        series.append((ts["time"], np.asarray(sample_steps, dtype=np.int64) * tick))
    if all(name in sn for name in SNAPSHOT_CLOCK):
        steps = np.asarray(snapshot_steps, dtype=np.int64)
        box = box_strain_at(steps, spt)
        values = {"time": steps * tick, "box_strain": box,
                  "box_offset": box * float(f.attrs["L"])}
        snaps = [(sn[name], values[name]) for name in SNAPSHOT_CLOCK]
    return series, snaps
