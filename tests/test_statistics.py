"""tests of blocking and block-jackknife errors against exact answers for synthetic series."""

import math

import numba
import numpy as np
import pytest

from sheargear.analysis.statistics import (
    BLOCK_OVER_TAU,
    MIN_BLOCKS,
    block_average,
    chi2_quantile,
    jackknife_blocks,
)


@numba.njit(cache=False)
def _ar1_kernel(a, eps):
    x = np.empty_like(eps)
    x[0] = eps[0] / np.sqrt(1.0 - a * a)  # start in the stationary distribution: no transient
    for t in range(1, eps.shape[0]):
        x[t] = a * x[t - 1] + eps[t]
    return x


def ar1(a, n, seed, sigma_eps=1.0):
    """x_t = a x_{t-1} + eps_t with eps ~ N(0, sigma_eps^2), stationary from t = 0."""
    return _ar1_kernel(a, sigma_eps * np.random.default_rng(seed).standard_normal(n))


def ar1_block_mean_variance(a, b, sigma_eps=1.0):
    """Exact variance of the mean of b consecutive samples of a stationary AR(1) series.

    With rho(t) = a^|t| and var x = sigma_eps^2 / (1 - a^2):
    var = var x / b * [(1 + a)/(1 - a) - 2 a (1 - a^b) / (b (1 - a)^2)].
    """
    var_x = sigma_eps**2 / (1.0 - a * a)
    return var_x / b * ((1 + a) / (1 - a) - 2 * a * (1 - a**b) / (b * (1 - a) ** 2))


# --- chi-square quantiles used by the M-test ------------------------------------------------


def test_chi2_quantile_closed_forms():
    # df = 2 is exponential with mean 2: P(X > x) = exp(-x/2).
    assert chi2_quantile(0.99, 2) == pytest.approx(-2.0 * math.log(0.01), rel=1e-12)
    # df = 1 is z^2: the 0.99 quantile is the square of the normal 0.995 quantile (tabulated).
    assert chi2_quantile(0.99, 1) == pytest.approx(2.5758293035489004**2, rel=1e-10)


@pytest.mark.parametrize("df", [3, 4, 7, 20, 41])
def test_chi2_quantile_against_integrated_density(df):
    # Brute force: integrate the chi^2 density from 0 up to the quantile.
    q = chi2_quantile(0.99, df)
    x = np.linspace(0.0, q, 400_001)[1:]
    log_pdf = (df / 2 - 1) * np.log(x) - x / 2 - (df / 2) * math.log(2) - math.lgamma(df / 2)
    pdf = np.exp(log_pdf)
    cdf = np.sum(0.5 * (pdf[1:] + pdf[:-1]) * np.diff(x)) + x[0] * pdf[0]
    assert cdf == pytest.approx(0.99, abs=2e-5)


# --- block_average ---------------------------------------------------------------------------


@pytest.mark.parametrize("a", [0.9, 0.99])
def test_ar1_stderr_matches_exact_asymptotic(a):
    n = 2**22
    x = ar1(a, n, seed=11)
    r = block_average(x)
    exact = 1.0 / ((1.0 - a) * math.sqrt(n))  # sigma_mean^2 = sigma_eps^2 / (1 - a)^2 / n
    # Tolerance: the error of an error estimate from B independent blocks is 1/sqrt(2 (B - 1)),
    # here <= 1/sqrt(2 * 1023) ~ 2.2 %, plus the known low bias of the first accepted level,
    # ~ tau/(4 b) <= 199 / 4096 ~ 5 % for a = 0.99; 15 % is > 4 sigma beyond the bias.
    assert r.n_blocks >= 1024
    assert r.stderr == pytest.approx(exact, rel=0.15)
    # tau_int = stderr^2 n / var x, so its relative tolerance is twice that of stderr.
    assert r.tau_int == pytest.approx((1 + a) / (1 - a), rel=0.30)
    assert r.reliable, r.note
    assert r.mean == pytest.approx(0.0, abs=5 * exact)


@pytest.mark.parametrize("a", [0.9, 0.99])
def test_ar1_stderr_matches_exact_value_at_chosen_block_length(a):
    # Sharper than the asymptotic check: the exact variance of block means of length b for an
    # AR(1) series includes the finite-b bias, so only the statistical error of the estimate
    # from B blocks, 1/sqrt(2 (B - 1)) relative, remains; allow 5 of those.
    n = 2**22
    r = block_average(ar1(a, n, seed=12))
    b = r.block_len
    expected = math.sqrt(ar1_block_mean_variance(a, b) * b / n)
    assert r.stderr == pytest.approx(expected, rel=5 / math.sqrt(2 * (r.n_blocks - 1)))


def test_white_noise_stderr_is_sigma_over_sqrt_n():
    n, sigma = 2**16, 2.0
    x = sigma * np.random.default_rng(3).standard_normal(n)
    r = block_average(x)
    # Error of the error at level 0: 1/sqrt(2n) ~ 0.3 %; even a false alarm of the M-test
    # (1 %) that stops a few levels deeper stays within ~1 %. 5 % is generous.
    assert r.stderr == pytest.approx(sigma / math.sqrt(n), rel=0.05)
    assert r.tau_int == pytest.approx(1.0, abs=0.1)
    assert r.reliable, r.note


@pytest.mark.parametrize("seed", range(5))
def test_short_correlated_series_is_flagged(seed):
    # tau_int = 199 samples and n = 1000: five independent samples, not enough for an error bar.
    r = block_average(ar1(0.99, 1000, seed))
    assert not r.reliable
    assert r.note


def test_flags_follow_documented_rule():
    r = block_average(ar1(0.99, 2000, seed=0))
    too_few = r.n_blocks < MIN_BLOCKS
    too_short = r.tau_int - 1 > r.block_len / BLOCK_OVER_TAU
    assert r.reliable == (not (too_few or too_short))


def test_non_power_of_two_length_uses_all_samples_in_the_mean():
    x = np.random.default_rng(5).standard_normal(1000)
    r = block_average(x)
    assert r.mean == pytest.approx(x.mean(), abs=1e-15)
    assert r.stderr_curve[0] == pytest.approx(x.std(ddof=1) / math.sqrt(1000), rel=1e-12)


def test_constant_series():
    r = block_average(np.full(100, 0.1))
    assert r.mean == 0.1
    assert r.stderr == 0.0
    assert r.reliable


@pytest.mark.parametrize("n", [0, 1])
def test_too_short_series_gives_nan(n):
    r = block_average(np.ones(n))
    assert math.isnan(r.stderr)
    assert not r.reliable


def test_alternating_series_mean_has_no_error_beyond_level_zero():
    # Pairs average to exactly 0: the blocked means are constant and the M-test rejects level 0
    # (rho = -1), so the error is that of a constant.
    x = np.tile([1.0, -1.0], 512)
    r = block_average(x)
    assert r.block_len >= 2
    assert r.stderr == 0.0


@pytest.mark.parametrize("bad", [np.zeros((3, 3)), np.array([1.0, np.nan, 2.0])])
def test_invalid_input_raises(bad):
    with pytest.raises(ValueError):
        block_average(bad)


# --- jackknife_blocks -----------------------------------------------------------------------


@pytest.mark.parametrize("n", [2**14, 10_000])
def test_jackknife_of_linear_function_equals_block_stderr(n):
    # For f = c1 x + c2 y the leave-one-out deviations are -(B_i - mean B)/(B - 1), so the
    # jackknife variance is var(block means, ddof=1)/B: exactly the blocking error.
    rng = np.random.default_rng(7)
    x = ar1(0.9, n, seed=8)
    y = rng.standard_normal(n)
    z = 2.0 * x - 3.0 * y
    ref = block_average(z)
    jk = jackknife_blocks(lambda a, b: 2.0 * a - 3.0 * b, x, y, block_len=ref.block_len)
    assert jk.stderr == pytest.approx(ref.stderr, rel=1e-10)
    assert jk.value == pytest.approx(ref.mean, rel=1e-12)


def test_jackknife_of_ratio_agrees_with_delta_method():
    # x = mu_x + u, y = mu_y + c u + w, with u, w independent AR(1) of the same a. With
    # V = 1/((1 - a)^2 n): var x_mean = V, var y_mean = (1 + c^2) V, cov = c V, and the delta
    # method gives var(x_mean/y_mean) = (var x - 2 r cov + r^2 var y) / mu_y^2, r = mu_x/mu_y.
    a, n, c, mu_x, mu_y = 0.9, 2**20, 0.5, 3.0, 2.0
    u = ar1(a, n, seed=21)
    w = ar1(a, n, seed=22)
    x, y = mu_x + u, mu_y + c * u + w
    v = 1.0 / ((1.0 - a) ** 2 * n)
    r = mu_x / mu_y
    delta = math.sqrt((v - 2 * r * c * v + r * r * (1 + c * c) * v) / mu_y**2)

    jk = jackknife_blocks(lambda p, q: p / q, x, y)
    # Same tolerance argument as for the AR(1) stderr (B >= 256 blocks, a = 0.9).
    assert jk.n_blocks >= 256
    assert jk.stderr == pytest.approx(delta, rel=0.15)
    assert jk.value == pytest.approx(r, abs=5 * delta)
    assert jk.reliable, jk.note


def test_jackknife_default_block_length_is_the_largest_chosen():
    n = 2**15
    white = np.random.default_rng(1).standard_normal(n)
    slow = ar1(0.95, n, seed=2)
    jk = jackknife_blocks(lambda p, q: p * q, white, slow)
    assert jk.block_len == max(block_average(white).block_len, block_average(slow).block_len)
    assert jk.block_len > 1


def test_jackknife_with_too_few_blocks_is_nan_and_unreliable():
    jk = jackknife_blocks(lambda p: p, np.arange(10.0), block_len=8)
    assert math.isnan(jk.stderr)
    assert not jk.reliable


def test_jackknife_rejects_unequal_lengths():
    with pytest.raises(ValueError):
        jackknife_blocks(lambda p, q: p / q, np.ones(10), np.ones(11))


@pytest.mark.parametrize("a", [0.9, 0.97])
def test_blocking_is_reliable_and_near_exact_from_a_hundred_correlation_times(a):
    """AR(1) x_t = a x_{t-1} + e_t: tau_int = (1 + a)/(1 - a), var = 1/(1 - a^2), so the exact
    standard error of the mean of n samples is sqrt(var tau_int / n). At 200 tau_int the
    blocks are long enough and many enough nearly always, and the error is within the
    blocking's known low bias (~10 %); at 20 tau_int the run is flagged nearly always (a short
    series can underestimate its own correlation time: 1-3 seeds in 60 pass)."""
    tau = (1 + a) / (1 - a)
    exact = np.sqrt(tau / ((1 - a * a) * int(200 * tau)))
    ratios, reliable, short_flagged = [], 0, 0
    for seed in range(30):
        e = np.random.default_rng(seed).normal(size=int(200 * tau))
        x = np.empty(e.size)
        x[0] = e[0] / np.sqrt(1 - a * a)
        for i in range(1, e.size):
            x[i] = a * x[i - 1] + e[i]
        r = block_average(x)
        reliable += r.reliable
        ratios.append(r.stderr / exact)
        short_flagged += not block_average(x[: int(20 * tau)]).reliable
    assert reliable >= 27 and short_flagged >= 27
    assert 0.8 < np.median(ratios) < 1.05
