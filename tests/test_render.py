"""render: the drawn region of a particle is the union of its arms (pixel area = shape area),
periodic and Lees-Edwards images are where the box says (brute force over image lattice, and
pixels), and the command writes pictures and movies."""

import math
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from sheargear.cli import plot as plot_cli
from sheargear.model import shapes
from sheargear.viz import render
from sheargear.viz.canvas import INSTALL_HINT

pytest.importorskip("matplotlib")

PX = 40  # pixels per D in the raster tests: a boundary pixel is 1/40 D


def frame_of(pos, shape, L, box_strain=0.0, D=None):
    pos = np.atleast_2d(np.asarray(pos, dtype=np.float64))
    D = np.ones(len(pos)) if D is None else np.asarray(D, dtype=np.float64)
    return render.Frame(pos, D, np.asarray(shape.arms), float(L), float(box_strain), 0.0,
                        shape.C)


def coverage(img):
    """Fraction of each pixel covered (render.rasterize's background is transparent)."""
    return img[:, :, 3] / 255.0


def filled(img):
    return img[:, :, 3] > 0


def area(img, px=PX):
    """[D^2] drawn area: the summed coverage."""
    return coverage(img).sum() / px**2


def pixel_x(img, L):
    """x [D] of each pixel column centre."""
    W = img.shape[1]
    return (np.arange(W) + 0.5) * L / W


# ----------------------------------------------------------------------------------------------
# geometry against brute force
# ----------------------------------------------------------------------------------------------

def brute_images(xy, reach, L, offset, window, n=4):
    """Every lattice image r + ny (offset, L) + nx (L, 0), |nx|, |ny| <= n, whose disk
    overlaps the window: the obvious reference."""
    x0, x1, y0, y1 = window
    out = set()
    for i, (x, y) in enumerate(xy):
        for ny in range(-n, n + 1):
            for nx in range(-n, n + 1):
                cx, cy = x + ny * offset + nx * L, y + ny * L
                dx = max(x0 - cx, 0.0, cx - x1)
                dy = max(y0 - cy, 0.0, cy - y1)
                if dx * dx + dy * dy < reach[i] ** 2:
                    out.add((i, round(ny * offset + nx * L, 9), round(ny * L, 9)))
    return out


@pytest.mark.parametrize("box_strain", [0.0, 0.37, -0.5, 0.4999])
@pytest.mark.parametrize("window", [None, (0.0, 10.0, 10.0, 13.0), (-2.0, 12.0, -2.0, 12.0)])
def test_image_translations_match_brute_force(box_strain, window):
    rng = np.random.default_rng(7)
    L = 10.0
    xy = rng.random((60, 2)) * L
    xy[:6] = [[0.1, 5], [9.95, 5], [5, 0.05], [5, 9.9], [0.2, 9.8], [9.9, 0.1]]  # edges, corners
    reach = rng.uniform(0.3, 3.0, len(xy))
    offset = box_strain * L
    idx, shift = render.image_translations(xy, reach, L, offset, window)
    got = {(int(i), round(sx, 9), round(sy, 9)) for i, (sx, sy) in zip(idx, shift)}
    assert len(got) == len(idx)  # no image twice
    assert got == brute_images(xy, reach, L, offset, window or (0.0, L, 0.0, L))


def test_image_translations_by_hand():
    L, offset = 10.0, 3.0
    idx, shift = render.image_translations([[5.0, 5.0]], 1.0, L, offset)
    assert idx.tolist() == [0] and shift.tolist() == [[0.0, 0.0]]
    idx, shift = render.image_translations([[0.3, 5.0]], 1.0, L, offset)
    assert sorted(map(tuple, shift)) == [(0.0, 0.0), (L, 0.0)]
    # near the top: the image below sits at r - (offset, L)
    idx, shift = render.image_translations([[5.0, 9.6]], 1.0, L, offset)
    assert sorted(map(tuple, shift)) == [(-offset, -L), (0.0, 0.0)]
    # the row above, seen in a band over the box: r + (offset, L), wrapped in x
    idx, shift = render.image_translations([[8.0, 1.0]], 0.5, L, offset, (0, L, L, L + 2))
    assert sorted(map(tuple, shift)) == [(offset - L, L)]  # x = 8 + 3 - 10 = 1


# ----------------------------------------------------------------------------------------------
# pixels
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("theta", [0.0, 0.7])
def test_filled_pixels_equal_union_area(theta):
    """A cross beta = 0.5 (area 6.5708 D^2, the union: the two arms overlap in a unit square)
    covers 𝒜 px^2 pixels within 1 %; at D = 1.4 it covers D^2 times that."""
    shape = shapes.cross(4.0, beta=0.5)
    assert shape.area == pytest.approx(2 * (math.pi / 4) + 4 + 2 - 1, abs=1e-9)  # caps + arms - overlap
    for D in (1.0, 1.4):
        img = render.rasterize(frame_of([[6.0, 6.0, theta]], shape, 12.0, D=[D]), PX)
        assert img.shape[:2] == (12 * PX, 12 * PX)
        assert area(img) == pytest.approx(D * D * shape.area, rel=0.01)


def test_staple_region_is_the_union_not_the_hull():
    """The non-convex staple fills 𝒜, not its convex envelope 𝒜_env (2 x larger)."""
    shape = shapes.staple(4.0)
    img = render.rasterize(frame_of([[7.0, 7.0, 0.3]], shape, 14.0), PX)
    assert area(img) == pytest.approx(shape.area, rel=0.01)


def test_particle_straddling_x_edge_is_drawn_on_both_sides():
    shape = shapes.cross(4.0, beta=0.5)
    L = 12.0
    img = render.rasterize(frame_of([[0.5, 6.0, 0.0]], shape, L), PX)
    f = filled(img)
    x = pixel_x(img, L)
    assert f[:, x < 0.2].any() and f[:, x > L - 0.2].any()
    assert not f[:, (x > 3.5) & (x < L - 2.5)].any()  # the long arm reaches 0.5 +- 2.5
    assert area(img) == pytest.approx(shape.area, rel=0.01)  # both pieces add to one particle


def test_particle_straddling_y_edge_reappears_shifted_by_the_offset():
    """Sticking out of the bottom, a particle comes back at the top displaced by +offset."""
    shape = shapes.cross(4.0, beta=0.5)
    L, g = 12.0, 0.25
    img = render.rasterize(frame_of([[4.0, 0.5, math.pi / 2]], shape, L, box_strain=g), PX)
    cov = coverage(img)
    top = cov[: PX // 2]  # rows with y in (L - 0.5, L): the long arm's piece below y = 0
    assert top.sum() > 0 and cov[-PX // 4:].sum() > 0
    x = pixel_x(img, L)
    assert (top.sum(axis=0) * x).sum() / top.sum() == pytest.approx(4.0 + g * L, abs=0.5 / PX)
    assert area(img) == pytest.approx(shape.area, rel=0.01)


@pytest.mark.parametrize("box_strain", [0.4, -0.3])
def test_image_row_above_is_offset_by_gamma_L_mod_L(box_strain):
    """In the band above the box, the particle at x = 8 appears at (8 + gamma L) mod L."""
    shape = shapes.cross(4.0, beta=0.5)
    L, band = 10.0, 3.0
    # theta = pi/2: the long arm spans y = 2.5 +- 2.5, the short one x = 8 +- 1.5
    img = render.rasterize(frame_of([[8.0, 2.5, math.pi / 2]], shape, L, box_strain), PX,
                           band=band)
    cov = coverage(img)
    n_band = int(band * PX)
    in_band, in_box = cov[:n_band], cov[n_band:]  # rows with y in (L, L + band), (0, L)
    x = pixel_x(img, L)
    expected = (8.0 + box_strain * L) % L
    assert (in_band.sum(axis=0) * x).sum() / in_band.sum() == pytest.approx(expected, abs=0.5 / PX)
    cols = x[in_band.sum(axis=0) > 0]
    assert cols.max() - cols.min() == pytest.approx(3.0, abs=2.0 / PX)  # the short arm, not wrapped
    assert (in_box.sum(axis=0) * x).sum() / in_box.sum() == pytest.approx(8.0, abs=0.5 / PX)
    # faded: the fully covered pixels of the band are at the band's opacity
    assert in_band.max() == pytest.approx(render.BAND_ALPHA, abs=2 / 255)
    assert in_box.max() == 1.0


def test_box_and_band_are_clipped_apart():
    """A particle sticking out of the top of the box is not drawn over the band at full
    opacity: the box shows it to y = L, the band shows the (faded) row above."""
    shape = shapes.cross(4.0, beta=0.5)
    L, band = 10.0, 3.0
    img = render.rasterize(frame_of([[5.0, 9.5, math.pi / 2]], shape, L), PX, band=band)
    cov = coverage(img)
    n_band = int(band * PX)
    assert cov[:n_band].max() == pytest.approx(render.BAND_ALPHA, abs=2 / 255)
    assert cov[n_band:].max() == 1.0
    # what the box shows plus what it shows of the image below adds up to one particle
    assert cov[n_band:].sum() / PX**2 == pytest.approx(shape.area, rel=0.01)


def test_orientation_colours_follow_the_symmetry():
    rod = shapes.rod(4.0)
    fr = frame_of([[1, 1, 0.3], [2, 2, 0.3 + math.pi], [3, 3, 0.3 + math.pi / 2]], rod, 10)
    c, period = render.particle_colors(fr, "orientation")
    assert period == pytest.approx(math.pi)
    np.testing.assert_allclose(c[0], c[1], atol=1e-12)
    assert not np.allclose(c[0], c[2])
    cross1 = shapes.cross(4.0, beta=1.0)
    fr = frame_of([[1, 1, 0.3], [2, 2, 0.3 + math.pi / 2], [3, 3, 0.3 + math.pi / 4]], cross1, 10)
    c, period = render.particle_colors(fr, "orientation")
    assert period == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(c[0], c[1], atol=1e-12)
    assert not np.allclose(c[0], c[2])
    a, _ = render.particle_colors(fr, "particle")
    b, _ = render.particle_colors(fr, "particle")
    np.testing.assert_array_equal(a, b)  # fixed: a movie keeps each particle's colour


# ----------------------------------------------------------------------------------------------
# the command, on a real tiny run
# ----------------------------------------------------------------------------------------------



def test_read_run_frames(run_file):
    run = render.read_run(run_file)
    assert len(run) == 5
    np.testing.assert_allclose(run.strain, [0, 0.05, 0.1, 0.15, 0.2], atol=1e-12)
    assert run.index() == 4 and run.index(frame=-2) == 3 and run.index(strain=0.11) == 2
    fr = run.frame(2)
    assert fr.offset == pytest.approx(0.1 * run.L)
    with pytest.raises(ValueError, match="--frame"):
        run.index(frame=5)


def test_render_command_png_and_gif(run_file, tmp_path):
    out, gif = tmp_path / "snap.png", tmp_path / "movie.gif"
    res = CliRunner().invoke(plot_cli.render, [run_file, "--strain", "0.1", "-o", str(out),
                                                     "--color", "orientation", "--movie", str(gif)])
    assert res.exit_code == 0, res.output
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1024
    data = gif.read_bytes()
    assert data[:4] == b"GIF8" and len(data) > 1024
    from PIL import Image
    assert Image.open(gif).n_frames == 5


def test_render_command_errors(run_file, tmp_path, monkeypatch):
    r = CliRunner()
    res = r.invoke(plot_cli.render, [run_file, "--frame", "9", "-o", str(tmp_path / "a.png")])
    assert res.exit_code == 2 and "--frame" in res.output
    res = r.invoke(plot_cli.render, [run_file, "--frame", "1", "--strain", "0.1"])
    assert res.exit_code == 2
    # a strain beyond the snapshots (0 ... 0.2, every 0.05) by more than half their spacing
    res = r.invoke(plot_cli.render, [run_file, "--strain", "9", "-o", str(tmp_path / "b.png")])
    assert res.exit_code == 2 and "--strain = 9" in res.output and "0.2]" in res.output
    assert not (tmp_path / "b.png").exists()
    res = r.invoke(plot_cli.render, [run_file, "--strain", "0.22", "-o", str(tmp_path / "c.png")])
    assert res.exit_code == 0, res.output
    monkeypatch.setattr(render.shutil, "which", lambda name: None)
    res = r.invoke(plot_cli.render, [run_file, "--movie", str(tmp_path / "m.mp4")])
    assert res.exit_code == 2 and "ffmpeg" in res.output
    assert not (tmp_path / "m.mp4").exists()


def test_render_without_matplotlib_exits_2(run_file, tmp_path, monkeypatch):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    res = CliRunner().invoke(plot_cli.render, [run_file, "-o", str(tmp_path / "a.png")])
    assert res.exit_code == 2
    assert res.output.strip() == f"error: {INSTALL_HINT}"
