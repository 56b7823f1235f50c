"""Paired differences of seeds against a reference step, and the fit of a power law in the
step to them: the analysis of benchmarks/studies/heun_bias.py.

values are (steps, seeds) arrays, row 0 the reference step; every seed ran every step from
the same prepared state, so a difference is taken seed by seed and its error is the spread of
the differences over the independent seeds.
"""

import numpy as np

EXPONENTS = np.arange(0.25, 5.0 + 1e-9, 0.0025)   # the grid the exponent is profiled on
# (heun_bias_render.EXPONENT_RANGE names its ends)


def paired(values, blocks):
    """Per dt (rows of values, (dts, seeds)): the mean paired difference against row 0, its
    error from the seeds' spread, and the block-averaging error of the same differences
    (blocks: (dts, seeds, blocks))."""
    d = values - values[0]
    n = values.shape[1]
    seed_err = d.std(axis=1, ddof=1) / np.sqrt(n)
    db = blocks - blocks[0]
    per_seed = db.std(axis=2, ddof=1) / np.sqrt(db.shape[2])   # (dts, seeds)
    block_err = np.sqrt((per_seed ** 2).sum(axis=1)) / n
    return d.mean(axis=1), seed_err, block_err


def fit_scale(x, d, w, offset=False):
    """(c, chi^2) of d = c x, or with offset of d = a + c x, by weighted least squares
    (weights w)."""
    if offset:
        sw, sx, sd = w.sum(), (w * x).sum(), (w * d).sum()
        c = float((sw * (w * x * d).sum() - sx * sd) / (sw * (w * x * x).sum() - sx * sx))
        a = (sd - c * sx) / sw
        return c, float((w * (d - a - c * x) ** 2).sum())
    c = float((w * x * d).sum() / (w * x * x).sum())
    return c, float((w * (d - c * x) ** 2).sum())


def fit_power(dts, d, w, exponents=EXPONENTS, offset=False):
    """(p, c, chi^2) of d = c (dt^p - dt_0^p) over dts[1:] (d[0] is the reference's 0), or
    with offset of d = a + c dt^p over every dt; p the best of exponents (a scalar fixes it)."""
    dts = np.asarray(dts, dtype=float)
    best = None
    for p in np.atleast_1d(exponents):
        if offset:
            c, chi2 = fit_scale(dts ** p, d, w, offset=True)
        else:
            c, chi2 = fit_scale(dts[1:] ** p - dts[0] ** p, d[1:], w[1:])
        if best is None or chi2 < best[2]:
            best = (float(p), c, chi2)
    return best


def fit_observable(dts, values, err, at, statistic=None):
    """The free and the dt^2 fits of one observable, values (dts, seeds), with delete-one-seed
    jackknife errors of p, c and the bias at dt = at against dt -> 0 (c at^p).

    Without statistic: the seeds' means at each dt fitted as a + c dt^p (err (dts,) their
    errors), the offset a taking up the reference's own noise, which every paired difference
    shares. With statistic ((dts, seeds) -> (dts,), e.g. an rms): statistic(values - values[0])
    fitted as c (dt^p - dt_0^p) (err its errors; row 0 is 0 by construction).
    """
    offset = statistic is None
    err = np.asarray(err, dtype=float)
    w = np.divide(1.0, err ** 2, out=np.zeros_like(err), where=err > 0)
    if not offset:
        w[0] = 0.0
    n = values.shape[1]

    def fits(v):
        d = v.mean(axis=1) if offset else statistic(v - v[0])
        p, c, chi2 = fit_power(dts, d, w, offset=offset)
        _, c2, chi2_2 = fit_power(dts, d, w, 2.0, offset=offset)
        return np.array([p, c, c * at ** p, c2, c2 * at ** 2]), chi2, chi2_2

    full, chi2, chi2_2 = fits(values)
    jack = np.array([fits(np.delete(values, i, axis=1))[0] for i in range(n)])
    jerr = np.sqrt((n - 1) / n * ((jack - jack.mean(axis=0)) ** 2).sum(axis=0))
    dof = len(dts) - (3 if offset else 2)    # points less the parameters of the free fit
    keys = ("p", "c", "bias_paper_dt", "c_dt2", "bias_paper_dt_dt2")
    out = {k: [float(v), float(e)] for k, v, e in zip(keys, full, jerr)}
    out.update(chi2_per_dof=chi2 / dof if dof > 0 else float("nan"),
               chi2_per_dof_dt2=chi2_2 / (dof + 1) if dof + 1 > 0 else float("nan"))
    return out
