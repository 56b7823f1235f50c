"""sheargear: athermal, overdamped 2D spherocylinder-union particles in steady Lees-Edwards shear."""

import os as _os
import signal as _signal
import sys as _sys

__version__ = "0.1.0"


def _is_command_line():
    """Is this process the command line (`sheargear ...` or `python -m sheargear.cli ...`), as
    opposed to a program that imports sheargear?"""
    argv = getattr(_sys, "orig_argv", [])
    if "-m" in argv:
        return argv[argv.index("-m") + 1:argv.index("-m") + 2] == ["sheargear.cli"]
    return len(argv) > 1 and _os.path.basename(argv[1]) == "sheargear"


def _stop_at_once(signum, frame):
    """SIGINT while the command line starts (its imports take most of a second) or ends, when
    no file is open: one line and exit 130, never a traceback. Installed here, the first code
    of the command line to run; `run` keeps it until the run driver installs handlers of its
    own (which checkpoint), the other commands go back to KeyboardInterrupt (cli.main)."""
    _os.write(2, b"SIGINT: stopped; no file was being written\n")
    _os._exit(128 + signum)


if _is_command_line():
    _signal.signal(_signal.SIGINT, _stop_at_once)
