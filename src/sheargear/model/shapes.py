"""particle shapes as tables of spherocylinder arms, and their exact mass properties.

A particle is a rigid union of spherocylinders ("arms") of width D = 1 (Marschall & Teitel,
Sec. 2): an arm is the set of points within 1/2 of its spine segment. A shape is therefore a
table ``arms: (n_arms, 4) [D]`` of spine end points ``x0, y0, x1, y1`` in the body frame, plus
the mass properties the equations of motion need (Eqs. (9)-(11), (13)-(14)): the area 𝒜 and
the second-moment tensor per unit area M = ∫ r⊗r dA / 𝒜 about the centre of mass.

How the mass properties are made exact
--------------------------------------
The union is built with shapely (each arm buffered by 1/2, then unioned) and integrated over the
polygon by Green's theorem, which is exact for the polygon. The polygon replaces every circular
arc of the true boundary by chords of angle θ = π/(2 quad_segs), which would underestimate the
area of a disk by a relative θ²/6 (6e-6 at quad_segs = 256, far above round-off). We therefore
recognise each chord (an edge whose midpoint lies strictly inside the circle of radius 1/2
about the nearest spine end point; the true boundary is the level set "distance to the
spines = 1/2", so no true boundary edge can do that) and add the circular segment between
chord and arc exactly (sector minus triangle). What remains is the error at vertices where an
arc meets another piece of boundary: shapely intersects the chord, not the arc, so the vertex
sits inside the true boundary by at most the sagitta; the error is ≲ chord × sagitta ≈ R²θ³/8
≈ 7e-9 D² per such vertex (measured: 2e-12 relative for two overlapping disks). Rods, disks,
crosses with β ≥ 1/α and staples have no such vertices and come out exact to round-off.

The convex envelope needs no polygon at all: the union is (spine set) ⊕ (disk of radius 1/2),
and hull(A ⊕ B) = hull(A) ⊕ hull(B), so the envelope is hull(spine end points) ⊕ disk, whose
area is given exactly by Steiner's formula 𝒜_env = A_hull + P_hull/2 + π/4.
"""

from __future__ import annotations

import itertools
import math
import numbers
from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType
from typing import Mapping

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPoint, Point
from shapely.geometry.polygon import orient
from shapely.ops import unary_union

from sheargear.kernels.layout import MAX_ARMS

__all__ = [
    "Shape", "ShapeError", "SHAPE_NAMES", "MISSING", "short_repr", "disk", "rod", "cross",
    "staple", "custom", "build_shape", "f_theta", "isolated_rotation", "isolated_order",
    "cross_C_eq23",
]

# Arm half-width [D]: every arm has width D = 1.
RADIUS = 0.5

# Circle resolution of the shapely buffers (vertices per quarter circle). The chord correction
# makes arcs exact, so this only sets the residual error at arc intersections (module
# docstring: ≈ 7e-9 D² per vertex at 256) and the cost (≈ 1.5 ms for a staple).
QUAD_SEGS = 256

# A polygon edge counts as a chord of an arc when its midpoint lies deeper than this inside the
# circle about a spine end point. A full chord is R θ²/8 = 2.4e-6 deep at QUAD_SEGS = 256; straight
# edges are at depth 0 up to round-off (~1e-16). Partial chords shallower than this carry a
# missing segment of area < 1e-15 D².
CHORD_DEPTH = 1e-11

# Geometric tolerance [D] for "the same point" in the degenerate-arm rule of custom().
ARM_TOL = 1e-9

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


class _Missing:
    def __repr__(self):
        return "<missing>"


MISSING = _Missing()

# Characters of a value that an error message shows (ShapeError here, config.ConfigError).
REPR_LIMIT = 160


def short_repr(value, limit: int = REPR_LIMIT) -> str:
    """repr(value) on one line, cut to at most `limit` characters with "...".

    Built piece by piece and stopped once past the limit, so the cost is O(limit) whatever
    the value: a YAML alias bomb (10 levels of 10 aliases: 10^10 leaves in ~500 bytes of file)
    would never finish a whole repr. Lists, tuples, dicts, sets and read-only mappings are
    walked (their output equals repr's while it fits); strings and bytes are cut before their
    repr; an integer too long to print is named by its number of digits; any other object is
    repr'd whole (numpy arrays summarise themselves) with its whitespace runs made one space.
    """
    parts = []
    room = limit + 1          # one character past the limit tells "cut" from "fits exactly"

    def emit(text):
        nonlocal room
        parts.append(text[:room])
        room -= len(parts[-1])

    def items(open_, close, values, one=None):
        emit(open_)
        for k, v in enumerate(values):
            if room <= 0:
                return
            if k:
                emit(", ")
            walk(v)
        emit(one if one is not None and len(values) == 1 else close)

    def walk(x):
        if room <= 0:
            return
        kind = type(x)
        if kind is list:
            items("[", "]", x)
        elif kind is tuple:
            items("(", ")", x, one=",)")
        elif kind in (set, frozenset):
            if not x:
                emit(f"{kind.__name__}()")
                return
            pre = "frozenset(" if kind is frozenset else ""
            items(pre + "{", "}" + (")" if pre else ""), list(itertools.islice(x, room)))
        elif kind is dict or kind is MappingProxyType:
            pre = "mappingproxy(" if kind is MappingProxyType else ""
            emit(pre + "{")
            for k, (key, v) in enumerate(x.items()):
                if room <= 0:
                    return
                if k:
                    emit(", ")
                walk(key)
                emit(": ")
                walk(v)
            emit("}" + (")" if pre else ""))
        elif kind in (str, bytes):
            emit(repr(x[:room]) if len(x) > room else repr(x))
        elif kind is int and x.bit_length() > 4 * limit:
            # over 1.2 limit digits: its repr costs O(digits^2) (and raises past 4300 digits)
            emit(f"<an integer of {int(x.bit_length() * math.log10(2)) + 1} digits>")
        else:
            emit(" ".join(repr(x).split()))   # reprs of exotic objects may span lines

    walk(value)
    text = "".join(parts)
    return text if room > 0 else text[: limit - 3] + "..."


class ShapeError(ValueError):
    """A shape parameter that is not allowed.

    Attributes: ``key`` (the parameter, e.g. ``"beta"`` or ``"arms[2]"``), ``value`` (what was
    given, ``MISSING`` if absent) and ``allowed`` (a phrase saying what is allowed). The message
    reads ``shape.beta = 1.5: must be in (0, 1]``.
    """

    def __init__(self, key: str, value, allowed: str):
        self.key = key
        self.value = value
        self.allowed = allowed
        super().__init__(f"shape.{key} = {short_repr(value)}: {allowed}")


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


# ----------------------------------------------------------------------------------------------
# Moments: vectors m = [A, Sx, Sy, Sxx, Syy, Sxy] of ∫ (1, x, y, x², y², xy) dA
# ----------------------------------------------------------------------------------------------

def _triangle_fan_moments(p, q):
    """Signed moments of the triangles (0, p_k, q_k), summed. p, q: (n, 2). Returns (6,)."""
    px, py, qx, qy = p[:, 0], p[:, 1], q[:, 0], q[:, 1]
    cr = px * qy - qx * py
    return np.array([
        cr.sum() / 2.0,
        (cr * (px + qx)).sum() / 6.0,
        (cr * (py + qy)).sum() / 6.0,
        (cr * (px * px + px * qx + qx * qx)).sum() / 12.0,
        (cr * (py * py + py * qy + qy * qy)).sum() / 12.0,
        (cr * (2 * px * py + px * qy + qx * py + 2 * qx * qy)).sum() / 24.0,
    ])


def _segment_moments(p, q, c):
    """Moments of the circular segments between chords p_k q_k and the arcs about c_k.

    Each is the signed sector (c, radius 1/2, from the angle of p to the angle of q) minus the
    signed triangle (c, p, q); signs follow the traversal, so a ring oriented with the region on
    its left adds the segment outside the chord. p, q, c: (n, 2). Returns (6,).
    """
    u, v = p - c, q - c
    a = np.arctan2(u[:, 1], u[:, 0])
    da = np.arctan2(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0], (u * v).sum(axis=1))
    b = a + da
    R = RADIUS
    sin_a, sin_b, cos_a, cos_b = np.sin(a), np.sin(b), np.cos(a), np.cos(b)
    dsin2 = np.sin(2 * b) - np.sin(2 * a)
    # Sector moments about c.
    A = R**2 * da / 2
    Sx = R**3 / 3 * (sin_b - sin_a)
    Sy = R**3 / 3 * (cos_a - cos_b)
    Sxx = R**4 / 8 * (da + dsin2 / 2)
    Syy = R**4 / 8 * (da - dsin2 / 2)
    Sxy = R**4 / 8 * (sin_b**2 - sin_a**2)
    # Minus the triangle (c, p, q), in the same local frame.
    ux, uy, vx, vy = u[:, 0], u[:, 1], v[:, 0], v[:, 1]
    cr = ux * vy - vx * uy
    A = A - cr / 2
    Sx = Sx - cr * (ux + vx) / 6
    Sy = Sy - cr * (uy + vy) / 6
    Sxx = Sxx - cr * (ux * ux + ux * vx + vx * vx) / 12
    Syy = Syy - cr * (uy * uy + uy * vy + vy * vy) / 12
    Sxy = Sxy - cr * (2 * ux * uy + ux * vy + vx * uy + 2 * vx * vy) / 24
    # Shift from c to the global origin (parallel axes).
    cx, cy = c[:, 0], c[:, 1]
    return np.array([
        A.sum(),
        (Sx + cx * A).sum(),
        (Sy + cy * A).sum(),
        (Sxx + 2 * cx * Sx + cx * cx * A).sum(),
        (Syy + 2 * cy * Sy + cy * cy * A).sum(),
        (Sxy + cx * Sy + cy * Sx + cx * cy * A).sum(),
    ])


def _union(arms):
    """shapely (Multi)Polygon of the union of the arms. arms: (n, 4) [D]."""
    pieces = []
    for x0, y0, x1, y1 in arms:
        if x0 == x1 and y0 == y1:
            pieces.append(Point(x0, y0).buffer(RADIUS, quad_segs=QUAD_SEGS))
        else:
            pieces.append(LineString([(x0, y0), (x1, y1)]).buffer(RADIUS, quad_segs=QUAD_SEGS))
    return unary_union(pieces)


def _union_moments(arms):
    """Exact moments (6,) of the union of the arms about the origin; see the module docstring."""
    geom = _union(arms)
    polygons = list(geom.geoms) if geom.geom_type == "MultiPolygon" else [geom]
    ends = arms.reshape(-1, 2)
    m = np.zeros(6)
    for poly in polygons:
        poly = orient(poly, sign=1.0)  # exterior CCW, holes CW: region always on the left
        for ring in [poly.exterior, *poly.interiors]:
            xy = shapely.get_coordinates(ring)  # closed: last vertex repeats the first
            p, q = xy[:-1], xy[1:]
            m += _triangle_fan_moments(p, q)
            mid = 0.5 * (p + q)
            d2 = ((mid[:, None, :] - ends[None, :, :]) ** 2).sum(axis=2)
            nearest = d2.argmin(axis=1)
            depth = RADIUS - np.sqrt(d2[np.arange(len(mid)), nearest])
            chord = depth > CHORD_DEPTH
            if chord.any():
                m += _segment_moments(p[chord], q[chord], ends[nearest[chord]])
    return m


def _envelope_area(arms) -> float:
    """Steiner's formula: area of hull(spine end points) ⊕ disk(1/2). arms: (n, 4) [D]."""
    hull = MultiPoint(arms.reshape(-1, 2)).convex_hull
    if hull.geom_type == "Polygon":
        a, perimeter = hull.area, hull.exterior.length
    elif hull.geom_type == "LineString":  # collinear: a degenerate polygon traversed twice
        a, perimeter = 0.0, 2.0 * hull.length
    else:  # a single point
        a, perimeter = 0.0, 0.0
    return a + perimeter * RADIUS + math.pi * RADIUS**2


def _mirror_symmetric(arms, column: int) -> bool:
    """Whether the set of arms is unchanged by reflecting coordinate `column` (0: x, 1: y).

    Exact test (negation is exact in floating point): when it holds, ∫ x dA (or ∫ y dA) and
    ∫ xy dA vanish identically, and we set them to 0 instead of keeping round-off.
    """
    def canon(a):
        return {tuple(sorted([(s[0], s[1]), (s[2], s[3])])) for s in a.tolist()}

    mirrored = arms.copy()
    mirrored[:, [column, column + 2]] *= -1.0
    mirrored += 0.0  # -0.0 -> 0.0 so that set comparison is not fooled by signed zeros
    return canon(arms + 0.0) == canon(mirrored)


@lru_cache(maxsize=256)
def _assemble(name: str, params: tuple, arms: tuple) -> Shape:
    """Shape from validated arms (tuple of 4-tuples, any origin); cached on its key."""
    arms = np.array(arms, dtype=np.float64).reshape(-1, 4)
    # Integrate about a point near the centroid so that the parallel-axis shift below does not
    # cancel digits.
    ref = arms.reshape(-1, 2).mean(axis=0)
    local = arms - np.tile(ref, 2)
    A, Sx, Sy, Sxx, Syy, Sxy = _union_moments(local)
    com = np.array([Sx / A, Sy / A])
    Mxx = Sxx / A - com[0] ** 2
    Myy = Syy / A - com[1] ** 2
    Mxy = Sxy / A - com[0] * com[1]
    com += ref
    sym_x, sym_y = _mirror_symmetric(arms, 0), _mirror_symmetric(arms, 1)
    if sym_x:
        com[0], Mxy = 0.0, 0.0
    if sym_y:
        com[1], Mxy = 0.0, 0.0
    body = arms - np.tile(com, 2)
    inertia = Mxx + Myy
    return Shape(
        name=name,
        params=dict(params),
        arms=body,
        area=float(A),
        inertia=float(inertia),
        delta_inertia=float(math.hypot(Mxx - Myy, 2.0 * Mxy)),
        c2=float((Mxx - Myy) / inertia),
        s2=float(2.0 * Mxy / inertia),
        area_env=_envelope_area(body),
        radius=float(np.sqrt((body.reshape(-1, 2) ** 2).sum(axis=1)).max()),
    )


# ----------------------------------------------------------------------------------------------
# Validation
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


def _on_spine(point, arm) -> bool:
    """Whether point (2,) lies within ARM_TOL of the spine of arm (4,)."""
    p0, p1 = arm[:2], arm[2:]
    d = p1 - p0
    L2 = float(d @ d)
    s = 0.0 if L2 == 0.0 else min(1.0, max(0.0, float((point - p0) @ d) / L2))
    return float(np.hypot(*(p0 + s * d - point))) <= ARM_TOL


def _validate_arms(arms) -> tuple:
    """Arms as a tuple of 4-tuples of floats, or ShapeError.

    Rejected besides malformed input: duplicate arms (the same segment, either direction),
    arms whose spine lies on another arm's spine, and collinear arms whose spines share a
    segment longer than ARM_TOL. For equal widths, capsule(a) ⊂ capsule(b) exactly when
    spine(a) ⊂ spine(b) (if an end of a is off b, stepping 1/2 further away from b leaves b's
    capsule), so such an arm adds nothing to the particle, yet the contact sum of Eq. (2) would
    count every contact on it twice. Two collinear arms that share a length are one arm (the
    union of their capsules is the capsule of the merged spine), and Eq. (2) would count every
    contact along the shared length once per arm: four times where two such particles meet
    there. Arms that cross at an angle (the two arms of a cross), are disjoint (a rigid
    cluster) or share only an end point (a staple's corners, two collinear arms end to end)
    are fine; Eq. (2) is the paper's model for those, and counts a contact within reach of a
    shared end point once on each arm.
    """
    if isinstance(arms, np.ndarray):
        arms = arms.tolist()
    if isinstance(arms, (str, bytes)) or not isinstance(arms, (list, tuple)):
        raise ShapeError("arms", arms, "must be a list of [x0, y0, x1, y1] lists")
    if len(arms) == 0:
        raise ShapeError("arms", arms, "must contain at least one arm")
    if len(arms) > MAX_ARMS:
        raise ShapeError("arms", f"<{len(arms)} arms>",
                         f"must contain at most {MAX_ARMS} arms (the neighbour list's arm index)")
    rows = []
    for i, arm in enumerate(arms):
        key = f"arms[{i}]"
        if isinstance(arm, np.ndarray):
            arm = arm.tolist()
        if not isinstance(arm, (list, tuple)) or len(arm) != 4:
            raise ShapeError(key, arm, "must be a list of 4 numbers [x0, y0, x1, y1]")
        for x in arm:
            if isinstance(x, bool) or not isinstance(x, numbers.Real) or not math.isfinite(x):
                raise ShapeError(key, arm, "must be 4 finite real numbers [x0, y0, x1, y1]")
        rows.append(tuple(float(x) for x in arm))
    table = np.array(rows)
    for i, a in enumerate(table):
        for j, b in enumerate(table):
            if i == j:
                continue
            if _on_spine(a[:2], b) and _on_spine(a[2:], b):
                if j < i and _on_spine(b[:2], a) and _on_spine(b[2:], a):
                    raise ShapeError(f"arms[{i}]", rows[i], f"must not duplicate arms[{j}]")
                if not (_on_spine(b[:2], a) and _on_spine(b[2:], a)):
                    raise ShapeError(f"arms[{i}]", rows[i],
                                     f"must not lie on the spine of arms[{j}] "
                                     "(it would add no area but double its contacts)")
    for i in range(len(table)):
        for j in range(i):
            merged = _collinear_union(table[j], table[i])
            if merged is not None:
                arm = ", ".join(f"{x:.12g}" for x in merged)
                raise ShapeError(f"arms[{i}]", rows[i],
                                 f"must not overlap arms[{j}] along one line (together they "
                                 f"are the single arm [{arm}], but would count every contact "
                                 "on their shared length twice); use that arm instead")
    return tuple(rows)


def _collinear_union(a, b):
    """The merged spine (x0, y0, x1, y1) of arms a, b (4,) when their spines lie on one line
    (b's end points within ARM_TOL of a's line) and share a segment longer than ARM_TOL; else
    None. The merged spine's end points are the two outermost of the four given ones."""
    p0, d = a[:2], a[2:] - a[:2]
    length = float(np.hypot(*d))
    if length <= ARM_TOL or float(np.hypot(*(b[2:] - b[:2]))) <= ARM_TOL:
        return None   # a disk arm shares no length with anything
    u = d / length
    ends = np.array([a[:2], a[2:], b[:2], b[2:]])
    rel = ends - p0
    if np.abs(rel[2:, 0] * u[1] - rel[2:, 1] * u[0]).max() > ARM_TOL:
        return None
    t = rel @ u                  # positions along a's line: a at 0 and length
    shared = min(length, t[2:].max()) - max(0.0, t[2:].min())
    if shared <= ARM_TOL:
        return None
    return (*ends[t.argmin()], *ends[t.argmax()])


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
    not be a built-in name other than "custom". See _validate_arms for the rejected tables.
    """
    if not isinstance(name, str) or not name or (name in SHAPE_NAMES and name != "custom"):
        raise ShapeError("name", name, "must be a non-empty label other than a built-in name")
    rows = _validate_arms(arms)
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
