"""`sheargear analyze` and `sheargear jamming`: what comes after the runs."""

import click

from .common import fail


@click.command(short_help="Correlations and contact maps of a run's snapshots.")
@click.argument("run_file", metavar="RUN.h5", type=click.Path(dir_okay=False))
@click.option("--transient", type=float, default=None,
              help="Discard snapshots below this strain (default: the run's transient).")
@click.option("--bins", type=int, default=120, show_default=True, help="Contact-map bins per axis.")
@click.option("--dr", type=float, default=0.05, show_default=True, help="g(r) bin width [D].")
def analyze(run_file, transient, bins, dr):
    """Pair and orientational correlations and contact maps of RUN.h5's snapshots.

    Writes the /analysis group into RUN.h5 and adds its scalar features (columns analysis_*)
    to the run's summary CSV.

    \b
    Example:
      sheargear analyze demo.h5
    """
    import os

    from sheargear.config import ConfigError
    from sheargear.runs.analyze import analyze_run
    from sheargear.runs.output import NotARun
    if not os.path.exists(run_file):
        fail(f"RUN = {run_file!r}: no such file")
    try:
        res = analyze_run(run_file, transient=transient, bins=bins, dr=dr)
    except (ConfigError, NotARun) as e:
        fail(str(e))
    click.echo(f"analysed {run_file}: director m = {res['m_director']}, "
               f"theta_ref = {res['theta_ref']:.4g} rad; wrote /analysis")


@click.command(short_help="phi_1, phi_2, phi_J per shape from summaries.")
@click.argument("summaries", metavar="SUMMARY.csv|SWEEP_DIR...", nargs=-1, required=True,
                type=click.Path(exists=True))
@click.option("-o", "--output", default=None,
              help="Also write the table as a CSV here (default: print it only).")
@click.option("--k", "k", type=float, default=2.0, show_default=True,
              help="p/gamma_dot of two rates agree if within k combined standard errors.")
def jamming(summaries, output, k):
    """phi_J per shape from run summaries, as the paper estimates it (Section 5.1).

    phi_1: the largest phi at which p/gamma_dot agrees within errors for the two smallest rates;
    phi_2: where Z crosses Z_iso = 6 (interpolated); phi_J = (phi_1 + phi_2)/2.

    \b
    Example:
      sheargear jamming sweep/summary.csv                # print the table
      sheargear jamming sweep_a/ sweep_b/ -o jamming.csv # sweep directories; write a CSV
    """
    from sheargear.analysis.jamming import (
        estimate_jamming,
        format_jamming_table,
        load_rows,
        write_jamming_csv,
    )
    from sheargear.sweep.files import summary_sources
    try:
        rows = [r for path in summary_sources(summaries) for r in load_rows(path)]
        est = estimate_jamming(rows, k=k)
    except ValueError as e:
        fail(str(e))
    click.echo(format_jamming_table(est))
    if output is not None:
        write_jamming_csv(est, output)
        click.echo(f"wrote {output}")
