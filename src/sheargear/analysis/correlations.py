"""snapshot correlations (Secs. 5.3-5.4): g and G_m in strips along the director, Eqs. (27)-(28),
and every analysis of a run's frames at once.

Every analysis is an object whose ``compute(...)`` returns itself, with the results as
properties (freud-like). Inputs are snapshots (snapshots.py):

    frames:   a sequence of (pos, box_strain), pos (N, 3) [D, D, rad] = x, y, theta, in the
              Lees-Edwards box of side L whose image above is displaced by +box_strain L in x;
    contacts: per frame, a record with i (M,), j (M,), separation (M, 2) [D] = r_j - r_i
              (minimum image), side (M,) bool (a ``probe.Contacts``, or a tuple
              (i, j, separation[, side])); :func:`frame_contacts` builds one from a frame.

    >>> pc = PairCorrelation(r_max=10.0, dr=0.05, width=0.5).compute(frames, L, theta_2)
    >>> pc.x, pc.g_x, pc.g_y           # g(x', 0) and g(0, y') of Eq. (27)
    >>> out = analyze_frames(system, frames)   # everything, as plain arrays and scalars

Coordinates: x' is the director axis at angle theta_ref from the flow direction x, y' is
perpendicular to it (Fig. 13b); the particle frame (x~, y~) of particle i is at angle theta_i,
and contact-map distances are scaled by D_ij = (D_i + D_j)/2 (Fig. 13a; contact_map.py).
Lengths in D.

The pair loops are O(N^2) per frame (all pairs, no cell list): fine for the N ~ 10^3 of the
paper; a cell list is the next step if larger N is needed.
"""

import numpy as np

from sheargear.kernels.correlations import ROW_R, ROW_X, ROW_Y, strip_pairs

from .contact_map import ContactMap
from .features import scalar_features
from .order import ensemble_order
from .snapshots import director, frame_arrays, frame_contacts, positive_number

__all__ = [
    "ContactMap",
    "OrientationalCorrelation",
    "PairCorrelation",
    "analyze_frames",
    "director",
    "frame_contacts",
    "scalar_features",
]

# ----------------------------------------------------------------------------------------------
# Eq. (27) and Eq. (28): correlations in strips along the director axes
# ----------------------------------------------------------------------------------------------

class _StripCorrelation:
    """Shared binning of PairCorrelation and OrientationalCorrelation."""

    def __init__(self, r_max, dr, width):
        self.dr = positive_number("dr", dr)
        self.width = positive_number("width", width)
        r_max = positive_number("r_max", r_max)
        self.n_bins = max(1, int(np.ceil(r_max / self.dr - 1e-9)))
        self.r_max = self.n_bins * self.dr  # rounded up to a whole number of bins
        self._counts = None

    def _accumulate(self, frames, L, theta_ref, ms):
        L = positive_number("L", L)
        reach = np.hypot(self.r_max, self.width)
        if reach >= 0.5 * L:
            raise ValueError(f"r_max = {self.r_max:.6g}, width = {self.width:.6g}: the strip "
                             f"must fit in the minimum-image disk, hypot(r_max, width) = "
                             f"{reach:.6g} < L/2 = {0.5 * L:.6g}")
        theta_ref = float(theta_ref)
        pos, strain = frame_arrays(frames)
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
    pos, strain = frame_arrays(frames)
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
