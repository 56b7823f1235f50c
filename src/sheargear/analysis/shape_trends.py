"""what summary tables say across shapes: rows by shape and rate, phi_J and mu_J against
convexity (Figs. 5, 7), the isolated particle against C (Fig. 3).

Rows are those of summary CSVs (summary.py, one per run), with floats in the numeric columns.
Repeated runs of one state point are combined as jamming.estimate_jamming combines them.
"""

import math
from functools import lru_cache

import numpy as np

from .jamming import curve_by_phi, estimate_jamming, round_key
from .snapshots import FOURFOLD_C

__all__ = [
    "PAPER_ALPHA", "PAPER_BETAS", "column_by_phi", "finite", "friction_at_jamming",
    "is_fourfold", "isolated_curves", "jamming_estimates", "jamming_points", "linear_fit",
    "rows_by_shape", "shape_of", "two_rates",
]

# The paper's crosses (Fig. 3): alpha = 4 long arm, three aspect ratios.
PAPER_ALPHA = 4.0
PAPER_BETAS = (0.25, 0.5, 1.0)


def finite(x):
    """Whether x is a finite float (a summary cell that holds a number)."""
    return isinstance(x, float) and math.isfinite(x)


@lru_cache(maxsize=64)
def _build(name, params):
    from sheargear.model.shapes import build_shape
    return build_shape(name, **dict(params))


def shape_of(row):
    """The shapes.Shape of a summary row, rebuilt from shape_name, alpha, beta; None for
    custom shapes (their arms are not in the table) or parameters that do not build."""
    from sheargear.model.shapes import ShapeError
    name = row.get("shape_name", "")
    if name == "custom" or not name:
        return None
    params = tuple((k, float(row[k])) for k in ("alpha", "beta") if finite(row.get(k)))
    try:
        return _build(name, params)
    except ShapeError:
        return None


def is_fourfold(shape):
    """Whether a shape (None: unknown) is 4-fold: S_4 and theta_4 replace S_2 and theta_2."""
    return shape is not None and shape.C < FOURFOLD_C


def rows_by_shape(rows):
    """{shape label: its rows}, in order of first appearance."""
    out = {}
    for r in rows:
        out.setdefault(r["shape"], []).append(r)
    return out


def two_rates(rows):
    """[(gamma_dot, rows at it)] for the two smallest rates, smaller first."""
    rates = sorted({round_key(r["gamma_dot"]) for r in rows if finite(r["gamma_dot"])})[:2]
    return [(g, [r for r in rows if finite(r["gamma_dot"]) and round_key(r["gamma_dot"]) == g])
            for g in rates]


def column_by_phi(rows, column):
    """(phi, value, error) of one rate, sorted by phi, repeats combined (jamming's rule);
    error NaN where the rows have no ``{column}_err``."""
    err = f"{column}_err"
    rows = [dict(r, **{err: r.get(err, math.nan)}) for r in rows]
    phi, v, e, _ = curve_by_phi(rows, column, err)
    return phi, v, e


def jamming_estimates(rows, notes):
    """{shape label: jamming.JammingEstimate}; notes (a list) gets the notes of the estimates."""
    out = {}
    for est in estimate_jamming(rows):
        out[est.shape] = est
        if est.note:
            notes.append(f"{est.shape}: {est.note}")
    return out


def jamming_points(rows, notes=None, bounds=False):
    """Fig. 5's points: per shape (first appearance order) a dict with shape, convexity
    A/A_env, phi_1, phi_2, phi_J, phi_J_err (jamming.estimate_jamming). Shapes that cannot be
    rebuilt (custom) or without a finite phi_J are left out with a note; with bounds=True a
    shape is kept when phi_1 or phi_2 alone is finite (the bound it sets on phi_J)."""
    notes = [] if notes is None else notes
    first = {}
    for r in rows:
        first.setdefault(r["shape"], r)
    out = []
    for label, est in jamming_estimates(rows, notes).items():
        shape = shape_of(first[label])
        if shape is None:
            notes.append(f"{label}: shape not rebuilt from the table (custom?): left out")
        elif bounds and not any(finite(v) for v in (est.phi_1, est.phi_2)):
            notes.append(f"{label}: neither phi_1 nor phi_2: left out")
        elif not bounds and not finite(est.phi_J):
            notes.append(f"{label}: no finite phi_J: left out")
        else:
            out.append({"shape": label, "convexity": shape.convexity, "phi_1": est.phi_1,
                        "phi_2": est.phi_2, "phi_J": est.phi_J, "phi_J_err": est.phi_J_err})
    return out


def linear_fit(x, y):
    """Least-squares y = intercept + slope x. Returns (slope, intercept, intercept_err);
    the error from the residuals needs three points or more (else NaN)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if len(x) < 2 or np.ptp(x) == 0:
        return math.nan, math.nan, math.nan
    if len(x) >= 3:
        (slope, intercept), cov = np.polyfit(x, y, 1, cov="unscaled")
        resid = y - (intercept + slope * x)
        s2 = float(resid @ resid) / (len(x) - 2)
        return float(slope), float(intercept), float(math.sqrt(cov[1, 1] * s2))
    slope, intercept = np.polyfit(x, y, 1)
    return float(slope), float(intercept), math.nan


def _inside(x, phi, values):
    """values linearly interpolated at x, NaN outside [phi[0], phi[-1]] (no extrapolation)."""
    if len(phi) == 0 or not phi[0] <= x <= phi[-1]:
        return math.nan
    return float(np.interp(x, phi, values))


def friction_at_jamming(rows, notes=None):
    """Fig. 7's points: mu_J = mu(phi_J) interpolated linearly in phi at the smallest rate.

    Per shape a dict as jamming_points plus ``mu_J``, ``mu_J_err`` (the error interpolated
    alike) and ``mu_1``, ``mu_2``, mu at phi_1 and phi_2 (the bracket's spread). NaN where
    phi_J lies outside the phi range of the mu data (no extrapolation).
    """
    notes = [] if notes is None else notes
    by_shape = rows_by_shape(rows)
    out = []
    for p in jamming_points(rows, notes):
        rates = two_rates(by_shape[p["shape"]])
        phi, mu, err = column_by_phi(rates[0][1], "mu")
        mu_J = _inside(p["phi_J"], phi, mu)
        if not finite(mu_J):
            notes.append(f"{p['shape']}: phi_J = {p['phi_J']:.4g} outside the mu data: no mu_J")
        e = float(np.interp(p["phi_J"], phi, np.nan_to_num(err))) if finite(mu_J) else math.nan
        out.append(dict(p, mu_J=mu_J, mu_J_err=e, mu_1=_inside(p["phi_1"], phi, mu),
                        mu_2=_inside(p["phi_2"], phi, mu)))
    return out


def isolated_curves(alpha=PAPER_ALPHA, betas=PAPER_BETAS, n_beta=50, n_C=201):
    """The curves of Fig. 3 for crosses with long-arm asphericity alpha.

    Returns dict of arrays: ``beta`` (n_beta,) in (0, 1] and ``C_shape``, C = dI/I of the
    exact union (shapes.cross); ``beta_eq23`` in [1/alpha, 1] and ``C_eq23``, Eq. (23);
    ``C`` (n_C,) in [0, 1], ``rotation`` = -<theta_dot>/gamma_dot, Eq. (21), ``S2``, Eq. (22);
    ``marked_beta`` (the paper's three beta), ``marked_C``, ``marked_rotation``, ``marked_S2``.
    """
    from sheargear.model import shapes
    beta = np.linspace(1.0 / n_beta, 1.0, n_beta)
    C_shape = np.array([min(shapes.cross(alpha, beta=float(b)).C, 1.0) for b in beta])
    beta_eq23 = np.linspace(1.0 / alpha, 1.0, n_beta)
    C_eq23 = np.array([shapes.cross_C_eq23(alpha, float(b)) for b in beta_eq23])
    C = np.linspace(0.0, 1.0, n_C)
    marked_beta = np.asarray(betas, dtype=np.float64)
    marked_C = np.array([min(shapes.cross(alpha, beta=float(b)).C, 1.0) for b in marked_beta])
    return {
        "beta": beta, "C_shape": C_shape, "beta_eq23": beta_eq23, "C_eq23": C_eq23,
        "C": C, "rotation": shapes.isolated_rotation(C), "S2": shapes.isolated_order(C),
        "marked_beta": marked_beta, "marked_C": marked_C,
        "marked_rotation": shapes.isolated_rotation(marked_C),
        "marked_S2": shapes.isolated_order(marked_C),
    }
