"""exact mass properties of a union of spherocylinder arms: area, centre of mass, second moments, envelope.

A shape's union is built with shapely (each arm buffered by 1/2, then unioned) and integrated
over the polygon by Green's theorem, which is exact for the polygon. The polygon replaces every
circular arc of the true boundary by chords of angle θ = π/(2 quad_segs), which would
underestimate the area of a disk by a relative θ²/6 (6e-6 at quad_segs = 256, far above
round-off). We therefore recognise each chord (an edge whose midpoint lies strictly inside the
circle of radius 1/2 about the nearest spine end point; the true boundary is the level set
"distance to the spines = 1/2", so no true boundary edge can do that) and add the circular
segment between chord and arc exactly (sector minus triangle). What remains is the error at
vertices where an arc meets another piece of boundary: shapely intersects the chord, not the
arc, so the vertex sits inside the true boundary by at most the sagitta; the error is
≲ chord × sagitta ≈ R²θ³/8 ≈ 7e-9 D² per such vertex (measured: 2e-12 relative for two
overlapping disks). Rods, disks, crosses with β ≥ 1/α and staples have no such vertices and
come out exact to round-off.

The convex envelope needs no polygon at all: the union is (spine set) ⊕ (disk of radius 1/2),
and hull(A ⊕ B) = hull(A) ⊕ hull(B), so the envelope is hull(spine end points) ⊕ disk, whose
area is given exactly by Steiner's formula 𝒜_env = A_hull + P_hull/2 + π/4.
"""

import math

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPoint, Point
from shapely.geometry.polygon import orient
from shapely.ops import unary_union

__all__ = ["QUAD_SEGS", "RADIUS", "envelope_area", "mass_properties", "union", "union_moments"]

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



def union(arms, quad_segs=QUAD_SEGS):
    """shapely (Multi)Polygon of the union of the arms, width 1. arms: (n, 4) [D]; quad_segs:
    vertices per quarter circle of the buffers."""
    pieces = []
    for x0, y0, x1, y1 in arms:
        if x0 == x1 and y0 == y1:
            pieces.append(Point(x0, y0).buffer(RADIUS, quad_segs=quad_segs))
        else:
            pieces.append(LineString([(x0, y0), (x1, y1)]).buffer(RADIUS, quad_segs=quad_segs))
    return unary_union(pieces)


def union_moments(arms):
    """Exact moments (6,) of the union of the arms about the origin; see the module docstring."""
    geom = union(arms)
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


def envelope_area(arms) -> float:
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


def mass_properties(arms) -> dict:
    """The mass properties of the union of the arms (any origin), as the fields of a Shape:
    ``arms`` (n, 4) [D] moved so that the centre of mass is at the origin, ``area`` [D²],
    ``inertia`` [D²], ``delta_inertia`` [D²], ``c2``, ``s2``, ``area_env`` [D²], ``radius`` [D]
    (shapes.Shape). arms: (n, 4) [D]."""
    arms = np.array(arms, dtype=np.float64).reshape(-1, 4)
    # Integrate about a point near the centroid so that the parallel-axis shift below does not
    # cancel digits.
    ref = arms.reshape(-1, 2).mean(axis=0)
    local = arms - np.tile(ref, 2)
    A, Sx, Sy, Sxx, Syy, Sxy = union_moments(local)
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
    if np.all(body == 0.0):
        # every arm a point at the centre of mass: the union is one disk, and a disk's
        # moments are the same about every axis. Mxx - Myy is then round-off of the
        # polygon integration (1.7e-16), which would give the disk a drag term f(theta) and a
        # theta that depend on its orientation; the mean leaves Mxx + Myy as it was
        # (halving and doubling are exact) and makes c2 = s2 = 0 exactly.
        Mxx = Myy = 0.5 * (Mxx + Myy)
        Mxy = 0.0
    inertia = Mxx + Myy
    return {
        "arms": body,
        "area": float(A),
        "inertia": float(inertia),
        "delta_inertia": float(math.hypot(Mxx - Myy, 2.0 * Mxy)),
        "c2": float((Mxx - Myy) / inertia),
        "s2": float(2.0 * Mxy / inertia),
        "area_env": envelope_area(body),
        "radius": float(np.sqrt((body.reshape(-1, 2) ** 2).sum(axis=1)).max()),
    }
