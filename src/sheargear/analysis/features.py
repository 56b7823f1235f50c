"""scalar features of computed snapshot analyses, for a summary table: peaks, decay lengths, areas."""

import numpy as np

from .contact_map import excluded_area

__all__ = ["decay_length", "scalar_features"]


def decay_length(r, G, k0):
    """First r > r[k0] where |G| falls below |G[k0]| / e, linearly interpolated; NaN if none."""
    a = np.abs(G)
    a0 = a[k0]
    if not np.isfinite(a0) or a0 == 0.0:
        return np.nan
    thr = a0 / np.e
    prev = k0
    for k in range(k0 + 1, len(a)):
        if not np.isfinite(a[k]):
            continue
        if a[k] < thr:
            return float(r[prev] + (a[prev] - thr) / (a[prev] - a[k]) * (r[k] - r[prev]))
        prev = k
    return np.nan


def scalar_features(pair=None, orientational=(), contact_map=None, r_contact=None):
    """A few scalars for a summary table, from computed analyses (any may be omitted).

    ``r_contact`` [D] bounds the search for the contact peak: bins with centre < r_contact
    (default: all). Particles in contact are closer than 2 R_max, so analyze_frames passes
    that; it keeps noise at large r from posing as the peak when statistics are poor.

    From ``pair`` (PairCorrelation), for s in (x, y), i.e. g(x', 0) and g(0, y'):
        ``g_{s}_peak_r`` [D], ``g_{s}_peak``: position (bin centre) and height of the highest
        bin below r_contact (the first, contact, peak); ``g_{s}_onset`` [D]: lower edge of the
        first non-empty bin (the closest approach seen along that axis).
    From each ``OrientationalCorrelation`` of symmetry m:
        ``G{m}_{s}_contact``: G_m in the most populated bin of the strip below r_contact (the
        bin of the g peak); ``G{m}_{s}_decay`` [D]: first distance beyond it at which |G_m|
        drops below 1/e of that value (linear interpolation between bin centres; NaN if it
        never does within r_max).
    From ``contact_map`` (ContactMap):
        ``contact_empty_fraction``: fraction of the map's bins that are empty (depends on the
        extent); ``excluded_area`` [D_ij^2]: area of the empty region around the origin (bins
        4-connected to the centre; NaN if it reaches the map edge, i.e. is not enclosed by
        sampled contacts); ``contact_z`` (weight="pairs": contacting neighbours per particle)
        or ``contact_Z`` (weight="contacts").
    """
    out = {}

    def peak_bin(obj, values):
        n = obj.n_bins if r_contact is None else max(1, int(np.sum(obj.x < r_contact)))
        return int(np.argmax(values[:n]))

    if pair is not None:
        for s, g in (("x", pair.g_x), ("y", pair.g_y)):
            k = peak_bin(pair, g)
            out[f"g_{s}_peak_r"] = float(pair.x[k])
            out[f"g_{s}_peak"] = float(g[k])
            nz = np.flatnonzero(g > 0)
            out[f"g_{s}_onset"] = float(pair.edges[nz[0]]) if len(nz) else np.nan
    for oc in orientational:
        for s, n, G in (("x", oc.pairs_x, oc.G_x), ("y", oc.pairs_y, oc.G_y)):
            k = peak_bin(oc, n)
            out[f"G{oc.m}_{s}_contact"] = float(G[k]) if n[k] > 0 else np.nan
            out[f"G{oc.m}_{s}_decay"] = decay_length(oc.x, G, k) if n[k] > 0 else np.nan
    if contact_map is not None:
        counts = contact_map.counts
        out["contact_empty_fraction"] = float(np.mean(counts == 0))
        out["excluded_area"] = excluded_area(counts, contact_map.bin_area)
        key = "contact_z" if contact_map.weight == "pairs" else "contact_Z"
        out[key] = contact_map.z
    return out
