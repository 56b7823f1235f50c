"""the summary of a run: its table, its one-line advice, the net-angle rotation rate."""

import numpy as np
import pytest

from sheargear.analysis.summary import (
    COLUMNS,
    advice,
    format_table,
    steady_span_needed,
    summarize,
)


def row_with(notes):
    row = {name: 1.0 for name, _ in COLUMNS}
    row.update({f"{name}_err": 0.1 for name, _ in COLUMNS})
    row.update(n_samples=1200, correlation_strain=0.3, reliable=not notes, notes=notes,
               diagnostics="pressure: blocks of 64 are shorter than 3 (tau_int - 1) = 150.2")
    return row


def test_the_table_prints_the_note_and_never_the_diagnostics():
    note = advice(0.3, 6.0, 2.0)
    table = format_table(row_with(note))
    assert table.splitlines()[-1] == f"note: {note}"
    assert "tau_int" not in table
    assert "note" not in format_table(row_with("")).splitlines()[-1]


def test_advice_names_the_span_that_reliable_errors_need():
    # 16 blocks of at least 3 correlation times, rounded up to a power of two: 96 of them;
    # here 96 x 0.3 = 28.8 of steady state, so after a transient of 2 a total of 30.8
    assert steady_span_needed(0.3) == pytest.approx(28.8)
    line = advice(0.3, 6.0, 2.0)
    assert "correlation strain 0.3" in line and "strain 30.8" in line
    assert "at least about strain 28.8 of steady state" in line and "where strain 6 was" in line
    assert "time 30.8" in advice(0.3, 6.0, 2.0, shearing=False)
    assert line.endswith("(sheargear run CONFIG --extend-to 31)")   # 30.8 rounded up
    assert len(line) < 240 and "\n" not in line


def _ar1(n, a, seed):
    e = np.random.default_rng(seed).normal(size=n)
    x = np.empty(n)
    x[0] = e[0] / np.sqrt(1.0 - a * a)
    for i in range(1, n):
        x[i] = a * x[i - 1] + e[i]
    return x


def _series(n, a, seed, step=0.01):
    """Every observable an AR(1) series around a plausible mean, sampled every `step`."""
    x = 0.01 * _ar1(n, a, seed)
    gamma = np.arange(n) * step
    ts = {k: 1.0 + x for k in ("pxx", "pyx", "pyy", "pressure", "energy", "Z")}
    ts.update(pxy=-0.3 + x, cos2=0.5 + x, sin2=0.3 + 0.01 * _ar1(n, a, seed + 1), cos4=0.2 + x,
              sin4=0.1 + x, strain=gamma, theta_dot=-0.4 + x,
              theta_unwrapped=-0.4 * gamma + np.cumsum(x))
    return ts


CFG = {"shape": {"name": "rod", "alpha": 4.0}, "mixture": [{"D": 1.0, "fraction": 1.0}],
       "N": 1, "phi": 0.5, "gamma_dot": 1e-3, "dt": 0.02, "integrator": "heun", "strain": 1.0,
       "seed": 1, "output": "x.h5"}


def test_a_run_as_long_as_advised_gets_reliable_errors_mostly():
    """An AR(1) run of 26 correlation times is too short; one as long as its advice says (from
    its own, low-biased, correlation time) mostly is not. The diagnostics stay in the row for
    the run file, the CSV gets the one line."""
    reliable = 0
    for seed in range(8):
        short = summarize(_series(1000, 0.95, seed), CFG, 0.0)   # tau_int = 39 samples
        assert not short["reliable"] and short["notes"].startswith("steady state too short")
        assert short["diagnostics"]
        need = steady_span_needed(short["correlation_strain"])
        longer = summarize(_series(int(need / 0.01) + 1, 0.95, seed + 100), CFG, 0.0)
        reliable += longer["reliable"]
        assert longer["reliable"] != longer["notes"].startswith("steady state too short")
    assert reliable >= 4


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


def _turning(theta_dot, step=0.01):
    """Time series whose particles turn as theta_dot says (its samples, per unit strain)."""
    n = theta_dot.size
    ts = {k: np.ones(n) for k in ("pxx", "pyx", "pyy", "pressure", "energy", "Z", "cos2",
                                  "sin2", "cos4", "sin4")}
    ts.update(pxy=-0.3 * np.ones(n), strain=np.arange(n) * step, theta_dot=theta_dot,
              theta_unwrapped=np.concatenate([[0.0], np.cumsum(theta_dot[:-1]) * step]))
    return ts


def test_notes_say_when_the_sampled_rotation_parts_from_the_net_angle():
    """Where the particles turn as the sampled theta_dot says, the two estimators agree to the
    window's end points and the notes are silent; where the samples carry a component that
    does not turn them (the sampled theta_dot 0.2 above the motion's: z about 0.2 / 0.014), the
    notes name how many combined errors apart they are and say which to read."""
    from sheargear.analysis.summary import rotation_disagreement
    rng = np.random.default_rng(3)
    motion = -0.4 + rng.normal(0.0, 0.5, 4000)
    same = summarize(_turning(motion), CFG, 0.0)
    assert same["rotation"] == pytest.approx(same["rotation_net"], abs=same["rotation_err"])
    assert "rotation_net" not in same["notes"]
    ts = _turning(motion)
    ts["theta_dot"] = motion + 0.2 + rng.normal(0.0, 0.5, motion.size)
    apart = summarize(ts, CFG, 0.0)
    z = abs(apart["rotation"] - apart["rotation_net"]) / np.hypot(apart["rotation_err"],
                                                                  apart["rotation_net_err"])
    assert z > 10
    assert f"{z:.1f} combined errors from rotation_net (net angles): read rotation_net" in \
        apart["notes"]
    # the line is there beyond 3 combined errors (sqrt(0.3^2 + 0.4^2) = 0.5 each) and not at
    # or below them
    edge = {"rotation": 0.0, "rotation_err": 0.3, "rotation_net": 0.0, "rotation_net_err": 0.4}
    assert rotation_disagreement(dict(edge, rotation=1.5)) == ""
    assert "3.0 combined errors" in rotation_disagreement(dict(edge, rotation=1.51))
    assert "4.0 combined errors" in rotation_disagreement(dict(edge, rotation_net=-2.0))
    assert rotation_disagreement(dict(edge, rotation_net=float("nan"), rotation=9.0)) == ""
    # disks turn at exactly gamma_dot/2: the sampled rate is 1/2 to round-off (error ~1e-16),
    # the net angle over a window of 1.6e7 steps 1/2 to 2e-11; hundreds of those round-off
    # errors apart, yet the same number, they are not flagged; 1e-6 apart they are
    disks = {"rotation": 0.5, "rotation_err": 6e-17, "rotation_net": 0.5 - 2e-11,
             "rotation_net_err": 5e-14}
    assert rotation_disagreement(disks) == ""
    assert "combined errors" in rotation_disagreement(dict(disks, rotation_net=0.5 - 1e-6))


def test_run_columns_tell_mixtures_schemes_and_files_apart(tmp_path, monkeypatch):
    """mixture as D:fraction pairs, tol and error_norm as the adaptive scheme used them (the
    values a Simulation built without them takes; none for a fixed-step scheme), rkc's
    damping, the version, and the run file's absolute path."""
    import math

    import sheargear
    from sheargear.model import shapes
    from sheargear.model.simulation import Simulation
    from sheargear.model.system import Species, System
    monkeypatch.chdir(tmp_path)
    mixture = [{"D": 1.0, "fraction": 0.5}, {"D": 1.4, "fraction": 0.5}]
    heun = summarize(_series(200, 0.5, 1), dict(CFG, mixture=mixture), 0.0)
    assert heun["mixture"] == "1:0.5;1.4:0.5"
    assert math.isnan(heun["tol"]) and heun["error_norm"] == ""
    assert heun["sheargear_version"] == sheargear.__version__
    assert heun["output_path"] == str(tmp_path / "x.h5") and heun["output"] == "x.h5"
    adaptive = summarize(_series(200, 0.5, 1), dict(CFG, integrator="adaptive", tol=None,
                                                    error_norm=None), 0.0)
    system = System(shapes.rod(4.0), (Species(),), N=16, phi=0.3)
    sim = Simulation(system, gamma_dot=1e-3, dt=0.02, integrator="adaptive")
    assert adaptive["tol"] == sim.tol and adaptive["error_norm"] == sim.error_norm
    given = summarize(_series(200, 0.5, 1), dict(CFG, integrator="adaptive", tol=1e-3,
                                                 error_norm="rms"), 0.0)
    assert given["tol"] == 1e-3 and given["error_norm"] == "rms"
    rkc = summarize(_series(200, 0.5, 1), dict(CFG, integrator="rkc", tol=None,
                                               error_norm=None), 0.0)
    sim = Simulation(system, gamma_dot=1e-3, dt=1.0, integrator="rkc")
    assert rkc["tol"] == sim.tol and rkc["error_norm"] == sim.error_norm
    # the RKC damping likewise: the engine's default, or as given; none for the other schemes
    assert rkc["rkc_damping"] == sim.rkc_damping
    damped = summarize(_series(200, 0.5, 1), dict(CFG, integrator="rkc", rkc_damping=5.0), 0.0)
    assert damped["rkc_damping"] == 5.0
    assert math.isnan(heun["rkc_damping"]) and math.isnan(adaptive["rkc_damping"])


def test_rows_with_different_columns_concatenate(tmp_path):
    """Rows written by different versions (one lacks a column the other has) share a CSV:
    every column is kept, empty where a row lacks it."""
    import csv

    from sheargear.analysis.summary import write_csv
    old = {"shape": "rod", "phi": 0.5}
    new = {"shape": "rod", "phi": 0.6, "mixture": "1:1"}
    path = tmp_path / "all.csv"
    write_csv([old, new], path)
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows == [{"shape": "rod", "phi": "0.5", "mixture": ""},
                    {"shape": "rod", "phi": "0.6", "mixture": "1:1"}]
