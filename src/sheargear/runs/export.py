"""a run's snapshots as trajectories for other tools: GSD (HOOMD-blue's format) and extended XYZ.

GSD (`write_gsd`, needs the `gsd` package: pip install "sheargear[export]"), read by OVITO,
freud, HOOMD-blue and MDAnalysis. One frame per snapshot:
  - configuration/box = [L, L, 0, xy, 0, 0], dimensions 2, with the tilt xy = box strain
    gamma mod 1 in [-1/2, 1/2): a triclinic cell whose second edge is (xy L, L), so the image
    row above is displaced by +xy L in x, exactly the Lees-Edwards image (box.py), in the
    convention of freud's Box(Lx=L, Ly=L, xy=xy);
  - particles/position: (x - L/2, y - L/2, 0), x moved by a multiple of L into the sheared
    cell centred at the origin (the same periodic image); float32, as GSD stores it;
  - particles/orientation: the z rotation by theta, quaternion (cos theta/2, 0, 0, sin theta/2)
    (real part first, HOOMD's order);
  - particles/typeid: the size species (types "D1", "D1.4", ... in ascending width),
    particles/diameter: D;
  - particles/type_shapes: per type, the particle's outline as a "Polygon" (rounding radius 0):
    the exterior of the union of its arms at width D, counter-clockwise, each cap's arc as
    OUTLINE_SEGS chords per quarter circle. It is the exact region up to those chords (relative
    area error ~4e-4 per cap), concave where the shape is (crosses, staples); a hole of a custom
    shape is not drawn. A spheropolygon (the convex hull of the spines rounded by D/2) would be
    exact only for a convex union (rods, disks); for crosses and staples it would fill the
    notches between the arms, so it is not used. OVITO (3.17) reads the polygon as each
    type's mesh, triangulated inside the concave outline (its triangles cover the polygon's
    area exactly, tests/test_export.py), and draws every particle as that flat shape, rotated
    by its orientation; a viewer that assumes convex polygons would fill the notches;
  - log/sheargear/strain, log/sheargear/time, log/sheargear/box_strain per frame (float64);
  - with snapshot_fields forces (runs/fields.py), per particle (GSD's per-particle log arrays,
    which OVITO reads as particle properties): log/particles/sheargear/force (N, 3) [k_e/D]
    (F_x, F_y, 0), log/particles/sheargear/torque (N, 3) [k_e] (0, 0, tau) and
    log/particles/sheargear/contact_number (N,) int32, float64 as stored.
GSD's configuration/step is the run's clock (integration steps; ticks of the adaptive scheme).

Extended XYZ (`write_xyz`, no dependency): one line per arm, a spherocylinder, in the form
OVITO's reader maps to its particle properties: species (the size species), pos (its spine's
centre; the particle's centre is wrapped into the sheared cell, its arms follow it), orientation
(x, y, z, w: OVITO's quaternion order, turning the local z axis onto the arm's direction in the
plane), aspherical_shape (D/2, D/2, spine length: what OVITO's "Spherocylinder" shape reads as
radius and cylinder length along local z), radius (D/2), particle (the particle's index) and arm.
The comment line holds Lattice (the sheared cell from the origin, a third edge (0, 0, 1)),
Origin, pbc="T T F", Time [t0], strain, box_strain and step. In OVITO set the Particles visual
element's shape to Spherocylinder: each arm is then drawn exactly, and crosses and staples are
their arms' union.
"""

import os
import re

import h5py
import numpy as np

from . import reader

__all__ = [
    "FORMATS",
    "arm_quaternion",
    "cell_positions",
    "export",
    "outline",
    "select_frames",
    "type_names",
    "world_arms",
    "write_gsd",
    "write_xyz",
    "z_quaternion",
]

FORMATS = ("gsd", "xyz")
SUFFIX_FORMAT = {".gsd": "gsd", ".xyz": "xyz", ".extxyz": "xyz"}
# Chords per quarter circle of a cap in the GSD outline (as the pictures of viz.render).
OUTLINE_SEGS = 16

_INT = r"[+-]?\d+"
_SLICE = re.compile(rf"^({_INT})?:({_INT})?(?::({_INT})?)?$")


class MissingGsd(RuntimeError):
    """The gsd package is not installed."""


def select_frames(spec, M):
    """Snapshot indices (K,) from a --frames SPEC over M snapshots: None or "all" (every one),
    a Python slice "start:stop[:step]", or indices "0,5,-1" (Python indexing). ValueError
    naming the option otherwise."""
    if spec is None or str(spec).strip() in ("", "all"):
        return np.arange(M)
    text = str(spec).replace(" ", "")
    m = _SLICE.match(text)
    if m:
        start, stop, step = (None if g is None else int(g) for g in m.groups())
        if step == 0:
            raise ValueError(f"--frames = {spec!r}: a slice step must not be 0")
        return np.arange(M)[slice(start, stop, step)]
    try:
        idx = [int(t) for t in text.split(",")]
    except ValueError:
        raise ValueError(f"--frames = {spec!r}: must be 'all', a slice start:stop[:step] or "
                         "indices such as 0,5,-1") from None
    bad = [k for k in idx if not -M <= k < M]
    if bad:
        raise ValueError(f"--frames = {spec!r}: index {bad[0]} is outside [{-M}, {M - 1}] "
                         f"({M} snapshots)")
    return np.asarray(idx, dtype=np.int64) % M


def cell_positions(xy, L, tilt, centred):
    """Positions (N, 2) [D] in [0, L)^2 moved into the sheared cell of tilt `tilt` by whole
    multiples of L in x (the same periodic images: x is periodic with L at any y).

    centred: the GSD/freud cell centred at the origin, y - L/2 in [-L/2, L/2) and
    x - tilt (y - L/2) in [-L/2, L/2); else the cell from the origin (extended XYZ), y in
    [0, L) and x - tilt y in [0, L)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if centred:
        x, y = xy[:, 0] - 0.5 * L, xy[:, 1] - 0.5 * L
        x = x - L * np.floor((x - tilt * y) / L + 0.5)
    else:
        x, y = xy[:, 0], xy[:, 1]
        x = x - L * np.floor((x - tilt * y) / L)
    return np.column_stack([x, y])


def z_quaternion(theta):
    """(N, 4) unit quaternions (w, x, y, z) of the rotations by theta (N,) [rad] about z."""
    h = 0.5 * np.asarray(theta, dtype=np.float64)
    z = np.zeros_like(h)
    return np.column_stack([np.cos(h), z, z, np.sin(h)])


def arm_quaternion(phi):
    """(N, 4) unit quaternions (x, y, z, w), OVITO's order, that turn the local z axis onto
    (cos phi, sin phi, 0): a quarter turn about y (z onto x), then phi about z."""
    h = 0.5 * np.asarray(phi, dtype=np.float64)
    c, s = np.cos(h) * np.sqrt(0.5), np.sin(h) * np.sqrt(0.5)
    return np.column_stack([-s, c, s, c])


def outline(arms, quad_segs=OUTLINE_SEGS):
    """(n, 2) [D] counter-clockwise vertices (not closed) of the exterior of the union of the
    arms (A, 4) at width 1, in the body frame; the largest piece if the union falls apart."""
    import shapely
    from shapely.geometry import LineString, Point
    from shapely.geometry.polygon import orient
    from shapely.ops import unary_union
    pieces = []
    for x0, y0, x1, y1 in np.asarray(arms, dtype=np.float64).reshape(-1, 4):
        spine = Point(x0, y0) if (x0, y0) == (x1, y1) else LineString([(x0, y0), (x1, y1)])
        pieces.append(spine.buffer(0.5, quad_segs=quad_segs))
    union = unary_union(pieces)
    if union.geom_type == "MultiPolygon":
        union = max(union.geoms, key=lambda p: p.area)
    ring = shapely.get_coordinates(orient(union, sign=1.0).exterior)
    return ring[:-1]


def type_names(D):
    """(type names, typeid (N,) uint32, widths (T,) [D]): one type per distinct width,
    "D1", "D1.4", ... in ascending width."""
    widths, typeid = np.unique(np.asarray(D, dtype=np.float64), return_inverse=True)
    return [f"D{w:g}" for w in widths], typeid.astype(np.uint32), widths


def world_arms(pos, D, arms):
    """Every arm of every particle in the world frame: centres (N, A, 2) [D] (relative to the
    particle's centre), direction angles (N, A) [rad], spine lengths (N, A) [D]."""
    pos = np.asarray(pos, dtype=np.float64)
    arms = np.asarray(arms, dtype=np.float64).reshape(-1, 4)
    mid = 0.5 * (arms[:, :2] + arms[:, 2:])
    d = arms[:, 2:] - arms[:, :2]
    c, s = np.cos(pos[:, 2])[:, None], np.sin(pos[:, 2])[:, None]
    D = np.asarray(D, dtype=np.float64)[:, None]
    centre = np.stack([D * (c * mid[:, 0] - s * mid[:, 1]), D * (s * mid[:, 0] + c * mid[:, 1])],
                      axis=-1)
    phi = pos[:, 2][:, None] + np.arctan2(d[:, 1], d[:, 0])[None, :]
    return centre, phi, D * np.hypot(d[:, 0], d[:, 1])[None, :]


def write_gsd(path, run, frames):
    """The snapshots `frames` (indices) of a reader.RunFile as a GSD trajectory at path."""
    try:
        import gsd.hoomd
    except ImportError:
        raise MissingGsd('export to GSD needs the gsd package: pip install "sheargear[export]" '
                         '(in a source checkout: pip install -e ".[export]"; or pip install '
                         'gsd)') from None
    snaps, L = run.snapshots, run.L
    names, typeid, widths = type_names(run.D)
    body = outline(run.arms)
    shapes = [{"type": "Polygon", "rounding_radius": 0.0,
               "vertices": (w * body).tolist()} for w in widths]
    with gsd.hoomd.open(os.fspath(path), "w") as traj:
        for k in frames:
            tilt = float(snaps.box_strain[k])
            pos = snaps.pos[k]
            fr = gsd.hoomd.Frame()
            fr.configuration.step = int(snaps.step[k])
            fr.configuration.dimensions = 2
            fr.configuration.box = [L, L, 0.0, tilt, 0.0, 0.0]
            fr.particles.N = len(pos)
            fr.particles.types = names
            fr.particles.typeid = typeid
            fr.particles.type_shapes = shapes
            fr.particles.diameter = run.D.astype(np.float32)
            xy = cell_positions(pos[:, :2], L, tilt, centred=True)
            fr.particles.position = np.column_stack([xy, np.zeros(len(pos))])
            fr.particles.orientation = z_quaternion(pos[:, 2])
            fr.log["sheargear/strain"] = np.array([snaps.strain[k]])
            fr.log["sheargear/time"] = np.array([snaps.time[k]])
            fr.log["sheargear/box_strain"] = np.array([tilt])
            fr.log.update(_particle_logs(snaps, k))
            traj.append(fr)


def _particle_logs(snaps, k):
    """The per-particle log arrays of snapshot k (module docstring): force and torque as 3D
    vectors in the plane's convention, the contact number; none without the fields."""
    if snaps.force is None:
        return {}
    N = snaps.force.shape[1]
    force = np.zeros((N, 3))
    force[:, :2] = snaps.force[k]
    torque = np.zeros((N, 3))
    torque[:, 2] = snaps.torque[k]
    return {"particles/sheargear/force": force, "particles/sheargear/torque": torque,
            "particles/sheargear/contact_number": np.asarray(snaps.z[k], dtype=np.int32)}


def write_xyz(path, run, frames):
    """The snapshots `frames` (indices) of a reader.RunFile as extended XYZ at path, one
    spherocylinder per arm (module docstring)."""
    snaps, L = run.snapshots, run.L
    names, typeid, _ = type_names(run.D)
    N, A = len(run.D), len(np.asarray(run.arms).reshape(-1, 4))
    species = np.repeat(np.asarray(names, dtype=object)[typeid], A)
    particle = np.repeat(np.arange(N), A)
    arm = np.tile(np.arange(A), N)
    radius = np.repeat(0.5 * np.asarray(run.D, dtype=np.float64), A)
    props = ("species:S:1:pos:R:3:orientation:R:4:aspherical_shape:R:3:radius:R:1:"
             "particle:I:1:arm:I:1")
    with open(path, "w") as fh:
        for k in frames:
            tilt = float(snaps.box_strain[k])
            pos = snaps.pos[k]
            xy = cell_positions(pos[:, :2], L, tilt, centred=False)
            centre, phi, length = world_arms(pos, run.D, run.arms)
            c = (xy[:, None, :] + centre).reshape(-1, 2)
            q = arm_quaternion(phi.reshape(-1))
            fh.write(f"{N * A}\n")
            fh.write(f'Lattice="{L!r} 0 0 {tilt * L!r} {L!r} 0 0 0 1" Origin="0 0 -0.5" '
                     f'Properties={props} pbc="T T F" Time={float(snaps.time[k])!r} '
                     f"strain={float(snaps.strain[k])!r} box_strain={tilt!r} "
                     f"step={int(snaps.step[k])}\n")
            rows = zip(species, c.tolist(), q.tolist(), radius.tolist(),
                       length.reshape(-1).tolist(), particle.tolist(), arm.tolist())
            fh.writelines(f"{name} {x!r} {y!r} 0.0 {qx!r} {qy!r} {qz!r} {qw!r} {r!r} {r!r} "
                          f"{ell!r} {r!r} {i} {a}\n"
                          for name, (x, y), (qx, qy, qz, qw), r, ell, i, a in rows)


def export(run_path, out, fmt=None, frames=None):
    """Write the run file's snapshots (--frames SPEC, select_frames) to out as GSD or extended
    XYZ (fmt; default from out's suffix, .gsd or .xyz/.extxyz). Returns the number of frames.
    Raises reader.output.NotARun for a path that is not a run file, ValueError for a bad
    option, MissingGsd when GSD is asked for without the gsd package."""
    by_suffix = SUFFIX_FORMAT.get(os.path.splitext(str(out))[1].lower())
    if fmt is None:
        fmt = by_suffix
        if fmt is None:
            raise ValueError(f"-o = {str(out)!r}: give a .gsd or .xyz file, or --format")
    if fmt not in FORMATS:
        raise ValueError(f"--format = {fmt!r}: must be one of {', '.join(FORMATS)}")
    if by_suffix not in (None, fmt):
        raise ValueError(f"-o = {str(out)!r}: a .{by_suffix} name for --format {fmt}; name "
                         f"the file .{fmt} or leave out --format")
    if os.path.isfile(out) and h5py.is_hdf5(out):   # the run itself, or another run's file
        raise ValueError(f"-o = {str(out)!r}: is an HDF5 file (an export never overwrites "
                         "one: it may be a run); choose another name")
    run = reader.open(run_path)
    M = len(run.snapshots)
    if M == 0:
        raise ValueError(f"RUN = {str(run_path)!r}: holds no snapshots (set snapshot_interval)")
    idx = select_frames(frames, M)
    if len(idx) == 0:
        raise ValueError(f"--frames = {frames!r}: selects none of the {M} snapshots")
    (write_gsd if fmt == "gsd" else write_xyz)(out, run, idx)
    return len(idx)
