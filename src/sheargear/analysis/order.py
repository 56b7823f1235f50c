"""orientational order S_m, theta_m and stress invariants p, sigma_d, mu from ensemble means.

The reference/analysis side of Eqs. (18), (19), (25), (26) of Marschall & Teitel (crosses). The
engine accumulates per-sample sums in its own kernels; this module turns them into the paper's
observables. Both S_m and sigma_d are magnitudes of *ensemble-averaged* components: average
first (cos, sin; p_xx, p_xy, p_yy over samples), then take the magnitude. Averaging per-sample
magnitudes instead would give a nonzero "order" even for a disordered system (for N isotropic
particles the per-sample S_2 is ~ 1/sqrt(N)).

Angles are in radians, measured from the flow direction x; stresses in units of k_e / D^2.
"""

from __future__ import annotations

import numpy as np

from .statistics import JackknifeResult, jackknife_blocks


def order_moments(theta, m: int):
    """Per-sample means of cos(m theta) and sin(m theta) over particles.

    Parameters
    ----------
    theta : (N,) or (M, N) array_like [rad]
        Particle orientations, one sample or M samples of N particles.
    m : int
        Symmetry of the order parameter (2 nematic, 4 tetratic).

    Returns
    -------
    cos_mean, sin_mean : () or (M,) ndarray
        ``(1/N) sum_i cos(m theta_i)`` and ``(1/N) sum_i sin(m theta_i)`` per sample.
    """
    t = np.asarray(theta, dtype=np.float64)
    if t.ndim not in (1, 2) or t.shape[-1] == 0:
        raise ValueError(f"theta must have shape (N,) or (M, N) with N >= 1, got {t.shape}")
    mt = m * t
    return np.cos(mt).mean(axis=-1), np.sin(mt).mean(axis=-1)


def order_parameter(cos_mean, sin_mean, m: int):
    """Eqs. (18)-(19): magnitude S_m and direction theta_m from (ensemble-averaged) moments.

    Parameters
    ----------
    cos_mean, sin_mean : float or array_like
        ``<(1/N) sum cos(m theta_i)>`` and ``<(1/N) sum sin(m theta_i)>``, same shape.
    m : int
        Symmetry of the order parameter.

    Returns
    -------
    S_m : float or ndarray
        ``sqrt(cos_mean^2 + sin_mean^2)``, in [0, 1].
    theta_m : float or ndarray [rad]
        ``atan2(sin_mean, cos_mean) / m``, in (-pi/m, pi/m]: one full period of an m-fold
        director (theta_m and theta_m + 2 pi/m are the same direction), so no information is
        lost. Eq. (19) gives tan(m theta_m) only; atan2 picks the branch at which
        cos(m [theta - theta_m]) is maximal, as Eq. (17) requires. theta_m = 0 when S_m = 0.
    """
    c = np.asarray(cos_mean, dtype=np.float64)
    s = np.asarray(sin_mean, dtype=np.float64)
    return np.hypot(c, s)[()], (np.arctan2(s, c) / m)[()]


def ensemble_order(theta_samples, m: int):
    """Eq. (18)-(19) over an ensemble: average the moments over samples, then the magnitude.

    Parameters
    ----------
    theta_samples : (M, N) array_like [rad]
        M steady-state samples of N particle orientations.
    m : int
        Symmetry of the order parameter.

    Returns
    -------
    S_m : float
    theta_m : float [rad], in (-pi/m, pi/m]
    """
    t = np.asarray(theta_samples, dtype=np.float64)
    if t.ndim != 2:
        raise ValueError(f"theta_samples must have shape (M, N), got {t.shape}")
    c, s = order_moments(t, m)
    return order_parameter(c.mean(), s.mean(), m)


def pressure(pxx, pyy):
    """Pressure p = (p_xx + p_yy)/2, half the trace of the stress tensor Eq. (24) [k_e/D^2]."""
    return 0.5 * (np.asarray(pxx, dtype=np.float64) + pyy)[()]


def deviatoric_stress(pxx, pxy, pyy):
    """Eq. (26): sigma_d = sqrt(p_xy^2 + (p_xx - p_yy)^2 / 4) [k_e/D^2].

    Half the difference of the eigenvalues of the symmetric tensor [[p_xx, p_xy], [p_xy, p_yy]];
    pass ensemble-averaged components. If the measured tensor is not symmetric, pass the
    symmetric part (p_xy + p_yx)/2 as ``pxy``, as Eq. (26) does.
    """
    pxx = np.asarray(pxx, dtype=np.float64)
    return np.hypot(pxy, 0.5 * (pxx - pyy))[()]


def macroscopic_friction(pxx, pxy, pyy):
    """Eq. (25): mu = sigma_d / p, from ensemble-averaged stress components (dimensionless);
    NaN where p = 0 (no contact), without a warning."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return (deviatoric_stress(pxx, pxy, pyy) / pressure(pxx, pyy))[()]


def order_parameter_error(
    cos_series, sin_series, m: int, block_len: int | None = None
) -> tuple[JackknifeResult, JackknifeResult]:
    """S_m and theta_m of the ensemble with block-jackknife errors.

    Parameters
    ----------
    cos_series, sin_series : (M,) array_like
        Time series of the per-sample moments from :func:`order_moments`.
    m : int
        Symmetry of the order parameter.
    block_len : int, optional
        Jackknife block length [samples]; default chosen by blocking (see
        :func:`sheargear.statistics.jackknife_blocks`).

    Returns
    -------
    S_m, theta_m : JackknifeResult
        theta_m [rad] in (-pi/m, pi/m]; its jackknife replicas are measured relative to the
        full-ensemble direction, so that replicas straddling the branch cut at +-pi/m do not
        produce a spurious 2 pi/m spread.
    """
    c0 = float(np.mean(cos_series))
    s0 = float(np.mean(sin_series))
    s_m = jackknife_blocks(lambda c, s: np.hypot(c, s), cos_series, sin_series, block_len=block_len)
    phi0 = np.arctan2(s0, c0)  # m theta_m of the full ensemble

    def theta(c, s):
        # Rotate the moments by -phi0, take the (small) angle, and rotate back.
        rel = np.arctan2(s * np.cos(phi0) - c * np.sin(phi0), c * np.cos(phi0) + s * np.sin(phi0))
        return (phi0 + rel) / m

    theta_m = jackknife_blocks(theta, cos_series, sin_series, block_len=s_m.block_len)
    return s_m, theta_m


def macroscopic_friction_error(pxx, pxy, pyy, block_len: int | None = None) -> JackknifeResult:
    """Eq. (25) mu = sigma_d/p of ensemble means, with block-jackknife error.

    Parameters
    ----------
    pxx, pxy, pyy : (M,) array_like [k_e/D^2]
        Time series of the per-sample stress components, Eq. (24).
    block_len : int, optional
        Jackknife block length [samples]; default chosen by blocking.
    """
    return jackknife_blocks(macroscopic_friction, pxx, pxy, pyy, block_len=block_len)
