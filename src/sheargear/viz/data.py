"""what the figures read: summary CSVs, run files' metadata and analysis, legend labels.

Summary CSVs hold one row per run (analysis.summary); run files follow the runs.output layout.
"""

import csv
import math
import os

import numpy as np

from sheargear.analysis.shape_trends import PAPER_ALPHA, finite

__all__ = [
    "TEXT_COLUMNS", "display_label", "format_rate", "is_run_file", "need_columns",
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


def run_meta(path):
    """(config dict, shape C, legend label) of a run file."""
    import yaml

    from sheargear.analysis.summary import shape_label
    from sheargear.runs import output
    attrs = output.read_attrs(path)
    cfg = yaml.safe_load(attrs["config"])
    with output.open_run(path) as f:
        C = float(f["shape"].attrs["C"])
    sh = cfg["shape"]
    row = {"shape": shape_label(sh, cfg["mixture"]), "shape_name": sh["name"],
           "alpha": float(sh.get("alpha", math.nan)), "beta": float(sh.get("beta", math.nan))}
    label = (f"{display_label(row)}, $\\phi$ = {cfg['phi']:g}, "
             f"$\\dot\\gamma$ = {format_rate(float(cfg['gamma_dot']))}")
    return cfg, C, label


def run_analysis(path, notes=None):
    """The analysis of a run file as a dict (names of analysis.analyze_frames): its
    /analysis group if present, else computed now from the snapshots at strain >= transient
    (all snapshots if none is). Adds ``source``: "file" or "computed"."""
    import yaml

    from sheargear.runs import output
    notes = [] if notes is None else notes
    with output.open_run(path) as f:
        if "analysis" in f and "contact_g" in f["analysis"]:
            g = f["analysis"]
            out = {k: g[k][...] for k in g}
            out.update({k: v for k, v in g.attrs.items()})
            out["source"] = "file"
            return out
    from sheargear.analysis.correlations import analyze_frames
    from sheargear.config import load_config
    attrs = output.read_attrs(path)
    cfg = load_config(yaml.safe_load(attrs["config"]))
    pos, strain, _ = output.read_snapshots(path)
    if len(strain) == 0:
        raise ValueError(f"RUN = {str(path)!r}: no /analysis group and no snapshots to compute "
                         "one from (set snapshot_interval)")
    keep = np.nonzero(strain >= cfg.transient - 1e-12)[0]
    if len(keep) == 0:
        notes.append(f"{path}: no snapshot after the transient: using all {len(strain)}")
        keep = np.arange(len(strain))
    frames = [(pos[k], float(strain[k] - np.floor(strain[k] + 0.5))) for k in keep]
    notes.append(f"{path}: no /analysis group: computed from {len(frames)} snapshots "
                 "(`sheargear analyze` stores it)")
    out = analyze_frames(cfg.system(), frames)
    out["source"] = "computed"
    return out
