"""steady-state means with error bars: blocking (Flyvbjerg-Petersen + M-test) and block jackknife.

A time series of one observable sampled in steady state, ``x: (n,)``, has correlated samples, so
``std(x)/sqrt(n)`` underestimates the error of its mean by ``sqrt(tau_int)``. Here:

* :func:`block_average` repeatedly averages neighbouring pairs of samples (the blocking
  transformation of Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)) and picks the first
  blocking level at which the block means are statistically independent by the "M-test" of
  Jonsson, Phys. Rev. E 98, 043304 (2018).
* :func:`jackknife_blocks` gives the error of a quantity that is a nonlinear function of several
  ensemble means (``mu = sigma_d / p``, ``S_m``) by leaving out one block at a time, with the block
  length chosen by :func:`block_average`.

Units are those of the input; block lengths and correlation times are in samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

# Fewer independent blocks than this and the error bar itself is uncertain by more than
# 1/sqrt(2 (16 - 1)) ~ 18 %, which we call not trustworthy.
MIN_BLOCKS = 16

# False-alarm probability of the M-test at each level (Jonsson 2018 uses 1 %).
SIGNIFICANCE = 0.01

# Blocks must be this many (excess) correlation times long to count as independent. For an
# exponentially correlated series the variance of the block means at block length b is low by
# ~ tau_int / (2 b), so b >= 3 (tau_int - 1) keeps the stderr less than ~8 % low, as far as the
# (itself low-biased) tau_int estimate can tell (tests/test_statistics.py, AR(1) series).
BLOCK_OVER_TAU = 3.0


@dataclass(frozen=True)
class BlockResult:
    """The mean of a time series and its blocking error.

    Attributes
    ----------
    mean : float
        Mean of all ``n`` samples [units of x].
    stderr : float
        Standard error of ``mean`` [units of x]; NaN for fewer than 2 samples.
    block_len : int
        Block length at the chosen blocking level [samples], a power of two.
    tau_int : float
        Integrated correlation time implied by ``stderr``: ``stderr**2 * n / var(x)`` [samples];
        1 for uncorrelated samples (our convention: tau_int = 1 + 2 sum_t rho(t)).
    n_blocks : int
        Number of blocks of length ``block_len``.
    reliable : bool
        False when the series is too short for ``stderr`` to be trusted.
    note : str
        Why ``reliable`` is False (empty otherwise, or a remark on a degenerate input).
    stderr_curve : tuple of float
        The blocking curve: naive standard error at every level 0, 1, ... (block length 2**level).
    """

    mean: float
    stderr: float
    block_len: int
    tau_int: float
    n_blocks: int
    reliable: bool
    note: str = ""
    stderr_curve: tuple = ()


@dataclass(frozen=True)
class JackknifeResult:
    """A function of ensemble means and its block-jackknife error.

    Attributes
    ----------
    value : float
        ``func`` evaluated at the means of the full series (not bias corrected).
    stderr : float
        Block-jackknife standard error of ``value``.
    block_len : int
        Block length used [samples].
    n_blocks : int
        Number of blocks left out one at a time.
    reliable : bool
        False with fewer than ``min_blocks`` blocks, or when a series' own blocking was unreliable.
    note : str
        Why ``reliable`` is False.
    """

    value: float
    stderr: float
    block_len: int
    n_blocks: int
    reliable: bool
    note: str = ""


def _as_series(x, name: str = "x") -> np.ndarray:
    """Validate one time series at the boundary: 1-D, finite, float64."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D time series, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite; it has {np.count_nonzero(~np.isfinite(a))} NaN/inf")
    return a


def _chi2_sf(x: float, df: int) -> float:
    """Survival function P(chi2_df > x) for integer df, from its closed form (no scipy).

    Even df: exp(-x/2) sum_{i<df/2} (x/2)^i / i!.  Odd df: erfc(sqrt(x/2)) plus
    2 phi(sqrt x) sum_{r=1}^{(df-1)/2} x^{r-1/2} / (1*3*...*(2r-1)), phi the normal density.
    """
    if x <= 0.0:
        return 1.0
    if df % 2 == 0:
        term, total = 1.0, 1.0
        for i in range(1, df // 2):
            term *= 0.5 * x / i
            total += term
        return math.exp(-0.5 * x) * total
    total = math.erfc(math.sqrt(0.5 * x))
    term = 2.0 * math.exp(-0.5 * x) / math.sqrt(2.0 * math.pi) * math.sqrt(x)  # r = 1
    for r in range(1, (df - 1) // 2 + 1):
        total += term
        term *= x / (2 * r + 1)
    return total


@lru_cache(maxsize=None)
def chi2_quantile(p: float, df: int) -> float:
    """Quantile x with P(chi2_df <= x) = p, for integer df >= 1, by bisection on the exact sf."""
    lo, hi = 0.0, df + 20.0 * math.sqrt(2.0 * df) + 60.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if _chi2_sf(mid, df) > 1.0 - p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def blocking_levels(x: np.ndarray) -> list[np.ndarray]:
    """Block means at every blocking level, ``[x, pair means of x, ...]`` down to 2 blocks.

    An odd trailing sample is dropped at each level, so level k averages the first
    ``(n // 2**k) * 2**k`` samples in blocks of ``2**k``.
    """
    levels = [x]
    while len(levels[-1]) >= 4:
        y = levels[-1]
        m = len(y) // 2
        levels.append(0.5 * (y[0 : 2 * m : 2] + y[1 : 2 * m : 2]))
    return levels


def _lag1_autocorrelation(y: np.ndarray) -> float:
    """Lag-1 autocorrelation of y with its own mean; 0 for a constant y (nothing correlated)."""
    d = y - y.mean()
    c0 = np.dot(d, d)
    if c0 == 0.0:
        return 0.0
    return float(np.dot(d[:-1], d[1:]) / c0)


def _level_stderr(y: np.ndarray, block_len: int, n: int) -> float:
    """Standard error of the mean of n samples from the block means y of length block_len.

    var(block mean) ~ sigma^2 tau_int / block_len, so var(mean of n) = var(block means) block_len / n;
    this is var(y)/len(y) when the blocks tile the series exactly.
    """
    return math.sqrt(np.var(y, ddof=1) * block_len / n)


def m_test_level(levels: list[np.ndarray], significance: float = SIGNIFICANCE) -> int:
    """Jonsson's M-test: the first level j whose block means, and those of all coarser levels,
    show no significant lag-1 autocorrelation.

    M_j = sum_{k >= j} n_k rho_k^2, with rho_k the lag-1 autocorrelation of the n_k block means at
    level k, is asymptotically chi^2 with (number of levels - j) degrees of freedom when those
    block means are independent; level j is accepted when M_j is below the (1 - significance)
    quantile. At the default significance the coarsest level (2 or 3 blocks, n rho^2 <= 3 <
    6.63) always passes, so a level is always found; a series too short to decorrelate shows up
    as too few blocks at that level.
    """
    terms = np.array([len(y) * _lag1_autocorrelation(y) ** 2 for y in levels])
    m = np.cumsum(terms[::-1])[::-1]
    n_levels = len(levels)
    for j in range(n_levels):
        if m[j] < chi2_quantile(1.0 - significance, n_levels - j):
            return j
    return n_levels - 1  # only for significance > ~0.08; the caller flags the few blocks


def block_average(
    x, min_blocks: int = MIN_BLOCKS, significance: float = SIGNIFICANCE
) -> BlockResult:
    """Mean of a steady-state time series with a blocking error bar.

    Parameters
    ----------
    x : (n,) array_like, finite
        Time series of one observable, equally spaced samples [any units].
    min_blocks : int
        Minimum number of independent blocks for the result to be called reliable.
    significance : float
        False-alarm probability of the M-test.

    Returns
    -------
    BlockResult
        The block length is chosen by :func:`m_test_level`, then raised level by level until
        the blocks are at least ``BLOCK_OVER_TAU * (tau_int - 1)`` long, tau_int the correlation
        time that level's error implies (blocks shorter than that are not independent of each
        other; with little data the M-test cannot see their residual correlation yet). The
        result is flagged unreliable when that level has fewer than ``min_blocks`` blocks, or
        when even the coarsest level is too short. For an AR(1) series this holds from about
        100 correlation times on (MIN_BLOCKS blocks of 3 tau_int, rounded up to a power of two:
        summary.steady_span_needed), where the error is within ~10 % of the exact one.

    Notes
    -----
    Like every "first level that looks independent" rule, the M-test stops where the residual
    correlation of the block means just stops being detectable, so ``stderr`` is biased low by
    roughly ``tau_int / (4 block_len)``: a few per cent for long series (AR(1) with a = 0.99 and
    n = 2**22: 3-5 %), more when the series is only a few hundred correlation times long.
    """
    a = _as_series(x)
    n = len(a)
    if n < 2:
        mean = float(a[0]) if n == 1 else math.nan
        return BlockResult(mean, math.nan, 1, math.nan, n, False, f"only {n} sample(s)")
    if np.ptp(a) == 0.0:
        # A constant has no error at all; tau_int = 1 by convention (0/0 otherwise).
        return BlockResult(float(a[0]), 0.0, 1, 1.0, n, True, "constant series", (0.0,))

    levels = blocking_levels(a)
    curve = tuple(_level_stderr(y, 2**k, n) for k, y in enumerate(levels))
    var = np.var(a, ddof=1)
    level = m_test_level(levels, significance)
    # then up to the first level whose blocks are as long as the correlation time they imply
    # asks (BLOCK_OVER_TAU): with little data the M-test accepts blocks whose residual
    # correlation it cannot yet see
    while level < len(levels) - 1 and curve[level] ** 2 * n / var - 1.0 > 2**level / BLOCK_OVER_TAU:
        level += 1
    block_len = 2**level
    n_blocks = len(levels[level])
    stderr = curve[level]
    tau_int = stderr**2 * n / var

    notes = []
    if n_blocks < min_blocks:
        notes.append(f"plateau reached only at {n_blocks} < {min_blocks} blocks of {block_len}")
    if tau_int - 1.0 > block_len / BLOCK_OVER_TAU:
        notes.append(
            f"blocks of {block_len} are shorter than {BLOCK_OVER_TAU:g} (tau_int - 1) = "
            f"{BLOCK_OVER_TAU * (tau_int - 1.0):.1f}"
        )
    return BlockResult(
        mean=float(a.mean()),
        stderr=stderr,
        block_len=block_len,
        tau_int=float(tau_int),
        n_blocks=n_blocks,
        reliable=not notes,
        note="; ".join(notes),
        stderr_curve=curve,
    )


def jackknife_blocks(
    func: Callable, *series, block_len: int | None = None, min_blocks: int = MIN_BLOCKS
) -> JackknifeResult:
    """Block-jackknife error of ``func(mean(series[0]), mean(series[1]), ...)``.

    Parameters
    ----------
    func : callable
        ``func(*means) -> float``, written elementwise (numpy ufuncs, arithmetic): it is called once
        with scalars and once with ``(B,)`` arrays of the B leave-one-block-out means.
    *series : (n,) array_like, finite
        Simultaneous time series of the observables whose means enter ``func`` (same n).
    block_len : int, optional
        Block length [samples]; default the largest :func:`block_average` block length among
        ``series``, so that the blocks of every series are decorrelated.
    min_blocks : int
        Fewer blocks than this flags the result unreliable.

    Returns
    -------
    JackknifeResult
        ``var = (B - 1)/B sum_b (f_b - mean_b f_b)^2`` over the B leave-one-block-out estimates
        f_b, rescaled by ``B * block_len / n`` for the trailing ``n % block_len`` samples, which
        are used in ``value`` but not in the error. For a linear ``func`` this is exactly the
        blocking error of :func:`block_average` at the same block length.
    """
    if not series:
        raise ValueError("jackknife_blocks needs at least one series")
    arrays = [_as_series(s, f"series[{i}]") for i, s in enumerate(series)]
    n = len(arrays[0])
    if any(len(s) != n for s in arrays):
        raise ValueError(f"series must have equal lengths, got {[len(s) for s in arrays]}")

    notes = []
    if block_len is None:
        results = [block_average(s, min_blocks) for s in arrays]
        block_len = max(r.block_len for r in results)
        notes += [f"series[{i}]: {r.note}" for i, r in enumerate(results) if not r.reliable]
    if block_len < 1:
        raise ValueError(f"block_len must be >= 1, got {block_len}")

    value = float(func(*(s.mean() for s in arrays)))
    n_blocks = n // block_len
    if n_blocks < 2:
        return JackknifeResult(value, math.nan, block_len, n_blocks, False, f"{n_blocks} block(s) of {block_len}")

    used = n_blocks * block_len
    sums = [s[:used].reshape(n_blocks, block_len).sum(axis=1) for s in arrays]
    # Leave-one-out means: (total - block) / (used - block_len), one per block.
    loo = [(b.sum() - b) / (used - block_len) for b in sums]
    f = np.asarray(func(*loo), dtype=np.float64)  # (n_blocks,)
    if f.shape != (n_blocks,):
        raise ValueError(f"func must be elementwise: got shape {f.shape} from {n_blocks} blocks")
    dev = f - f.mean()
    stderr = math.sqrt((n_blocks - 1) / n_blocks * np.dot(dev, dev) * used / n)

    if n_blocks < min_blocks:
        notes.append(f"only {n_blocks} < {min_blocks} blocks of {block_len}")
    return JackknifeResult(value, stderr, block_len, n_blocks, not notes, "; ".join(notes))
