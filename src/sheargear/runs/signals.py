"""SIGINT and SIGTERM during a run: an exit at once while nothing is written yet (placement and
compilation), then a flag that the driver's loop checks between chunks."""

import contextlib
import os
import signal
import sys


@contextlib.contextmanager
def exit_on_sigint(enabled, say):
    """If enabled, SIGINT ends the process at once (after say(); exit 130) while this is open.
    It wraps placement and compilation, when the driver has written nothing, so nothing is
    lost. A KeyboardInterrupt instead is swallowed when it lands in one of llvmlite's ctypes
    callbacks during compilation, which then goes on and fails later with a traceback (about one
    Ctrl-C in two during a cold start). Numba writes its cache files whole (a temporary file,
    then a rename), so the cache stays sound."""
    def handle(signum, frame):
        say()
        sys.stderr.flush()
        os._exit(128 + signum)
    installed = False
    if enabled:
        try:
            old = signal.signal(signal.SIGINT, handle)
            installed = True
        except ValueError:  # not the main thread: no signals arrive here
            pass
    try:
        yield
    finally:
        if installed:
            signal.signal(signal.SIGINT, old)


class Signals:
    """Turn SIGINT/SIGTERM into a flag the loop checks between chunks."""

    def __init__(self):
        self.caught = None
        self._old = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread
                pass
        return self

    def _handle(self, signum, frame):
        self.caught = signum

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
