"""what a drawn particle's colour says: a fixed hue, its orientation, or a per-particle
quantity of the snapshot (virial pressure, contact number, rotation rate) with its colour bar.

The quantities come from the snapshot's stored fields (config snapshot_fields, runs/fields.py)
through analysis.particle_fields:

    pressure   p_i [k_e], the particle's share of the Eq. (24) virial (sum_i p_i = L^2 p),
               from the contact list: needs snapshot_fields contacts
    Z          z_i, its contacting arm pairs, side-to-side counted twice (mean over particles:
               the time series' Z), stored with forces (or counted from the contact list)
    theta_dot  theta_dot_i / gamma_dot, Eq. (14) from the stored torque by the step loop's own
               velocity kernel (theta_dot_i [1/t0] in a relaxation): needs forces
"""

from dataclasses import dataclass

import numpy as np

from .canvas import require_matplotlib

__all__ = ["COLORS", "QUANTITIES", "Scale", "particle_colors", "particle_quantity", "scale_of"]

COLORS = ("particle", "orientation", "pressure", "Z", "theta_dot")
QUANTITIES = ("pressure", "Z", "theta_dot")
# the snapshot_fields entry each quantity is read from (Z: either)
NEEDS = {"pressure": ("contacts",), "Z": ("forces", "contacts"), "theta_dot": ("forces",)}
# Seed of the per-particle colours: fixed, so that a particle keeps its colour in a movie.
COLOR_SEED = 20190417


@dataclass(frozen=True)
class Scale:
    """The colour scale of a quantity: values vmin..vmax mapped onto the colormap cmap (a
    matplotlib name); label names the quantity and its unit (the colour bar's)."""

    vmin: float
    vmax: float
    cmap: str
    label: str

    def colors(self, values):
        """(N, 4) RGBA of values (N,)."""
        mpl = require_matplotlib()
        from matplotlib.colors import Normalize
        return mpl.colormaps[self.cmap](Normalize(self.vmin, self.vmax)(np.asarray(values)))


def _label(color, gamma_dot):
    if color == "pressure":
        return "$p_i$ [$k_e$], share of $\\mathcal{L}^2 p$ (Eq. 24)"
    if color == "Z":
        return "$z_i$, contacts (side-to-side counted twice)"
    return "$\\dot\\theta_i/\\dot\\gamma$" if gamma_dot > 0 else "$\\dot\\theta_i$ [$1/t_0$]"


def scale_of(color, values, gamma_dot=1.0):
    """The Scale of a quantity over values (any shape, e.g. every frame of a movie): from 0
    (or a lower minimum) to the maximum for pressure and Z, symmetric about 0 for
    theta_dot."""
    v = np.asarray(values, dtype=np.float64)
    hi = float(v.max()) if v.size else 1.0
    if color == "theta_dot":
        top = float(np.abs(v).max()) if v.size else 1.0
        top = top if top > 0 else 1.0
        return Scale(-top, top, "coolwarm", _label(color, gamma_dot))
    lo = min(0.0, float(v.min())) if v.size else 0.0
    return Scale(lo, hi if hi > lo else lo + 1.0, "viridis", _label(color, gamma_dot))


def particle_quantity(run, k, color):
    """(N,) the quantity `color` (one of QUANTITIES) of snapshot k of a reader.RunFile.
    ValueError in one line naming the snapshot_fields to set when the file lacks them."""
    from sheargear.analysis import particle_fields
    have = run.fields
    need = NEEDS[color]
    if not any(name in have for name in need):
        raise ValueError(f"--color = {color!r}: {run.path} stores no per-snapshot "
                         f"{' or '.join(need)}; run it with snapshot_fields: [{need[0]}]")
    N = len(run.D)
    if color == "Z":
        if "forces" in have:
            return np.asarray(run.snapshots.z[k])
        return particle_fields.contact_numbers(run.contacts(k), N)
    if color == "pressure":
        return particle_fields.virial_pressure(run.contacts(k), N)
    cfg = run.config
    sn = run.snapshots
    rate = particle_fields.rotation_rates(cfg.system(), sn.pos[k], sn.torque[k], cfg.gamma_dot)
    return rate / cfg.gamma_dot if cfg.gamma_dot > 0 else rate


def particle_colors(frame, color="particle", scale=None):
    """(N, 4) RGBA per particle and what the colour bar shows: fixed random hues
    ("particle", None); a cyclic map of theta mod pi, mod pi/2 for 4-fold shapes
    ("orientation", the period [rad]); or frame.values, the frame's quantity `color`, on
    `scale` (default scale_of the frame's values; a Scale)."""
    mpl = require_matplotlib()
    from matplotlib.colors import hsv_to_rgb
    N = len(frame.pos)
    if color == "particle":
        rng = np.random.default_rng(COLOR_SEED)
        hsv = np.column_stack([rng.random(N), rng.uniform(0.35, 0.75, N),
                               rng.uniform(0.75, 0.95, N)])
        return np.column_stack([hsv_to_rgb(hsv), np.ones(N)]), None
    if color == "orientation":
        period = np.pi / 2 if frame.fourfold else np.pi
        cmap = mpl.colormaps["twilight_shifted"]
        return cmap(np.mod(frame.pos[:, 2], period) / period), period
    if color not in QUANTITIES:
        raise ValueError(f"--color = {color!r}: must be one of {', '.join(COLORS)}")
    if frame.values is None or frame.quantity != color:
        raise ValueError(f"--color = {color!r}: this frame holds no {color} values "
                         "(take it with Run.frame(k, color))")
    scale = scale or scale_of(color, frame.values, frame.gamma_dot)
    return scale.colors(frame.values), scale
