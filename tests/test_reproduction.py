"""the committed reproduction results (results/reproduction/*.csv) against the paper's trends.

These read the sweep summaries that `sheargear sweep` wrote for configs/sweeps/reproduction/
and assert only what the paper states and the data resolve: the order of the jamming bound
phi_2 (Z = Z_iso = 6) across shapes follows A/A_env (Fig. 5), mu at that bound rises as A/A_env
falls (Fig. 7), the beta = 1 cross rotates faster than the host's 1/2 and the beta = 0.25 cross
slows down with phi (Fig. 9), and the nematic director sits at theta_2 > 0 (Fig. 12). When the
campaign is rerun after a change to the engine, these catch a change of its physics.
"""

import math
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from sheargear.analysis.jamming import Z_ISO, load_rows
from sheargear.analysis.shape_trends import shape_of
from sheargear.viz.data import read_summaries

pytestmark = pytest.mark.validation

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results" / "reproduction"


def _make_reproduction():
    """docs/reproduction/make_reproduction.py as a module: its rule for a finished data set."""
    import importlib.util
    path = ROOT / "docs" / "reproduction" / "make_reproduction.py"
    spec = importlib.util.spec_from_file_location("make_reproduction", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# the CSVs of whole data sets (every sweep of a shape at a rate finished)
_finished = _make_reproduction().finished
CSVS = [p for p in sorted(RESULTS.glob("*.csv")) if _finished(p)]


@pytest.fixture(scope="module")
def by_shape():
    """shape label -> rows at that shape's smallest strain rate, sorted by phi."""
    rows = read_summaries(CSVS)
    out = defaultdict(list)
    for r in rows:
        out[r["shape"]].append(r)
    smallest = {}
    for label, sub in out.items():
        g = min(r["gamma_dot"] for r in sub)
        smallest[label] = sorted((r for r in sub if r["gamma_dot"] == g), key=lambda r: r["phi"])
    return smallest


def z_iso_bracket(rows):
    """The phi interval known to hold Z = Z_iso at this rate: the two phi around the crossing,
    [phi_max, inf) when Z stays below it, (-inf, phi_min] when Z is above it at every phi."""
    phi = np.array([r["phi"] for r in rows])
    Z = np.array([r["Z"] for r in rows])
    above = Z >= Z_ISO
    if not above.any():
        return phi[-1], math.inf
    if above.all():
        return -math.inf, phi[0]
    k = int(np.argmax(above))
    return phi[k - 1], phi[k]


def test_the_results_cover_the_five_shapes(by_shape):
    names = {shape_of(rows[0]).name for rows in by_shape.values()}
    assert names == {"rod", "cross", "staple"}
    assert len(by_shape) == 5
    for rows in by_shape.values():   # every committed row parses as the jamming table needs
        load_rows(rows)


def test_the_jamming_bound_follows_convexity(by_shape):
    """Fig. 5: phi_J falls with A/A_env (rods 1 > beta 0.25 > 0.5 > 1 > staples): the
    intervals that hold Z = Z_iso, taken in order of falling A/A_env, never rise."""
    order = sorted(by_shape, key=lambda s: -shape_of(by_shape[s][0]).convexity)
    brackets = [z_iso_bracket(by_shape[s]) for s in order]
    for (lo_a, _), (_, hi_b), a, b in zip(brackets, brackets[1:], order, order[1:]):
        # adjacent brackets may share one grid step (0.02 at most in these sweeps)
        assert hi_b <= lo_a + 0.02, (
            f"{b} reaches Z_iso at phi <= {hi_b}, not below {a} (from phi {lo_a})")


def test_friction_at_the_bound_rises_as_convexity_falls(by_shape):
    """Fig. 7: mu_J grows as A/A_env falls through rods and crosses; here mu at phi_2 (the
    crosses, whose Z crosses Z_iso inside the data), interpolated at the smallest rate."""
    crosses = sorted((s for s in by_shape if shape_of(by_shape[s][0]).name == "cross"),
                     key=lambda s: -shape_of(by_shape[s][0]).convexity)
    mu = []
    for s in crosses:
        rows = by_shape[s]
        phi = np.array([r["phi"] for r in rows])
        Z = np.array([r["Z"] for r in rows])
        phi_2 = float(np.interp(Z_ISO, Z, phi))      # Z rises with phi
        mu.append(float(np.interp(phi_2, phi, [r["mu"] for r in rows])))
    assert len(mu) == 3 and mu[0] < mu[1] < mu[2], dict(zip(crosses, mu))


def test_rotation_trends(by_shape):
    """Fig. 9: the beta = 1 cross rotates faster than 1/2 (the host's vorticity) below
    jamming, falling back toward the isolated value 1/2 above it; the
    beta = 0.25 cross, the least non-convex, slows as phi grows (net-angle estimator)."""
    for s, rows in by_shape.items():
        shape = shape_of(rows[0])
        if shape.name != "cross":
            continue
        rot = np.array([r["rotation_net"] for r in rows])
        err = np.array([r["rotation_net_err"] for r in rows])
        if shape.params.get("beta") == 1.0:   # below jamming (Z < Z_iso), where it peaks
            below = np.array([r["Z"] for r in rows]) < Z_ISO
            assert below.sum() >= 2 and np.all((rot - 2 * err > 0.5)[below]), (s, rot)
        if shape.params.get("beta") == 0.25:
            assert rot[-1] + 2 * err[-1] < rot[0] - 2 * err[0], (s, rot)


def test_the_director_leans_into_the_flow(by_shape):
    """Fig. 12: theta_2 > 0 for the shapes with nematic order (rods, beta = 0.25 and 0.5)."""
    for s, rows in by_shape.items():
        shape = shape_of(rows[0])
        if shape.name == "rod" or (shape.name == "cross" and shape.params["beta"] < 1):
            theta2 = np.array([r["theta2"] for r in rows])
            assert np.all(theta2 > 0), (s, theta2)
