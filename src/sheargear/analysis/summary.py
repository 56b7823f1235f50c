"""steady-state means with error bars, one summary row per run, and the CSV they go to.

Means are over samples at strain >= transient. Errors come from block averaging
(statistics.block_average, block length chosen from the data); quantities that are nonlinear in
ensemble means (S_m, theta_m from the averaged cos and sin, Eq. 18-19; sigma_d and mu from the
averaged tensor, Eqs. 25-26) get block-jackknife errors. The symmetric part of P_xy enters
sigma_d (the elastic tensor of non-spherical particles is not symmetric; its antisymmetric part
is the mean elastic torque density). A run too short for trustworthy errors says so in
`reliable` and `notes` rather than printing a small number.
"""

import csv
import math
import os

import numpy as np

from sheargear._version import __version__
from sheargear.kernels.layout import (
    DEFAULT_NORM,
    DEFAULT_STABILITY,
    DEFAULT_TOL,
    RKC_DAMPING,
    TICKED,
)

from .order import macroscopic_friction_error, order_parameter_error
from .statistics import BLOCK_OVER_TAU, MIN_BLOCKS, block_average, jackknife_blocks

# Observables of the summary, in column order: (name, description [units]).
COLUMNS = (
    ("pressure", "p, Eq. (24) [k_e/D^2]"),
    ("p_over_gamma_dot", "p / gamma_dot [k_e t0/D^2]"),
    ("pxx", "<P_xx> [k_e/D^2]"),
    ("pxy", "<P_xy> [k_e/D^2]"),
    ("pyy", "<P_yy> [k_e/D^2]"),
    ("sigma_d", "deviatoric stress, Eq. (26) [k_e/D^2]"),
    ("mu", "macroscopic friction sigma_d/p, Eq. (25)"),
    ("energy", "elastic energy per particle [k_e]"),
    ("Z", "contacts per particle, side-to-side twice"),
    ("rotation", "-<theta_dot>/gamma_dot, Eq. (16)"),
    ("rotation_net", "the same from net rotations (unwrapped angles)"),
    ("S2", "nematic order, Eq. (18)"),
    ("theta2", "nematic director, Eq. (19) [rad]"),
    ("S4", "tetratic order"),
    ("theta4", "tetratic director [rad]"),
)


def shape_label(shape_cfg, mixture):
    """A short label that tells shapes (and size mixtures) apart in tables and plots."""
    name = shape_cfg["name"]
    params = ",".join(f"{k}={v:g}" for k, v in shape_cfg.items()
                      if k != "name" and isinstance(v, (int, float)))
    label = f"{name}({params})" if params else name
    if len(mixture) > 1 or mixture[0]["D"] != 1.0:
        label += "|D=" + ",".join(f"{m['D']:g}:{m['fraction']:g}" for m in mixture)
    return label


def mixture_label(mixture):
    """The size mixture as "D:fraction" pairs joined by ";", e.g. "1:0.5;1.4:0.5"."""
    return ";".join(f"{m['D']:.12g}:{m['fraction']:.12g}" for m in mixture)


def run_columns(config):
    """The summary's columns that tell runs apart beyond the shape and the state point:
    mixture (mixture_label), tol [D] and error_norm as the step controller (adaptive, rkc)
    used them (its defaults resolved; NaN and "" for the fixed-step schemes, which have neither),
    rkc_damping, the RKC2 damping eps (its default resolved; NaN for the other schemes),
    stability, what limits the adaptive scheme's steps ("bound" or "measured"; "" for the
    other schemes),
    sheargear_version, and output_path, the run file's absolute path when the row was
    written (rows copied along with their files keep it; output is the file's name)."""
    adaptive = config["integrator"] in TICKED   # the schemes with a step controller
    tol, norm = config.get("tol"), config.get("error_norm")
    damping = config.get("rkc_damping")
    return {
        "mixture": mixture_label(config["mixture"]),
        "tol": float(DEFAULT_TOL if tol is None else tol) if adaptive else float("nan"),
        "error_norm": (norm or DEFAULT_NORM) if adaptive else "",
        "rkc_damping": (float(RKC_DAMPING if damping is None else damping)
                        if config["integrator"] == "rkc" else float("nan")),
        "stability": ((config.get("stability") or DEFAULT_STABILITY)
                      if config["integrator"] == "adaptive" else ""),
        "sheargear_version": __version__,
        "output_path": os.path.abspath(str(config["output"])),
    }


def _put(row, name, value, err, reliable, notes, note=""):
    row[name] = float(value)
    row[f"{name}_err"] = float(err)
    if not reliable:
        notes.append(f"{name}: {note or 'error unreliable'}")
    return reliable


def run_parameters(config, transient):
    """The first columns of a run's summary row: its parameters, from the config dict."""
    return {
        "shape": shape_label(config["shape"], config["mixture"]),
        "shape_name": config["shape"]["name"],
        "alpha": config["shape"].get("alpha", float("nan")),
        "beta": config["shape"].get("beta", float("nan")),
        "N": config["N"], "phi": config["phi"], "gamma_dot": float(config["gamma_dot"]),
        "dt": config["dt"], "integrator": config["integrator"], "strain": config.get("strain"),
        "time": config.get("time"),
        "transient": transient, "seed": config["seed"],
        "output": os.path.basename(str(config["output"])),
        **run_columns(config),
    }


def summarize(ts, config, transient):
    """Steady-state means and errors from a time series dict (output.read_timeseries).

    config is the run's config dict; returns an ordered dict: run parameters, then each of
    COLUMNS with its _err, then n_samples, correlation_strain, reliable, notes.
    """
    strain = np.asarray(ts["strain"])
    keep = strain >= transient - 1e-12
    n = int(keep.sum())
    row = run_parameters(config, transient)
    if n < 2:
        for name, _ in COLUMNS:
            row[name] = row[f"{name}_err"] = float("nan")
        row.update(n_samples=n, correlation_strain=float("nan"), reliable=False,
                   notes="fewer than 2 steady-state samples: lower transient or run longer",
                   diagnostics="")
        return row
    x = {k: np.asarray(v, dtype=float)[keep] for k, v in ts.items()}
    sample_strain = (strain[keep][-1] - strain[keep][0]) / max(n - 1, 1)
    notes, tau = [], []
    ok = steady_means(row, x, row["gamma_dot"], sample_strain, notes, tau)
    finite_tau = [t for t in tau if np.isfinite(t)]
    row["n_samples"] = n
    row["correlation_strain"] = (float(max(finite_tau) * sample_strain) if finite_tau
                                 else float("nan"))
    row["reliable"] = bool(ok)
    too_short = "" if ok else advice(row["correlation_strain"], n * sample_strain, transient,
                                     config.get("strain") is not None)
    row["notes"] = "; ".join(line for line in (too_short, rotation_disagreement(row)) if line)
    row["diagnostics"] = "; ".join(notes)
    return row


# Combined standard errors beyond which the two rotation estimators are said to disagree, and
# the difference below which they agree whatever their errors: the round-off of the unwrapped
# angles (disks turn at exactly gamma_dot/2, their errors are ~1e-16), far below the 0.01 to
# which the rotation is resolved.
ROTATION_SIGMAS = 3.0
ROTATION_ROUNDOFF = 1e-9


def rotation_disagreement(row):
    """A line when the time average of the sampled theta_dot (rotation) and the net-angle rate
    (rotation_net) differ by more than ROTATION_SIGMAS combined errors, else "" (also where
    either value or error is missing, where both errors are zero: nothing to weigh it by, and
    where they differ by no more than ROTATION_ROUNDOFF).

    On an exact trajectory the two have the same mean. A scheme stepping near its stability
    limit leaves stiff components in the state whose velocity does not turn the particles,
    and the sampled theta_dot carries them (docs/performance.md, "The velocity at a sampled
    state"); the net angle counts only the turning."""
    a, ea = row.get("rotation", np.nan), row.get("rotation_err", np.nan)
    b, eb = row.get("rotation_net", np.nan), row.get("rotation_net_err", np.nan)
    err = float(np.hypot(ea, eb))
    if not (np.isfinite(a) and np.isfinite(b) and np.isfinite(err) and err > 0):
        return ""
    if abs(a - b) <= ROTATION_ROUNDOFF:
        return ""
    z = abs(a - b) / err
    if z <= ROTATION_SIGMAS:
        return ""
    return (f"rotation (the time average of the sampled theta_dot) is {z:.1f} combined errors "
            f"from rotation_net (net angles): read rotation_net")


def steady_means(row, x, gd, sample_strain, notes, tau):
    """Each of COLUMNS and its _err into row, in column order, from the steady-state series x
    (a dict of (n,) arrays, n >= 2) at shear rate gd, samples sample_strain apart.

    Appends to notes what makes an error unreliable and to tau the correlation time (in
    samples) of each block-averaged series; returns whether every error is reliable.
    """
    ok = True

    def plain(name, series, scale=1.0):
        nonlocal ok
        res = block_average(series)
        tau.append(res.tau_int)
        ok &= _put(row, name, scale * res.mean, abs(scale) * res.stderr, res.reliable, notes,
                   res.note)
        return res

    plain("pressure", x["pressure"])
    plain("p_over_gamma_dot", x["pressure"], 1.0 / gd if gd else float("nan"))
    plain("pxx", x["pxx"])
    plain("pxy", x["pxy"])
    plain("pyy", x["pyy"])
    pxy_sym = 0.5 * (x["pxy"] + x["pyx"])
    sd = jackknife_blocks(
        lambda a, b, c: np.sqrt(b * b + 0.25 * (a - c) ** 2), x["pxx"], pxy_sym, x["pyy"])
    ok &= _put(row, "sigma_d", sd.value, sd.stderr, sd.reliable, notes, sd.note)
    if np.all(x["pressure"] == 0):
        ok &= _put(row, "mu", float("nan"), float("nan"), True, notes)
    else:
        mu = macroscopic_friction_error(x["pxx"], pxy_sym, x["pyy"])
        ok &= _put(row, "mu", mu.value, mu.stderr, mu.reliable, notes, mu.note)
    plain("energy", x["energy"])
    plain("Z", x["Z"])
    if gd:
        plain("rotation", -x["theta_dot"])
    else:
        row["rotation"] = row["rotation_err"] = float("nan")
    if gd and "theta_unwrapped" in x:
        # -<theta_dot>/gamma_dot as the rate of the mean net rotation: the sample-to-sample
        # increments of the unwrapped mean angle per unit strain, whose mean over the window
        # telescopes to -[Theta(end) - Theta(start)] / (strain span), and whose block means are
        # the same over each block: the elastic oscillations of theta_dot, which average to
        # nothing, drop out of the mean and of its error
        plain("rotation_net", -np.diff(x["theta_unwrapped"]) / sample_strain)
    else:
        row["rotation_net"] = row["rotation_net_err"] = float("nan")
    for m in (2, 4):
        S, th = order_parameter_error(x[f"cos{m}"], x[f"sin{m}"], m)
        ok &= _put(row, f"S{m}", S.value, S.stderr, S.reliable, notes, S.note)
        ok &= _put(row, f"theta{m}", th.value, th.stderr, th.reliable, notes, th.note)
    return ok


def steady_span_needed(correlation_strain):
    """The steady-state span [clock] that reliable errors need: MIN_BLOCKS blocks, each at
    least BLOCK_OVER_TAU correlation times long (statistics.block_average's two tests), the
    block length a power of two samples, so up to twice that: 96 correlation times."""
    return 2.0 * MIN_BLOCKS * BLOCK_OVER_TAU * correlation_strain


def advice(correlation_strain, span, transient, shearing=True):
    """One line on what to do when errors are unreliable: how long the steady state must be,
    and the total to extend the run to (from the longest correlation time of the run)."""
    clock = "strain" if shearing else "time"
    if not np.isfinite(correlation_strain) or correlation_strain <= 0.0:
        return f"errors unreliable: the steady state ({clock} {span:.3g}) is too short to tell"
    need = steady_span_needed(correlation_strain)
    if need <= span:   # enough length, yet a series failed a test: say which in diagnostics
        return "errors unreliable for some observables (see the diagnostics in the run file)"
    return (f"steady state too short for reliable errors: correlation {clock} "
            f"{correlation_strain:.2g}, so at least about {clock} {need:.3g} of steady state is "
            f"needed where {clock} {span:.3g} was run; extend the run to {clock} "
            f"{transient + need:.3g} or more "
            f"(sheargear run CONFIG --extend-to {math.ceil(transient + need)})")


# The run's cost, the last columns of its row (the driver adds them, from the Simulation):
# integration steps (accepted ones for the adaptive schemes, carried across resumes),
# force evaluations (rejected tries and the RKC scheme's spectral-radius
# estimates included), rejected steps, and the run loop's wall seconds over all its starts
# (each earlier start's up to its last checkpoint). The evaluations count the work whatever
# the machine's load.
COSTS = ("integration_steps", "force_evaluations", "rejected_steps", "wall_seconds")


# Columns of a summary row kept in the run file only: the per-observable diagnostics of the
# error analysis (up to ~1500 characters); the CSV's notes say what to do in one line.
FILE_ONLY = ("diagnostics",)


def write_csv(rows, path):
    """Write summary rows as CSV; rows of many runs concatenate.

    Column policy: columns are read by name, and a column is never renamed or dropped, only
    added; rows with different columns (written by different versions) are written with
    every column any of them has, in the order they first appear, empty where a row lacks
    one."""
    rows = [{k: v for k, v in r.items() if k not in FILE_ONLY} for r in rows]
    names = list(dict.fromkeys(k for r in rows for k in r))
    tmp = f"{path}.tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=names, restval="")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    os.replace(tmp, path)


def format_table(row):
    """The summary as an aligned text table: observable, mean, error, meaning."""
    lines = [f"{'observable':<18} {'mean':>14} {'error':>12}  meaning"]
    for name, desc in COLUMNS:
        lines.append(f"{name:<18} {row[name]:>14.6g} {row[name + '_err']:>12.3g}  {desc}")
    lines.append(f"steady-state samples: {row['n_samples']}, correlation strain: "
                 f"{row['correlation_strain']:.3g}")
    if row["notes"]:
        lines.append(f"note: {row['notes']}")
    return "\n".join(lines)
