"""tests of orientational order and stress invariants against analytic limits and brute force."""

import math

import numpy as np
import pytest

from sheargear.analysis.order import (
    deviatoric_stress,
    ensemble_order,
    macroscopic_friction,
    macroscopic_friction_error,
    order_moments,
    order_parameter,
    order_parameter_error,
    pressure,
)


def order_of(theta, m):
    return order_parameter(*order_moments(theta, m), m)


def direction_difference(a, b, m):
    """a - b for m-fold directions (theta and theta + 2 pi k/m are the same), in [-pi/m, pi/m]."""
    period = 2 * math.pi / m
    return (a - b + period / 2) % period - period / 2


# --- S_m and theta_m ------------------------------------------------------------------------


@pytest.mark.parametrize("theta0", [0.0, 0.3, -1.2])
def test_aligned_set_has_full_nematic_order(theta0):
    s2, t2 = order_of(np.full(50, theta0), 2)
    assert s2 == pytest.approx(1.0, abs=1e-12)
    assert t2 == pytest.approx(theta0, abs=1e-12)  # all three lie inside (-pi/2, pi/2]


def test_head_tail_flip_does_not_change_nematic_order():
    theta = np.r_[np.full(10, 0.3), np.full(7, 0.3 + math.pi)]
    s2, t2 = order_of(theta, 2)
    assert s2 == pytest.approx(1.0, abs=1e-12)
    assert t2 == pytest.approx(0.3, abs=1e-12)


@pytest.mark.parametrize("m, tilt, expected", [(2, 2.0, 2.0 - math.pi), (4, 1.0, 1.0 - math.pi / 2),
                                               (4, -0.9, -0.9 + math.pi / 2), (4, 0.5, 0.5)])
def test_tilted_set_wraps_into_principal_branch(m, tilt, expected):
    s, t = order_of(np.full(8, tilt), m)
    assert s == pytest.approx(1.0, abs=1e-12)
    assert t == pytest.approx(expected, abs=1e-12)
    assert -math.pi / m < t <= math.pi / m


@pytest.mark.parametrize("m", [1, 2, 3, 4, 6])
def test_closed_form_matches_definition_eq17_by_brute_force(m):
    # Eq. (17): S_m is the maximum over theta_m of <(1/N) sum cos(m [theta_i - theta_m])>.
    rng = np.random.default_rng(m)
    theta = rng.vonmises(0.7, 1.5, size=(20, 60)) / m  # m theta ordered around 0.7, with spread
    s, t = ensemble_order(theta, m)

    def objective(g):  # (G,) trial directions -> (G,) ensemble mean of cos(m [theta - g])
        return np.cos(m * (theta.reshape(-1, 1) - g)).mean(axis=0)

    coarse = np.linspace(-math.pi / m, math.pi / m, 2001)  # spacing <= pi/1000
    g0 = coarse[np.argmax(objective(coarse))]
    fine = np.linspace(g0 - 2e-3, g0 + 2e-3, 4001)  # spacing 1e-6 around the coarse maximum
    values = objective(fine)
    assert s == pytest.approx(values.max(), abs=1e-9)
    assert abs(direction_difference(t, fine[np.argmax(values)], m)) < 2e-6


def test_isotropic_set_has_order_of_one_over_sqrt_n():
    # For N independent uniform angles, N S_2^2 = |sum_i exp(2 i theta_i)|^2 / N has mean 1
    # exactly and variance 1 - 1/N. Over R realisations the mean of N S_2^2 is 1 within
    # sqrt((1 - 1/N)/R); allow 4 of those.
    n, r = 64, 4000
    theta = np.random.default_rng(0).uniform(0, 2 * math.pi, size=(r, n))
    s2, _ = order_parameter(*order_moments(theta, 2), 2)
    assert s2.shape == (r,)
    assert np.mean(n * s2**2) == pytest.approx(1.0, abs=4 * math.sqrt((1 - 1 / n) / r))


def test_four_fold_set_has_tetratic_but_no_nematic_order():
    # theta = k pi/2 + delta, delta ~ N(0, s^2), 100 of each k. cos(2 theta) = (-1)^k cos(2 delta),
    # so S_2 comes only from the fluctuations: |sin part| ~ 2 s/sqrt(N). S_4 = <cos 4 delta> =
    # exp(-8 s^2) for Gaussian delta, with a sample error ~ sqrt(2*64 s^4)/sqrt(N).
    n_each, s = 100, 0.01
    rng = np.random.default_rng(4)
    k = np.repeat(np.arange(4), n_each)
    theta = k * math.pi / 2 + s * rng.standard_normal(4 * n_each)
    n = theta.size
    s2, _ = order_of(theta, 2)
    s4, t4 = order_of(theta, 4)
    assert s2 < 5 * 2 * s / math.sqrt(n)
    assert s4 == pytest.approx(math.exp(-8 * s**2), abs=5 * math.sqrt(128 * s**4 / n))
    assert abs(t4) < 5 * s / math.sqrt(n)


def test_ensemble_averages_moments_before_magnitude():
    # Two samples, each perfectly aligned, at 0 and pi/2: nematic directors that cancel.
    theta = np.array([np.zeros(10), np.full(10, math.pi / 2)])
    per_sample, _ = order_parameter(*order_moments(theta, 2), 2)
    np.testing.assert_allclose(per_sample, [1.0, 1.0], atol=1e-12)
    s2, _ = ensemble_order(theta, 2)
    assert s2 == pytest.approx(0.0, abs=1e-12)


def test_order_moments_shapes():
    c, s = order_moments(np.zeros(5), 2)
    assert np.shape(c) == () and np.shape(s) == ()
    c, s = order_moments(np.zeros((3, 5)), 2)
    assert c.shape == (3,) and s.shape == (3,)
    with pytest.raises(ValueError):
        order_moments(np.zeros((2, 2, 2)), 2)


# --- stress invariants ----------------------------------------------------------------------


def test_stress_invariants_match_eigenvalues():
    rng = np.random.default_rng(9)
    for _ in range(50):
        pxx, pyy = rng.uniform(0.5, 2.0, size=2)
        pxy = rng.uniform(-1.0, 1.0)
        lam = np.linalg.eigvalsh(np.array([[pxx, pxy], [pxy, pyy]]))  # ascending
        assert deviatoric_stress(pxx, pxy, pyy) == pytest.approx((lam[1] - lam[0]) / 2, rel=1e-12)
        assert pressure(pxx, pyy) == pytest.approx((lam[1] + lam[0]) / 2, rel=1e-12)
        assert macroscopic_friction(pxx, pxy, pyy) == pytest.approx(
            (lam[1] - lam[0]) / (lam[1] + lam[0]), rel=1e-12)


def test_stress_invariants_broadcast_over_arrays():
    pxx, pxy, pyy = np.array([1.0, 2.0]), np.array([0.5, 0.0]), np.array([1.0, 1.0])
    np.testing.assert_allclose(deviatoric_stress(pxx, pxy, pyy), [0.5, 0.5])
    np.testing.assert_allclose(macroscopic_friction(pxx, pxy, pyy), [0.5, 0.5 / 1.5])


def test_friction_without_contacts_is_nan_without_a_warning():
    """No contact: p = sigma_d = 0, so mu = 0/0 is undefined; NaN, and no RuntimeWarning on
    the user's terminal (warnings raised as errors here)."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isnan(macroscopic_friction(0.0, 0.0, 0.0))
        mu = macroscopic_friction(np.array([0.0, 1.0]), np.array([0.0, 0.5]),
                                  np.array([0.0, 1.0]))
    assert np.isnan(mu[0]) and mu[1] == pytest.approx(0.5)


# --- errors by block jackknife --------------------------------------------------------------


@pytest.mark.parametrize("phi0", [0.4, math.pi - 1e-3])  # the second straddles the branch cut
def test_order_parameter_error_matches_delta_method(phi0):
    # Independent samples: moments (c, s) = S (cos phi0, sin phi0) + N(0, sd^2) each. To first
    # order S_m fluctuates with the radial component (sd/sqrt(M)) and m theta_m with the
    # tangential one (sd/(S sqrt(M))). Tolerance: the error of an error from M = 2^14
    # independent samples is 1/sqrt(2 M) ~ 0.6 %; 5 % leaves room for blocking at 2-4 samples.
    m, big_s, sd, n = 2, 0.3, 0.05, 2**14
    rng = np.random.default_rng(17)
    c = big_s * math.cos(phi0) + sd * rng.standard_normal(n)
    s = big_s * math.sin(phi0) + sd * rng.standard_normal(n)
    s_m, theta_m = order_parameter_error(c, s, m)
    assert s_m.stderr == pytest.approx(sd / math.sqrt(n), rel=0.05)
    assert theta_m.stderr == pytest.approx(sd / (big_s * m * math.sqrt(n)), rel=0.05)
    assert abs(direction_difference(theta_m.value, phi0 / m, m)) < 5 * theta_m.stderr
    assert -math.pi / m < theta_m.value <= math.pi / m


def test_macroscopic_friction_error_matches_delta_method():
    # Independent Gaussian components with known sd: var(mu) = sum_k (d mu/d p_k)^2 sd^2 / M,
    # the gradient taken by central finite differences of Eq. (25).
    n, sd = 2**14, 0.02
    mean = np.array([1.0, -0.3, 0.8])  # p_xx, p_xy, p_yy
    rng = np.random.default_rng(23)
    series = mean[:, None] + sd * rng.standard_normal((3, n))
    h = 1e-6
    grad = [(macroscopic_friction(*(mean + h * e)) - macroscopic_friction(*(mean - h * e)))
            / (2 * h) for e in np.eye(3)]
    delta = math.sqrt(sum(g * g for g in grad) * sd**2 / n)
    res = macroscopic_friction_error(*series)
    assert res.stderr == pytest.approx(delta, rel=0.05)
    assert res.value == pytest.approx(macroscopic_friction(*mean), abs=5 * delta)
