"""the printed summary table: long notes are shortened, the file keeps them whole."""

import pytest

from sheargear.analysis.summary import COLUMNS, NOTES_SHOWN, format_table, short_notes

WHY = "blocks of 64 are shorter than 3 (tau_int - 1) = 150.2"


def row_with(notes):
    row = {name: 1.0 for name, _ in COLUMNS}
    row.update({f"{name}_err": 0.1 for name, _ in COLUMNS})
    row.update(n_samples=1200, correlation_strain=0.3, reliable=not notes, notes=notes)
    return row


def test_short_notes_print_whole():
    notes = f"pressure: {WHY}"
    assert short_notes(notes) == notes
    assert format_table(row_with(notes)).splitlines()[-1] == f"notes: {notes}"


def test_long_notes_name_every_unreliable_observable_once():
    # as summary.summarize writes them: "name: why" joined by "; ", a multi-series
    # observable's own notes joined the same way
    bad = ["pressure", "p_over_gamma_dot", "pxy", "S2", "Z", "rotation"]
    parts = [f"{name}: {WHY}" for name in bad[:3]]
    parts.append(f"S2: series[0]: {WHY}; series[1]: {WHY}")
    parts += [f"{name}: {WHY}" for name in bad[4:]]
    notes = "; ".join(parts)
    assert len(notes) > NOTES_SHOWN
    line = format_table(row_with(notes)).splitlines()[-1]
    assert len(line) < NOTES_SHOWN
    named = line.split("errors unreliable for ")[1].split("; first:")[0].split(", ")
    assert sorted(named) == sorted(bad)   # theta2 and pyy are not named: they had no note
    assert f"first: pressure: {WHY}" in line


def test_net_rotation_drops_the_oscillations_that_theta_dot_carries():
    """A mean angle that turns at the rate 0.4 gamma_dot plus a fast oscillation, sampled
    every 0.01 of strain, with theta_dot its exact derivative plus independent noise: both
    estimators of -<theta_dot>/gamma_dot are near 0.4, the net-angle one being the telescoped
    -[Theta(end) - Theta(start)] / (strain span), with an error far smaller than that of the
    instantaneous one (whose oscillation amplitude is 50x the rate)."""
    import numpy as np

    from sheargear.analysis.summary import summarize
    rng = np.random.default_rng(0)
    gamma = np.arange(0, 40.0, 0.01)
    A, w = 0.1, 200.0   # oscillation amplitude [rad] and frequency [1/strain]
    theta = -0.4 * gamma + A * np.sin(w * gamma)
    theta_dot = -0.4 + A * w * np.cos(w * gamma) + rng.normal(0, 1.0, gamma.size)
    ts = {k: np.zeros_like(gamma) for k in ("pxx", "pxy", "pyx", "pyy", "pressure", "energy",
                                             "Z", "cos2", "sin2", "cos4", "sin4")}
    ts.update(strain=gamma, theta_dot=theta_dot, theta_unwrapped=theta)
    cfg = {"shape": {"name": "rod", "alpha": 4.0}, "mixture": [{"D": 1.0, "fraction": 1.0}],
           "N": 1, "phi": 0.5, "gamma_dot": 1e-3, "dt": 0.02, "integrator": "heun",
           "strain": 40.0, "seed": 1, "output": "x.h5"}
    row = summarize(ts, cfg, transient=4.0)
    keep = gamma >= 4.0 - 1e-12
    span = gamma[keep][-1] - gamma[keep][0]
    assert row["rotation_net"] == pytest.approx(-(theta[keep][-1] - theta[keep][0]) / span,
                                                rel=1e-12)
    # the oscillation's end points leave at most 2 A / span (0.006) in the net-angle mean
    assert abs(row["rotation_net"] - 0.4) <= 2 * A / span
    assert abs(row["rotation"] - 0.4) < 5 * row["rotation_err"]
    assert row["rotation_err"] > 10 * row["rotation_net_err"]
