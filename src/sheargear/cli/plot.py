"""`sheargear plot` and `sheargear render`: figures and pictures (matplotlib, imported when a
command runs)."""

import os

import click

from sheargear.viz.figures import FIGURES

from .common import fail


@click.command("plot", short_help="One of the paper's figures from summaries or runs.")
@click.argument("sources", metavar="[SUMMARY.csv... | SWEEP_DIR... | RUN.h5...]", nargs=-1,
                type=click.Path(exists=True))
@click.option("-f", "--figure", "figure", required=True, type=click.Choice(list(FIGURES)),
              help="Which figure (paper figure in parentheses): " + "; ".join(
                  f"{k} ({v.paper})" for k, v in FIGURES.items()))
@click.option("-o", "--output", default=None,
              help="Image file; .png, .pdf or .svg. Default: FIGURE.png.")
@click.option("--dpi", type=int, default=200, show_default=True, help="Raster resolution.")
def plot(sources, figure, output, dpi):
    """Draw one of the paper's figures from summary CSVs, sweep directories or run files.

    Summary figures (rheology, flow, jamming, friction, rotation, order, rotation-order,
    director) take SUMMARY.csv files or sweep directories (their summary.csv), every strain
    rate drawn; run figures (timeseries, contacts, correlations) take RUN.h5 files; isolated
    takes nothing.

    \b
    Example:
      sheargear plot sweep/*.summary.csv --figure rheology -o fig4.pdf
      sheargear plot sweep_1e-4/ sweep_1e-5/ --figure flow -o flow.png
      sheargear plot cross_0.74.h5 --figure contacts -o fig14.png
      sheargear plot --figure isolated -o fig3.png
    """
    from sheargear.viz.canvas import (
        SUFFIXES,
        MissingMatplotlib,
        require_matplotlib,
        save_figure,
    )
    from sheargear.viz.figures import make_figure
    try:
        require_matplotlib()
    except MissingMatplotlib as e:
        fail(str(e))
    output = output or f"{figure}.png"
    if os.path.splitext(output)[1].lower() not in SUFFIXES:
        fail(f"-o = {output!r}: the suffix must be one of {', '.join(SUFFIXES)}")
    notes = []
    try:
        fig = make_figure(figure, sources, notes)
        save_figure(fig, output, dpi)
    except (OSError, KeyError) as e:
        fail(f"cannot read the input ({type(e).__name__}: {e})")
    except ValueError as e:
        fail(str(e))
    for n in notes:
        click.echo(f"note: {n}", err=True)
    click.echo(f"wrote {output}")


@click.command("render", short_help="Particle outlines of a snapshot, or a movie.")
@click.argument("run_file", metavar="RUN.h5", type=click.Path(exists=True, dir_okay=False))
@click.option("--frame", type=int, default=None,
              help="Snapshot index (Python indexing; default the last).")
@click.option("--strain", type=float, default=None, help="The snapshot nearest this strain.")
@click.option("-o", "--output", default=None,
              help="Picture (.png, .pdf, .svg); default RUN.png unless only --movie is given.")
@click.option("--color", type=click.Choice(["particle", "orientation", "pressure", "Z",
                                           "theta_dot"]), default="particle",
              show_default=True,
              help="Random fixed colour per particle, theta (cyclic), or per particle the "
                   "virial pressure (needs snapshot_fields contacts), the contact number or "
                   "theta_dot/gamma_dot (need snapshot_fields forces).")
@click.option("--movie", default=None, help="Also write every snapshot as a movie (.gif, .mp4).")
@click.option("--fps", type=int, default=10, show_default=True, help="Movie frames per second.")
@click.option("--every", type=int, default=1, show_default=True,
              help="Movie: use every n-th snapshot.")
@click.option("--dpi", type=int, default=150, show_default=True)
def render(run_file, frame, strain, output, color, movie, fps, every, dpi):
    """Draw RUN.h5's particles (true outlines) in the Lees-Edwards box, or a movie of them.

    The image row above the box is drawn faded, displaced by the offset gamma L mod L.

    \b
    Example:
      sheargear render demo.h5 --strain 5 -o snap.png --color orientation
      sheargear render demo.h5 --movie demo.gif --every 2
      sheargear render forces.h5 --color pressure -o pressure.png
    """
    from sheargear.viz.canvas import MissingMatplotlib, require_matplotlib, save_figure
    from sheargear.viz.render import read_run, save_movie, snapshot_figure
    try:
        require_matplotlib()
    except MissingMatplotlib as e:
        fail(str(e))
    if output is None and movie is None:
        output = os.path.splitext(run_file)[0] + ".png"
    try:
        run = read_run(run_file)
        if output is not None:
            k = run.index(frame=frame, strain=strain)
            fig = snapshot_figure(run.frame(k, color), color)
            save_figure(fig, output, dpi)
            click.echo(f"wrote {output} (snapshot {k}, strain {run.strain[k]:.6g})")
        if movie is not None:
            n = save_movie(run, movie, color, fps=fps, every=every, dpi=min(dpi, 120))
            click.echo(f"wrote {movie} ({n} frames)")
    except (OSError, KeyError) as e:
        fail(f"RUN = {run_file!r}: not a readable sheargear run file ({e})")
    except ValueError as e:
        fail(str(e))
