"""particle shapes as tables of spherocylinder arms, with their mass properties.

A particle is a rigid union of spherocylinders ("arms") of width D = 1 (Marschall & Teitel,
Sec. 2): an arm is the set of points within 1/2 of its spine segment. A shape is therefore a
table ``arms: (n_arms, 4) [D]`` of spine end points ``x0, y0, x1, y1`` in the body frame, plus
the mass properties the equations of motion need (Eqs. (9)-(11), (13)-(14)): the area 𝒜 and
the second-moment tensor per unit area M = ∫ r⊗r dA / 𝒜 about the centre of mass, computed
exactly for the union by mass.py. A custom table is checked by arms_check.py; the builders here
check their parameters.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType

import numpy as np

from .arms_check import validate_arms
from .errors import MISSING, REPR_LIMIT, ShapeError, short_repr
from .mass import mass_properties

__all__ = [
    "MISSING",
    "REPR_LIMIT",
    "SHAPE_NAMES",
    "Shape",
    "ShapeError",
    "build_shape",
    "cross",
    "cross_C_eq23",
    "custom",
    "disk",
    "f_theta",
    "isolated_order",
    "isolated_rotation",
    "rod",
    "short_repr",
    "staple",
]

SHAPE_NAMES = ("disk", "rod", "cross", "staple", "custom")

# Parameters each builder takes, with defaults (None = required). alpha = 4 is the paper's value
# for every arm (Sec. 2).
SIGNATURES = {
    "disk": {},
    "rod": {"alpha": 4.0},
    "cross": {"alpha": 4.0, "beta": None},
    "staple": {"alpha": 4.0},
    "custom": {"arms": None},
}



@dataclass(frozen=True, eq=False, repr=False)
class Shape:
    """A rigid union of spherocylinder arms of width D = 1, with its mass properties.

    Attributes:
        name: "disk" | "rod" | "cross" | "staple" | "custom" (or a custom label).
        params: read-only mapping of the builder's parameters, e.g. {"alpha": 4.0, "beta": 0.5};
            for custom shapes {"arms": ((x0, y0, x1, y1), ...)} as given (before centring).
        arms: (n_arms, 4) [D] spine end points x0, y0, x1, y1 in the body frame, centre of mass
            of the union at the origin; read-only.
        area: 𝒜 [D²], area of the union (overlaps counted once), Eq. (9).
        inertia: I [D²] = ∫ r² dA / 𝒜 about the centre of mass = sum of the eigenvalues of M,
            Eqs. (10)-(11).
        delta_inertia: ΔI [D²] ≥ 0, difference of the eigenvalues of M.
        c2: (M_xx - M_yy) / I in the body frame (= C for the built-in shapes, whose body axis
            is a principal axis).
        s2: 2 M_xy / I in the body frame (0 for the built-in shapes).
        area_env: 𝒜_env [D²], area of the convex envelope (Sec. 5, Fig. 5).
        radius: [D] largest distance from the centre of mass to a spine point; the particle
            fits in a disk of radius ``radius + 1/2``.

    Two shapes are equal (and hash equal) when name and params are; everything else is a
    function of those.
    """

    name: str
    params: Mapping
    arms: np.ndarray
    area: float
    inertia: float
    delta_inertia: float
    c2: float
    s2: float
    area_env: float
    radius: float

    def __post_init__(self):
        arms = np.array(self.arms, dtype=np.float64).reshape(-1, 4)
        arms.flags.writeable = False
        object.__setattr__(self, "arms", arms)
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))

    @property
    def C(self) -> float:
        """ΔI / I (= sqrt(c2² + s2²)), the anisotropy in Eqs. (11), (20)-(23)."""
        return self.delta_inertia / self.inertia

    @property
    def convexity(self) -> float:
        """𝒜 / 𝒜_env: 1 for convex particles, smaller the more non-convex (Fig. 5)."""
        return self.area / self.area_env

    @property
    def n_arms(self) -> int:
        return self.arms.shape[0]

    def _key(self):
        return (self.name, tuple(sorted(self.params.items())))

    def __eq__(self, other):
        if not isinstance(other, Shape):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def __repr__(self):
        return (f"Shape(name={self.name!r}, params={dict(self.params)!r}, n_arms={self.n_arms}, "
                f"area={self.area:.6g}, inertia={self.inertia:.6g}, C={self.C:.6g}, "
                f"convexity={self.convexity:.6g})")


# ----------------------------------------------------------------------------------------------
# Physics helpers
# ----------------------------------------------------------------------------------------------

def f_theta(shape: Shape, theta):
    """Eq. (11), generalised: rotational drag f(θ) = ½[1 - c2 cos 2θ + s2 sin 2θ].

    f(θ) = ∫ y² dA / ∫ r² dA for the body rotated by θ (counter-clockwise) from the body frame:
    the lab y of a body point is x_b sin θ + y_b cos θ, so ∫ y² dA / 𝒜 = M_xx sin²θ + M_yy cos²θ
    + 2 M_xy sin θ cos θ, and dividing by I = M_xx + M_yy gives the form above. With s2 = 0 and
    c2 = ΔI/I it is the paper's Eq. (11).

    Args:
        shape: the particle.
        theta: array-like [rad], any shape.
    Returns:
        f: same shape as theta [dimensionless], in [(1 - C)/2, (1 + C)/2].
    """
    two_theta = 2.0 * np.asarray(theta, dtype=np.float64)
    return 0.5 * (1.0 - shape.c2 * np.cos(two_theta) + shape.s2 * np.sin(two_theta))


def _check_C(C):
    C = np.asarray(C, dtype=np.float64)
    if not np.all((C >= 0.0) & (C <= 1.0)):
        raise ValueError(f"C = {C!r}: must be in [0, 1] (C = ΔI/I)")
    return C


def isolated_rotation(C):
    """Eq. (21): -⟨θ̇⟩/γ̇ = ½ √(1 - C²) for an isolated particle.

    Args: C: array-like in [0, 1]. Returns: same shape, in [0, 1/2].
    """
    return 0.5 * np.sqrt(1.0 - _check_C(C) ** 2)


def isolated_order(C):
    """Eq. (22): nematic order S₂ = (1 - √(1 - C²)) / C of an isolated particle.

    Evaluated as the algebraically equal C / (1 + √(1 - C²)), which has no cancellation for
    small C and gives the C → 0 limit S₂ = 0 without a special case.

    Args: C: array-like in [0, 1]. Returns: same shape, in [0, 1].
    """
    C = _check_C(C)
    return C / (1.0 + np.sqrt(1.0 - C**2))


def cross_C_eq23(alpha: float, beta: float) -> float:
    """Eq. (23): C = ΔI/I of a cross with long arm α, short arm βα, width 1.

    Valid for α ≥ 1 and 1/α ≤ β ≤ 1, where the two arms overlap in exactly a unit square (then
    𝒜 I and 𝒜 ΔI follow from two spherocylinders minus that square); outside it raises.
    """
    a, b = float(alpha), float(beta)
    if not (a >= 1.0 and 1.0 / a <= b <= 1.0):
        raise ValueError(f"Eq. (23) needs alpha >= 1 and 1/alpha <= beta <= 1, got {a}, {b}")
    num = 4 * a * (1 - b) + 3 * math.pi * a**2 * (1 - b**2) + 4 * a**3 * (1 - b**3)
    den = (3 * math.pi - 8 + 12 * a * (1 + b) + 3 * math.pi * a**2 * (1 + b**2)
           + 4 * a**3 * (1 + b**3))
    return num / den


@lru_cache(maxsize=256)
def _assemble(name: str, params: tuple, arms: tuple) -> Shape:
    """Shape from validated arms (tuple of 4-tuples, any origin); cached on its key."""
    return Shape(name=name, params=dict(params), **mass_properties(arms))


# ----------------------------------------------------------------------------------------------
# Validation of the builders' parameters
# ----------------------------------------------------------------------------------------------

def _real(key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ShapeError(key, value, "must be a real number")
    x = float(value)
    if not math.isfinite(x):
        raise ShapeError(key, value, "must be finite")
    return x


def _alpha(value, strict: bool) -> float:
    a = _real("alpha", value)
    if strict and not a > 0.0:
        raise ShapeError("alpha", value,
                         "must be > 0 (alpha = 0 would stack all arms on one point)")
    if a < 0.0:
        raise ShapeError("alpha", value, "must be >= 0")
    return a


# ----------------------------------------------------------------------------------------------
# Builders
# ----------------------------------------------------------------------------------------------

def disk() -> Shape:
    """A disk of diameter D = 1: one zero-length arm at the origin (α = 0, Sec. 2)."""
    return _assemble("disk", (), ((0.0, 0.0, 0.0, 0.0),))


def rod(alpha: float = 4.0) -> Shape:
    """A spherocylinder of asphericity α = L/D (Fig. 1a): spine from (-α/2, 0) to (α/2, 0).

    α = 0 is geometrically a disk but keeps the name "rod".
    """
    a = _alpha(alpha, strict=False)
    return _assemble("rod", (("alpha", a),), ((-a / 2, 0.0, a / 2, 0.0),))


def cross(alpha: float = 4.0, *, beta: float) -> Shape:
    """A cross (Fig. 1c, d): long arm L = α along x, short arm L' = βα along y, both centred.

    θ = 0 puts the long arm along the flow (Fig. 2a). Requires α > 0 and 0 < β ≤ 1.
    """
    a = _alpha(alpha, strict=True)
    b = _real("beta", beta)
    if not 0.0 < b <= 1.0:
        raise ShapeError("beta", beta, "must be in (0, 1]")
    s = b * a
    return _assemble("cross", (("alpha", a), ("beta", b)),
                     ((-a / 2, 0.0, a / 2, 0.0), (0.0, -s / 2, 0.0, s / 2)))


def staple(alpha: float = 4.0) -> Shape:
    """A U-shaped staple (Fig. 1b): three spherocylinders of spine length α.

    Cross piece from (-α/2, 0) to (α/2, 0), prongs from (±α/2, 0) to (±α/2, α); the table is
    then shifted so that the centre of mass of the union is at the origin (it moves up along
    the symmetry axis). θ = 0 puts the cross piece along the flow. Requires α > 0.
    """
    a = _alpha(alpha, strict=True)
    h = a / 2
    return _assemble("staple", (("alpha", a),),
                     ((-h, 0.0, h, 0.0), (-h, 0.0, -h, a), (h, 0.0, h, a)))


def custom(arms, name: str = "custom") -> Shape:
    """A shape from a list of arms [[x0, y0, x1, y1], ...] [D], width 1.

    The table is shifted so that the centre of mass of the union is at the origin; the user's
    axes are kept, so the body x axis need not be principal (s2 ≠ 0). `name` is a label; it may
    not be a built-in name other than "custom". See arms_check.validate_arms for the rejected
    tables.
    """
    if not isinstance(name, str) or not name or (name in SHAPE_NAMES and name != "custom"):
        raise ShapeError("name", name, "must be a non-empty label other than a built-in name")
    rows = validate_arms(arms)
    return _assemble(name, (("arms", rows),), rows)


_BUILDERS = {"disk": disk, "rod": rod, "cross": cross, "staple": staple, "custom": custom}


def build_shape(name: str, **params) -> Shape:
    """Validated dispatch by name: the boundary where configs become shapes.

    Parameters and defaults: disk(); rod(alpha=4); cross(alpha=4, beta); staple(alpha=4);
    custom(arms). Raises ShapeError naming the key for an unknown name, a missing or extra
    parameter, or a value out of range.
    """
    if not isinstance(name, str) or name not in SIGNATURES:
        raise ShapeError("name", name, "must be one of " + ", ".join(SHAPE_NAMES))
    signature = SIGNATURES[name]
    for key, value in params.items():
        if key not in signature:
            takes = ", ".join(signature) or "no parameters"
            raise ShapeError(key, value, f"is not a parameter of {name} (it takes {takes})")
    for key, default in signature.items():
        if default is None and key not in params:
            raise ShapeError(key, MISSING, f"must be given for {name}")
    return _BUILDERS[name](**params)
