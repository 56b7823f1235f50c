"""shapes: mass properties against closed forms, the paper's numbers, and brute force.

Every expected value is one of: a closed form derived in the test's docstring or comments, a
number quoted in Marschall & Teitel (crosses paper), an invariance, or an independent brute-force
integral (`quadtree_moments`, which uses neither shapely nor Green's theorem).
"""

import dataclasses
import math
import time

import numpy as np
import pytest

from sheargear.model import shapes
from sheargear.model.shapes import (
    MISSING, Shape, ShapeError, build_shape, cross, cross_C_eq23, custom, disk, f_theta,
    isolated_order, isolated_rotation, rod, staple,
)

PI = math.pi

# A custom shape with no symmetry: oblique arms (arc-line intersections at odd angles), a
# zero-length arm (a disk) poking out of an arm, and a disjoint-looking prong that touches.
ASYM = [[0.0, 0.0, 3.0, 0.7], [3.0, 0.7, 2.2, 2.5], [0.4, -0.3, 0.4, -1.9], [1.5, 0.55, 1.5, 0.55]]


# ----------------------------------------------------------------------------------------------
# Brute force: adaptive quadtree over {points within 1/2 of a spine}, independent of shapely
# ----------------------------------------------------------------------------------------------

def spine_distance(pts, arms):
    """Distance (n,) from points (n, 2) to the nearest spine of arms (m, 4)."""
    d = np.full(len(pts), np.inf)
    for x0, y0, x1, y1 in np.asarray(arms, dtype=float):
        p0 = np.array([x0, y0])
        e = np.array([x1 - x0, y1 - y0])
        L2 = e @ e
        s = np.zeros(len(pts)) if L2 == 0 else np.clip((pts - p0) @ e / L2, 0.0, 1.0)
        d = np.minimum(d, np.hypot(*(p0 + s[:, None] * e - pts).T))
    return d


def _moment_integrands(x, y):
    return np.stack([np.ones_like(x), x, y, x * x, y * y, x * y])


def quadtree_moments(arms, h_leaf=1.3e-4, seed=0):
    """∫ (1, x, y, x², y², xy) dA over the union of width-1 arms, and a bound on its std error.

    The distance to the spines is 1-Lipschitz, so a square cell of half-diagonal r whose centre
    is at distance d is wholly inside when d + r ≤ 1/2 and wholly outside when d - r ≥ 1/2.
    Inside cells are integrated exactly (polynomials over a square); cut cells are split until
    they are h_leaf wide, then each is sampled at one uniformly random point (unbiased). By
    Popoviciu's inequality each leaf adds variance ≤ h⁴ (2F)²/4 with F = max |integrand| over
    the cell, so sigma = sqrt(Σ h⁴ F²) bounds the standard error.
    Returns (m (6,), sigma (6,)).
    """
    arms = np.asarray(arms, dtype=float)
    ends = arms.reshape(-1, 2)
    lo, hi = ends.min(axis=0) - 0.5, ends.max(axis=0) + 0.5
    h = 0.25
    nx, ny = np.ceil((hi - lo) / h).astype(int)
    gx, gy = np.meshgrid(lo[0] + h * (np.arange(nx) + 0.5), lo[1] + h * (np.arange(ny) + 0.5))
    centres = np.column_stack([gx.ravel(), gy.ravel()])
    total = np.zeros(6)
    while True:
        d = spine_distance(centres, arms)
        r = h / math.sqrt(2.0)
        inside = d + r <= 0.5
        cut = ~inside & (d - r < 0.5)
        cx, cy = centres[inside].T
        # Exact square-cell integrals: ∫x² = h² (xc² + h²/12), ∫xy = h² xc yc.
        total += h * h * np.array([cx.size, cx.sum(), cy.sum(), (cx * cx + h * h / 12).sum(),
                                   (cy * cy + h * h / 12).sum(), (cx * cy).sum()])
        centres = centres[cut]
        if h <= h_leaf:
            break
        q = h / 4
        centres = np.concatenate([centres + [sx, sy] for sx in (-q, q) for sy in (-q, q)])
        h /= 2
    rng = np.random.default_rng(seed)
    pts = centres + (rng.random(centres.shape) - 0.5) * h
    hit = spine_distance(pts, arms) <= 0.5
    total += h * h * (_moment_integrands(*pts[hit].T)).sum(axis=1)
    F = _moment_integrands(np.abs(centres[:, 0]) + h, np.abs(centres[:, 1]) + h)
    sigma = np.sqrt((h**4 * F**2).sum(axis=1))
    return total, sigma


def code_moments(shape, offset=(0.0, 0.0)):
    """The same six moments from the Shape's fields, about a point at -offset from the COM."""
    A, I = shape.area, shape.inertia
    Mxx, Myy, Mxy = I * (1 + shape.c2) / 2, I * (1 - shape.c2) / 2, I * shape.s2 / 2
    cx, cy = offset
    return np.array([A, A * cx, A * cy, A * (Mxx + cx * cx), A * (Myy + cy * cy),
                     A * (Mxy + cx * cy)])


def rotate_arms(arms, phi):
    a = np.asarray(arms, dtype=float).reshape(-1, 2, 2)
    c, s = math.cos(phi), math.sin(phi)
    return (a @ np.array([[c, s], [-s, c]])).reshape(-1, 4)


# ----------------------------------------------------------------------------------------------
# Closed forms
# ----------------------------------------------------------------------------------------------

def capsule_second_moments(L):
    """∫x², ∫y² about the centre of a width-1 spherocylinder with spine L along x.

    Rectangle L×1: ∫x² = L³/12, ∫y² = L/12. The two end caps are half disks of radius R = 1/2
    centred at ±L/2: ∫x² = Σ ∫(L/2 + u)² = πR²L²/4 + 2L·(2R³/3) + πR⁴/4 (using ∫u = 2R³/3 and
    ∫u² = πR⁴/8 over a half disk), ∫y² = πR⁴/4.
    """
    return L**3 / 12 + PI * L**2 / 16 + L / 6 + PI / 64, L / 12 + PI / 64


def cross_closed_form(alpha, beta):
    """𝒜, I, ΔI, 𝒜_env of a cross with βα ≥ 1, by inclusion-exclusion.

    The two capsules overlap in exactly the unit square (|x|, |y| ≤ 1/2: the short arm's caps lie
    beyond |y| = 1/2 and the long arm's beyond |x| = 1/2), so 𝒜 = (α + π/4) + (βα + π/4) - 1
    and ∫x², ∫y² are the capsules' minus the square's 1/12. The envelope is the rhombus of
    diagonals α, βα grown by 1/2 (Steiner): α²β/2 + α√(1 + β²) + π/4.
    """
    s = beta * alpha
    lxx, lyy = capsule_second_moments(alpha)
    sxx, syy = capsule_second_moments(s)  # along y: swap
    Ixx, Iyy = lxx + syy - 1 / 12, lyy + sxx - 1 / 12
    area = alpha + s + PI / 2 - 1
    env = alpha**2 * beta / 2 + alpha * math.sqrt(1 + beta**2) + PI / 4
    return area, (Ixx + Iyy) / area, (Ixx - Iyy) / area, env


def raw(A, P, S1, S2):
    """Moments about the origin of a piece with area A, first moments S1 = (Su, Sv) and second
    moments S2 = (Suu, Svv, Suv) about the point P (parallel-axis theorem)."""
    (px, py), (su, sv), (suu, svv, suv) = P, S1, S2
    return np.array([A, px * A + su, py * A + sv, suu + 2 * px * su + px * px * A,
                     svv + 2 * py * sv + py * py * A, suv + px * sv + py * su + px * py * A])


def staple_closed_form(alpha):
    """Moments of the staple in its construction frame, by inclusion-exclusion.

    Three capsules; the prongs are disjoint (α > 1) and each meets the cross piece in
    D ∪ Q, D the unit-diameter disk at the shared corner and Q the 1/2 × 1/2 square inside the
    corner, so overlap = disk + square - quarter disk. Quarter disk of R = 1/2 about the corner:
    area π/16, ∫u = ∓1/24 (= area·4R/3π), ∫v = 1/24, ∫u² = ∫v² = πR⁴/16, ∫uv = ∓R⁴/8.
    """
    h = alpha / 2
    cxx, cyy = capsule_second_moments(alpha)
    m = raw(alpha + PI / 4, (0, 0), (0, 0), (cxx, cyy, 0))
    for sgn in (-1, 1):  # prong at x = sgn·h, and the overlap at the corner (sgn·h, 0)
        m = m + raw(alpha + PI / 4, (sgn * h, h), (0, 0), (cyy, cxx, 0))
        m = m - raw(PI / 4, (sgn * h, 0), (0, 0), (PI / 64, PI / 64, 0))
        m = m - raw(0.25, (sgn * (h - 0.25), 0.25), (0, 0), (1 / 192, 1 / 192, 0))
        m = m + raw(PI / 16, (sgn * h, 0), (-sgn / 24, 1 / 24),
                    (PI / 256, PI / 256, -sgn / 128))
    return m


# ----------------------------------------------------------------------------------------------
# Built-in shapes: closed forms and the paper's numbers
# ----------------------------------------------------------------------------------------------

def test_disk():
    # R = 1/2: 𝒜 = πR², ∫r² dA / 𝒜 = R²/2 = 1/8, isotropic.
    s = disk()
    assert s.area == pytest.approx(PI / 4, rel=1e-13)
    assert s.inertia == pytest.approx(1 / 8, rel=1e-13)
    assert s.convexity == pytest.approx(1.0, rel=1e-13)
    # isotropic exactly (a rotation maps the disk onto itself), not to round-off: the drag
    # term f(theta) of Eq. (11) is then exactly 1/2 for every theta
    assert s.radius == 0.0 and s.c2 == 0.0 and s.s2 == 0.0 and s.C == 0.0
    np.testing.assert_array_equal(s.arms, [[0, 0, 0, 0]])


@pytest.mark.parametrize("alpha", [0.0, 0.5, 1.0, 4.0, 10.0])
def test_rod_closed_form(alpha):
    s = rod(alpha)
    Ixx, Iyy = capsule_second_moments(alpha)
    area = alpha + PI / 4  # rectangle α×1 plus the two half disks
    assert s.area == pytest.approx(area, rel=1e-12)
    assert s.inertia == pytest.approx((Ixx + Iyy) / area, rel=1e-12)
    assert s.C == pytest.approx((Ixx - Iyy) / (Ixx + Iyy), rel=1e-12, abs=1e-13)
    assert s.c2 == pytest.approx(s.C, abs=1e-13) and s.s2 == 0.0
    assert s.convexity == pytest.approx(1.0, rel=1e-12)  # convex
    assert s.radius == pytest.approx(alpha / 2, rel=1e-15)


def test_rod_alpha4_quoted():
    s = rod(4.0)
    assert s.area == pytest.approx(4.7854, abs=5e-5)
    assert s.C == pytest.approx(0.920, abs=5e-4)


@pytest.mark.parametrize("beta, C_quoted, area_quoted, convexity_quoted", [
    (0.25, 0.84164, 5.5708, 0.806), (0.5, 0.62754, 6.5708, 0.710),
    # 8.5708 / (8 + 4√2 + π/4) = 0.59345: rounds to 0.593.
    (1.0, 0.0, 8.5708, 0.593)])
def test_cross_quoted_values(beta, C_quoted, area_quoted, convexity_quoted):
    s = cross(4.0, beta=beta)
    assert s.C == pytest.approx(C_quoted, abs=5e-6)
    assert s.area == pytest.approx(area_quoted, abs=5e-5)
    assert s.convexity == pytest.approx(convexity_quoted, abs=5e-4)
    assert s.s2 == 0.0


def test_cross_alpha5_paper():
    # Sec. 5: the experimental β = 1 crosses with α = 5 arms have A/A_env = 0.519.
    assert cross(5.0, beta=1.0).convexity == pytest.approx(0.519, abs=5e-4)


@pytest.mark.parametrize("alpha, beta", [(4.0, b) for b in np.linspace(0.25, 1.0, 7)]
                         + [(1.0, 1.0), (2.5, 0.4), (10.0, 0.1)])
def test_cross_closed_form_and_eq23(alpha, beta):
    s = cross(alpha, beta=beta)
    area, inertia, delta, env = cross_closed_form(alpha, beta)
    assert s.area == pytest.approx(area, rel=1e-12)
    assert s.inertia == pytest.approx(inertia, rel=1e-12)
    assert s.delta_inertia == pytest.approx(delta, rel=1e-11, abs=1e-13)
    assert s.area_env == pytest.approx(env, rel=1e-12)
    assert s.C == pytest.approx(cross_C_eq23(alpha, beta), rel=1e-11, abs=1e-13)
    assert s.radius == pytest.approx(alpha / 2, rel=1e-15)


def test_eq23_quoted_and_domain():
    assert cross_C_eq23(4.0, 0.25) == pytest.approx(0.84164, abs=5e-6)
    assert cross_C_eq23(4.0, 0.5) == pytest.approx(0.62754, abs=5e-6)
    assert cross_C_eq23(4.0, 1.0) == 0.0  # every (1 - β^k) vanishes
    with pytest.raises(ValueError):
        cross_C_eq23(4.0, 0.2)  # β < 1/α: the arms no longer overlap in a unit square


def test_staple_closed_form():
    alpha = 4.0
    s = staple(alpha)
    area = 3 * (alpha + PI / 4) - 2 * (PI / 4 + 1 / 4 - PI / 16)  # = 3α + 3π/8 - 1/2
    assert s.area == pytest.approx(area, rel=1e-12)
    env = alpha**2 + 2 * alpha + PI / 4  # α×α square grown by 1/2 (Steiner)
    assert s.area_env == pytest.approx(env, rel=1e-12)
    assert s.convexity == pytest.approx(0.512, abs=5e-4)  # the paper's A/A_env for staples
    m = staple_closed_form(alpha)
    A, Sx, Sy, Sxx, Syy, Sxy = m
    com_y = Sy / A
    # The body table is the construction table shifted by -COM.
    np.testing.assert_allclose(s.arms[0], [-2, -com_y, 2, -com_y], rtol=0, atol=1e-12)
    assert Sx == pytest.approx(0.0, abs=1e-12) and Sxy == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(code_moments(s, (0.0, com_y)), m, rtol=1e-12, atol=1e-12)
    assert s.s2 == 0.0
    assert s.radius == pytest.approx(math.hypot(2, alpha - com_y), rel=1e-13)


def test_f_theta_is_eq11_for_builtins():
    theta = np.linspace(-3, 7, 41)
    for s in (rod(4.0), cross(beta=0.5), staple(), disk()):
        np.testing.assert_allclose(f_theta(s, theta), 0.5 * (1 - s.C * np.cos(2 * theta)),
                                   rtol=0, atol=1e-14)


# ----------------------------------------------------------------------------------------------
# Custom shapes: analytic cases for holes, arc-arc intersections, disjoint pieces
# ----------------------------------------------------------------------------------------------

def test_square_frame_with_hole():
    # Closed frame of side a: outer boundary is the a×a square grown by 1/2 (Steiner:
    # a² + 2a + π/4), the hole is the (a-1)×(a-1) square, so 𝒜 = 4a - 1 + π/4.
    a = 3.0
    s = custom([[0, 0, a, 0], [a, 0, a, a], [a, a, 0, a], [0, a, 0, 0]])
    assert s.area == pytest.approx(4 * a - 1 + PI / 4, rel=1e-12)
    assert s.area_env == pytest.approx(a * a + 2 * a + PI / 4, rel=1e-12)
    assert s.C == pytest.approx(0.0, abs=1e-12)  # four-fold symmetric
    np.testing.assert_allclose(s.arms[0], [-a / 2, -a / 2, a / 2, -a / 2], atol=1e-12)


def test_two_overlapping_disks_lens():
    # Union of two R = 1/2 disks at distance d: 2πR² - lens, lens = 2R² acos(d/2R) - (d/2)√(4R²-d²).
    # The boundary is two arcs meeting at arc-arc intersections (the inexact vertices).
    R = 0.5
    for d in (0.3, 0.6, 0.95):
        s = custom([[0, 0, 0, 0], [d, 0.0, d, 0.0]])
        lens = 2 * R * R * math.acos(d / (2 * R)) - d / 2 * math.sqrt(4 * R * R - d * d)
        assert s.area == pytest.approx(2 * PI * R * R - lens, rel=1e-9)


def test_disjoint_disks_multipolygon():
    # Two disks at (±d/2, 0): M_xx = d²/4 + 1/16, M_yy = 1/16.
    d = 3.0
    s = custom([[0, 0, 0, 0], [d, 0, d, 0]])
    assert s.area == pytest.approx(PI / 2, rel=1e-13)
    assert s.inertia == pytest.approx(d * d / 4 + 1 / 8, rel=1e-13)
    assert s.delta_inertia == pytest.approx(d * d / 4, rel=1e-13)
    assert s.area_env == pytest.approx(d + PI / 4, rel=1e-13)  # a rod of length d
    np.testing.assert_allclose(s.arms, [[-d / 2, 0, -d / 2, 0], [d / 2, 0, d / 2, 0]], atol=1e-14)


# ----------------------------------------------------------------------------------------------
# Brute force
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("arms", [
    staple().arms,
    custom(ASYM).arms,
    cross(4.0, beta=0.1).arms,  # short arm shorter than its width: arc-line intersections
    custom([[0, 0, 3, 0], [3, 0, 3, 3], [3, 3, 0, 3], [0, 3, 0, 0.4]]).arms,  # hole with a gap
], ids=["staple", "asym", "cross-0.1", "open-frame"])
def test_moments_against_quadtree(arms):
    """In the body frame: the brute-force centroid is 0 and the moments match the Shape's."""
    s = custom(arms)
    m, sigma = quadtree_moments(s.arms)
    np.testing.assert_array_less(np.abs(m - code_moments(s)), 5 * sigma + 1e-12)
    # The bound is meaningful: the area is checked to better than 1e-5 relative.
    assert 5 * sigma[0] < 1e-5 * s.area


def test_quadtree_on_user_frame_of_asym():
    """The brute force on the user's table: COM and moments about the user's origin."""
    s = custom(ASYM)
    com = np.asarray(ASYM[0][:2]) - s.arms[0, :2]
    m, sigma = quadtree_moments(ASYM, seed=1)
    np.testing.assert_array_less(np.abs(m - code_moments(s, com)), 5 * sigma + 1e-12)
    assert abs(s.s2) > 0.1  # the user's axis is not principal here


@pytest.mark.parametrize("theta", [0.7, 2.0])
def test_f_theta_brute_force(theta):
    # f(θ) = ∫ y² dA / ∫ r² dA about the COM of the body rotated by θ, by brute force.
    s = custom(ASYM)
    m, sigma = quadtree_moments(rotate_arms(s.arms, theta), seed=2)
    A, Sx, Sy, Sxx, Syy, _ = m
    yy = Syy - Sy * Sy / A
    rr = Sxx + Syy - (Sx * Sx + Sy * Sy) / A
    assert f_theta(s, theta) == pytest.approx(yy / rr, abs=5 * (sigma[3] + sigma[4]) / rr)


# ----------------------------------------------------------------------------------------------
# Invariances
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("phi", [0.3, 1.0, -2.2, PI / 2])
def test_rotation_covariance(phi):
    # M' = R M Rᵀ: the traceless part (c2, s2) turns by 2φ; scalars are invariant.
    s0, s1 = custom(ASYM), custom(rotate_arms(ASYM, phi))
    c, sn = math.cos(2 * phi), math.sin(2 * phi)
    assert s1.c2 == pytest.approx(s0.c2 * c - s0.s2 * sn, abs=1e-9)
    assert s1.s2 == pytest.approx(s0.c2 * sn + s0.s2 * c, abs=1e-9)
    for field in ("area", "inertia", "delta_inertia", "area_env", "radius"):
        assert getattr(s1, field) == pytest.approx(getattr(s0, field), rel=1e-9)
    assert s1.C == pytest.approx(s0.C, rel=1e-9)
    # f of the rotated body at θ is f of the original at θ + φ.
    theta = np.linspace(0, PI, 9)
    np.testing.assert_allclose(f_theta(s1, theta), f_theta(s0, theta + phi), atol=1e-9)


def test_f_theta_matches_rotated_shape():
    # f(θ) = M_yy/I of the body rotated by θ = (1 - c2(θ))/2, computed from a rotated table.
    s = custom(ASYM)
    for theta in (0.0, 0.4, 1.3, 2.9):
        assert f_theta(s, theta) == pytest.approx((1 - custom(rotate_arms(ASYM, theta)).c2) / 2,
                                                  abs=1e-9)


def test_translation_invariance():
    s0 = custom(ASYM)
    shift = np.tile([13.25, -7.5], 2)
    s1 = custom((np.asarray(ASYM) + shift).tolist())
    np.testing.assert_allclose(s1.arms, s0.arms, atol=1e-10)
    for field in ("area", "inertia", "delta_inertia", "c2", "s2", "area_env", "radius"):
        assert getattr(s1, field) == pytest.approx(getattr(s0, field), rel=1e-9, abs=1e-12)


def test_custom_reproduces_builtin():
    s = cross(4.0, beta=0.5)
    c = custom(s.arms)
    for field in ("area", "inertia", "delta_inertia", "c2", "area_env", "radius"):
        assert getattr(c, field) == pytest.approx(getattr(s, field), rel=1e-13)
    assert c.s2 == 0.0  # mirror symmetry is detected on custom tables too


# ----------------------------------------------------------------------------------------------
# Isolated particle, Eqs. (20)-(22)
# ----------------------------------------------------------------------------------------------

def test_isolated_limits():
    # C → 0 is a disk: uniform rotation at half the shear rate and no order.
    assert isolated_rotation(0.0) == 0.5 and isolated_order(0.0) == 0.0
    # Series: S₂ = C/2 + O(C³); a naive (1 - √(1-C²))/C would return 0 here.
    assert isolated_order(1e-10) == pytest.approx(5e-11, rel=1e-12)
    # C = 1 (a needle): it stops at θ = 0, perfectly aligned.
    assert isolated_rotation(1.0) == 0.0 and isolated_order(1.0) == 1.0
    with pytest.raises(ValueError):
        isolated_order(1.5)


@pytest.mark.parametrize("C", [0.1, 0.5, 0.84164, 0.99])
def test_isolated_against_eq20_quadrature(C):
    # Trapezoid over a full period is spectrally accurate for smooth periodic integrands.
    theta = np.linspace(0, 2 * PI, 1 << 14, endpoint=False)
    dth = theta[1] - theta[0]
    P = math.sqrt(1 - C * C) / (2 * PI * (1 - C * np.cos(2 * theta)))
    f = 0.5 * (1 - C * np.cos(2 * theta))
    assert (P.sum() * dth) == pytest.approx(1.0, rel=1e-12)
    assert (P * f).sum() * dth == pytest.approx(isolated_rotation(C), rel=1e-12)
    assert (P * np.cos(2 * theta)).sum() * dth == pytest.approx(isolated_order(C), rel=1e-12)


@pytest.mark.parametrize("beta", [0.25, 0.5])
def test_isolated_from_the_dynamics(beta):
    # Independently of Eq. (20): with τ_el = 0, Eq. (14) gives θ̇ = -f(θ) (γ̇ = 1). f has
    # period π, so a half turn takes T = ∫₀^π dθ/f; -⟨θ̇⟩ = π/T and the time average of
    # cos 2θ is (1/T) ∫₀^π cos 2θ dθ/f.
    s = cross(4.0, beta=beta)
    theta = np.linspace(0, PI, 1 << 13, endpoint=False)
    dth = theta[1] - theta[0]
    inv_f = 1 / f_theta(s, theta)
    T = inv_f.sum() * dth
    assert PI / T == pytest.approx(isolated_rotation(s.C), rel=1e-12)
    assert (np.cos(2 * theta) * inv_f).sum() * dth / T == pytest.approx(isolated_order(s.C),
                                                                       rel=1e-12)


# ----------------------------------------------------------------------------------------------
# Validation, immutability, caching, speed
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("make, key", [
    (lambda: build_shape("star"), "name"),
    (lambda: build_shape(3), "name"),
    (lambda: build_shape("rod", alpha=-1.0), "alpha"),
    (lambda: build_shape("rod", alpha=float("nan")), "alpha"),
    (lambda: build_shape("rod", alpha="4"), "alpha"),
    (lambda: build_shape("rod", alpha=True), "alpha"),
    (lambda: build_shape("cross", alpha=0.0, beta=0.5), "alpha"),
    (lambda: build_shape("staple", alpha=0.0), "alpha"),
    (lambda: build_shape("cross", beta=1.5), "beta"),
    (lambda: build_shape("cross", beta=0.0), "beta"),
    (lambda: build_shape("cross", beta=float("inf")), "beta"),
    (lambda: build_shape("cross", alpha=4.0), "beta"),
    (lambda: build_shape("rod", alpha=4.0, beta=0.5), "beta"),
    (lambda: build_shape("disk", alpha=1.0), "alpha"),
    (lambda: build_shape("custom"), "arms"),
    (lambda: build_shape("custom", arms=[]), "arms"),
    (lambda: build_shape("custom", arms="0 0 1 1"), "arms"),
    (lambda: build_shape("custom", arms=[[0, 0, 1]]), "arms[0]"),
    (lambda: build_shape("custom", arms=[[0, 0, 1, 0], 5]), "arms[1]"),
    (lambda: build_shape("custom", arms=[[0, 0, 1, float("nan")]]), "arms[0]"),
    (lambda: build_shape("custom", arms=[[0, 0, 1, "x"]]), "arms[0]"),
    (lambda: build_shape("custom", arms=[[0, 0, 1, 0], [1, 0, 0, 0]]), "arms[1]"),  # duplicate
    (lambda: build_shape("custom", arms=[[0, 0, 0, 0], [0, 0, 0, 0]]), "arms[1]"),  # duplicate
    (lambda: build_shape("custom", arms=[[0.2, 0, 0.7, 0], [0, 0, 1, 0]]), "arms[0]"),  # inside
    (lambda: build_shape("custom", arms=[[0, 0, 2, 0], [1, 0, 1, 0]]), "arms[1]"),  # on spine
    # more arms than an arm index of the neighbour list holds (layout.MAX_ARMS = 256)
    (lambda: build_shape("custom", arms=[[i, 0, i, 1] for i in range(257)]), "arms"),
    (lambda: custom([[0, 0, 1, 0]], name="rod"), "name"),
    (lambda: rod(-0.5), "alpha"),
    (lambda: cross(beta=-0.1), "beta"),
])
def test_shape_errors(make, key):
    with pytest.raises(ShapeError) as info:
        make()
    err = info.value
    assert isinstance(err, ValueError)
    assert err.key == key
    assert str(err).startswith(f"shape.{key} = {err.value!r}: ")
    assert err.allowed in str(err)


def test_error_message_format():
    with pytest.raises(ShapeError, match=r"^shape\.beta = 1\.5: must be in \(0, 1\]$"):
        cross(beta=1.5)
    with pytest.raises(ShapeError) as info:
        build_shape("star")
    assert all(n in info.value.allowed for n in shapes.SHAPE_NAMES)
    with pytest.raises(ShapeError) as info:
        build_shape("cross")
    assert info.value.value is MISSING


def test_allowed_degenerate_arms():
    # A disk arm off the spine, collinear arms that only share an end point (no length in
    # common), parallel arms off each other's line, and disjoint arms are all legitimate
    # particles.
    custom([[0, 0, 2, 0], [1, 0.3, 1, 0.3]])
    custom([[0, 0, 1, 0], [1, 0, 2, 0]])
    custom([[0, 0, 2, 0], [1, 1e-6, 3, 1e-6]])
    custom([[0, 0, 0, 0], [5, 0, 5, 0]])


@pytest.mark.parametrize("arms, key, merged, others", [
    ([[0, 0, 2, 0], [1, 0, 3, 0]], "arms[1]", [0, 0, 3, 0], []),
    ([[0, 0, 1, 0], [0.5, 0, 2, 0]], "arms[1]", [0, 0, 2, 0], []),
    ([[0, 0, 2, 0], [3, 0, 1, 0]], "arms[1]", [0, 0, 3, 0], []),        # the second reversed
    ([[0, 0, 1, 1], [2, 2, 0.5, 0.5]], "arms[1]", [0, 0, 2, 2], []),    # along a diagonal
    ([[0, 0, 0, 2], [5, 5, 6, 5], [0, 1.5, 0, 4]], "arms[2]", [0, 0, 0, 4], [[5, 5, 6, 5]]),
])
def test_collinear_overlapping_arms_are_refused_with_the_merged_arm(arms, key, merged, others):
    # Two collinear arms that share a length are one arm: the union of their capsules is the
    # capsule of the merged spine (checked on the mass properties, which use the union), yet
    # Eq. (2) would count each contact on the shared length once per arm.
    with pytest.raises(ShapeError) as info:
        custom(arms)
    err = info.value
    assert err.key == key and "along one line" in err.allowed
    assert "the single arm [" + ", ".join(f"{x:g}" for x in merged) + "]" in err.allowed
    union = shapes._assemble("union", (), tuple(map(tuple, arms)))   # unchecked: the union
    single = custom([merged, *others])
    assert single.area == pytest.approx(union.area, rel=1e-9)
    assert single.inertia == pytest.approx(union.inertia, rel=1e-9)


def test_short_repr_is_repr_while_it_fits():
    from types import MappingProxyType
    values = [[], [0.5, 0.4], (2.0, 0.0, 0.0, 0.0), (1,), (), {}, {"a": [1, (2,)]}, set(),
              {3}, frozenset(), frozenset({3}), MappingProxyType({"x": 1}), "ab'c", b"xy",
              None, True, 1.5, float("nan"), 2**64, MISSING, [[0, 0, 1]]]
    for value in values:
        assert shapes.short_repr(value) == repr(value)
    long = list(range(1000))
    assert shapes.short_repr(long) == repr(long)[:157] + "..."
    assert len(shapes.short_repr("x" * 10**6)) == shapes.REPR_LIMIT
    # an integer whose repr would be long (and raises past 4300 digits) is named by its size
    assert shapes.short_repr(10**5000) == "<an integer of 5001 digits>"
    loop = []
    loop.append(loop)
    assert shapes.short_repr(loop).endswith("[[[...")


def test_short_repr_of_an_alias_bomb_is_bounded():
    # 10 levels of 10 references: 10^10 leaves, whose whole repr (~70 GB) could not be built
    bomb = ["lol"] * 10
    for _ in range(10):
        bomb = [bomb] * 10
    text = shapes.short_repr(bomb)
    assert len(text) == shapes.REPR_LIMIT and text.startswith("[[[[[[[[[[['lol', 'lol'")
    with pytest.raises(ShapeError) as info:
        custom([[0, 0, 1, 0], bomb])
    assert info.value.key == "arms[1]" and len(str(info.value)) < 400


def test_build_shape_dispatch_and_defaults():
    assert build_shape("cross", beta=0.5) == cross(4.0, beta=0.5)
    assert build_shape("rod").params["alpha"] == 4.0  # the paper's α for every arm
    assert build_shape("staple", alpha=4) == staple(4.0)
    assert build_shape("disk") == disk()
    arms = [[0, 0, 1, 0], [0, 0, 0, 1]]
    assert build_shape("custom", arms=arms).area == pytest.approx(custom(arms).area)
    assert len({cross(beta=0.5), build_shape("cross", alpha=4.0, beta=0.5)}) == 1


def test_shape_is_immutable():
    s = cross(beta=0.5)
    with pytest.raises(ValueError):
        s.arms[0, 0] = 1.0
    with pytest.raises(TypeError):
        s.params["beta"] = 0.7
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.area = 1.0
    assert dict(s.params) == {"alpha": 4.0, "beta": 0.5}
    assert isinstance(s, Shape) and s.n_arms == 2


def test_build_is_fast():
    shapes._assemble.cache_clear()
    t0 = time.perf_counter()
    custom(ASYM)
    staple(3.7)
    assert (time.perf_counter() - t0) / 2 < 0.05
