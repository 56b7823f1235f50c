"""the `sheargear` command line.

Exit codes: 0 success (also a run stopped by SIGTERM after writing its checkpoint), 1 a run
that failed: unstable integration, or its file could not be written (disk full, the file moved
or deleted; one line; the file keeps its last checkpoint), 2 bad input (one line on stderr
naming the key, the value and what is allowed; nothing written; also an output that another
sheargear process is writing), 130 stopped by Ctrl-C at any moment (after the run's checkpoint,
or before its first step, its output not created or changed).
"""

import os
import signal
import sys
from importlib import resources

import click

from . import __version__, _stop_at_once

DEMO = "demo.yaml"


def _fail(msg, code=2):
    click.echo(f"error: {msg}", err=True)
    sys.exit(code)


def _load(config_path, overrides):
    from .config import ConfigError, load_config, parse_set_option
    try:
        pairs = [parse_set_option(s) for s in overrides]
        if config_path is None:
            import yaml
            text = resources.files("sheargear").joinpath("data", DEMO).read_text()
            return load_config(yaml.safe_load(text), pairs)
        return load_config(config_path, pairs)
    except ConfigError as e:
        _fail(str(e))


def _common_overrides(phi, gamma_dot, seed, output, threads, sets):
    pairs = []
    for key, value in (("phi", phi), ("gamma_dot", gamma_dot), ("seed", seed),
                       ("output", output), ("threads", threads)):
        if value is not None:
            pairs.append(f"{key}={value}")
    return pairs + list(sets)


def _overrides(f):
    f = click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
                     help="Override any config key (dotted for nested keys, e.g. "
                          "shape.beta=0.25; values parsed as YAML). Repeatable.")(f)
    f = click.option("--threads", type=int, default=None, help="Numba threads (0: all cores).")(f)
    f = click.option("-o", "--output", default=None, help="Output HDF5 file.")(f)
    f = click.option("--seed", type=int, default=None, help="Seed of the initial state.")(f)
    f = click.option("--gamma-dot", type=float, default=None, help="Strain rate [1/t0].")(f)
    f = click.option("--phi", type=float, default=None, help="Packing fraction.")(f)
    return f


_NO_ARGS_IS_HELP = getattr(click.exceptions, "NoArgsIsHelpError", ())


class _OneLineErrors(click.Group):
    """Usage errors as one line, `error: ...`, exit 2, like every other bad input."""

    def main(self, *args, standalone_mode=True, **kwargs):
        if not standalone_mode:
            return super().main(*args, standalone_mode=False, **kwargs)
        try:
            self._main(*args, **kwargs)
        except SystemExit as e:
            if signal.getsignal(signal.SIGINT) is _stop_at_once:
                # the command line's own process, its work done: ended here, since Ctrl-C
                # during the interpreter's shutdown (tens of ms: numba, h5py) would end it by
                # the signal instead of its exit code
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(code)
            raise

    def _main(self, *args, **kwargs):
        try:
            rv = super().main(*args, standalone_mode=False, **kwargs)
        except _NO_ARGS_IS_HELP as e:  # bare `sheargear`: keep the help text
            e.show()
            sys.exit(e.exit_code)
        except click.UsageError as e:
            _fail(" ".join(e.format_message().split()), e.exit_code)
        except click.ClickException as e:
            e.show()
            sys.exit(e.exit_code)
        except click.Abort as e:
            if isinstance(e.__context__, KeyboardInterrupt):   # click's word for Ctrl-C
                click.echo("SIGINT: stopped", err=True)
                sys.exit(130)
            click.echo("Aborted!", err=True)
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)


@click.group(cls=_OneLineErrors, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="sheargear")
@click.pass_context
def main(ctx):
    """sheargear: athermal, overdamped 2D rods, crosses and staples in steady shear.

    \b
    Example:
      sheargear run configs/demo.yaml
      sheargear validate configs/cross_beta0.5.yaml --set phi=0.74
    """
    if (ctx.invoked_subcommand != "run"
            and signal.getsignal(signal.SIGINT) is _stop_at_once):
        signal.signal(signal.SIGINT, signal.default_int_handler)


@main.command()
@click.argument("config", required=False, type=click.Path(dir_okay=False))
@_overrides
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
        _fail("--force = given with --resume: use one of them (--resume continues the run at "
              "the output from its checkpoint; --force discards the output and starts over)")
    from .config import ConfigError
    from .driver import RunError
    from .driver import run as run_config
    cfg = _load(config, _common_overrides(phi, gamma_dot, seed, output, threads, sets))
    if config is None and not quiet:
        click.echo(f"no config given: running the embedded demo ({DEMO}) to {cfg.output}",
                   err=True)
    try:
        result = run_config(cfg, resume=resume, force=force, quiet=quiet, exit_at_start=True)
    except ConfigError as e:
        _fail(str(e))
    except RunError as e:
        _fail(str(e), code=1)
    if result.signal == signal.SIGINT:   # also one that came after the last step
        sys.exit(130)


@main.command()
@click.argument("config", type=click.Path(dir_okay=False))
@_overrides
def validate(config, phi, gamma_dot, seed, output, threads, sets):
    """Check CONFIG without running it, and print what follows from it.

    \b
    Example:
      sheargear validate configs/rods_alpha4.yaml --set N=2048
    """
    cfg = _load(config, _common_overrides(phi, gamma_dot, seed, output, threads, sets))
    d = cfg.derived()
    click.echo(f"{config}: valid")
    width = max(len(k) for k in d)
    for k, v in d.items():
        click.echo(f"  {k:<{width}}  {v:.6g}" if isinstance(v, float) else f"  {k:<{width}}  {v}")


@main.command()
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
    from .config import ConfigError
    from .postprocess import analyze_run
    if not os.path.exists(run_file):
        _fail(f"RUN = {run_file!r}: no such file")
    try:
        res = analyze_run(run_file, transient=transient, bins=bins, dr=dr)
    except ConfigError as e:
        _fail(str(e))
    click.echo(f"analysed {run_file}: director m = {res['m_director']}, "
               f"theta_ref = {res['theta_ref']:.4g} rad; wrote /analysis")


@main.command()
@click.argument("summaries", metavar="SUMMARY.csv...", nargs=-1, required=True,
                type=click.Path(dir_okay=False, exists=True))
@click.option("-o", "--output", default="jamming.csv", show_default=True, help="CSV to write.")
@click.option("--k", "k", type=float, default=2.0, show_default=True,
              help="p/gamma_dot of two rates agree if within k combined standard errors.")
def jamming(summaries, output, k):
    """The paper's jamming estimate per shape from run summaries (Sec. 5.1).

    phi_1: the largest phi at which p/gamma_dot agrees within errors for the two smallest rates;
    phi_2: where Z crosses Z_iso = 6 (interpolated); phi_J = (phi_1 + phi_2)/2.

    \b
    Example:
      sheargear jamming sweep/summary.csv -o jamming.csv
    """
    from .jamming import estimate_jamming, format_jamming_table, load_rows, write_jamming_csv
    try:
        rows = [r for path in summaries for r in load_rows(path)]
        est = estimate_jamming(rows, k=k)
    except ValueError as e:
        _fail(str(e))
    click.echo(format_jamming_table(est))
    write_jamming_csv(est, output)
    click.echo(f"wrote {output}")


def _register_optional():
    """Commands that live in their own modules (their heavy imports stay lazy)."""
    for module, name in (("plotting", "plot_command"), ("render", "render_command"),
                         ("sweep", "sweep_command")):
        try:
            mod = __import__(f"sheargear.{module}", fromlist=[name])
        except ImportError:
            continue
        cmd = getattr(mod, name, None)
        if cmd is not None:
            main.add_command(cmd)


_register_optional()

if __name__ == "__main__":
    main()
