"""the paper's estimate of phi_J per shape from a table of run summaries (Sec. 5.1).

Marschall & Teitel bracket the shear-driven jamming packing fraction phi_J by

* a lower bound phi_1: below phi_J the rheology is Newtonian, p ~ gamma_dot, so p/gamma_dot is
  independent of gamma_dot; phi_1 is "the largest packing phi at which the values of
  p/gamma_dot_1 ~ p/gamma_dot_2" for the two smallest strain rates gamma_dot_1 < gamma_dot_2;
* an upper bound phi_2: jamming of these particles is hypostatic, Z_J < Z_iso = 2 d_f = 6, so the
  phi at which the contact number Z reaches Z_iso lies above phi_J;

and take phi_J ~ (phi_1 + phi_2)/2 with the bracket [phi_1, phi_2] as its error bar (Fig. 5).

Input is a summary table, one row per run, as a list of dicts or a CSV path, with the columns
``shape, phi, gamma_dot, p_over_gamma_dot, p_over_gamma_dot_err, Z, Z_err``. Missing data (one
rate only, no phi common to both rates, no crossing of Z_iso) gives NaN with a note, never an
exception; only a malformed table (missing column, non-numeric value) raises.
"""

from __future__ import annotations

import csv
import math
import os
from collections import defaultdict
from dataclasses import astuple, dataclass, fields

import numpy as np

REQUIRED_COLUMNS = ("shape", "phi", "gamma_dot", "p_over_gamma_dot", "p_over_gamma_dot_err", "Z", "Z_err")
NUMERIC_COLUMNS = REQUIRED_COLUMNS[1:]

# Isostatic contact number of frictionless 2D particles without rotational symmetry:
# Z_iso = 2 d_f with d_f = 3 degrees of freedom (two translations, one rotation).
Z_ISO = 6.0


@dataclass(frozen=True)
class JammingEstimate:
    """phi_J of one shape, bracketed by phi_1 (p/gamma_dot) and phi_2 (Z = Z_iso).

    Attributes
    ----------
    shape : str
        Shape label as in the summary table.
    gamma_dot_1, gamma_dot_2 : float [1/t_0]
        The two smallest strain rates in the table for this shape (NaN if absent).
    phi_1 : float
        Largest phi at which p/gamma_dot agrees at the two rates (lower bound on phi_J).
    phi_2 : float
        phi at which Z = z_iso at gamma_dot_1, linearly interpolated (upper bound on phi_J).
    phi_J : float
        (phi_1 + phi_2) / 2.
    phi_J_err : float
        Half-width of the bracket, |phi_2 - phi_1| / 2: phi_J +- phi_J_err spans [phi_1, phi_2].
    note : str
        Why a value is NaN, or what was unusual about the data; empty if nothing.
    """

    shape: str
    gamma_dot_1: float
    gamma_dot_2: float
    phi_1: float
    phi_2: float
    phi_J: float
    phi_J_err: float
    note: str = ""


def round_key(x: float) -> float:
    """Equality key for phi and gamma_dot: the same state point written twice (0.6 vs
    0.6000000000000001 from a linspace, '1e-06' vs 1e-6) must match; 10 significant digits."""
    return float(f"{x:.10g}")


def _to_float(value, column: str, index: int) -> float:
    if value is None or (isinstance(value, str) and value.strip() == ""):
        return math.nan  # an empty cell is missing data, not a malformed table
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"row {index}: column {column!r} has non-numeric value {value!r}") from None


def load_rows(source) -> list[dict]:
    """Normalise a summary table once, at the boundary.

    Parameters
    ----------
    source : str, os.PathLike or iterable of mappings
        A CSV file with a header row, or rows as dicts. Extra columns are ignored.

    Returns
    -------
    list of dict
        One dict per row with ``shape`` a str and the numeric columns as floats (NaN if empty).
    """
    if isinstance(source, (str, os.PathLike)):
        try:
            with open(source, newline="") as f:
                raw = list(csv.DictReader(f))
        except UnicodeDecodeError:
            raise ValueError(f"SUMMARY = {str(source)!r}: not a summary CSV (not a text file; "
                             "a summary is the .summary.csv beside a run file)") from None
    else:
        raw = list(source)
    rows = []
    for i, r in enumerate(raw):
        missing = [c for c in REQUIRED_COLUMNS if c not in r]
        if missing:
            raise ValueError(f"row {i}: missing column(s) {missing}; required are {list(REQUIRED_COLUMNS)}")
        row = {"shape": str(r["shape"])}
        row.update({c: _to_float(r[c], c, i) for c in NUMERIC_COLUMNS})
        rows.append(row)
    return rows


def _combine(values: list[float], errors: list[float]) -> tuple[float, float]:
    """One value per state point: repeated runs are combined by inverse-variance weighting; if
    any error is unknown or zero, by the plain mean with its propagated error."""
    v, e = np.asarray(values), np.asarray(errors)
    if len(v) == 1:
        return float(v[0]), float(e[0])
    if np.all(np.isfinite(e) & (e > 0)):
        w = 1.0 / e**2
        return float(np.sum(w * v) / np.sum(w)), float(1.0 / math.sqrt(np.sum(w)))
    return float(v.mean()), float(math.sqrt(np.sum(e**2)) / len(v))


def curve_by_phi(rows: list[dict], value: str, error: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """(phi, value, error) sorted by phi, one point per phi, rows with a NaN value dropped;
    also the number of rows merged into another as repeats."""
    by_phi = defaultdict(list)
    for r in rows:
        if math.isfinite(r[value]) and math.isfinite(r["phi"]):
            by_phi[round_key(r["phi"])].append((r[value], r[error]))
    phis = sorted(by_phi)
    pairs = [_combine([v for v, _ in by_phi[p]], [e for _, e in by_phi[p]]) for p in phis]
    repeats = sum(len(by_phi[p]) - 1 for p in phis)
    return (np.array(phis), np.array([v for v, _ in pairs]), np.array([e for _, e in pairs]), repeats)


def lower_bound_phi_1(rows_1: list[dict], rows_2: list[dict], k: float = 2.0) -> tuple[float, str]:
    """phi_1: the largest phi at which p/gamma_dot at the two rates agree within k sigma.

    Parameters
    ----------
    rows_1, rows_2 : list of dict
        Rows of one shape at gamma_dot_1 and gamma_dot_2.
    k : float
        Agreement means |a - b| <= k sqrt(ea^2 + eb^2).

    Returns
    -------
    phi_1 : float
        NaN if no phi common to both rates agrees.
    note : str

    Notes
    -----
    Taken literally from the paper: the largest agreeing phi, *without* requiring agreement at
    every smaller phi. If the rates disagree at some smaller phi (noise, or a bad run), the note
    says so, since phi_1 is then less certain.
    """
    phi_a, a, ea, _ = curve_by_phi(rows_1, "p_over_gamma_dot", "p_over_gamma_dot_err")
    phi_b, b, eb, _ = curve_by_phi(rows_2, "p_over_gamma_dot", "p_over_gamma_dot_err")
    common, ia, ib = np.intersect1d(phi_a, phi_b, return_indices=True)
    if len(common) == 0:
        return math.nan, "no phi with p/gamma_dot at both rates"
    # NaN errors make the comparison False: an unknown error never counts as agreement.
    agree = np.abs(a[ia] - b[ib]) <= k * np.hypot(ea[ia], eb[ib])
    if not agree.any():
        return math.nan, f"p/gamma_dot differs at every common phi (k = {k:g})"
    phi_1 = float(common[agree][-1])
    below = common[(~agree) & (common < phi_1)]
    note = ""
    if len(below):
        note = f"p/gamma_dot also differs below phi_1, at phi = {', '.join(f'{p:g}' for p in below)}"
    return phi_1, note


def upper_bound_phi_2(rows: list[dict], z_iso: float = Z_ISO) -> tuple[float, str]:
    """phi_2: where Z(phi) first reaches z_iso, linearly interpolated between bracketing phi.

    Parameters
    ----------
    rows : list of dict
        Rows of one shape at a single strain rate (the smallest, closest to quasistatic).
    z_iso : float
        Isostatic contact number.

    Returns
    -------
    phi_2 : float
        The first upward crossing in increasing phi; a data point with Z == z_iso exactly is its
        own phi. NaN if Z stays below z_iso, or is already at or above it at the smallest phi
        (the crossing is outside the data and not extrapolated).
    note : str
    """
    phi, z, _, _ = curve_by_phi(rows, "Z", "Z_err")
    if len(phi) == 0:
        return math.nan, "no Z data"
    above = z >= z_iso
    if not above.any():
        return math.nan, f"Z < Z_iso = {z_iso:g} at all phi (max Z = {z.max():.4g} at phi = {phi[np.argmax(z)]:g})"
    i = int(np.argmax(above))  # first phi with Z >= z_iso
    if i == 0:
        if z[0] == z_iso:
            return float(phi[0]), ""
        return math.nan, f"Z >= Z_iso = {z_iso:g} already at the smallest phi = {phi[0]:g}"
    # Linear interpolation on [phi[i-1], phi[i]], where z[i-1] < z_iso <= z[i].
    t = (z_iso - z[i - 1]) / (z[i] - z[i - 1])
    phi_2 = float(phi[i - 1] + t * (phi[i] - phi[i - 1]))
    n_up = int(np.count_nonzero(~above[:-1] & above[1:]))
    note = f"Z crosses Z_iso {n_up} times; the first is used" if n_up > 1 else ""
    return phi_2, note


def _estimate_one(shape: str, rows: list[dict], k: float, z_iso: float) -> JammingEstimate:
    rates = sorted({round_key(r["gamma_dot"]) for r in rows if math.isfinite(r["gamma_dot"])})
    notes = []
    nan = math.nan
    if not rates:
        return JammingEstimate(shape, nan, nan, nan, nan, nan, nan, "no finite gamma_dot")
    g1 = rates[0]
    g2 = rates[1] if len(rates) > 1 else nan
    at = {g: [r for r in rows if round_key(r["gamma_dot"]) == g] for g in rates[:2]}

    if len(rates) < 2:
        phi_1, note_1 = nan, "phi_1: only one strain rate"
    else:
        phi_1, note_1 = lower_bound_phi_1(at[g1], at[g2], k)
        note_1 = f"phi_1: {note_1}" if note_1 else ""
    phi_2, note_2 = upper_bound_phi_2(at[g1], z_iso)
    note_2 = f"phi_2: {note_2}" if note_2 else ""
    notes += [n for n in (note_1, note_2) if n]

    repeats = sum(curve_by_phi(at[g], "p_over_gamma_dot", "p_over_gamma_dot_err")[3] for g in at)
    if repeats:
        notes.append(f"{repeats} repeated run(s) combined by inverse-variance weighting")
    if phi_2 < phi_1:
        notes.append("phi_2 < phi_1: the bounds are inverted")
    return JammingEstimate(
        shape=shape,
        gamma_dot_1=g1,
        gamma_dot_2=g2,
        phi_1=phi_1,
        phi_2=phi_2,
        phi_J=0.5 * (phi_1 + phi_2),
        phi_J_err=0.5 * abs(phi_2 - phi_1),
        note="; ".join(notes),
    )


def estimate_jamming(rows, k: float = 2.0, z_iso: float = Z_ISO) -> list[JammingEstimate]:
    """phi_J per shape from a summary table, Sec. 5.1.

    Parameters
    ----------
    rows : str, os.PathLike or iterable of mappings
        The summary table (see module docstring for the columns).
    k : float
        p/gamma_dot at two rates agree if |a - b| <= k sqrt(ea^2 + eb^2).
    z_iso : float
        Isostatic contact number, 6 for 2D particles without rotational symmetry.

    Returns
    -------
    list of JammingEstimate
        One per shape, in order of first appearance in the table. phi_1 uses the two smallest
        rates of that shape; phi_2 uses the smallest rate only, the closest to the quasistatic
        limit in which Z_iso is meaningful.
    """
    by_shape: dict[str, list[dict]] = {}
    for r in load_rows(rows):
        by_shape.setdefault(r["shape"], []).append(r)
    return [_estimate_one(shape, shape_rows, k, z_iso) for shape, shape_rows in by_shape.items()]


def write_jamming_csv(estimates: list[JammingEstimate], path) -> None:
    """Write estimates as CSV, one row per shape, columns named as the dataclass fields."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow([fld.name for fld in fields(JammingEstimate)])
        for e in estimates:
            writer.writerow([repr(v) if isinstance(v, float) else v for v in astuple(e)])


def format_jamming_table(estimates: list[JammingEstimate]) -> str:
    """An aligned plain-text table of the estimates, for a terminal or a log."""
    header = ["shape", "gamma_dot_1", "gamma_dot_2", "phi_1", "phi_2", "phi_J", "+-", "note"]
    body = [
        [e.shape, f"{e.gamma_dot_1:.3g}", f"{e.gamma_dot_2:.3g}", f"{e.phi_1:.4f}", f"{e.phi_2:.4f}",
         f"{e.phi_J:.4f}", f"{e.phi_J_err:.4f}", e.note]
        for e in estimates
    ]
    table = [header] + body
    widths = [max(len(row[c]) for row in table) for c in range(len(header))]
    # Text columns left-aligned, numbers right-aligned; the trailing note is not padded.
    def fmt(row):
        cells = [row[0].ljust(widths[0])] + [row[c].rjust(widths[c]) for c in range(1, 7)] + [row[7]]
        return "  ".join(cells).rstrip()
    return "\n".join(fmt(row) for row in table)
