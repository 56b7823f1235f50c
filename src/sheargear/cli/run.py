"""`sheargear run` and `sheargear validate`."""

import math
import re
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
@click.option("--strain", type=float, default=None,
              help="Total strain of the run (overrides the config's).")
@click.option("--time", "time_", type=float, default=None,
              help="Total time [t0] of a pure relaxation, gamma_dot = 0 (overrides the config's).")
@click.option("--extend-to", type=float, default=None, metavar="TOTAL",
              help="Continue the complete run at the output to this larger total strain (time "
                   "for a relaxation), as if asked for it from the start.")
@click.option("--from", "from_", default=None, metavar="OLD.h5",
              type=click.Path(dir_okay=False),
              help="Start from the state of another run of the same particles (its last "
                   "checkpoint; its box strain is not carried over: docs/output.md).")
@click.option("--frame", type=int, default=None, metavar="K",
              help="With --from: start from its snapshot K instead (negative: from the end).")
@click.option("--rescale", is_flag=True,
              help="With --from at another phi: map its state onto this box (positions "
                   "scaled affinely, angles kept, overlaps relaxed).")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar, no summary table.")
@click.option("--log-every", default=None, metavar="DURATION",
              help="When stderr is not a terminal: a progress line this often (e.g. 30s, "
                   "5min, 1h; 'never'; default 10min), besides one at each checkpoint.")
def run(config, phi, gamma_dot, seed, output, threads, sets, resume, force, strain, time_,
        extend_to, from_, frame, rescale, quiet, log_every):
    """Run the strain ramp of CONFIG (default: the embedded demo) to HDF5 and a summary CSV.

    \b
    Example:
      sheargear run configs/cross_beta0.5.yaml --phi 0.74 -o cross_0.74.h5
      sheargear run run.yaml --resume
      sheargear run run.yaml --strain 2 --set transient=0.5
      sheargear run run.yaml --extend-to 40
      sheargear run slow.yaml --from fast.h5 --frame -1
    """
    if resume and force:   # before anything is read: --force would discard the checkpoint
        fail("--force = given with --resume: use one of them (--resume continues the run at "
              "the output from its checkpoint; --force discards the output and starts over)")
    if extend_to is not None and force:
        fail(f"--extend-to = {extend_to:g}: not with --force (it continues the run at the "
             "output, which --force would discard)")
    _check_from(from_, frame, rescale, resume, extend_to)
    from sheargear.config import ConfigError
    from sheargear.runs.driver import RunError
    from sheargear.runs.driver import run as run_config
    every = None if log_every is None else wall_seconds("--log-every", log_every)
    cfg = load(config, common_overrides(sets, phi=phi, gamma_dot=gamma_dot, seed=seed,
                                        output=output, threads=threads, strain=strain,
                                        time=time_),
               hint=lambda e: _shorter_transient(e, strain, time_, sets))
    if extend_to is not None:
        cfg = _extended(cfg, extend_to)
    start = None if from_ is None else _start(from_, frame, rescale, cfg)
    if config is None and not quiet:
        click.echo(f"no config given: running the embedded demo ({DEMO}) to {cfg.output}",
                   err=True)
    try:
        result = run_config(cfg, resume=resume, force=force, quiet=quiet, exit_at_start=True,
                            log_every=every, extend=extend_to is not None, start=start)
    except ConfigError as e:
        fail(str(e))
    except RunError as e:
        fail(str(e), code=1)
    if result.signal == signal.SIGINT:   # also one that came after the last step
        sys.exit(130)


def _check_from(from_, frame, rescale, resume, extend_to):
    """Fail on options that go with --from but came without it, or that exclude it."""
    if from_ is None:
        for option, given, does in (("--frame", frame is not None, "chooses"),
                                    ("--rescale", rescale, "rescales")):
            if given:
                fail(f"{option} = given without --from: it {does} the state of the run "
                     "given by --from OLD.h5")
        return
    if resume:
        fail(f"--from = {from_!r}: not with --resume (--resume continues the run at the "
             "output from its own checkpoint; --from starts a new one)")
    if extend_to is not None:
        fail(f"--from = {from_!r}: not with --extend-to (that continues the run at the output)")


def _start(from_, frame, rescale, cfg):
    """The start.Start of --from, checked against cfg before anything is written."""
    from sheargear.config import ConfigError
    from sheargear.runs import start
    try:
        source = start.read_source(from_, frame)
        start.check_particles(source, cfg, rescale)
    except ConfigError as e:
        fail(str(e))
    return start.Start(source)


def _shorter_transient(error, strain, time, sets=()):
    """What to do when a total given on the command line (--strain, --time, or --set of
    either) is not longer than the transient."""
    from sheargear.config import ConfigError, parse_set_option
    if error.key != "transient":   # (a malformed --set is the error itself: not parsed again)
        return None
    total, option = (strain, "--strain ") if strain is not None else (time, "--time ")
    if total is None:
        for text in reversed(sets):
            try:
                key, value = parse_set_option(text)
            except ConfigError:
                continue
            if key in ("strain", "time"):
                total, option = value, f"--set {key}="
                break
    if not isinstance(total, (int, float)) or total <= 0:
        return None
    return (f"with {option}{total:g}, give a shorter transient, e.g. --set "
            f"transient={0.1 * total:g} (a tenth of the total, the default)")


def _extended(cfg, total):
    """cfg run to `total` of its clock (strain, or time for a relaxation), every other key
    as resolved for the run it extends (its transient and intervals kept)."""
    from sheargear.config import ConfigError
    try:
        return cfg.with_overrides([(cfg.clock, total)])
    except ConfigError as e:
        fail(f"--extend-to = {total:g}: {e}")


_UNITS = {"s": 1.0, "sec": 1.0, "min": 60.0, "m": 60.0, "h": 3600.0}


def wall_seconds(option, text):
    """A wall-time DURATION as seconds: a number with s, min or h (30s, 5min, 1.5h; a bare
    number is seconds), or 'never' (inf); else fail, naming the option."""
    text = text.strip().lower()
    if text == "never":
        return math.inf
    m = re.fullmatch(r"(\d+(?:\.\d*)?|\.\d+)\s*(s|sec|min|m|h)?", text)
    if m is None or float(m.group(1)) <= 0:
        fail(f"{option} = {text!r}: must be a positive duration such as 30s, 5min or 1h, "
             "or 'never'")
    return float(m.group(1)) * _UNITS[m.group(2) or "s"]


@click.command(short_help="Check a config; print its resolved keys and costs.")
@click.argument("config", type=click.Path(dir_okay=False))
@override_options
@click.option("--estimate", is_flag=True,
              help="Also time a short calibration run of this config's system (compiling "
                   "the kernels on first use) and estimate its steps, force evaluations and "
                   "wall time on this machine.")
def validate(config, phi, gamma_dot, seed, sets, estimate):
    """Check CONFIG without running it: print every key's resolved value and what follows,
    each with its unit and meaning.

    \b
    Example:
      sheargear validate configs/rods_alpha4.yaml --set N=2048
      sheargear validate configs/demo.yaml --estimate
    """
    from sheargear.config.derived import derived_rows
    from sheargear.config.reference import resolved_rows
    cfg, raw = load(config, common_overrides(sets, phi=phi, gamma_dot=gamma_dot, seed=seed),
                    with_raw=True, hint=lambda e: _shorter_transient(e, None, None, sets))
    threads = _threads(cfg) if estimate else None   # refused before anything is printed
    click.echo(f"{config}: valid")
    click.echo("config (resolved; unit; given or default):")
    _table(resolved_rows(cfg.to_dict(), raw))
    click.echo("derived (value; unit; meaning):")
    _table(derived_rows(cfg))
    if estimate:
        _estimate(config, cfg, threads)


def _table(rows):
    """Rows of text cells, every column but the last padded to its widest cell."""
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]) - 1)]
    for row in rows:
        click.echo("  " + "  ".join(f"{c:<{w}}" for c, w in zip(row, widths)) + "  " + row[-1])


# integration steps timed by --estimate (as sweep --dry-run's default)
CALIBRATION_STEPS = 300


def _threads(cfg):
    """The numba threads of cfg's run (0: all), or fail as the run would."""
    import numba
    most = numba.config.NUMBA_NUM_THREADS
    if cfg.threads > most:
        fail(f"threads = {cfg.threads}: at most {most} on this machine")
    return cfg.threads or most


def _estimate(config, cfg, threads):
    """Print the estimate of --estimate: a calibration of cfg's system at `threads`, then its
    steps, force evaluations and wall time (sweep.estimate, as the dry run's)."""
    from sheargear.sweep.estimate import calibrate, calibration_line, cost_rows
    try:
        cal = calibrate(cfg, CALIBRATION_STEPS, threads)
    except Exception as e:  # noqa: BLE001 - one line, as every error of the command
        fail(f"--estimate = given: the calibration run failed ({type(e).__name__}: {e})",
             code=1)
    click.echo("estimate (value; meaning):")
    click.echo("  " + calibration_line(config, cfg, cal, CALIBRATION_STEPS, threads))
    _table(cost_rows(cfg, cal))
