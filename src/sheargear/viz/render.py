"""configuration pictures and movies: true particle outlines in the Lees-Edwards box.

A particle of width D_i is its shape scaled by D_i: the union of the arms D_i /shape/arms,
each the set of points within D_i/2 of its spine, rotated by theta_i and moved to (x_i, y_i).
The union is built once per shape in the body frame with shapely (`body_path`) and placed
per particle with one affine map, so every drawn particle is that union, filled.

The picture shows the box [0, L)^2 and, faded above it, a band of the image row above, which
Lees-Edwards boundaries displace by the offset delta = gamma L mod L in x (box.py): a
particle at r has images at r + n_y (delta, L) + n_x (L, 0). Everything whose bounding disk
reaches the box (or the band) is drawn at each such image and clipped to it, so a particle
straddling an edge appears on both sides.

    >>> run = read_run("demo.h5")
    >>> fig = snapshot_figure(run.frame(-1), color="orientation")
    >>> fig = snapshot_figure(run.frame(-1, "pressure"), color="pressure")   # coloring.py
    >>> save_movie(run, "demo.gif")

Geometry (`body_path`, `place`, `image_translations`) needs numpy and shapely only;
drawing imports matplotlib lazily (plotting.require_matplotlib).
"""

import os
import shutil
from dataclasses import dataclass

import numpy as np

from .canvas import require_matplotlib
from .coloring import (
    COLORS,
    QUANTITIES,
    Scale,
    particle_colors,
    particle_quantity,
    scale_of,
)

__all__ = [
    "COLORS", "Run", "Frame", "read_run", "body_path", "place", "image_translations",
    "particle_colors", "draw_particles", "snapshot_figure", "rasterize",
    "save_movie", "wrapped_offset",
]

# Vertices per quarter circle of the drawn outlines: the chords lose a relative area of about
# theta^2/6 = 4e-4 of each cap (theta = pi/32), invisible at any sensible resolution.
OUTLINE_SEGS = 16
# Shapes with C = dI/I below this are 4-fold (as analysis.FOURFOLD_C): orientation mod pi/2.
FOURFOLD_C = 1e-9
# An offset within this fraction of L of 0 or L is drawn and labelled 0: the kernels' box
# strain at a whole strain is step x (gamma_dot tick), a few ulps off the integer.
OFFSET_ROUNDOFF = 1e-9
# Opacity of the image row above the box.
BAND_ALPHA = 0.35


# ----------------------------------------------------------------------------------------------
# runs and frames
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Frame:
    """One snapshot, with what is needed to draw it.

    pos: (N, 3) [D, D, rad] x, y in [0, L), theta; D: (N,) [D] widths; arms: (A, 4) [D]
    spine end points in the body frame at width 1; L [D] box side; box_strain: gamma mod 1 in
    [-1/2, 1/2); strain: total strain gamma; C: dI/I of the shape; title: a one-line caption;
    values: (N,) the per-particle quantity named by `quantity` (coloring.QUANTITIES) or None;
    gamma_dot [1/t0] of the run.
    """

    pos: np.ndarray
    D: np.ndarray
    arms: np.ndarray
    L: float
    box_strain: float
    strain: float
    C: float
    title: str = ""
    values: np.ndarray | None = None
    quantity: str = ""
    gamma_dot: float = 1.0

    @property
    def offset(self):
        """[D] Lees-Edwards offset of the image row above, box_strain L, in [-L/2, L/2)."""
        return self.box_strain * self.L

    @property
    def fourfold(self):
        return self.C < FOURFOLD_C

    @property
    def reach(self):
        """(N,) [D] bounding radius of each particle about its centre of mass."""
        r = np.sqrt((self.arms.reshape(-1, 2) ** 2).sum(axis=1)).max()
        return self.D * (r + 0.5)


def box_strain_of(strain):
    """Box strain gamma mod 1 in [-1/2, 1/2) of total strain(s), as box.box_strain."""
    s = np.asarray(strain, dtype=np.float64)
    return s - np.floor(s + 0.5)


@dataclass(frozen=True)
class Run:
    """The snapshots of a run file: pos (M, N, 3), strain (M,), box_strain (M,) (the kernels'
    Lees-Edwards box strain of each), the per-run tables, and source, the reader.RunFile
    that the per-particle quantities are read from."""

    path: str
    config: dict
    pos: np.ndarray
    strain: np.ndarray
    D: np.ndarray
    arms: np.ndarray
    L: float
    C: float
    box_strain: np.ndarray = None
    source: object = None

    def __len__(self):
        return len(self.strain)

    def index(self, frame=None, strain=None):
        """Snapshot index: `frame` (Python indexing, default the last) or the nearest to
        `strain` (within half a snapshot spacing of their span). Raises ValueError naming the
        option when out of range."""
        M = len(self)
        if M == 0:
            raise ValueError(f"RUN = {self.path!r}: holds no snapshots (set snapshot_interval)")
        if frame is not None and strain is not None:
            raise ValueError("--frame and --strain: give one of them, not both")
        if strain is not None:
            # the nearest snapshot, within half the snapshots' spacing of their span
            lo, hi = float(self.strain[0]), float(self.strain[-1])
            half = 0.5 * (hi - lo) / (M - 1) if M > 1 else 0.0
            if not lo - half <= strain <= hi + half:
                raise ValueError(f"--strain = {strain!r}: must be within the snapshots' "
                                 f"strains [{lo:.6g}, {hi:.6g}] ({M} snapshots)")
            return int(np.argmin(np.abs(self.strain - strain)))
        k = -1 if frame is None else int(frame)
        if not -M <= k < M:
            raise ValueError(f"--frame = {k}: must be in [{-M}, {M - 1}] ({M} snapshots)")
        return k % M

    def frame(self, k, color="particle"):
        """Snapshot k as a Frame, with the per-particle values of `color` when it is one of
        coloring.QUANTITIES (ValueError naming the snapshot_fields to set if the file lacks
        them)."""
        from sheargear.analysis.summary import shape_label
        cfg = self.config
        label = shape_label(cfg["shape"], cfg["mixture"])
        s = float(self.strain[k])
        title = (f"{label}, N = {cfg['N']}, $\\phi$ = {cfg['phi']:g}, "
                 f"$\\dot\\gamma$ = {cfg['gamma_dot']:g}, $\\gamma$ = {s:.4g}")
        box = float(box_strain_of(s) if self.box_strain is None else self.box_strain[k])
        values = (particle_quantity(self.source, k % len(self), color)
                  if color in QUANTITIES else None)
        return Frame(self.pos[k], self.D, self.arms, self.L, box, s, self.C, title, values,
                     color if values is not None else "", float(cfg["gamma_dot"]))


def read_run(path):
    """The snapshots and tables of a run file (output.py layout) as a Run, read through
    sheargear.open (reader.RunFile)."""
    from sheargear.runs import reader
    source = reader.open(path)   # NotARun (a ValueError) for a file that is not a run
    sn = source.snapshots
    cfg = source.config
    return Run(source.path, cfg.to_dict(), np.asarray(sn.pos),
               np.asarray(sn.strain, dtype=np.float64), np.asarray(source.D, dtype=np.float64),
               np.asarray(source.arms, dtype=np.float64), source.L,
               float(cfg.shape_obj().C), np.asarray(sn.box_strain, dtype=np.float64), source)


# ----------------------------------------------------------------------------------------------
# geometry
# ----------------------------------------------------------------------------------------------

def body_union(arms, quad_segs=OUTLINE_SEGS):
    """shapely (Multi)Polygon of the union of the arms, width 1, in the body frame.

    As mass.union, at a drawing resolution rather than the mass properties' one.
    """
    from sheargear.model.mass import union
    return union(np.asarray(arms, dtype=np.float64).reshape(-1, 4), quad_segs)


def body_path(arms, quad_segs=OUTLINE_SEGS):
    """The outline of the arms' union as path data: vertices (n, 2) [D], codes (n,) uint8.

    Matplotlib Path codes (1 MOVETO, 2 LINETO, 79 CLOSEPOLY); exteriors counter-clockwise and
    holes clockwise, so a non-zero fill leaves holes empty.
    """
    import shapely
    from shapely.geometry.polygon import orient
    geom = body_union(arms, quad_segs)
    polys = list(geom.geoms) if geom.geom_type == "MultiPolygon" else [geom]
    verts, codes = [], []
    for poly in polys:
        poly = orient(poly, sign=1.0)
        for ring in [poly.exterior, *poly.interiors]:
            xy = shapely.get_coordinates(ring)  # closed: the last vertex repeats the first
            c = np.full(len(xy), 2, dtype=np.uint8)
            c[0], c[-1] = 1, 79
            verts.append(xy)
            codes.append(c)
    return np.concatenate(verts), np.concatenate(codes)


def place(vertices, pos, D):
    """Body-frame vertices (n, 2) of a width-1 particle placed as particles (N, 3) of widths
    D (N,): D_i R(theta_i) v + r_i. Returns (N, n, 2) [D]."""
    pos = np.asarray(pos, dtype=np.float64).reshape(-1, 3)
    c, s = np.cos(pos[:, 2]), np.sin(pos[:, 2])
    v = np.asarray(vertices, dtype=np.float64)
    x = c[:, None] * v[None, :, 0] - s[:, None] * v[None, :, 1]
    y = s[:, None] * v[None, :, 0] + c[:, None] * v[None, :, 1]
    D = np.asarray(D, dtype=np.float64).reshape(-1, 1)
    return np.stack([D * x + pos[:, 0:1], D * y + pos[:, 1:2]], axis=-1)


def image_translations(xy, reach, L, offset, window=None):
    """Lees-Edwards images of disks that reach a rectangle.

    The images of a point r are r + n_y (offset, L) + n_x (L, 0) for integers n_x, n_y: the
    box above is displaced by +offset in x (box.minimum_image).

    Args:
        xy: (N, 2) [D] centres in the box [0, L)^2.
        reach: scalar or (N,) [D] radius of a disk holding each particle.
        L: [D] box side. offset: [D] box strain times L.
        window: (x0, x1, y0, y1) [D], default the box (0, L, 0, L).
    Returns:
        idx (K,) int, shift (K, 2) [D]: image k is particle idx[k] translated by shift[k];
        every image whose disk overlaps the window, once, n_y then n_x ascending.
    """
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    N = len(xy)
    reach = np.broadcast_to(np.asarray(reach, dtype=np.float64), (N,))
    x0, x1, y0, y1 = (0.0, L, 0.0, L) if window is None else map(float, window)
    R = float(reach.max()) if N else 0.0
    idx, shift = [], []
    for ny in range(int(np.floor((y0 - R - L) / L)), int(np.ceil((y1 + R) / L)) + 1):
        sx = ny * offset
        xmin, xmax = xy[:, 0].min() + sx, xy[:, 0].max() + sx
        for nx in range(int(np.floor((x0 - R - xmax) / L)), int(np.ceil((x1 + R - xmin) / L)) + 1):
            cx = xy[:, 0] + sx + nx * L
            cy = xy[:, 1] + ny * L
            dx = np.maximum(np.maximum(x0 - cx, cx - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - cy, cy - y1), 0.0)
            hit = np.nonzero(dx * dx + dy * dy < reach * reach)[0]
            idx.append(hit)
            shift.append(np.tile([sx + nx * L, ny * L], (len(hit), 1)))
    if not idx:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 2))
    return np.concatenate(idx).astype(np.int64), np.concatenate(shift).reshape(-1, 2)


# ----------------------------------------------------------------------------------------------
# drawing
# ----------------------------------------------------------------------------------------------

def _clip_to(artist, ax, window):
    """Clip an artist already added to ax to the data rectangle (x0, x1, y0, y1).

    After adding: add_patch/add_collection replace a clip box given before with the axes'.
    """
    from matplotlib.transforms import Bbox, TransformedBbox
    x0, x1, y0, y1 = window
    artist.set_clip_box(TransformedBbox(Bbox([[x0, y0], [x1, y1]]), ax.transData))
    artist.set_clip_on(True)


def _collection(ax, verts, codes, face, alpha, edges):
    from matplotlib.collections import PathCollection
    from matplotlib.path import Path
    face = face.copy()
    face[:, 3] *= alpha
    return PathCollection([Path(v, codes) for v in verts], facecolors=face,
                          edgecolors=(0.1, 0.1, 0.1, 0.8 * alpha) if edges else "none",
                          linewidths=0.3 if edges else 0.0, transform=ax.transData)


def draw_particles(ax, frame, color="particle", band=0.0, edges=True, scale=None):
    """Draw the frame's particles in the box and, faded, a band of the image row above.

    Args:
        ax: matplotlib Axes in data units [D].
        band: [D] height of the image row shown above the box (0: none).
        edges: thin dark outlines (the fill alone is the particle region).
        scale: the coloring.Scale of a quantity (default: the frame's own range).
    Returns what the colour bar shows (coloring.particle_colors): the period (rad) for
    "orientation", a coloring.Scale for a quantity, else None.
    """
    colors, period = particle_colors(frame, color, scale)
    L = frame.L
    verts, codes = body_path(frame.arms)
    placed = place(verts, frame.pos, frame.D)
    layers = [((0.0, L, 0.0, L), 1.0)]
    if band > 0:
        layers.append(((0.0, L, L, L + band), BAND_ALPHA))
    for window, alpha in layers:
        idx, shift = image_translations(frame.pos[:, :2], frame.reach, L, frame.offset, window)
        coll = _collection(ax, placed[idx] + shift[:, None, :], codes, colors[idx], alpha, edges)
        ax.add_collection(coll, autolim=False)
        _clip_to(coll, ax, window)
    ax.set_xlim(0.0, L)
    ax.set_ylim(0.0, L + band)
    ax.set_aspect("equal")
    return period


def wrapped_offset(offset, L):
    """[D] the Lees-Edwards offset gamma L mod L in [0, L), 0 where it is within
    OFFSET_ROUNDOFF L of 0 or L (a whole strain, up to the round-off of the kernels' box
    strain, whose tiny negative values would otherwise wrap to L)."""
    d = float(np.mod(offset, L))
    return 0.0 if min(d, L - d) <= OFFSET_ROUNDOFF * L else d


def offset_label(offset, L):
    """The text of the offset's label: 'offset gamma L mod L = ... D'."""
    return (f"offset $\\gamma\\mathcal{{L}}$ mod $\\mathcal{{L}}$ = "
            f"{wrapped_offset(offset, L):.3g} $D$")


def _draw_box(ax, frame, band):
    """The box, and the image box above displaced by the Lees-Edwards offset."""
    from matplotlib.patches import Rectangle
    L, d = frame.L, wrapped_offset(frame.offset, frame.L)
    ax.add_patch(Rectangle((0, 0), L, L, fill=False, lw=1.0, ec="k", zorder=5))
    if band <= 0:
        return
    for x in (d - L, d):  # the image box [d, d + L) (and the one left of it) in the band
        r = ax.add_patch(Rectangle((x, L), L, band + L, fill=False, lw=0.9, ec="k", ls="--",
                                   zorder=5))
        _clip_to(r, ax, (0.0, L, L, L + band))
    y = L + 0.5 * band
    ax.annotate("", xy=(d, y), xytext=(0, y), zorder=6,
                arrowprops=dict(arrowstyle="->", lw=1.0, color="k", shrinkA=0, shrinkB=0))
    ax.text(0.01 * L, y + 0.05 * band, offset_label(frame.offset, L),
            ha="left", va="bottom", fontsize=7, zorder=6,
            bbox=dict(fc="white", ec="none", alpha=0.7, pad=1))


def default_band(frame):
    """[D] height of the image row drawn above the box: a fifth of L, at least a particle."""
    return float(min(frame.L, max(0.2 * frame.L, 2.0 * frame.reach.max())))


def snapshot_figure(frame, color="particle", band=None, size=6.0):
    """A Figure of one frame: particles, box, the offset image row above, a caption, and a
    colour bar for every color but "particle" (a quantity's frame from Run.frame(k, color))."""
    require_matplotlib()
    from matplotlib.figure import Figure
    band = default_band(frame) if band is None else float(band)
    fig = Figure(figsize=(size, size * (frame.L + band) / frame.L + 0.6), layout="constrained")
    ax = fig.add_subplot()
    _fill_snapshot(fig, ax, frame, color, band, colorbar=True)
    return fig


def _fill_snapshot(fig, ax, frame, color, band, colorbar, scale=None):
    period = draw_particles(ax, frame, color, band, scale=scale)
    _draw_box(ax, frame, band)
    ax.set_xlabel("$x$ [$D$]")
    ax.set_ylabel("$y$ [$D$]")
    ax.set_title(frame.title, fontsize=8)
    if isinstance(period, Scale) and colorbar:
        import matplotlib as mpl
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import Normalize
        sm = ScalarMappable(Normalize(period.vmin, period.vmax), mpl.colormaps[period.cmap])
        fig.colorbar(sm, ax=ax, shrink=0.6, pad=0.01).set_label(period.label)
    elif period is not None and colorbar:
        import matplotlib as mpl
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import Normalize
        sm = ScalarMappable(Normalize(0, period), mpl.colormaps["twilight_shifted"])
        cb = fig.colorbar(sm, ax=ax, shrink=0.6, pad=0.01)
        ticks = [0, period / 2, period]
        names = ["0", "$\\pi/4$", "$\\pi/2$"] if period < 2 else ["0", "$\\pi/2$", "$\\pi$"]
        cb.set_ticks(ticks, labels=names)
        cb.set_label("$\\theta$ mod $\\pi/2$" if period < 2 else "$\\theta$ mod $\\pi$")


def rasterize(frame, px_per_D, color="particle", band=0.0):
    """The particles alone (no box, no text) on a transparent background, as drawn.

    Returns (H, W, 4) uint8 with W = round(L px_per_D), H = round((L + band) px_per_D);
    pixel (row, col) covers x = (col + [0, 1]) L / W, y = L + band - (row + [0, 1]) (L + band)
    / H. The alpha channel is the antialiased coverage (times 0.35 in the band): its sum
    over pixels is the drawn area in pixels. (Agg's non-antialiased fill is no measure: it
    dilates the region by about half a pixel.)
    """
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    W = int(round(frame.L * px_per_D))
    H = int(round((frame.L + band) * px_per_D))
    dpi = 100.0
    fig = Figure(figsize=(W / dpi, H / dpi), dpi=dpi, facecolor="none")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_axis_off()
    draw_particles(ax, frame, color, band, edges=False)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba()).copy()


def save_movie(run, path, color="particle", fps=10, every=1, dpi=120, band=None, size=6.0):
    """Every `every`-th snapshot of the run as a movie: .gif (Pillow) or .mp4 (ffmpeg)."""
    require_matplotlib()
    from matplotlib import animation
    from matplotlib.figure import Figure
    ext = os.path.splitext(path)[1].lower()
    if ext == ".gif":
        writer = animation.PillowWriter(fps=fps)
    elif ext == ".mp4":
        if shutil.which("ffmpeg") is None:
            raise ValueError(f"--movie = {path!r}: mp4 needs ffmpeg on PATH (not found); "
                             "write a .gif instead")
        writer = animation.FFMpegWriter(fps=fps)
    else:
        raise ValueError(f"--movie = {path!r}: must end in .gif or .mp4")
    if len(run) == 0:
        raise ValueError(f"RUN = {run.path!r}: holds no snapshots (set snapshot_interval)")
    frames = [run.frame(k, color) for k in range(0, len(run), max(1, int(every)))]
    first = frames[0]
    # one colour scale over every frame: the colour bar drawn once holds for all of them
    scale = (scale_of(color, np.concatenate([fr.values for fr in frames]), first.gamma_dot)
             if color in QUANTITIES else None)
    band = default_band(first) if band is None else float(band)
    fig = Figure(figsize=(size, size * (first.L + band) / first.L + 0.6), layout="constrained")
    ax = fig.add_subplot()
    with writer.saving(fig, path, dpi):
        for n, fr in enumerate(frames):
            if n:
                ax.clear()  # the colour bar axes stay: it does not change between frames
            _fill_snapshot(fig, ax, fr, color, band, colorbar=(n == 0), scale=scale)
            writer.grab_frame()
    return len(frames)


# ----------------------------------------------------------------------------------------------
# command line
# ----------------------------------------------------------------------------------------------
