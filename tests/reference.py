"""slow, obvious NumPy references that the kernels are tested against.

Nothing here imports sheargear's kernels: distances, images and contacts are recomputed from
first principles.
"""

import itertools

import numpy as np


def point_segment(p, q0, q1):
    """Closest point on segment q0-q1 to p, and the distance."""
    d = q1 - q0
    e = d @ d
    t = 0.0 if e == 0 else float(np.clip((p - q0) @ d / e, 0.0, 1.0))
    foot = q0 + t * d
    return foot, float(np.linalg.norm(p - foot))


def _segments_intersect(p0, p1, q0, q1):
    def orient(a, b, c):
        return np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
    o1, o2 = orient(p0, p1, q0), orient(p0, p1, q1)
    o3, o4 = orient(q0, q1, p0), orient(q0, q1, p1)
    return o1 * o2 < 0 and o3 * o4 < 0


def segment_distance(p0, p1, q0, q1):
    """Shortest distance between two 2D segments: 0 if they cross, otherwise the smallest of
    the four end point to segment distances (a fact of plane geometry)."""
    p0, p1, q0, q1 = map(np.asarray, (p0, p1, q0, q1))
    if _segments_intersect(p0, p1, q0, q1):
        return 0.0
    return min(point_segment(p0, q0, q1)[1], point_segment(p1, q0, q1)[1],
               point_segment(q0, p0, p1)[1], point_segment(q1, p0, p1)[1])


def segment_closest_points(p0, p1, q0, q1):
    """Closest points (on P, on Q) for non-crossing segments, from the end point cases."""
    p0, p1, q0, q1 = map(np.asarray, (p0, p1, q0, q1))
    cands = []
    for p in (p0, p1):
        foot, d = point_segment(p, q0, q1)
        cands.append((d, p, foot))
    for q in (q0, q1):
        foot, d = point_segment(q, p0, p1)
        cands.append((d, foot, q))
    d, a, b = min(cands, key=lambda c: c[0])
    return a, b


def dense_segment_distance(p0, p1, q0, q1, n=2001):
    """Distance by dense sampling of both segments (an upper bound converging as 1/n)."""
    s = np.linspace(0, 1, n)[:, None]
    P = p0 + s * (np.asarray(p1) - p0)
    Q = q0 + s * (np.asarray(q1) - q0)
    d = P[:, None, :] - Q[None, :, :]
    return float(np.sqrt((d**2).sum(-1)).min())


def world_arms(system, pos, i):
    """(n_arms, 2, 2) [D] spine end points of particle i in the lab frame (relative to r_i)."""
    c, s = np.cos(pos[i, 2]), np.sin(pos[i, 2])
    R = np.array([[c, -s], [s, c]])
    out = []
    for arm in system.body[i, : system.n_arms[i]]:
        m, h = arm[:2], arm[2:4]
        out.append([R @ (m - h), R @ (m + h)])
    return np.array(out)


def images(L, box_strain, reach):
    """Lees-Edwards image shifts (ix, iy) -> displacement vectors within reach of the box."""
    n = int(np.ceil(reach / L)) + 1
    out = []
    for iy in range(-n, n + 1):
        for ix in range(-n - 1, n + 2):
            out.append(np.array([ix * L + iy * box_strain * L, iy * L]))
    return out


def all_contacts(system, pos, box_strain):
    """Every contacting arm pair over all pairs and all images, O(N^2 x images).

    Returns a list of dicts with i, j, r, the closest points (lab frame, p_i relative to r_i,
    p_j relative to r_i), the force on i and the separation r_j - r_i of that image.
    """
    L = system.L
    out = []
    Rmax = system.R_max
    shifts = images(L, box_strain, 4 * Rmax)
    for i, j in itertools.combinations(range(system.N), 2):
        Dij = 0.5 * (system.D[i] + system.D[j])
        Ai, Aj = world_arms(system, pos, i), world_arms(system, pos, j)
        for shift in shifts:
            d = pos[j, :2] + shift - pos[i, :2]
            if np.linalg.norm(d) > 2 * Rmax + 1e-9:
                continue
            for a, b in itertools.product(range(len(Ai)), range(len(Aj))):
                p0, p1 = Ai[a]
                q0, q1 = Aj[b] + d
                r = segment_distance(p0, p1, q0, q1)
                if r >= Dij:
                    continue
                pi, pj = segment_closest_points(p0, p1, q0, q1)
                n = (pi - pj) / r
                F = (1 - r / Dij) / Dij * n
                out.append(dict(i=i, j=j, r=r, pi=pi, pj=pj, F=F, d=d, Dij=Dij))
    return out


def energy_forces_stress(system, pos, box_strain):
    """Reference energy, forces (N, 3) and Eq. (24) tensor (2, 2), from all_contacts."""
    U = 0.0
    F = np.zeros((system.N, 3))
    P = np.zeros((2, 2))
    for c in all_contacts(system, pos, box_strain):
        i, j, f, d = c["i"], c["j"], c["F"], c["d"]
        U += 0.5 * (1 - c["r"] / c["Dij"]) ** 2
        point = 0.5 * (c["pi"] + c["pj"])
        F[i, :2] += f
        F[j, :2] -= f
        F[i, 2] += point[0] * f[1] - point[1] * f[0]
        sj = point - d
        F[j, 2] -= sj[0] * f[1] - sj[1] * f[0]
        # Eq. (24): -sum over both particles of s (x) F
        P -= np.outer(point, f) + np.outer(sj, -f)
    return U, F, P / system.L**2


def arm_pairs_within(system, pos, box_strain, skin):
    """Every arm pair (i, j, a, b), i < j, whose spines come closer than D_ij + skin over all
    images: what the neighbour list must hold, O(N^2 x images)."""
    L = system.L
    out = set()
    Rmax = system.R_max
    shifts = images(L, box_strain, 4 * Rmax + skin)
    shifts = np.array(shifts)
    arms = [world_arms(system, pos, i) for i in range(system.N)]
    for i in range(system.N - 1):
        # (N - i - 1, images, 2) separations r_j + shift - r_i; only centres this close can
        # hold arm pairs within the cut
        d = pos[i + 1:, None, :2] + shifts[None, :, :] - pos[i, :2]
        near = np.argwhere(np.hypot(d[..., 0], d[..., 1]) <= 2 * Rmax + skin + 1e-9)
        for k, s in near:
            j = i + 1 + k
            cut = 0.5 * (system.D[i] + system.D[j]) + skin
            for a, b in itertools.product(range(len(arms[i])), range(len(arms[j]))):
                p0, p1 = arms[i][a]
                q0, q1 = arms[j][b] + d[k, s]
                if segment_distance(p0, p1, q0, q1) < cut:
                    out.add((i, j, a, b))
    return out


def spine_distances(system, pos, box_strain, cut):
    """Every arm pair (i, j, a, b, r), i < j, whose spines are closer than cut [D] over all
    Lees-Edwards images, with r the exact segment distance (0 if the spines cross), O(N^2 x
    images); the centre distance only skips pairs that cannot come within cut."""
    L = system.L
    reach = 2.0 * float(np.max(system.pdata[:, 1] - 0.5 * system.D)) + cut
    shifts = np.array(images(L, box_strain, reach))
    arms = [world_arms(system, pos, i) for i in range(system.N)]
    out = []
    for i in range(system.N - 1):
        # (N - i - 1, images, 2) separations r_j + shift - r_i
        d = pos[i + 1:, None, :2] + shifts[None, :, :] - pos[i, :2]
        near = np.argwhere(np.hypot(d[..., 0], d[..., 1]) < reach)
        for k, s in near:
            j = i + 1 + k
            for a, b in itertools.product(range(len(arms[i])), range(len(arms[j]))):
                p0, p1 = arms[i][a]
                q0, q1 = arms[j][b] + d[k, s]
                r = segment_distance(p0, p1, q0, q1)
                if r < cut:
                    out.append((i, j, a, b, r))
    return out
