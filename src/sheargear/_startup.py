"""what the command line does before anything else: Ctrl-C while it starts exits at once."""

import os
import signal
import sys


def is_command_line():
    """Is this process the command line (`sheargear ...`, `python -m sheargear` or
    `python -m sheargear.cli ...`), as opposed to a program that imports sheargear?"""
    argv = getattr(sys, "orig_argv", [])
    if "-m" in argv:
        return argv[argv.index("-m") + 1:argv.index("-m") + 2] in (["sheargear"],
                                                                    ["sheargear.cli"])
    return len(argv) > 1 and os.path.basename(argv[1]) == "sheargear"


def stop_at_once(signum, frame):
    """SIGINT while the command line starts (its imports take most of a second) or ends, when
    no file is open: one line and exit 130, never a traceback. Installed by the package's first
    lines in a command-line process; `run` keeps it until the run driver installs handlers of
    its own (which checkpoint), the other commands go back to KeyboardInterrupt (cli.main)."""
    os.write(2, b"SIGINT: stopped; no file was being written\n")
    os._exit(128 + signum)


def install():
    """stop_at_once as the SIGINT handler, in a command-line process only."""
    if is_command_line():
        signal.signal(signal.SIGINT, stop_at_once)
