"""what a sweep shows while its points run: how far each running point is, and the sum.

A running point's worker writes its clock to a small file beside its run file
(files.progress_path: `clock total`, rewritten whole at most every WRITE_EVERY_S; it works
alike for local workers and, over the shared output_dir, for Dask's). The sweep process reads
the files of its running points and counts each point by the fraction of its strain (time
for a relaxation) done: a bar on a terminal ("sweep 3.4/9 points"), and a parseable line
every log_every seconds to sweep.log, and to stderr in batch jobs unless quiet. Nothing here
changes a run or its file.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time

from sheargear.runs.progress import duration
from sheargear.sweep.files import atomic_write, log_line, progress_path

__all__ = ["WRITE_EVERY_S", "PointWatch", "SweepProgress", "read_fraction"]

WRITE_EVERY_S = 1.0   # wall seconds between writes of a running point's progress file
READ_EVERY_S = 1.0    # wall seconds between reads of the running points' files


class PointWatch:
    """driver.run's watch for a sweep's point: writes `clock total` to path (the point's
    progress file) when WRITE_EVERY_S have passed since the last write; close() removes it."""

    def __init__(self, path):
        self.path, self.last = path, -math.inf

    def __call__(self, clock, total):
        if time.monotonic() - self.last >= WRITE_EVERY_S:
            with contextlib.suppress(OSError):   # progress is a display: never stop a run
                atomic_write(self.path, f"{clock!r} {total!r}\n")
            self.last = time.monotonic()

    def close(self):
        with contextlib.suppress(OSError):
            os.remove(self.path)


def read_fraction(path):
    """The fraction of its clock a running point has done, from its progress file (in
    [0, 1]), or None while there is none (not started, or compiling)."""
    try:
        with open(path) as fh:
            clock, total = (float(x) for x in fh.read().split())
    except (OSError, ValueError):
        return None
    return min(max(clock / total, 0.0), 1.0) if total > 0 else None


# the bar: "sweep 3.4/9 points |####    | 38% [12:00<19:35]"
BAR_FORMAT = ("{desc} {n:.1f}/{total:.0f} points |{bar}| {percentage:3.0f}% "
              "[{elapsed}<{remaining}]")


class SweepProgress:
    """The sweep's progress over `total` points to run: the ones that ended (done or failed)
    count 1, a running one the fraction its progress file says. On a terminal a tqdm bar
    (unless quiet); a line `progress points=3.4/9 running=2 ended=3 eta=0:19:35` to
    sweep.log (log_path) every `every` seconds and at the end, and to stderr too when stderr
    is not a terminal and not quiet."""

    def __init__(self, total, quiet, log_path, every, tty=None):
        from tqdm import tqdm
        self.total, self.quiet, self.log_path, self.every = total, quiet, log_path, every
        self.tty = sys.stderr.isatty() if tty is None else tty
        self.ended, self.fractions = 0, {}
        # the time left goes by the progress made here: a resumed point's first reading (its
        # strain before this sweep) is not part of it
        self.first, self.gained = {}, 0.0
        self.start = self.last_line = self.last_read = time.monotonic()
        self.bar = tqdm(total=total, desc="sweep", bar_format=BAR_FORMAT, dynamic_ncols=True,
                        file=sys.stderr, disable=quiet or not self.tty)

    @property
    def n(self):
        """Points done in all: the ended ones and the running ones' fractions."""
        return self.ended + sum(self.fractions.values())

    def end(self, index, count=1):
        """Point `index` ended (and count - 1 others with it: a failed ladder's successors)."""
        self.fractions.pop(index, None)
        self.ended += count
        self.gained += count - self.first.pop(index, 0.0)
        self._show()

    def poll(self, running):
        """running: {index: run file} of the running points; read their progress files
        (every READ_EVERY_S), move the bar, and write a line when `every` has passed."""
        now = time.monotonic()
        if now - self.last_read >= READ_EVERY_S:
            self.last_read = now
            self.fractions = {}
            for i, file in running.items():
                f = read_fraction(progress_path(file))
                if f is not None:
                    self.fractions[i] = f
                    self.first.setdefault(i, f)
            self._show()
        if now - self.last_line >= self.every:
            self.line(len(running))

    def _show(self):
        self.bar.n = self.n
        self.bar.refresh()

    def line(self, running):
        """One parseable line: points done of the total (running ones by fraction), how many
        run and have ended, the time left at the rate of the progress made since the start."""
        self.last_line = time.monotonic()
        n = self.n
        gained = self.gained + sum(f - self.first[i] for i, f in self.fractions.items())
        rate = gained / max(self.last_line - self.start, 1e-9)
        left = (self.total - n) / rate if rate > 0 else math.inf
        text = (f"progress points={n:.2f}/{self.total} running={running} ended={self.ended} "
                f"eta={duration(left)}")
        log_line(self.log_path, text)
        if not self.quiet and not self.tty:
            self.bar.write(text, file=sys.stderr)

    def close(self):
        self.line(0)
        self.bar.close()
