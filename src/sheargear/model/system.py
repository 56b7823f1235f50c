"""the per-particle tables of a system: a shape, a size mixture, N and phi.

A `System` is a plain immutable value: everything the kernels need that does not change while
the state evolves. Particles of a mixture are the same shape scaled by their width D_i.
"""

from dataclasses import dataclass, field

import numpy as np

from sheargear.kernels.layout import N_PDATA, P_AREA, P_C2, P_D, P_INERTIA, P_MOBR, P_MOBT, P_R, P_S2
from .shapes import Shape


@dataclass(frozen=True)
class Species:
    """A fraction of the particles, of width D [D]."""

    D: float = 1.0
    fraction: float = 1.0


# one species of width 1
DEFAULT_MIXTURE = (Species(1.0, 1.0),)


def box_length(total_area, phi):
    """Eq. (15): L = sqrt(sum_i A_i / phi) [D]."""
    return float(np.sqrt(total_area / phi))


def species_counts(N, mixture):
    """Particle counts per species: largest remainders, so they sum to N (deterministic)."""
    raw = np.array([m.fraction for m in mixture]) * N
    counts = np.floor(raw).astype(int)
    short = N - counts.sum()
    order = np.argsort(-(raw - counts), kind="stable")
    counts[order[:short]] += 1
    return counts


@dataclass(frozen=True)
class System:
    """Shape, mixture and box of N particles at packing fraction phi.

    D: (N,) [D] particle widths; body: (N, A, 5) [D] arms in the body frame, scaled by D_i
    (midpoint x, y, half spine x, y, half length); n_arms: (N,); pdata: (N, 8), see contacts.
    """

    shape: Shape
    mixture: tuple
    N: int
    phi: float
    L: float = field(init=False)
    D: np.ndarray = field(init=False, repr=False)
    body: np.ndarray = field(init=False, repr=False)
    n_arms: np.ndarray = field(init=False, repr=False)
    pdata: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        counts = species_counts(self.N, self.mixture)
        D = np.repeat([m.D for m in self.mixture], counts).astype(np.float64)
        shape = self.shape
        arms = np.asarray(shape.arms, dtype=np.float64)
        mid = 0.5 * (arms[:, :2] + arms[:, 2:])
        half = 0.5 * (arms[:, 2:] - arms[:, :2])
        hl = np.hypot(half[:, 0], half[:, 1])
        unit = np.concatenate([mid, half, hl[:, None]], axis=1)  # (A, 5) at D = 1
        body = D[:, None, None] * unit[None, :, :]
        area = D**2 * shape.area
        inertia = D**2 * shape.inertia
        pdata = np.empty((self.N, N_PDATA))
        pdata[:, P_D] = D
        pdata[:, P_R] = D * (shape.radius + 0.5)
        pdata[:, P_MOBT] = 1.0 / area
        pdata[:, P_MOBR] = 1.0 / (inertia * area)
        pdata[:, P_C2] = shape.c2
        pdata[:, P_S2] = shape.s2
        pdata[:, P_AREA] = area
        pdata[:, P_INERTIA] = inertia
        for name, value in [("D", D), ("body", body), ("pdata", pdata)]:
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        n_arms = np.full(self.N, len(arms), dtype=np.int64)
        n_arms.setflags(write=False)
        object.__setattr__(self, "n_arms", n_arms)
        object.__setattr__(self, "L", box_length(area.sum(), self.phi))

    @property
    def areas(self):
        """(N,) [D^2] particle areas A_i."""
        return self.pdata[:, P_AREA]

    @property
    def R_max(self):
        """Largest bounding radius [D]."""
        return float(self.pdata[:, P_R].max())
