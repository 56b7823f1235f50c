"""`sheargear export`: a run's snapshots as a GSD or extended XYZ trajectory."""

import os

import click

from .common import fail


@click.command("export", short_help="Snapshots as GSD or extended XYZ (OVITO, freud).")
@click.argument("run_file", metavar="RUN.h5", type=click.Path(dir_okay=False))
@click.option("-o", "--output", default=None,
              help="Trajectory to write (.gsd or .xyz); default RUN.gsd.")
@click.option("--format", "fmt", type=click.Choice(["gsd", "xyz"]), default=None,
              help="gsd (OVITO, freud, HOOMD; needs the gsd package) or xyz (extended XYZ, "
                   "one spherocylinder per arm); default from the suffix of -o.")
@click.option("--frames", default=None, metavar="SPEC",
              help="Snapshots to write: all (default), a slice start:stop[:step], or indices "
                   "such as 0,5,-1.")
def export(run_file, output, fmt, frames):
    """Write RUN.h5's snapshots as a trajectory for OVITO, freud, HOOMD-blue or MDAnalysis.

    GSD: the Lees-Edwards offset as the box tilt xy (the box strain), theta as a z rotation,
    each size species a type whose shape is the particle's outline polygon. Extended XYZ: one
    spherocylinder per arm (OVITO: Particles shape Spherocylinder).

    \b
    Example:
      sheargear export demo.h5 -o demo.gsd
      sheargear export demo.h5 -o demo.xyz --frames -10:
    """
    from sheargear.runs.export import MissingGsd
    from sheargear.runs.export import export as write
    from sheargear.runs.output import NotARun
    if output is None:
        output = os.path.splitext(run_file)[0] + (".xyz" if fmt == "xyz" else ".gsd")
    try:
        n = write(run_file, output, fmt, frames)
    except (NotARun, MissingGsd, ValueError) as e:
        fail(str(e))
    except OSError as e:
        fail(f"-o = {output!r}: cannot be written ({e.strerror or e})")
    click.echo(f"wrote {output} ({n} frames)")
