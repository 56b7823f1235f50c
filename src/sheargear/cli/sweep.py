"""`sheargear sweep`: every point of a parameter grid."""

import sys

import click


@click.command("sweep", short_help="Run (or resume) every point of a sweep file.",
               context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("sweep_file", type=click.Path(dir_okay=False))
@click.option("--dry-run", "dry", is_flag=True,
              help="Print the points and a cost estimate; run nothing.")
@click.option("--force", is_flag=True,
              help="Rerun the points whose config changed instead of refusing.")
@click.option("--scheduler", metavar="ADDRESS", default=None,
              help="Send the points to this Dask scheduler (e.g. tcp://host:8786).")
@click.option("--scheduler-file", type=click.Path(dir_okay=False), default=None,
              help="Send the points to the Dask scheduler of this scheduler file.")
@click.option("--workers", type=int, default=None, help="Local worker processes.")
@click.option("--threads-per-worker", type=int, default=None, help="Numba threads per point.")
@click.option("--retries", type=int, default=None, help="Extra attempts of a failed point.")
@click.option("-o", "--output-dir", default=None, help="Directory of the sweep's files.")
@click.option("--calibration-steps", type=int, default=300, show_default=True,
              help="Steps timed by --dry-run for its estimate (0: none).")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar and no report.")
@click.option("--log-every", default=None, metavar="DURATION",
              help="A progress line this often (e.g. 30s, 5min, 1h; 'never'; default 10min) "
                   "in sweep.log, each running point's besides one at its checkpoints, and "
                   "the sweep's on stderr when it is not a terminal.")
def sweep(sweep_file, dry, force, scheduler, scheduler_file, workers,
                  threads_per_worker, retries, output_dir, calibration_steps, quiet, log_every):
    """Run every point of SWEEP_FILE (a base run config and axes), resuming a previous run.

    \b
    Example:
      sheargear sweep sweep.yaml --dry-run
      sheargear sweep sweep.yaml --workers 2 --threads-per-worker 2
      sheargear sweep sweep.yaml --scheduler tcp://192.168.1.5:8786

    Exit codes: 0 every point done, 1 some point failed, 2 a bad sweep file, a point that is
    not a valid run config (each one named; nothing is run) or a refused change, 130 stopped
    by Ctrl-C, 143 stopped by SIGTERM (rerun to continue).
    """
    from sheargear.config import ConfigError
    from sheargear.sweep import InvalidPoints, dry_run, load_sweep, run_sweep

    from .run import wall_seconds
    if scheduler and scheduler_file:
        click.echo("error: --scheduler and --scheduler-file: give one of them", err=True)
        sys.exit(2)
    every = None if log_every is None else wall_seconds("--log-every", log_every)
    try:
        sw = load_sweep(sweep_file, output_dir=output_dir, workers=workers,
                        threads_per_worker=threads_per_worker, retries=retries)
        if dry:
            code = dry_run(sw, force=force, calibration_steps=calibration_steps,
                           scheduler=scheduler, scheduler_file=scheduler_file)
        else:
            code = run_sweep(sw, scheduler=scheduler, scheduler_file=scheduler_file,
                             force=force, quiet=quiet, log_every=every)
    except InvalidPoints as e:   # every invalid point named, one line each
        for line in e.lines():
            click.echo(f"error: {line}", err=True)
        sys.exit(2)
    except ConfigError as e:
        click.echo(f"error: {e}", err=True)
        sys.exit(2)
    sys.exit(code)
