"""snapshot analysis: pair and orientational correlations, contact maps (Secs. 5.3-5.4).

Every analysis is an object whose ``compute(...)`` returns itself, with the results as
properties (freud-like). Inputs are snapshots:

    frames:   a sequence of (pos, box_strain), pos (N, 3) [D, D, rad] = x, y, theta, in the
              Lees-Edwards box of side L whose image above is displaced by +box_strain L in x;
    contacts: per frame, a record with i (M,), j (M,), separation (M, 2) [D] = r_j - r_i
              (minimum image), side (M,) bool (a ``simulation.Contacts``, or a tuple
              (i, j, separation[, side])); :func:`frame_contacts` builds one from a frame.

    >>> pc = PairCorrelation(r_max=10.0, dr=0.05, width=0.5).compute(frames, L, theta_2)
    >>> pc.x, pc.g_x, pc.g_y           # g(x', 0) and g(0, y') of Eq. (27)
    >>> out = analyze_frames(system, frames)   # everything, as plain arrays and scalars

Coordinates: x' is the director axis at angle theta_ref from the flow direction x, y' is
perpendicular to it (Fig. 13b); the particle frame (x~, y~) of particle i is at angle theta_i,
and contact-map distances are scaled by D_ij = (D_i + D_j)/2 (Fig. 13a). Lengths in D.

The pair loops are O(N^2) per frame (all pairs, no cell list): fine for the N ~ 10^3 of the
paper; a cell list is the next step if larger N is needed.
"""

import numpy as np

from sheargear.kernels.correlations import ROW_R, ROW_X, ROW_Y, strip_pairs
from .order import ensemble_order

__all__ = [
    "PairCorrelation",
    "OrientationalCorrelation",
    "ContactMap",
    "frame_contacts",
    "director",
    "scalar_features",
    "analyze_frames",
]

# shapes with C = dI/I below this are 4-fold (beta = 1 cross, disk): their director is theta_4
FOURFOLD_C = 1e-9


# ----------------------------------------------------------------------------------------------
# input normalisation (once, at the boundary)
# ----------------------------------------------------------------------------------------------

def _positive(name, value):
    v = float(value)
    if not np.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} = {value!r}: must be a finite number > 0")
    return v


def _frames(frames):
    """(F, N, 3) positions and (F,) box strains from a sequence of (pos, box_strain)."""
    frames = list(frames)
    if not frames:
        raise ValueError("frames: need at least one (pos, box_strain) frame, got none")
    pos, strain = [], []
    for f, item in enumerate(frames):
        try:
            p, g = item
        except (TypeError, ValueError):
            raise ValueError(f"frames[{f}]: must be a pair (pos, box_strain), got {type(item)}")
        p = np.asarray(p, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2:
            raise ValueError(f"frames[{f}]: pos must have shape (N, 3) with N >= 2, got {p.shape}")
        if pos and p.shape != pos[0].shape:
            raise ValueError(f"frames[{f}]: pos has shape {p.shape}, frame 0 has {pos[0].shape}; "
                             "all frames must hold the same N")
        if not np.all(np.isfinite(p)):
            raise ValueError(f"frames[{f}]: pos has non-finite entries")
        g = float(g)
        if not np.isfinite(g):
            raise ValueError(f"frames[{f}]: box_strain = {g!r} must be finite")
        pos.append(p)
        strain.append(g)
    return np.ascontiguousarray(pos), np.array(strain)


def _contacts(record, f, need_side):
    """(i, j, separation, side) arrays of one frame's contact record."""
    if hasattr(record, "separation"):
        i, j, sep = record.i, record.j, record.separation
        side = getattr(record, "side", None)
    else:
        try:
            i, j, sep, *rest = record
        except (TypeError, ValueError):
            raise ValueError(f"frames_contacts[{f}]: must be a Contacts record or a tuple "
                             f"(i, j, separation[, side]), got {type(record)}")
        side = rest[0] if rest else None
    i = np.asarray(i, dtype=np.int64).ravel()
    j = np.asarray(j, dtype=np.int64).ravel()
    sep = np.asarray(sep, dtype=np.float64).reshape(-1, 2)
    if not len(i) == len(j) == len(sep):
        raise ValueError(f"frames_contacts[{f}]: i, j, separation have lengths "
                         f"{len(i)}, {len(j)}, {len(sep)}; they must agree")
    if side is None:
        if need_side:
            raise ValueError(f"frames_contacts[{f}]: weight='contacts' needs the side-to-side "
                             "flags (a Contacts record, or a tuple with side)")
        side = np.zeros(len(i), dtype=bool)
    side = np.asarray(side, dtype=bool).ravel()
    if len(side) != len(i):
        raise ValueError(f"frames_contacts[{f}]: side has length {len(side)}, i has {len(i)}")
    return i, j, sep, side


# ----------------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------------

def frame_contacts(system, pos, box_strain):
    """Every contacting arm pair of one snapshot, as a ``simulation.Contacts`` record.

    Parameters
    ----------
    system : System
    pos : (N, 3) array_like [D, D, rad]
    box_strain : float
        Lees-Edwards box strain of the frame (only its value mod 1 matters).
    """
    from sheargear.model.simulation import contacts_at  # the kernels only for this helper
    return contacts_at(system, pos, box_strain)


def director(thetas, C):
    """The run's director: (m, theta_m) with m = 2, or m = 4 for 4-fold shapes (C < 1e-9).

    Eqs. (18)-(19) over the ensemble; Sec. 5.4 takes x' along S_2, or along S_4 for the
    beta = 1 cross (C = 0).

    Parameters
    ----------
    thetas : (F, N) array_like [rad]
    C : float
        The shape's anisotropy dI/I (``shape.C``).

    Returns
    -------
    m : int
    theta_m : float [rad], in (-pi/m, pi/m]
    """
    m = 4 if C < FOURFOLD_C else 2
    return m, float(ensemble_order(np.asarray(thetas, dtype=np.float64), m)[1])


# ----------------------------------------------------------------------------------------------
# Eq. (27) and Eq. (28): correlations in strips along the director axes
# ----------------------------------------------------------------------------------------------

class _StripCorrelation:
    """Shared binning of PairCorrelation and OrientationalCorrelation."""

    def __init__(self, r_max, dr, width):
        self.dr = _positive("dr", dr)
        self.width = _positive("width", width)
        r_max = _positive("r_max", r_max)
        self.n_bins = max(1, int(np.ceil(r_max / self.dr - 1e-9)))
        self.r_max = self.n_bins * self.dr  # rounded up to a whole number of bins
        self._counts = None

    def _accumulate(self, frames, L, theta_ref, ms):
        L = _positive("L", L)
        reach = np.hypot(self.r_max, self.width)
        if reach >= 0.5 * L:
            raise ValueError(f"r_max = {self.r_max:.6g}, width = {self.width:.6g}: the strip "
                             f"must fit in the minimum-image disk, hypot(r_max, width) = "
                             f"{reach:.6g} < L/2 = {0.5 * L:.6g}")
        theta_ref = float(theta_ref)
        pos, strain = _frames(frames)
        F, N = pos.shape[:2]
        ms = np.asarray(ms, dtype=np.float64).reshape(-1)
        counts = np.zeros((3, self.n_bins))
        cos_sums = np.zeros((len(ms), 3, self.n_bins))
        c, s = np.cos(theta_ref), np.sin(theta_ref)
        for f in range(F):
            strip_pairs(pos[f], L, strain[f] * L, c, s, self.dr, self.width, ms, counts,
                         cos_sums)
        self._counts = counts
        self._L, self._N, self._F, self._theta_ref = L, N, F, theta_ref
        return pos, cos_sums

    def _need(self):
        if self._counts is None:
            raise RuntimeError(f"{type(self).__name__}: call compute() first")

    @property
    def edges(self):
        """(n_bins + 1,) [D] bin edges 0, dr, ..., r_max along the strip."""
        return self.dr * np.arange(self.n_bins + 1)

    @property
    def x(self):
        """(n_bins,) [D] bin centres: |x'| for the x' strip, |y'| for the y' strip, |r|."""
        return self.dr * (np.arange(self.n_bins) + 0.5)

    @property
    def theta_ref(self):
        """[rad] angle of the x' axis from the flow direction x, as given to compute()."""
        self._need()
        return self._theta_ref

    @property
    def pairs_x(self):
        """(n_bins,) ordered pairs (i->j and j->i both counted) summed over frames, x' strip."""
        self._need()
        return self._counts[ROW_X].copy()

    @property
    def pairs_y(self):
        """(n_bins,) ordered pairs summed over frames in the y' strip."""
        self._need()
        return self._counts[ROW_Y].copy()

    @property
    def pairs_r(self):
        """(n_bins,) ordered pairs summed over frames in the annuli |r| in [r_k, r_k + dr)."""
        self._need()
        return self._counts[ROW_R].copy()


class PairCorrelation(_StripCorrelation):
    """Eq. (27): g(x', 0) and g(0, y') in thin strips along the director axes, and radial g(r).

    g(x', 0): ordered pairs i != j (Lees-Edwards minimum image) with |y'| < width and |x'| in
    [x_k, x_k + dr) (both signs of x' folded), divided per frame by N (N / L^2) (2 dr)(2 width),
    the count an ideal gas of density N / L^2 would give around each of N particles; likewise
    g(0, y') with x' and y' exchanged, and g(r) over annuli of area pi (r_{k+1}^2 - r_k^2).
    This is Eq. (27) averaged over the strip, so N uniform random points give (N - 1)/N.

    Parameters
    ----------
    r_max : float [D]
        Extent of the strips (rounded up to a multiple of dr); hypot(r_max, width) < L/2.
    dr : float [D]
        Bin width along the strip.
    width : float [D]
        Half-width of the strips.
    """

    def compute(self, frames, L, theta_ref):
        """Accumulate the frames.

        Parameters
        ----------
        frames : sequence of (pos (N, 3) [D, D, rad], box_strain float)
        L : float [D]
            Box side.
        theta_ref : float [rad]
            Angle of the x' axis from the flow direction (theta_2, or theta_4 for 4-fold shapes).
        """
        self._accumulate(frames, L, theta_ref, ())
        return self

    def _norm(self):
        self._need()
        return self._F * self._N * self._N / self._L**2

    @property
    def g_x(self):
        """(n_bins,) g(x', 0), dimensionless, at the bin centres ``x``."""
        return self._counts[ROW_X] / (self._norm() * 4.0 * self.dr * self.width)

    @property
    def g_y(self):
        """(n_bins,) g(0, y'), dimensionless, at the bin centres ``x``."""
        return self._counts[ROW_Y] / (self._norm() * 4.0 * self.dr * self.width)

    @property
    def g_r(self):
        """(n_bins,) radial g(r), dimensionless, at the bin centres ``x``."""
        e = self.edges
        return self._counts[ROW_R] / (self._norm() * np.pi * (e[1:] ** 2 - e[:-1] ** 2))


class OrientationalCorrelation(_StripCorrelation):
    """Eq. (28): G_m(x', 0) and G_m(0, y') = <cos m(theta_j - theta_i)> - S_m^2 in the strips.

    The mean runs over the ordered pairs in a bin (same strips and bins as PairCorrelation)
    and over frames; S_m is the ensemble order parameter of the same frames, Eq. (18) (moments
    averaged over frames, then the magnitude). NaN in bins without pairs.

    Parameters
    ----------
    m : int
        Symmetry (2 nematic, 4 tetratic).
    r_max, dr, width : float [D]
        As for PairCorrelation.
    """

    def __init__(self, m, r_max, dr, width):
        if int(m) != m or m < 1:
            raise ValueError(f"m = {m!r}: must be a positive integer")
        self.m = int(m)
        super().__init__(r_max, dr, width)

    def compute(self, frames, L, theta_ref):
        """Accumulate the frames (see PairCorrelation.compute)."""
        pos, cos_sums = self._accumulate(frames, L, theta_ref, (self.m,))
        self._cos = cos_sums[0]
        self._S = float(ensemble_order(pos[:, :, 2], self.m)[0])
        return self

    @property
    def S_m(self):
        """S_m of the frames, Eq. (18)."""
        self._need()
        return self._S

    def _mean(self, row):
        self._need()
        n = self._counts[row]
        out = np.full(self.n_bins, np.nan)
        np.divide(self._cos[row], n, out=out, where=n > 0)
        return out

    @property
    def cos_x(self):
        """(n_bins,) <cos m(theta_j - theta_i)> in the x' strip (NaN where empty)."""
        return self._mean(ROW_X)

    @property
    def cos_y(self):
        """(n_bins,) <cos m(theta_j - theta_i)> in the y' strip (NaN where empty)."""
        return self._mean(ROW_Y)

    @property
    def G_x(self):
        """(n_bins,) G_m(x', 0), dimensionless, at the bin centres ``x`` (NaN where empty)."""
        return self._mean(ROW_X) - self._S**2

    @property
    def G_y(self):
        """(n_bins,) G_m(0, y'), dimensionless (NaN where empty)."""
        return self._mean(ROW_Y) - self._S**2

    @property
    def G_r(self):
        """(n_bins,) radially averaged G_m(r), dimensionless (NaN where empty)."""
        return self._mean(ROW_R) - self._S**2


# ----------------------------------------------------------------------------------------------
# Sec. 5.3: contact maps in the particle frame
# ----------------------------------------------------------------------------------------------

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
        self.extent = _positive("extent", extent)
        self.bins = int(bins)
        self.weight = weight
        self._hist = None

    def compute(self, frames_contacts, thetas, D):
        """Accumulate the contacts of F frames.

        Parameters
        ----------
        frames_contacts : sequence of F contact records
            Each a ``simulation.Contacts`` or a tuple (i (M,), j (M,), separation (M, 2) [D]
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
            i, j, sep, side = _contacts(rec, f, self.weight == "contacts")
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


# ----------------------------------------------------------------------------------------------
# scalar features
# ----------------------------------------------------------------------------------------------

def _decay_length(r, G, k0):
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


def _excluded_area(counts, bin_area):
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
            out[f"G{oc.m}_{s}_decay"] = _decay_length(oc.x, G, k) if n[k] > 0 else np.nan
    if contact_map is not None:
        counts = contact_map.counts
        out["contact_empty_fraction"] = float(np.mean(counts == 0))
        out["excluded_area"] = _excluded_area(counts, contact_map.bin_area)
        key = "contact_z" if contact_map.weight == "pairs" else "contact_Z"
        out[key] = contact_map.z
    return out


# ----------------------------------------------------------------------------------------------
# everything at once
# ----------------------------------------------------------------------------------------------

def analyze_frames(system, frames, m_values=(2, 4), r_max=None, dr=0.05, width=0.5,
                   extent=None, bins=120, contacts=None):
    """All of Secs. 5.3-5.4 for the frames of one run, as plain arrays and scalars.

    The director axis x' is theta_2, or theta_4 for 4-fold shapes (shape.C < 1e-9), of the
    frames (:func:`director`).

    Parameters
    ----------
    system : System
        Supplies L, D (N,) and the shape.
    frames : sequence of (pos (N, 3), box_strain)
    m_values : tuple of int
        Symmetries for G_m, G~_m and S_m.
    r_max : float [D], optional
        Strip extent; default min(8 R_max, largest allowed by L/2).
    dr, width : float [D]
        Strip bin width and half-width.
    extent : float [D_ij], optional
        Contact-map half-side; default 2 (shape.radius + 1/2), which holds every contact.
    bins : int
        Contact-map bins per axis.
    contacts : sequence of contact records, optional
        One per frame; default computed with :func:`frame_contacts`.

    Returns
    -------
    dict of ndarray / float / int:
        ``m_director``, ``theta_ref`` [rad]; ``r`` (n_bins,) [D] strip bin centres; ``g_x``,
        ``g_y``, ``g_r`` (n_bins,); for each m: ``S{m}``, ``theta{m}`` [rad], ``G{m}_x``,
        ``G{m}_y``, ``G{m}_r`` (n_bins,), ``contact_G{m}`` (bins, bins); ``contact_x``
        (bins,) [D_ij] map bin centres (both axes); ``contact_g`` (bins, bins) [1/D_ij^2]
        (weight="pairs"), ``contact_g_contacts`` (weight="contacts"), indexed [ix, iy]; and the
        scalars of :func:`scalar_features` (plus ``contact_Z``).
    """
    pos, strain = _frames(frames)
    frames = list(zip(pos, strain))
    L, D = float(system.L), np.asarray(system.D)
    if pos.shape[1] != len(D):
        raise ValueError(f"frames hold N = {pos.shape[1]} particles, system.N = {len(D)}")
    thetas = pos[:, :, 2]
    m_dir, theta_ref = director(thetas, system.shape.C)
    if r_max is None:
        r_max = min(8.0 * system.R_max, 0.999 * np.sqrt((0.5 * L) ** 2 - width**2) - dr)
    if extent is None:
        extent = 2.0 * (system.shape.radius + 0.5) * (1.0 + 1e-9)
    if contacts is None:
        contacts = [frame_contacts(system, p, g) for p, g in frames]
    contacts = list(contacts)
    if len(contacts) != len(frames):
        raise ValueError(f"contacts: {len(contacts)} records for {len(frames)} frames")

    out = {"m_director": m_dir, "theta_ref": theta_ref}
    pc = PairCorrelation(r_max, dr, width).compute(frames, L, theta_ref)
    out.update(r=pc.x, g_x=pc.g_x, g_y=pc.g_y, g_r=pc.g_r)
    ocs = []
    cmap = None
    for m in m_values:
        oc = OrientationalCorrelation(m, r_max, dr, width).compute(frames, L, theta_ref)
        ocs.append(oc)
        S, th = ensemble_order(thetas, m)
        out.update({f"S{m}": float(S), f"theta{m}": float(th), f"G{m}_x": oc.G_x,
                    f"G{m}_y": oc.G_y, f"G{m}_r": oc.G_r})
        cm = ContactMap(m, extent, bins).compute(contacts, thetas, D)
        out[f"contact_G{m}"] = cm.G
        if cmap is None:
            cmap = cm
    if cmap is None:  # no m given: the map itself does not depend on m
        cmap = ContactMap(2, extent, bins).compute(contacts, thetas, D)
    cz = ContactMap(2, extent, bins, weight="contacts").compute(contacts, thetas, D)
    out.update(contact_x=cmap.x, contact_g=cmap.g, contact_g_contacts=cz.g, contact_Z=cz.z)
    out.update(scalar_features(pc, ocs, cmap, r_contact=2.0 * system.R_max))
    return out
