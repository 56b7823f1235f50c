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

import click

from sheargear._startup import stop_at_once
from sheargear._version import __version__

from . import analyze, export, plot, run, sweep
from .common import fail

_NO_ARGS_IS_HELP = getattr(click.exceptions, "NoArgsIsHelpError", ())


class _OneLineErrors(click.Group):
    """Usage errors as one line, `error: ...`, exit 2, like every other bad input."""

    def main(self, *args, standalone_mode=True, **kwargs):
        if not standalone_mode:
            return super().main(*args, standalone_mode=False, **kwargs)
        try:
            self._main(*args, **kwargs)
        except SystemExit as e:
            if signal.getsignal(signal.SIGINT) is stop_at_once:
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
            fail(" ".join(e.format_message().split()), e.exit_code)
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
            and signal.getsignal(signal.SIGINT) is stop_at_once):
        signal.signal(signal.SIGINT, signal.default_int_handler)



for _command in (run.run, run.validate, analyze.analyze, analyze.jamming, plot.plot,
                 plot.render, export.export, sweep.sweep):
    main.add_command(_command)

if __name__ == "__main__":
    main()
