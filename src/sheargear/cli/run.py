"""`sheargear run` and `sheargear validate`."""

import signal
import sys

import click

from .common import DEMO, common_overrides, fail, load, output_options, override_options


@click.command(short_help="Run a config (default: the demo) into an HDF5 file.")
@click.argument("config", required=False, type=click.Path(dir_okay=False))
@override_options
@output_options
@click.option("--resume", is_flag=True,
              help="Continue the interrupted run found at the output (not with --force).")
@click.option("--force", is_flag=True,
              help="Overwrite a sheargear output that exists (not with --resume).")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar, no summary table.")
def run(config, phi, gamma_dot, seed, output, threads, sets, resume, force, quiet):
    """Run the strain ramp of CONFIG (default: the embedded demo) to HDF5 and a summary CSV.

    \b
    Example:
      sheargear run configs/cross_beta0.5.yaml --phi 0.74 -o cross_0.74.h5
      sheargear run run.yaml --resume
    """
    if resume and force:   # before anything is read: --force would discard the checkpoint
        fail("--force = given with --resume: use one of them (--resume continues the run at "
              "the output from its checkpoint; --force discards the output and starts over)")
    from sheargear.config import ConfigError
    from sheargear.runs.driver import RunError
    from sheargear.runs.driver import run as run_config
    cfg = load(config, common_overrides(sets, phi=phi, gamma_dot=gamma_dot, seed=seed,
                                        output=output, threads=threads))
    if config is None and not quiet:
        click.echo(f"no config given: running the embedded demo ({DEMO}) to {cfg.output}",
                   err=True)
    try:
        result = run_config(cfg, resume=resume, force=force, quiet=quiet, exit_at_start=True)
    except ConfigError as e:
        fail(str(e))
    except RunError as e:
        fail(str(e), code=1)
    if result.signal == signal.SIGINT:   # also one that came after the last step
        sys.exit(130)


@click.command(short_help="Check a config; print its resolved keys and costs.")
@click.argument("config", type=click.Path(dir_okay=False))
@override_options
def validate(config, phi, gamma_dot, seed, sets):
    """Check CONFIG without running it: print every key's resolved value and what follows.

    \b
    Example:
      sheargear validate configs/rods_alpha4.yaml --set N=2048
    """
    from sheargear.config.reference import resolved_rows
    cfg, raw = load(config, common_overrides(sets, phi=phi, gamma_dot=gamma_dot, seed=seed),
                    with_raw=True)
    click.echo(f"{config}: valid")
    click.echo("config (resolved; unit; given or default):")
    rows = resolved_rows(cfg.to_dict(), raw)
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    for row in rows:
        click.echo("  " + "  ".join(f"{c:<{w}}" for c, w in zip(row, widths)) + "  " + row[3])
    click.echo("derived:")
    d = cfg.derived()
    width = max(len(k) for k in d)
    for k, v in d.items():
        click.echo(f"  {k:<{width}}  {v:.6g}" if isinstance(v, float) else f"  {k:<{width}}  {v}")
