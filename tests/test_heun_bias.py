"""benchmarks/studies/heun_bias.py and power_fit.py: the paired differences, their errors and
the power-law fit, on hand-made numbers whose answers are known."""

import numpy as np
import pytest
from conftest import load_benchmark


@pytest.fixture(scope="module")
def study():
    return load_benchmark("studies/heun_bias.py")


@pytest.fixture(scope="module")
def fit():
    return load_benchmark("studies/power_fit.py")


DTS = np.array([0.02, 0.04, 0.08, 0.16, 0.32])


def test_an_exact_power_law_gives_its_exponent_and_scale(fit):
    for p_true in (1.0, 2.0, 3.0):
        d = 0.7 * (DTS ** p_true - DTS[0] ** p_true)
        p, c, chi2 = fit.fit_power(DTS, d, np.ones_like(DTS))
        assert p == pytest.approx(p_true, abs=1e-9)
        assert c == pytest.approx(0.7, rel=1e-9) and chi2 == pytest.approx(0.0, abs=1e-20)


def test_an_exact_power_law_with_an_offset_gives_its_exponent_and_scale(fit):
    d = 3.0 - 0.4 * DTS ** 1.5
    p, c, chi2 = fit.fit_power(DTS, d, np.ones_like(DTS), offset=True)
    assert p == pytest.approx(1.5, abs=1e-9)
    assert c == pytest.approx(-0.4, rel=1e-9) and chi2 == pytest.approx(0.0, abs=1e-20)


def test_differences_common_to_every_dt_cancel_in_the_pairing(fit):
    """Seed-to-seed scatter shared by every dt (the same prepared state) drops out of the
    paired difference: its error is the spread of what differs, here exactly 0."""
    rng = np.random.default_rng(1)
    shared = rng.normal(0.0, 1.0, size=8)               # per seed, the same at every dt
    bias = np.array([0.0, 0.1, 0.4])
    values = bias[:, None] + shared[None, :]
    blocks = np.repeat(values[:, :, None], 4, axis=2)   # flat blocks: no block error either
    d, seed_err, block_err = fit.paired(values, blocks)
    assert d == pytest.approx(bias, abs=1e-12)
    assert seed_err == pytest.approx(0.0, abs=1e-12) and block_err == pytest.approx(0.0, abs=1e-12)


def test_the_paired_errors_are_the_spread_of_the_differences(fit):
    values = np.array([[1.0, 2.0, 3.0], [1.5, 2.0, 3.5]])        # differences 0.5, 0, 0.5
    blocks = np.stack([values - 0.1, values + 0.1], axis=2)
    blocks[1, :, 0] -= 0.2                                      # blocks of the differences: ∓0.1
    d, seed_err, block_err = fit.paired(values, blocks)
    spread = np.std([0.5, 0.0, 0.5], ddof=1) / np.sqrt(3)
    assert d[1] == pytest.approx(1.0 / 3) and seed_err[1] == pytest.approx(spread)
    # each seed's two block differences are -0.1 and +0.1 about the mean: std 0.1 sqrt(2),
    # error 0.1 per seed, combined over three seeds sqrt(3) 0.1 / 3
    assert block_err[1] == pytest.approx(np.sqrt(3) * 0.1 / 3)


def test_the_linearised_order_parameter_blocks_average_to_s2(study):
    cos2, sin2 = [0.3, 0.5, 0.1, 0.2], [0.2, -0.1, 0.0, 0.3]
    point = {"blocks": {"p_over_gamma_dot": [1.0] * 4, "Z": [4.0] * 4, "rotation_net": [0.3] * 4,
                        "cos2": cos2, "sin2": sin2}}
    S2, per_block = study.seed_values(point)["S2"]
    assert S2 == pytest.approx(np.hypot(np.mean(cos2), np.mean(sin2)))
    assert per_block.mean() == pytest.approx(S2, rel=1e-12)


def test_a_noise_free_dt2_bias_extrapolates_to_the_papers_step(fit):
    """Every seed with the same c dt^2 on its own offset: p = 2, the bias at dt = 0.02 is
    c 0.02^2, and the jackknife over seeds sees no scatter (a seed left out moves a alone)."""
    seeds = np.arange(6.0)
    values = 5.0 * DTS[:, None] ** 2 + seeds[None, :]
    err = np.full(len(DTS), 0.01)
    f = fit.fit_observable(DTS, values, err, 0.02)
    assert f["p"][0] == pytest.approx(2.0, abs=1e-9) and f["p"][1] == pytest.approx(0.0, abs=1e-9)
    assert f["bias_paper_dt_dt2"][0] == pytest.approx(5.0 * 0.02 ** 2, rel=1e-9)


def test_the_rms_of_differences_that_grow_like_dt2_has_exponent_2(study, fit):
    """Seeds whose errors are C_s dt^2 with C_s of either sign: the mean difference cancels,
    the rms over seeds is rms(C) (dt^2 - dt_0^2), exponent 2."""
    C = np.array([1.0, -2.0, 0.5, -0.5, 2.0, -1.0])
    values = DTS[:, None] ** 2 * C[None, :]
    d = values - values[0]
    assert d.mean(axis=1) == pytest.approx(0.0, abs=1e-15)
    r = study.rms(d)
    assert r == pytest.approx(np.sqrt((C ** 2).mean()) * (DTS ** 2 - DTS[0] ** 2))
    f = fit.fit_observable(DTS, values, np.full(len(DTS), 0.01), 0.02, statistic=study.rms)
    assert f["p"][0] == pytest.approx(2.0, abs=1e-9)


def test_the_short_check_takes_the_dyadic_steps(study):
    assert study.dyadic([0.02, 0.04, 0.08, 0.11, 0.16, 0.32, 0.45, 0.64]) == [
        0.02, 0.04, 0.08, 0.16, 0.32, 0.64]
    # a whole number of steps of each reaches the same clock
    assert all(abs(study.SHORT_TIME / dt - round(study.SHORT_TIME / dt)) < 1e-9
               for dt in study.dyadic(list(study.DTS)))


def test_the_tables_name_the_ends_of_the_exponent_grid(fit):
    render = load_benchmark("studies/heun_bias_render.py")
    assert render.EXPONENT_RANGE == pytest.approx((fit.EXPONENTS[0], fit.EXPONENTS[-1]))
    assert "grid's end" in render.exponent(fit.EXPONENTS[-1], 0.0)
    assert render.exponent(2.0, 0.25) == "2.00 ± 0.25"
