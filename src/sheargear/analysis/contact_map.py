"""contact maps in the particle frame (Sec. 5.3, Fig. 14), and the excluded area they show."""

import numpy as np

from .snapshots import contact_arrays, positive_number

__all__ = ["ContactMap", "excluded_area"]


class ContactMap:
    """Sec. 5.3, Fig. 14: g~(x~, y~) and G~_m(x~, y~) of contacting neighbours.

    For every contact, particle j is placed at (x~, y~) = R(-theta_i)(r_j - r_i) / D_ij in
    particle i's frame, and i at R(-theta_j)(r_i - r_j) / D_ij in j's frame (both sides).

    Normalisation: g~ = (weight histogram) / (F N dx~ dy~), a density per particle, so that
    its integral over the plane is the mean weight per particle:

    * ``weight="pairs"`` (default, the paper's "contacting neighbour"): each distinct
      contacting pair counts once per side, however many arm pairs touch, so
      integral g~ dx~ dy~ = 2 (distinct contacting pairs) / N, the mean number of contacting
      neighbours per particle;
    * ``weight="contacts"``: each arm contact counts 1, a side-to-side contact 2 (Sec. 5.1),
      per side, so the integral is Z = 2 (contacts + side-to-side) / N, sheargear's Z.

    Note that the two differ: Z counts arm contacts, and a cross may touch a neighbour with
    several arms. Only the square |x~|, |y~| <= extent is binned; ``z`` is the total including
    anything outside it, ``z_integral`` the integral of the map (equal when the extent holds
    every contact; 2 (shape.radius + 1/2) always does, for particles of one shape).

    G~_m = <cos m(theta_j - theta_i)> over the (weighted) entries of a bin; NaN where empty.

    Parameters
    ----------
    m : int
        Symmetry of G~_m.
    extent : float [D_ij]
        Half-side of the square map.
    bins : int
        Bins per axis.
    weight : "pairs" | "contacts"
    """

    WEIGHTS = ("pairs", "contacts")

    def __init__(self, m, extent, bins, weight="pairs"):
        if int(m) != m or m < 1:
            raise ValueError(f"m = {m!r}: must be a positive integer")
        if int(bins) != bins or bins < 1:
            raise ValueError(f"bins = {bins!r}: must be a positive integer")
        if weight not in self.WEIGHTS:
            raise ValueError(f"weight = {weight!r}: must be one of {self.WEIGHTS}")
        self.m = int(m)
        self.extent = positive_number("extent", extent)
        self.bins = int(bins)
        self.weight = weight
        self._hist = None

    def compute(self, frames_contacts, thetas, D):
        """Accumulate the contacts of F frames.

        Parameters
        ----------
        frames_contacts : sequence of F contact records
            Each a ``probe.Contacts`` or a tuple (i (M,), j (M,), separation (M, 2) [D]
            r_j - r_i [, side (M,) bool]); side is needed for weight="contacts".
        thetas : (F, N) array_like [rad]
            Orientations of each frame.
        D : (N,) array_like [D]
            Particle widths D_i.
        """
        records = list(frames_contacts)
        D = np.asarray(D, dtype=np.float64).ravel()
        N = len(D)
        th = np.asarray(thetas, dtype=np.float64)
        if th.ndim == 1:
            th = th[None, :]
        if th.ndim != 2 or th.shape != (len(records), N):
            raise ValueError(f"thetas must have shape (F, N) = ({len(records)}, {N}), "
                             f"got {th.shape}")
        if N == 0 or not np.all(D > 0):
            raise ValueError("D must hold N >= 1 positive widths")
        edges = np.linspace(-self.extent, self.extent, self.bins + 1)
        hist = np.zeros((self.bins, self.bins))
        chist = np.zeros((self.bins, self.bins))
        total = 0.0
        for f, rec in enumerate(records):
            i, j, sep, side = contact_arrays(rec, f, self.weight == "contacts")
            if np.any((i < 0) | (i >= N) | (j < 0) | (j >= N) | (i == j)):
                raise ValueError(f"frames_contacts[{f}]: particle indices must be in [0, {N}) "
                                 "with i != j")
            if self.weight == "pairs":
                # several arm contacts of one pair count the pair once
                key = np.minimum(i, j) * N + np.maximum(i, j)
                _, first = np.unique(key, return_index=True)
                i, j, sep = i[first], j[first], sep[first]
                w = np.ones(len(i))
            else:
                w = 1.0 + side
            t = th[f]
            Dij = 0.5 * (D[i] + D[j])
            cosm = np.cos(self.m * (t[j] - t[i]))
            for a, s in ((i, 1.0), (j, -1.0)):  # j seen from i, and i seen from j
                c, sn = np.cos(t[a]), np.sin(t[a])
                dx, dy = s * sep[:, 0] / Dij, s * sep[:, 1] / Dij
                xt = c * dx + sn * dy
                yt = -sn * dx + c * dy
                hist += np.histogram2d(xt, yt, bins=(edges, edges), weights=w)[0]
                chist += np.histogram2d(xt, yt, bins=(edges, edges), weights=w * cosm)[0]
            total += 2.0 * w.sum()
        self._edges = edges
        self._hist, self._chist = hist, chist
        self._F, self._N, self._total = len(records), N, total
        return self

    def _need(self):
        if self._hist is None:
            raise RuntimeError("ContactMap: call compute() first")

    @property
    def x_edges(self):
        """(bins + 1,) [D_ij] bin edges along x~ (the same along y~)."""
        return np.linspace(-self.extent, self.extent, self.bins + 1)

    y_edges = x_edges

    @property
    def x(self):
        """(bins,) [D_ij] bin centres along x~ (the same along y~)."""
        e = self.x_edges
        return 0.5 * (e[1:] + e[:-1])

    y = x

    @property
    def bin_area(self):
        """[D_ij^2] area dx~ dy~ of one bin."""
        return (2.0 * self.extent / self.bins) ** 2

    @property
    def g(self):
        """(bins, bins) [1/D_ij^2] g~ at (x[ix], y[iy]) as g[ix, iy] (transpose for imshow)."""
        self._need()
        return self._hist / (self._F * self._N * self.bin_area)

    @property
    def counts(self):
        """(bins, bins) summed weights per bin over frames (entries from both sides)."""
        self._need()
        return self._hist.copy()

    @property
    def G(self):
        """(bins, bins) G~_m = <cos m(theta_j - theta_i)> per bin, NaN where empty."""
        self._need()
        out = np.full(self._hist.shape, np.nan)
        np.divide(self._chist, self._hist, out=out, where=self._hist > 0)
        return out

    @property
    def z(self):
        """Mean weight per particle over the whole plane (inside the extent or not):
        contacting neighbours per particle (weight="pairs") or Z (weight="contacts")."""
        self._need()
        return self._total / (self._F * self._N)

    @property
    def z_integral(self):
        """integral of g~ over the map; equals ``z`` when no contact lies outside the extent."""
        return float(self.g.sum() * self.bin_area)



def excluded_area(counts, bin_area):
    """Area of the empty bins 4-connected to the centre of the map; NaN if they reach its edge."""
    empty = counts == 0
    n = empty.shape[0]
    lo, hi = (n - 1) // 2, n // 2  # the central bin(s) of each axis
    seed = np.zeros_like(empty)
    seed[lo:hi + 1, lo:hi + 1] = True
    region = seed & empty
    if not region.any():
        return 0.0
    while True:
        grown = region.copy()
        grown[1:, :] |= region[:-1, :]
        grown[:-1, :] |= region[1:, :]
        grown[:, 1:] |= region[:, :-1]
        grown[:, :-1] |= region[:, 1:]
        grown &= empty
        if (grown == region).all():
            break
        region = grown
    if region[0, :].any() or region[-1, :].any() or region[:, 0].any() or region[:, -1].any():
        return np.nan
    return float(region.sum() * bin_area)
