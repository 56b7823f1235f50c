"""analysis: Eq. (27) g, Eq. (28) G_m and the Sec. 5.3 contact maps against brute force and
configurations whose answer is known by hand."""

from types import SimpleNamespace

import numpy as np
import pytest
from conftest import BIDISPERSE, MONO, SHAPES
from reference import images

from sheargear.model import shapes
from sheargear.analysis.correlations import (ContactMap, OrientationalCorrelation, PairCorrelation,
                                analyze_frames, director, frame_contacts, scalar_features)
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System

# ----------------------------------------------------------------------------------------------
# configurations
# ----------------------------------------------------------------------------------------------


def le_shortest(d, L, box_strain):
    """Shortest Lees-Edwards image of separations d (..., 2), by trying every image shift."""
    shifts = np.array(images(L, box_strain, reach=L))  # (S, 2)
    cand = d[..., None, :] + shifts  # (..., S, 2)
    k = np.argmin((cand**2).sum(-1), axis=-1)
    return np.take_along_axis(cand, k[..., None, None], axis=-2)[..., 0, :]


def rsa_disks(N, L, box_strain, rng, d=1.0):
    """Random sequential addition of N disks of diameter d in the Lees-Edwards box."""
    pts = np.empty((0, 2))
    while len(pts) < N:
        p = rng.uniform(0.0, L, 2)
        if len(pts):
            sep = le_shortest(pts - p, L, box_strain)
            if np.min((sep**2).sum(-1)) < d * d:
                continue
        pts = np.vstack([pts, p])
    return np.column_stack([pts, rng.uniform(-np.pi, np.pi, N)])


def le_translate(pos, u, h, L, box_strain):
    """Move every particle by (u, h) and wrap by the Lees-Edwards rule (crossing y = L shifts x
    by -offset), written here from the definition of the images."""
    out = pos.copy()
    x, y = pos[:, 0] + u, pos[:, 1] + h
    n = np.floor(y / L)
    out[:, 1] = y - n * L
    out[:, 0] = np.mod(x - n * box_strain * L, L)
    return out


def brute_strips(pos, L, box_strain, theta_ref, dr, n_bins, width, m):
    """Ordered-pair counts and cos m(dtheta) sums in the strips, over all i != j."""
    N = len(pos)
    i, j = np.nonzero(~np.eye(N, dtype=bool))
    sep = le_shortest(pos[j, :2] - pos[i, :2], L, box_strain)
    c, s = np.cos(theta_ref), np.sin(theta_ref)
    xp = np.abs(c * sep[:, 0] + s * sep[:, 1])
    yp = np.abs(-s * sep[:, 0] + c * sep[:, 1])
    r = np.hypot(sep[:, 0], sep[:, 1])
    cosm = np.cos(m * (pos[j, 2] - pos[i, 2]))
    edges = dr * np.arange(n_bins + 1)
    out = []
    for sel, q in ((yp < width, xp), (xp < width, yp), (np.ones_like(r, bool), r)):
        n = np.histogram(q[sel], edges)[0]
        cs = np.histogram(q[sel], edges, weights=cosm[sel])[0]
        out.append((n, cs))
    return out


def row_lattice(n, a, kinds):
    """n x n square lattice of spacing a; row r has orientation kinds[r % len(kinds)]."""
    k = np.arange(n)
    x, y = np.meshgrid((k + 0.5) * a, (k + 0.5) * a, indexing="xy")
    theta = np.asarray(kinds)[np.arange(n) % len(kinds)][:, None] * np.ones((1, n))
    return np.column_stack([x.ravel(), y.ravel(), theta.ravel()])


def disk_lattice_system(n, a, D=1.0):
    """A disk System whose box holds an n x n lattice of spacing a (phi chosen so L = n a)."""
    phi = n * n * np.pi * D**2 / 4.0 / (n * a) ** 2
    system = System(shapes.disk(), (Species(D, 1.0),), N=n * n, phi=phi)
    assert system.L == pytest.approx(n * a, rel=1e-12)
    return system


# ----------------------------------------------------------------------------------------------
# Eq. (27): pair correlation
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("box_strain, theta_ref", [(0.0, 0.0), (0.3, 0.7), (-0.45, -1.2)])
def test_strip_counts_match_brute_force(box_strain, theta_ref):
    rng = np.random.default_rng(1)
    L, N = 12.0, 70
    pos = np.column_stack([rng.uniform(0, L, (N, 2)), rng.uniform(-np.pi, np.pi, N)])
    dr, width, r_max = 0.25, 0.4, 5.0
    pc = PairCorrelation(r_max, dr, width).compute([(pos, box_strain)], L, theta_ref)
    oc = OrientationalCorrelation(2, r_max, dr, width).compute([(pos, box_strain)], L, theta_ref)
    (nx, cx), (ny, cy), (nr, cr) = brute_strips(pos, L, box_strain, theta_ref, dr, pc.n_bins,
                                                width, 2)
    assert nx.sum() > 50 and ny.sum() > 50
    np.testing.assert_array_equal(pc.pairs_x, nx)
    np.testing.assert_array_equal(pc.pairs_y, ny)
    np.testing.assert_array_equal(pc.pairs_r, nr)
    np.testing.assert_array_equal(oc.pairs_x, nx)
    with np.errstate(invalid="ignore", divide="ignore"):
        np.testing.assert_allclose(oc.cos_x, np.where(nx > 0, cx / nx, np.nan), atol=1e-12)
        np.testing.assert_allclose(oc.cos_y, np.where(ny > 0, cy / ny, np.nan), atol=1e-12)
    # Eq. (27) normalisation of one frame: count / (N (N/L^2) area)
    np.testing.assert_allclose(pc.g_x, nx / (N * N / L**2 * 2 * dr * 2 * width))
    e = pc.edges
    np.testing.assert_allclose(pc.g_r, nr / (N * N / L**2 * np.pi * (e[1:] ** 2 - e[:-1] ** 2)))


def test_ideal_gas_is_one_within_poisson_error():
    rng = np.random.default_rng(7)
    L, N, F = 20.0, 200, 40
    frames = [(np.column_stack([rng.uniform(0, L, (N, 2)), rng.uniform(-np.pi, np.pi, N)]),
               rng.uniform(-0.5, 0.5)) for _ in range(F)]
    dr, width = 0.5, 0.5
    pc = PairCorrelation(8.0, dr, width).compute(frames, L, 0.4)
    # each of N particles sees N - 1 uniform others: Eq. (27) gives (N - 1)/N
    g0 = (N - 1) / N
    rho = (N - 1) / L**2
    e = pc.edges
    for g, area in ((pc.g_x, 4 * dr * width), (pc.g_y, 4 * dr * width),
                    (pc.g_r, np.pi * (e[1:] ** 2 - e[:-1] ** 2))):
        lam = F * N * rho * area  # expected ordered pairs; they come in twos, var = 2 lam
        sigma = g0 * np.sqrt(2.0 / lam)
        assert np.all(np.abs(g - g0) < 4 * sigma), np.max(np.abs(g - g0) / sigma)


@pytest.mark.parametrize("box_strain", [0.0, 0.3])
def test_random_disks_excluded_core_and_large_r(box_strain):
    rng = np.random.default_rng(11)
    N, L, F = 150, 24.0, 12  # area fraction 0.2
    frames = [(rsa_disks(N, L, box_strain, rng), box_strain) for _ in range(F)]
    dr, width = 0.1, 0.5
    pc = PairCorrelation(9.0, dr, width).compute(frames, L, 0.3)
    # no two disk centres closer than D: empty annuli below r = 1, and strip bins whose
    # farthest corner is closer, |x'|^2 + width^2 < 1
    inside = pc.edges[1:] <= 1.0 + 1e-12
    assert np.all(pc.g_r[inside] == 0.0)
    core = pc.edges[1:] ** 2 + width**2 < 1.0
    assert core.sum() == 8  # bins up to |x'| = 0.8 < sqrt(3)/2
    assert np.all(pc.g_x[core] == 0.0) and np.all(pc.g_y[core] == 0.0)
    assert pc.g_r[np.argmax(~inside)] > 1.0  # the contact value of RSA exceeds 1
    # large r: pooled over r in [4, 9) the radial g is 1 within statistical error; the
    # finite-N canonical offset (N - 1)/N and the O(1/N) compressibility term add 2/N at most
    far = pc.edges[:-1] >= 4.0
    g_far = pc.pairs_r[far].sum() / (F * N * N / L**2 * np.pi * (pc.r_max**2 - 16.0))
    sigma = np.sqrt(2.0 / pc.pairs_r[far].sum())
    assert abs(g_far - 1.0) < 4 * sigma + 2.0 / N
    # the strips too, bin by bin beyond r = 4 (Poisson error of each bin)
    lam = F * N * N / L**2 * 4 * dr * width
    for g in (pc.g_x, pc.g_y):
        assert np.all(np.abs(g[far] - 1.0) < 4.5 * np.sqrt(2.0 / lam) + 2.0 / N)


def test_pair_across_the_sheared_boundary():
    # B's image above the box, B + (offset, L), sits at A + (0, 1.2)
    L, gamma = 10.0, 0.3
    A = np.array([1.0, L - 0.4, 0.0])
    B = np.array([np.mod(1.0 - gamma * L, L), 0.8, 0.0])
    frames = [(np.array([A, B]), gamma)]
    pc = PairCorrelation(4.0, 0.5, 0.25).compute(frames, L, 0.0)
    expected = np.zeros(pc.n_bins)
    expected[2] = 2.0  # |r| = 1.2 in [1.0, 1.5), seen from A and from B
    np.testing.assert_array_equal(pc.pairs_y, expected)
    np.testing.assert_array_equal(pc.pairs_r, expected)
    np.testing.assert_array_equal(pc.pairs_x, 0.0)
    pc = PairCorrelation(4.0, 0.5, 0.25).compute(frames, L, np.pi / 2)  # x' along y
    np.testing.assert_array_equal(pc.pairs_x, expected)
    np.testing.assert_array_equal(pc.pairs_y, 0.0)


def test_invariant_under_lees_edwards_translation():
    rng = np.random.default_rng(5)
    L, gamma = 14.0, 0.3
    pos = rsa_disks(120, L, gamma, rng)
    moved = le_translate(pos, 3.3, 6.1, L, gamma)
    assert np.all((moved[:, :2] >= 0) & (moved[:, :2] < L))
    a = PairCorrelation(6.0, 0.2, 0.5).compute([(pos, gamma)], L, 0.9)
    b = PairCorrelation(6.0, 0.2, 0.5).compute([(moved, gamma)], L, 0.9)
    for p, q in ((a.pairs_x, b.pairs_x), (a.pairs_y, b.pairs_y), (a.pairs_r, b.pairs_r)):
        np.testing.assert_array_equal(p, q)


def test_strip_must_fit_in_half_box():
    pos = np.zeros((2, 3))
    pos[1, 0] = 1.0
    with pytest.raises(ValueError, match="L/2"):
        PairCorrelation(5.0, 0.5, 0.5).compute([(pos, 0.0)], 10.0, 0.0)
    with pytest.raises(ValueError, match="dr"):
        PairCorrelation(5.0, 0.0, 0.5)
    with pytest.raises(ValueError, match="same N"):
        PairCorrelation(1.0, 0.5, 0.5).compute([(pos, 0.0), (np.zeros((3, 3)), 0.0)], 10, 0.0)


# ----------------------------------------------------------------------------------------------
# Eq. (28): orientational correlation
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("m", [2, 4])
def test_aligned_set_has_no_orientational_correlation(m):
    rng = np.random.default_rng(2)
    L, N = 15.0, 100
    theta = 0.4 + np.pi * rng.integers(0, 2, N)  # head-tail flips: the same for even m
    pos = np.column_stack([rng.uniform(0, L, (N, 2)), theta])
    oc = OrientationalCorrelation(m, 6.0, 0.5, 0.5).compute([(pos, 0.2)], L, 0.4)
    assert oc.S_m == pytest.approx(1.0)
    for n, G in ((oc.pairs_x, oc.G_x), (oc.pairs_y, oc.G_y), (oc.pairs_r, oc.G_r)):
        assert np.all(np.isnan(G[n == 0]))
        np.testing.assert_allclose(G[n > 0], 0.0, atol=1e-12)


# Rows of a square lattice (spacing 1) along the flow alternate between theta = pi/2 (A) and
# theta = 0 (B), so that neighbours one row apart are perpendicular: cos 2(dtheta) = -1.
# "AB": S_2 = 0, cos at row distance k is (-1)^k.
# "AAB": S_2 = |2/3 - 1/3| = 1/3, theta_2 = pi/2; at row distance k = 1, 2 (mod 3) the pairs
#   (rows r, r+k) are A-A, A-B, B-A in turn: <cos> = (1 - 1 - 1)/3 = -1/3; at k = 3: +1.
# Along a row all neighbours are parallel: <cos> = 1. G_2 = <cos> - S_2^2.
@pytest.mark.parametrize("kinds, n, S2, cos_k", [
    ((np.pi / 2, 0.0), 8, 0.0, [-1.0, 1.0, -1.0]),
    ((np.pi / 2, np.pi / 2, 0.0), 9, 1.0 / 3.0, [-1.0 / 3.0, -1.0 / 3.0, 1.0, -1.0 / 3.0]),
])
def test_perpendicular_rows(kinds, n, S2, cos_k):
    a = 1.0
    L = n * a
    pos = row_lattice(n, a, kinds)
    box_strain = 3.0 / n  # an offset of 3 spacings maps the lattice onto itself
    m_dir, theta_ref = director(pos[None, :, 2], C=0.5)
    assert m_dir == 2
    if S2 > 0:
        assert theta_ref == pytest.approx(np.pi / 2)  # x' along the lab y axis
    else:
        theta_ref = np.pi / 2
    dr = 0.35  # bins [0.7, 1.05), [1.75, 2.1), [2.8, 3.15), [3.85, 4.2): no distance on an edge
    r_max = 0.35 * int((L / 2 - 0.1) / 0.35)
    oc = OrientationalCorrelation(2, r_max, dr, 0.1).compute([(pos, box_strain)], L, theta_ref)
    assert oc.S_m == pytest.approx(S2, abs=1e-12)
    k_bins = [2, 5, 8, 11][: len(cos_k)]
    occupied = np.flatnonzero(oc.pairs_x)
    np.testing.assert_array_equal(occupied, k_bins)
    np.testing.assert_array_equal(oc.pairs_x[k_bins], 2 * n * n)  # two neighbours each, +-k
    np.testing.assert_allclose(oc.G_x[k_bins], np.array(cos_k) - S2**2, atol=1e-12)
    np.testing.assert_array_equal(np.flatnonzero(oc.pairs_y), k_bins)
    np.testing.assert_allclose(oc.G_y[k_bins], 1.0 - S2**2, atol=1e-12)
    # m = 4: cos 4(pi/2) = 1 for every pair and S_4 = 1, so G_4 = 0
    oc4 = OrientationalCorrelation(4, r_max, dr, 0.1).compute([(pos, box_strain)], L, theta_ref)
    np.testing.assert_allclose(oc4.G_x[k_bins], 0.0, atol=1e-12)


# ----------------------------------------------------------------------------------------------
# Sec. 5.3: contact maps
# ----------------------------------------------------------------------------------------------


def bin_of(cm, p):
    e = cm.x_edges
    return tuple(int(np.searchsorted(e, v, side="right")) - 1 for v in p)


@pytest.mark.parametrize("theta0", [0.0, np.pi / 6])
def test_square_lattice_of_disks_touches_four(warm, theta0):
    n, a = 6, 0.97  # disks of D = 1 at spacing 0.97: only the 4 nearest overlap
    system = disk_lattice_system(n, a)
    pos = row_lattice(n, a, [theta0])
    contacts = frame_contacts(system, pos, 0.0)
    assert len(contacts) == 2 * n * n
    cm = ContactMap(2, extent=1.5, bins=31).compute([contacts], pos[None, :, 2], system.D)
    c, s = np.cos(theta0), np.sin(theta0)
    expected = np.zeros((31, 31))
    for v in ([a, 0], [-a, 0], [0, a], [0, -a]):  # lab frame, rotated by -theta0
        expected[bin_of(cm, (c * v[0] + s * v[1], -s * v[0] + c * v[1]))] = 1.0
    np.testing.assert_allclose(cm.g * cm.bin_area, expected, atol=1e-12)
    assert cm.z_integral == pytest.approx(4.0)
    assert cm.z == pytest.approx(4.0)
    np.testing.assert_allclose(cm.G[expected > 0], 1.0)
    assert np.all(np.isnan(cm.G[expected == 0]))
    cz = ContactMap(2, 1.5, 31, weight="contacts").compute([contacts], pos[None, :, 2], system.D)
    assert cz.z_integral == pytest.approx(4.0)  # disks: one arm, never side-to-side
    f = scalar_features(contact_map=cm)
    assert f["contact_empty_fraction"] == pytest.approx(1.0 - 4.0 / 31**2)
    assert np.isnan(f["excluded_area"])  # four points enclose nothing
    assert f["contact_z"] == pytest.approx(4.0)


def test_frame_contacts_applies_the_box_strain(warm):
    # an offset of half a spacing breaks the lattice across y = L: the row pairs across it are
    # at sqrt(1/4 + 1) a = 1.08 > D apart, so 6 of the 72 contacts go
    n, a = 6, 0.97
    system = disk_lattice_system(n, a)
    pos = row_lattice(n, a, [0.0])
    for gamma in (1.0 / 12.0, 1.0 / 12.0 + 3.0, -11.0 / 12.0):  # the same box strain mod 1
        contacts = frame_contacts(system, pos, gamma)
        assert len(contacts) == 2 * n * n - n
        cm = ContactMap(2, 1.5, 31).compute([contacts], pos[None, :, 2], system.D)
        assert cm.z == pytest.approx(2 * (2 * n * n - n) / (n * n))


@pytest.mark.parametrize("shape_key", ["rod", "cross0.5"])
def test_contact_map_integrals(warm, shape_key):
    system = System(SHAPES[shape_key](), MONO, N=40, phi=0.6)
    sim = Simulation(system, gamma_dot=0.1, seed=4)
    records, thetas = [], []
    for _ in range(2):
        sim.run(5)
        c = sim.contacts()
        records.append(c)
        thetas.append(sim.pos[:, 2].copy())
        same = frame_contacts(system, sim.pos, sim.box_strain)
        np.testing.assert_array_equal(same.separation, c.separation)
    n_side = sum(int(c.side.sum()) for c in records)
    n_pairs = [len({(min(i, j), max(i, j)) for i, j in zip(c.i, c.j)}) for c in records]
    if shape_key == "rod":
        assert n_side > 0  # the test needs side-to-side contacts
    else:
        assert sum(n_pairs) < sum(len(c) for c in records)  # and pairs touching twice
    N = system.N
    Z = np.mean([2.0 * (len(c) + c.side.sum()) / N for c in records])
    cz = ContactMap(2, 2 * (system.shape.radius + 0.5), 60, weight="contacts").compute(
        records, thetas, system.D)
    assert cz.z_integral == pytest.approx(Z)
    assert cz.z == pytest.approx(Z)
    cm = ContactMap(2, 2 * (system.shape.radius + 0.5), 60).compute(records, thetas, system.D)
    assert cm.z_integral == pytest.approx(np.mean([2.0 * p / N for p in n_pairs]))
    # the engine's own Z of the last state
    last = ContactMap(2, 2 * (system.shape.radius + 0.5), 60, weight="contacts").compute(
        records[-1:], thetas[-1:], system.D)
    assert last.z_integral == pytest.approx(sim.measure()["Z"])


def test_bidisperse_contacts_scale_by_mean_width(warm):
    system = System(shapes.disk(), BIDISPERSE, N=40, phi=0.85)
    sim = Simulation(system, gamma_dot=0.1, seed=2)
    sim.run(3)
    c = sim.contacts()
    assert len(c) > 0 and len(np.unique(system.D[c.i] + system.D[c.j])) > 1
    # disks touch when |r_ij| < D_ij, i.e. inside the unit circle of the scaled map
    cm = ContactMap(2, 1.0 + 1e-9, 41).compute([c], sim.pos[None, :, 2], system.D)
    assert cm.z_integral == pytest.approx(cm.z)
    X, Y = np.meshgrid(cm.x, cm.y, indexing="ij")
    h = cm.x[1] - cm.x[0]
    assert np.all(np.hypot(X, Y)[cm.counts > 0] < 1.0 + h)


def test_orientational_contact_map_of_a_constructed_pair_set():
    theta = np.array([0.0, 0.3, 1.0, 2.0])
    i = np.array([0, 2, 1])
    j = np.array([1, 3, 0])  # (1, 0): a second arm contact of pair (0, 1), seen from 1
    sep = np.array([[1.0, 0.2], [-0.4, 0.9], [-1.0, -0.2]])
    cm = ContactMap(2, 1.5, 15).compute([(i, j, sep)], theta[None], np.ones(4))
    assert cm.z == pytest.approx(2 * 2 / 4)  # two distinct pairs, both sides, over 4 particles

    def rot(t, v):
        return (np.cos(t) * v[0] + np.sin(t) * v[1], -np.sin(t) * v[0] + np.cos(t) * v[1])

    want = {bin_of(cm, rot(0.0, (1.0, 0.2))): np.cos(2 * 0.3),
            bin_of(cm, rot(0.3, (-1.0, -0.2))): np.cos(2 * 0.3),
            bin_of(cm, rot(1.0, (-0.4, 0.9))): np.cos(2 * 1.0),
            bin_of(cm, rot(2.0, (0.4, -0.9))): np.cos(2 * 1.0)}
    assert len(want) == 4
    G = cm.G
    assert np.count_nonzero(~np.isnan(G)) == 4
    for b, v in want.items():
        assert G[b] == pytest.approx(v)
        assert cm.counts[b] == 1.0
    with pytest.raises(ValueError, match="side"):
        ContactMap(2, 1.5, 15, weight="contacts").compute([(i, j, sep)], theta[None], np.ones(4))
    # weight="contacts" counts both arm contacts of (0, 1); side-to-side ones twice
    side = np.array([True, False, False])
    cz = ContactMap(2, 1.5, 15, weight="contacts").compute([(i, j, sep, side)], theta[None],
                                                           np.ones(4))
    assert cz.z == pytest.approx(2 * (3 + 1) / 4)


# ----------------------------------------------------------------------------------------------
# scalar features and the whole pipeline
# ----------------------------------------------------------------------------------------------


def test_excluded_area_of_a_ring():
    K, a = 4000, 1.0
    phi = 2 * np.pi * np.arange(K) / K
    sep = a * np.column_stack([np.cos(phi), np.sin(phi)])
    cm = ContactMap(2, 1.5, 61).compute([(np.zeros(K, int), np.arange(1, K + 1), sep)],
                                        np.zeros((1, K + 1)), np.ones(K + 1))
    h = 3.0 / 61
    area = scalar_features(contact_map=cm)["excluded_area"]
    assert abs(area - np.pi * a**2) < 2 * np.pi * a * h  # the ring's bins blur it by one bin


def test_decay_length_and_peak():
    x = 0.1 * (np.arange(60) + 0.5)
    xi, k0 = 0.8, 10
    pairs = np.where(np.arange(60) == k0, 100.0, 1.0)
    G = np.exp(-(x - x[k0]) / xi)
    G[:k0] = 0.0
    stub = SimpleNamespace(m=2, n_bins=60, x=x, pairs_x=pairs, G_x=G, pairs_y=pairs, G_y=-G)
    f = scalar_features(orientational=[stub])
    # exp is convex, so the chord crosses 1/e at most one bin late
    assert x[k0] + xi <= f["G2_x_decay"] < x[k0] + xi + 0.1
    assert f["G2_y_decay"] == f["G2_x_decay"]
    assert f["G2_y_contact"] == pytest.approx(-1.0)
    # the peak of g on a lattice: neighbours at distance 1 along y' (one bin holds them)
    pos = row_lattice(9, 1.0, [0.0])
    pc = PairCorrelation(4.2, 0.35, 0.1).compute([(pos, 0.0)], 9.0, 0.0)
    f = scalar_features(pair=pc)
    assert f["g_y_peak_r"] == pytest.approx(0.875) and f["g_y_onset"] == pytest.approx(0.7)
    N, L = 81, 9.0  # each particle has 2 neighbours in the bin: g = 2 N / (N (N / L^2) area)
    assert f["g_y_peak"] == pytest.approx(2 * N / (N * (N / L**2) * 4 * 0.35 * 0.1))


def test_analyze_frames(warm):
    system = System(shapes.cross(4.0, beta=1.0), MONO, N=40, phi=0.6)
    sim = Simulation(system, gamma_dot=0.1, seed=1)
    frames = []
    for _ in range(2):
        sim.run(5)
        frames.append((sim.pos.copy(), sim.box_strain))
    out = analyze_frames(system, frames, bins=40)
    assert out["m_director"] == 4  # beta = 1: C = 0, the director is theta_4
    assert out["theta_ref"] == out["theta4"]
    nb = len(out["r"])
    for key in ("g_x", "g_y", "g_r", "G2_x", "G2_y", "G4_x", "G4_r"):
        assert out[key].shape == (nb,)
    for key in ("contact_g", "contact_g_contacts", "contact_G2", "contact_G4"):
        assert out[key].shape == (40, 40)
    assert out["contact_Z"] == pytest.approx(
        np.mean([2 * (len(c) + c.side.sum()) / system.N
                 for c in (frame_contacts(system, p, g) for p, g in frames)]))
    assert out["contact_z"] <= out["contact_Z"]
    assert {"g_x_peak_r", "g_y_peak", "G4_y_decay", "excluded_area"} <= set(out)
