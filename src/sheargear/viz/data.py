"""what the figures read: summary CSVs, run files' metadata and analysis, legend labels.

Summary CSVs hold one row per run (analysis.summary); run files are read through
sheargear.open (runs/reader.py), given as paths or as the RunFile it returns.
"""

import csv
import math
import os

import numpy as np

from sheargear.analysis.shape_trends import PAPER_ALPHA, finite

__all__ = [
    "TEXT_COLUMNS", "as_run", "display_label", "format_rate", "is_run_file", "need_columns",
    "plain_number", "read_summaries", "run_analysis", "run_meta",
]

# Columns of a summary CSV that are text; every other column is read as a float.
TEXT_COLUMNS = ("shape", "shape_name", "integrator", "output", "notes")


def _number(text):
    if text is None or str(text).strip() == "":
        return math.nan
    if text in ("True", "False"):
        return text == "True"
    try:
        return float(text)
    except ValueError:
        return text


def read_summaries(paths):
    """The rows of summary CSVs, concatenated: text columns as str, the rest as floats
    (NaN where empty; `reliable` as bool). Raises ValueError for a file without `shape`."""
    rows = []
    for path in paths:
        try:
            with open(path, newline="") as fh:
                reader = csv.DictReader(fh)
                if reader.fieldnames is None or "shape" not in reader.fieldnames:
                    raise ValueError(f"SUMMARY = {str(path)!r}: not a summary CSV (no 'shape' "
                                     "column)")
                for r in reader:
                    rows.append({k: (v if k in TEXT_COLUMNS else _number(v))
                                 for k, v in r.items()})
        except UnicodeDecodeError:
            raise ValueError(f"SUMMARY = {str(path)!r}: not a summary CSV (not a text file; "
                             "a summary is the .summary.csv beside a run file)") from None
    return rows


def need_columns(rows, columns, figure):
    """ValueError naming the figure and the column unless every row has each of columns."""
    for c in columns:
        if rows and not all(c in r for r in rows):
            raise ValueError(f"--figure {figure}: the summaries lack the column {c!r}")


def is_run_file(path):
    """Whether path names a run file (.h5, .hdf5) rather than a summary CSV."""
    return os.path.splitext(str(path))[1].lower() in (".h5", ".hdf5")


def plain_number(x):
    """x in the shortest form (%g)."""
    return f"{x:g}"


def display_label(row):
    """A legend label: 'cross, β = 0.5', 'rod, α = 4, D = 1, 1.4', ..."""
    name = row.get("shape_name") or row["shape"].split("(")[0]
    alpha, beta = row.get("alpha"), row.get("beta")
    parts = [name]
    if name == "cross":
        parts.append(f"$\\beta$ = {plain_number(beta)}")
        if finite(alpha) and alpha != PAPER_ALPHA:
            parts.append(f"$\\alpha$ = {plain_number(alpha)}")
    elif name in ("rod", "staple") and finite(alpha):
        parts.append(f"$\\alpha$ = {plain_number(alpha)}")
    elif name == "custom":
        parts = [row["shape"].split("|")[0]]
    if "|D=" in row["shape"]:
        sizes = [s.split(":")[0] for s in row["shape"].split("|D=")[1].split(",")]
        parts.append("$D$ = " + ", ".join(sizes))
    return ", ".join(parts)


def format_rate(g):
    """1e-05 -> $10^{-5}$, 5e-06 -> $5\\times10^{-6}$."""
    e = math.floor(math.log10(g))
    m = g / 10**e
    if abs(m - round(m)) < 1e-9:
        m = round(m)
    return f"$10^{{{e}}}$" if m == 1 else f"${plain_number(m)}\\times10^{{{e}}}$"


def as_run(run):
    """The reader.RunFile of run: a path (sheargear.open), or a RunFile as it is."""
    from sheargear.runs import reader
    return run if isinstance(run, reader.RunFile) else reader.open(run)


def run_meta(run):
    """(config dict, shape C, legend label) of a run file (a path or a RunFile)."""
    from sheargear.analysis.summary import shape_label
    run = as_run(run)
    cfg = run.config_dict
    C = float(run.shape_attrs["C"])
    sh = cfg["shape"]
    row = {"shape": shape_label(sh, cfg["mixture"]), "shape_name": sh["name"],
           "alpha": float(sh.get("alpha", math.nan)), "beta": float(sh.get("beta", math.nan))}
    label = (f"{display_label(row)}, $\\phi$ = {cfg['phi']:g}, "
             f"$\\dot\\gamma$ = {format_rate(float(cfg['gamma_dot']))}")
    return cfg, C, label


def run_analysis(run, notes=None):
    """The analysis of a run file (a path or a RunFile) as a dict (names of
    analysis.analyze_frames): its /analysis group if present, else computed now from the
    snapshots after the transient (RunFile.frames; all snapshots if none is). Adds
    ``source``: "file" or "computed"."""
    run = as_run(run)
    notes = [] if notes is None else notes
    stored = run.analysis
    if "contact_g" in stored:
        return {**stored, "source": "file"}
    from sheargear.analysis.correlations import analyze_frames
    n = len(run.snapshots)
    if n == 0:
        raise ValueError(f"RUN = {run.path!r}: no /analysis group and no snapshots to compute "
                         "one from (set snapshot_interval)")
    frames = run.frames()
    if not frames:
        notes.append(f"{run.path}: no snapshot after the transient: using all {n}")
        frames = run.frames(-np.inf)
    notes.append(f"{run.path}: no /analysis group: computed from {len(frames)} snapshots "
                 "(`sheargear analyze` stores it)")
    out = analyze_frames(run.config.system(), frames)
    out["source"] = "computed"
    return out
