"""export: GSD frames read back with gsd.hoomd hold the run file's positions, angles and box
tilt; the tilt follows freud's convention (minimum images equal sheargear's Lees-Edwards ones);
freud's RDF of the exported frames is sheargear's g(r); extended XYZ rows are the world-frame
arms; OVITO loads both files."""

import re
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from sheargear.analysis.correlations import PairCorrelation
from sheargear.cli import main
from sheargear.config import load_config
from sheargear.kernels.box import minimum_image
from sheargear.runs import export, reader
from sheargear.runs.driver import run as run_config

# 48 bidisperse crosses sheared to strain 0.5: snapshot tilts 0, 0.05, ..., 0.45 and, at
# strain 0.5, -0.5 (the box strain wraps into [-1/2, 1/2))
RUN = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 48, "phi": 0.6,
       "mixture": [{"D": 1.0, "fraction": 0.5}, {"D": 1.4, "fraction": 0.5}],
       "gamma_dot": 0.01, "dt": 0.02, "integrator": "heun", "strain": 0.5,
       "transient": 0.1, "sample_interval": 0.01, "snapshot_interval": 0.05, "seed": 4}


@pytest.fixture(scope="module")
def run_path(warm, tmp_path_factory):
    path = tmp_path_factory.mktemp("export") / "run.h5"
    run_config(load_config(dict(RUN, output=str(path))), quiet=True)
    return path


@pytest.fixture(scope="module")
def gsd_path(run_path):
    pytest.importorskip("gsd")
    out = run_path.with_suffix(".gsd")
    assert export.export(run_path, out) == 11
    return out


def _unwrapped(position, L):
    """GSD positions (N, 3) back in [0, L)^2."""
    return np.mod(position[:, :2].astype(np.float64) + 0.5 * L, L)


def _periodic_close(a, b, L, tol):
    d = a - b
    d -= L * np.round(d / L)
    return np.abs(d).max() < tol


# ----------------------------------------------------------------------------------------------
# GSD
# ----------------------------------------------------------------------------------------------

def test_gsd_round_trip(run_path, gsd_path):
    import gsd.hoomd
    run = reader.open(run_path)
    snaps, L = run.snapshots, run.L
    with gsd.hoomd.open(gsd_path, "r") as traj:
        assert len(traj) == len(snaps)
        for k, fr in enumerate(traj):
            f32 = np.finfo(np.float32).eps
            assert fr.configuration.dimensions == 2
            assert fr.configuration.step == snaps.step[k]
            box = fr.configuration.box
            assert box[0] == box[1] == np.float32(L) and box[2] == 0.0
            # the tilt is the box strain of the strain stored with the snapshot
            strain = snaps.strain[k]
            assert box[3] == np.float32(strain - np.floor(strain + 0.5))
            # positions: the same points, float32 (relative eps of L)
            assert _periodic_close(_unwrapped(fr.particles.position, L), snaps.pos[k, :, :2],
                                   L, 4 * f32 * L)
            q = fr.particles.orientation.astype(np.float64)
            assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=4 * f32)
            assert np.all(q[:, 1:3] == 0.0)
            theta = 2.0 * np.arctan2(q[:, 3], q[:, 0])
            assert _periodic_close(theta, snaps.pos[k, :, 2], 2 * np.pi, 8 * f32)
            assert fr.particles.types == ["D1", "D1.4"]
            assert np.array_equal(np.array([1.0, 1.4])[fr.particles.typeid], run.D)
            assert fr.log["sheargear/strain"][0] == strain


def test_gsd_positions_lie_in_the_sheared_cell(run_path, gsd_path):
    import gsd.hoomd
    L = reader.open(run_path).L
    with gsd.hoomd.open(gsd_path, "r") as traj:
        for fr in traj:
            p = fr.particles.position.astype(np.float64)
            xy = fr.configuration.box[3]
            # fractional coordinates of the cell (a1 = (L, 0), a2 = (xy L, L)) from -1/2
            s2 = p[:, 1] / L
            s1 = (p[:, 0] - xy * p[:, 1]) / L
            eps = 1e-6
            assert np.all((s1 >= -0.5 - eps) & (s1 < 0.5 + eps))
            assert np.all((s2 >= -0.5 - eps) & (s2 < 0.5 + eps))


def test_the_tilt_is_freuds_lees_edwards_image(run_path, gsd_path):
    """Every pair's minimum-image separation in freud's box of the exported frame equals
    sheargear's Lees-Edwards minimum image (box.minimum_image) at offset box strain L."""
    freud = pytest.importorskip("freud")
    import gsd.hoomd
    run = reader.open(run_path)
    L = run.L
    with gsd.hoomd.open(gsd_path, "r") as traj:
        for k in (3, 9, 10):   # tilts 0.15, 0.45 and -0.5
            fr = traj[k]
            box = freud.Box.from_box(fr.configuration.box, dimensions=2)
            assert box == freud.Box.from_box(run.box(k))
            p = fr.particles.position
            i, j = np.triu_indices(len(p), 1)
            d_freud = box.wrap(p[j] - p[i])[:, :2]
            pos = run.snapshots.pos[k]
            offset = run.snapshots.box_strain[k] * L
            d_ref = np.array([minimum_image(pos[b, 0] - pos[a, 0], pos[b, 1] - pos[a, 1], L,
                                            offset) for a, b in zip(i, j)])
            # pairs near half a box away may pick either image; every other pair agrees
            near = np.hypot(*d_ref.T) < 0.45 * L
            assert near.sum() > 100
            assert np.abs(d_freud[near] - d_ref[near]).max() < 1e-4


def test_freud_rdf_equals_sheargears_g_r(run_path, gsd_path):
    """freud's RDF (normalisation "exact": N_query N / V per unit area, as PairCorrelation's
    g_r) over the exported frames equals g(r) from the run file's snapshots within the
    statistical error of each bin (Poisson: sqrt of its pair count)."""
    freud = pytest.importorskip("freud")
    import gsd.hoomd
    run = reader.open(run_path)
    snaps, L = run.snapshots, run.L
    frames = [(snaps.pos[k], snaps.box_strain[k]) for k in range(len(snaps))]
    dr, r_max = 0.25, 8.0
    pc = PairCorrelation(r_max, dr, 0.5).compute(frames, L, 0.0)
    rdf = freud.density.RDF(bins=pc.n_bins, r_max=pc.r_max, normalization_mode="exact")
    with gsd.hoomd.open(gsd_path, "r") as traj:
        for fr in traj:
            rdf.compute(system=fr, reset=False)
    assert np.allclose(rdf.bin_centers, pc.x)
    counts = pc.pairs_r
    err = np.sqrt(np.maximum(counts, 1.0)) * pc.g_r / np.maximum(counts, 1.0)
    assert counts.sum() > 5000
    assert np.all(np.abs(rdf.rdf - pc.g_r) <= 3.0 * err + 1e-12)


def test_gsd_type_shapes_are_the_outline(run_path, gsd_path):
    """The type's polygon is the union of the arms at width D: its area is the shape's area
    D^2 A up to the chords of the caps, counter-clockwise (positive signed area), and it spans
    the arms' extent (alpha/2 + 1/2 along the long arm)."""
    import gsd.hoomd
    run = reader.open(run_path)
    area = run.config.shape_obj().area
    with gsd.hoomd.open(gsd_path, "r") as traj:
        shapes = traj[0].particles.type_shapes
    for D, shape in zip((1.0, 1.4), shapes):
        assert shape["type"] == "Polygon" and shape["rounding_radius"] == 0.0
        v = np.asarray(shape["vertices"])
        x, y = v[:, 0], v[:, 1]
        signed = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        # 16 chords per quarter circle lose (theta^2/6) of a cap's pi/8 each, theta = pi/32
        assert 0.0 < D**2 * area - signed < D**2 * 4 * (np.pi / 8) * (np.pi / 32) ** 2 / 6 * 1.01
        assert np.isclose(np.abs(x).max(), D * 2.5)


def test_gsd_frames_option(run_path, tmp_path):
    pytest.importorskip("gsd")
    import gsd.hoomd
    out = tmp_path / "some.gsd"
    assert export.export(run_path, out, frames="2:8:3") == 2
    with gsd.hoomd.open(out, "r") as traj:
        steps = [int(fr.configuration.step) for fr in traj]
    assert steps == list(reader.open(run_path).snapshots.step[2:8:3])


@pytest.mark.parametrize("spec, expected", [
    (None, list(range(6))), ("all", list(range(6))), ("-2:", [4, 5]), ("::2", [0, 2, 4]),
    ("0,5,-1", [0, 5, 5]), ("3", [3]),
])
def test_frame_specs(spec, expected):
    assert list(export.select_frames(spec, 6)) == expected


@pytest.mark.parametrize("spec", ["6", "-7", "a:b", "1::0", "x"])
def test_bad_frame_specs(spec):
    with pytest.raises(ValueError, match=r"^--frames = "):
        export.select_frames(spec, 6)


# ----------------------------------------------------------------------------------------------
# extended XYZ
# ----------------------------------------------------------------------------------------------

def _rotate(q, v):
    """v rotated by unit quaternions q (K, 4) given as (x, y, z, w)."""
    u, w = q[:, :3], q[:, 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def test_arm_quaternion_turns_z_onto_the_arm():
    phi = np.linspace(-4.0, 4.0, 17)
    q = export.arm_quaternion(phi)
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0)
    z = np.tile([0.0, 0.0, 1.0], (len(phi), 1))
    assert np.allclose(_rotate(q, z), np.column_stack([np.cos(phi), np.sin(phi), 0 * phi]))


def _parse_xyz(path):
    frames, lines = [], path.read_text().splitlines()
    k = 0
    while k < len(lines):
        n = int(lines[k])
        head = dict(re.findall(r'(\w+)=("[^"]*"|\S+)', lines[k + 1]))
        rows = [ln.split() for ln in lines[k + 2:k + 2 + n]]
        frames.append((head, rows))
        k += 2 + n
    return frames


def test_xyz_rows_are_the_world_frame_arms(run_path, tmp_path):
    """Each row's spherocylinder (centre, z axis turned by its orientation, length) has the
    spine end points of the arm it names, D R(theta) arm + r, up to a lattice vector."""
    run = reader.open(run_path)
    snaps, L = run.snapshots, run.L
    arms = np.asarray(run.arms)
    out = tmp_path / "run.xyz"
    assert export.export(run_path, out, frames="-3:") == 3
    frames = _parse_xyz(out)
    assert len(frames) == 3
    for (head, rows), k in zip(frames, range(len(snaps) - 3, len(snaps))):
        tilt = snaps.box_strain[k]
        assert float(head["box_strain"]) == tilt and float(head["strain"]) == snaps.strain[k]
        lattice = np.array(head["Lattice"].strip('"').split(), dtype=float).reshape(3, 3)
        assert np.allclose(lattice, [[L, 0, 0], [tilt * L, L, 0], [0, 0, 1]])
        assert len(rows) == len(run.D) * len(arms)
        props = head["Properties"].split(":")
        assert props[0::3] == ["species", "pos", "orientation", "aspherical_shape", "radius",
                               "particle", "arm"]
        num = np.array([r[1:] for r in rows], dtype=float)
        c, q, shape = num[:, 0:3], num[:, 3:7], num[:, 7:10]
        i, a = num[:, 11].astype(int), num[:, 12].astype(int)
        axis = _rotate(q, np.tile([0.0, 0.0, 1.0], (len(q), 1)))
        half = 0.5 * shape[:, 2:3] * axis[:, :2]
        ends = np.stack([c[:, :2] - half, c[:, :2] + half], axis=1)
        pos, D = snaps.pos[k], run.D
        th = pos[i, 2]
        R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]).transpose(2, 0, 1)
        ref = np.stack([pos[i, :2] + D[i, None] * np.einsum("kab,kb->ka", R, arms[a, 0:2]),
                        pos[i, :2] + D[i, None] * np.einsum("kab,kb->ka", R, arms[a, 2:4])],
                       axis=1)
        # x is periodic with L at fixed y; the row's spine may run either way
        dx = ends[:, 0, 0] - ref[:, 0, 0]
        shifted = ends.copy()
        shifted[:, :, 0] -= L * np.round(dx / L)[:, None]
        same = np.minimum(np.abs(shifted - ref).max(axis=(1, 2)),
                          np.abs(shifted[:, ::-1] - ref).max(axis=(1, 2)))
        assert same.max() < 1e-9
        assert np.allclose(shape[:, 0], 0.5 * D[i]) and np.all(c[:, 2] == 0.0)
        assert [r[0] for r in rows] == [f"D{d:g}" for d in D[i]]


# ----------------------------------------------------------------------------------------------
# OVITO
# ----------------------------------------------------------------------------------------------

def test_ovito_loads_both_exports(run_path, gsd_path, tmp_path):
    ovito_io = pytest.importorskip("ovito.io", reason="ovito is not installed")
    run = reader.open(run_path)
    L = run.L
    xyz = tmp_path / "run.xyz"
    export.export(run_path, xyz)
    for path, count in ((gsd_path, len(run.D)), (xyz, len(run.D) * len(run.arms))):
        pipe = ovito_io.import_file(str(path))
        assert pipe.source.num_frames == len(run.snapshots)
        data = pipe.compute(9)
        assert data.particles.count == count
        cell = np.asarray(data.cell[...])
        assert np.isclose(cell[0, 1], run.snapshots.box_strain[9] * L, rtol=1e-6)
        assert np.isclose(cell[1, 1], L, rtol=1e-6)
    types = data.particles.particle_types
    assert "Orientation" in data.particles and "Aspherical Shape" in data.particles
    # the GSD polygon arrives as each type's mesh: the concave outline itself (its triangles
    # cover the polygon's area, far below that of its convex hull), not the hull
    import shapely
    data = ovito_io.import_file(str(gsd_path)).compute(0)
    types = data.particles.particle_types.types
    assert [t.name for t in types] == ["D1", "D1.4"]
    polygon = shapely.Polygon(export.outline(run.arms))
    for t, D in zip(types, (1.0, 1.4)):
        v = np.asarray(t.mesh.get_vertices())
        f = np.asarray(t.mesh.get_faces())
        cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])[:, 2]
        assert np.isclose(0.5 * np.abs(cross).sum(), D**2 * polygon.area, rtol=1e-5)
        # the union's area (chords aside), where the convex envelope is 1.4 times larger
        shape = run.config.shape_obj()
        assert np.isclose(polygon.area, shape.area, rtol=1e-3)
        assert shape.area < 0.75 * shape.area_env
        assert np.isclose(np.abs(v[:, 0]).max(), 2.5 * D, rtol=1e-6)


# ----------------------------------------------------------------------------------------------
# the command
# ----------------------------------------------------------------------------------------------

def test_export_command(run_path, tmp_path):
    pytest.importorskip("gsd")
    out = tmp_path / "cmd.gsd"
    res = CliRunner().invoke(main, ["export", str(run_path), "-o", str(out), "--frames", "-2:"])
    assert res.exit_code == 0, res.output
    assert "wrote" in res.output and "(2 frames)" in res.output and out.exists()


@pytest.mark.parametrize("args, words", [
    (["--frames", "99"], "--frames = '99'"),
    (["-o", "x.pdb"], "-o = "),
    (["-o", "x.gsd", "--format", "xyz"], "-o = "),
])
def test_export_command_bad_options(run_path, tmp_path, args, words):
    res = CliRunner().invoke(main, ["export", str(run_path), *args])
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and words in lines[0], res.output


@pytest.mark.parametrize("fmt", ["gsd", "xyz"])
def test_export_never_overwrites_a_run_file(run_path, tmp_path, fmt):
    """-o naming the run itself, or another run's file, with --format: refused, both intact."""
    other = tmp_path / "other.h5"
    shutil.copyfile(run_path, other)
    before = {p: p.read_bytes() for p in (run_path, other)}
    for out in (run_path, other):
        res = CliRunner().invoke(main, ["export", str(run_path), "-o", str(out),
                                        "--format", fmt])
        lines = [ln for ln in res.output.splitlines() if ln.strip()]
        assert res.exit_code == 2 and len(lines) == 1, res.output
        assert "is an HDF5 file" in lines[0] and "Traceback" not in res.output
    assert all(p.read_bytes() == b for p, b in before.items())


# ----------------------------------------------------------------------------------------------
# the three ways out, as the user manual shows them (there on the demo, whose transient is
# strain 2; here on the small run, transient 0.1)
# ----------------------------------------------------------------------------------------------

EXAMPLES = {
    "open": '''
import sheargear
run = sheargear.open("demo.h5")                   # config, time series, snapshots, summary
print(run.config.phi, run.status, len(run.snapshots), "snapshots")
print(run.summary["pressure"], "+-", run.summary["pressure_err"])
x, y, theta = run.snapshots.pos[-1].T             # the last snapshot, (N,) each
''',
    "xarray": '''
import sheargear
import xarray as xr
ds = xr.open_dataset("demo.h5", group="timeseries", engine="h5netcdf")  # strain: coordinate
print(float(ds["pressure"].sel(strain=slice(2.0, None)).mean()))          # steady-state mean
df = sheargear.open("demo.h5").to_pandas()                                 # indexed by strain
print(df.loc[2.0:, ["pressure", "Z", "S2"]].describe())
''',
    "freud": '''
import freud
import gsd.hoomd
rdf = freud.density.RDF(bins=100, r_max=5.0)      # `sheargear export demo.h5 -o demo.gsd` first
with gsd.hoomd.open("demo.gsd") as traj:          # the Lees-Edwards offset is the box tilt
    for frame in traj[4:]:                        # past the transient (strain 2)
        rdf.compute(system=frame, reset=False)
print(rdf.bin_centers[rdf.rdf.argmax()], rdf.rdf.max())
''',
}


def test_the_manuals_examples_run(run_path, tmp_path, monkeypatch, capsys):
    for module in ("xarray", "h5netcdf", "pandas", "gsd", "freud"):
        pytest.importorskip(module)
    import shutil
    shutil.copy(run_path, tmp_path / "demo.h5")
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(main, ["export", "demo.h5", "-o", "demo.gsd"])
    assert res.exit_code == 0, res.output
    for name, code in EXAMPLES.items():
        exec(compile(code.replace("2.0", "0.1"), name, "exec"), {})   # noqa: S102
    out = capsys.readouterr().out
    pressure = reader.open(run_path).summary["pressure"]
    assert f"{pressure}" in out and "nan" not in out.split("\n")[2]
