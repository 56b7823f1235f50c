"""after-the-run work on files: snapshot analysis into a run's HDF5, jamming across summaries.

`analyze_run(path)` reads the steady-state snapshots of a complete (or interrupted) run
through the reader (reader.RunFile.frames), computes Secs. 5.3-5.4 with
`analysis.analyze_frames`, writes every array into the file's /analysis group (replacing an
earlier one) and adds the scalar features to the run's summary, both in /summary and in the
CSV beside the file, as columns prefixed "analysis_".
"""

import csv
import os
import re

import numpy as np
import yaml

from sheargear.analysis.correlations import analyze_frames
from sheargear.config import ConfigError

from . import output, reader

# Units of what analyze_frames returns, by name (first match; a pattern names its group)
_ANALYSIS_UNITS = (
    (r"r|g_[xy]_peak_r|g_[xy]_onset|G\d+_[xy]_decay", "D"),
    (r"theta_ref|theta\d+", "rad"),
    (r"contact_x", "D_ij (contact distances over (D_i + D_j)/2)"),
    (r"contact_g|contact_g_contacts", "1/D_ij^2"),
    (r"excluded_area", "D_ij^2"),
)


def analysis_units(name):
    """The units of an /analysis dataset or attribute (analyze_frames' names); "1" for the
    dimensionless ones (g, G_m, S_m, counts, fractions)."""
    for pattern, units in _ANALYSIS_UNITS:
        if re.fullmatch(pattern, name):
            return units
    return "1"


def analyze_run(path, transient=None, **kw):
    """Analyse the run file at path in place; returns the analyze_frames dict.

    Holds the file's lock (output.lock) from the first read to the last write: ConfigError
    while a run writes the file, output.NotARun for a file that is not a run. The write creates groups, which HDF5's SWMR mode forbids, so
    it runs outside it: killed then, the file keeps HDF5's 'open for writing' flag, which
    readers see through and the next writer clears (output.open_run, clear_stale_flags)."""
    from sheargear.runs.lock import Busy, describe

    from .driver import summary_path
    output.check_run_file(path)   # before the lock: no lock file beside a file that is no run
    try:
        held = output.lock(path).acquire()
    except Busy as e:
        raise ConfigError("RUN", str(path), f"is being written by another sheargear process "
                          f"({describe(e.owner)}); analyse it when that is done") from None
    except OSError as e:
        raise ConfigError("RUN", str(path), f"its lock file {output.lock_path(path)} cannot be "
                          f"created ({e.strerror})") from None
    try:
        return _analyze_locked(path, transient, summary_path(path), **kw)
    finally:
        held.release()


def _analyze_locked(path, transient, csv_path, **kw):
    try:
        run = reader.open(path)
        cfg, frames = run.config, run.frames(transient)
    except (OSError, KeyError, ValueError) as e:
        raise ConfigError("RUN", str(path), f"not a readable sheargear run file ({e})") from None
    if not frames:
        raise ConfigError("RUN", str(path), "holds no snapshots after the transient; run with "
                          "snapshot_interval set, or pass a smaller --transient")
    res = analyze_frames(cfg.system(), frames, **kw)
    scalars = {f"analysis_{k}": float(v) for k, v in res.items() if np.ndim(v) == 0}
    scalars["analysis_n_frames"] = float(len(frames))
    need = sum(np.asarray(v).nbytes for v in res.values())
    try:
        with output.transaction(path, need, "the analysis", swmr=False) as f:
            if "analysis" in f:
                del f["analysis"]
            g = f.create_group("analysis")
            g.attrs["n_frames"] = len(frames)
            g.attrs["transient"] = cfg.transient if transient is None else transient
            scalar_units = {}
            for k, v in res.items():
                if np.ndim(v) == 0:
                    g.attrs[k] = v
                    scalar_units[k] = analysis_units(k)
                else:
                    g.create_dataset(k, data=np.asarray(v)).attrs["units"] = analysis_units(k)
            scalar_units.update(n_frames="1", transient=cfg.clock if cfg.gamma_dot > 0
                                else "t0 (time of a relaxation)")
            g.attrs["units"] = yaml.safe_dump(scalar_units, default_flow_style=True).strip()
            for k, v in scalars.items():
                f["summary"].attrs[k] = v
    except (output.WriteFailed, OSError) as e:
        raise ConfigError("RUN", str(path), f"cannot write its analysis ({e})") from None
    if os.path.exists(csv_path):
        with open(csv_path, newline="") as fh:
            rows = list(csv.DictReader(fh))
        for r in rows:
            r.update({k: repr(v) for k, v in scalars.items()})
        from sheargear.analysis.summary import write_csv
        write_csv(rows, csv_path)
    return res
