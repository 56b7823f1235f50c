"""the norms over particles of the per-particle errors: against numpy, ordered, exact, and
what they do to the step controllers."""

import numpy as np
import pytest
from conftest import make_sim

from sheargear.kernels import layout
from sheargear.kernels.norms import error_norm, select
from sheargear.model.simulation import Simulation

PERCENTILES = list(layout.PERCENTILES)


def _errors(rng, N, kind):
    if kind == "uniform":
        return rng.random(N)
    if kind == "ties":             # few distinct values: the rank falls inside a run of ties
        return rng.integers(0, 4, N).astype(float) * 0.01
    if kind == "heavy":            # a plastic event: a few particles far above the rest
        return rng.pareto(1.5, N) * 1e-3
    return np.sort(rng.random(N))[::-1].copy()   # descending


@pytest.mark.parametrize("kind", ["uniform", "ties", "heavy", "descending"])
@pytest.mark.parametrize("name", PERCENTILES)
def test_percentile_is_numpys_inverted_cdf_bit_for_bit(name, kind):
    # inverted_cdf: the smallest value with at least Q % of the values at or below it, an
    # element of the vector (no interpolation), which an exact selection must hit exactly
    rng = np.random.default_rng(sum(map(ord, name + kind)))
    q = layout.PERCENTILES[name] / 10.0
    for N in (1, 2, 3, 10, 47, 48, 100, 256, 511, 512, 1000, 4096):
        err = _errors(rng, N, kind)
        tol = 0.03
        got = error_norm(err.copy(), tol, layout.norm_code(name, N))
        want = np.percentile(err, q, method="inverted_cdf") / tol
        assert got == want, (N, got, want)


def test_rms_and_max_are_the_textbook_norms():
    err = np.random.default_rng(1).random(300)
    assert error_norm(err.copy(), 0.5, layout.norm_code("max", 300)) == err.max() / 0.5
    assert np.isclose(error_norm(err.copy(), 0.5, layout.norm_code("rms", 300)),
                      np.sqrt(np.mean(err ** 2)) / 0.5, rtol=1e-15, atol=0)


def test_norms_are_ordered():
    # order statistics of higher rank are larger: max >= p99 >= p95 >= p90, and rms <= max
    rng = np.random.default_rng(2)
    for _ in range(50):
        N = int(rng.integers(1, 2000))
        err = rng.pareto(1.0, N)
        v = {n: error_norm(err.copy(), 1.0, layout.norm_code(n, N)) for n in layout.NORMS}
        assert v["max"] >= v["p99"] >= v["p95"] >= v["p90"] >= err.min()
        assert v["rms"] <= v["max"]


def test_the_percentile_rank_at_the_study_size():
    # N = 512, p99: ceil(512 x 0.99) = 507th smallest, so five particles lie above it
    assert layout.norm_code("p99", 512) - layout.NORM_PERCENTILE == 506
    assert layout.norm_code("p90", 48) - layout.NORM_PERCENTILE == 43
    assert layout.norm_code("p99", 50) - layout.NORM_PERCENTILE == 49   # p99 of 50 is the max


def test_selection_keeps_the_values_and_splits_around_the_rank():
    rng = np.random.default_rng(3)
    a = rng.random(777)
    b = a.copy()
    v = select(b, 300)
    assert np.array_equal(np.sort(b), np.sort(a))
    assert b[300] == v == np.sort(a)[300]
    assert b[:300].max() <= v <= b[301:].min()


def test_the_percentile_depends_only_on_the_values():
    # any order of the same errors (as threads might have written them) gives the same norm
    rng = np.random.default_rng(4)
    err = rng.random(512)
    code = layout.norm_code("p99", 512)
    ref = error_norm(err.copy(), 1.0, code)
    for _ in range(20):
        assert error_norm(rng.permutation(err), 1.0, code) == ref


@pytest.mark.parametrize("name", list(layout.NORMS))
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_non_finite_error_gives_a_non_finite_norm(name, bad):
    # the step loops stop as UNSTABLE on a non-finite norm: no norm may hide a blown-up particle
    err = np.random.default_rng(5).random(200)
    err[17] = bad
    assert not np.isfinite(error_norm(err, 1.0, layout.norm_code(name, 200)))


@pytest.fixture(scope="module")
def dense_state(warm):
    base = make_sim("cross0.5", N=60, phi=0.72, gamma_dot=1e-2)
    base.run(1500)
    return base.system, base.pos.copy()


@pytest.mark.parametrize("integrator, dt", [("adaptive", 0.25), ("rkc", 2.0)])
def test_a_lower_percentile_takes_fewer_force_evaluations_than_max(dense_state, integrator,
                                                                   dt):
    # p90 <= p95 <= max for any error vector (test_norms_are_ordered): from the same state at
    # the same tol, the controller accepts every step the max controller would and proposes
    # longer ones; over a stretch with 60 particles of unequal errors it needs fewer
    # evaluations (p99 of 60 particles is their max: the same run bit for bit)
    system, pos = dense_state
    runs = {}
    for norm in ("max", "p99", "p95", "p90"):
        sim = Simulation(system, gamma_dot=1e-2, dt=dt, integrator=integrator, pos=pos,
                         tol=1e-4, error_norm=norm)
        sim.run(round(2.0 / sim.dt))
        runs[norm] = sim
    assert np.array_equal(runs["p99"].pos, runs["max"].pos)
    evals = {n: s.force_evaluations for n, s in runs.items()}
    assert evals["p90"] < evals["max"] and evals["p95"] < evals["max"], evals
