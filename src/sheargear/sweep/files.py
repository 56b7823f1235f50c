"""the sweep directory: its file names, sweep.log lines, atomic rewrites, one sweep at a time."""

from __future__ import annotations

import os
import time
from contextlib import contextmanager

from sheargear.config import ConfigError
from sheargear.runs.lock import Busy, PathLock, describe

__all__ = [
    "LOCK",
    "LOG",
    "MANIFEST",
    "SUMMARY",
    "atomic_write",
    "directory_lock",
    "log_line",
    "now",
    "progress_path",
    "summary_sources",
]

MANIFEST, SUMMARY, LOG, LOCK = "manifest.yaml", "summary.csv", "sweep.log", ".sweep.lock"


def summary_sources(sources):
    """sources with every directory replaced by the sweep summary in it (DIR/summary.csv).
    Raises ValueError for a directory without one."""
    out = []
    for s in sources:
        if os.path.isdir(s):
            path = os.path.join(s, SUMMARY)
            if not os.path.isfile(path):
                raise ValueError(f"SOURCE = {s!r}: a directory without {SUMMARY} (a sweep "
                                 "directory holds one once a point has finished)")
            s = path
        out.append(s)
    return out


def progress_path(run_file):
    """The small file beside a running point's run file that says how far it is
    (sweep.progress): run.h5 -> run.h5.progress."""
    return f"{run_file}.progress"


def now():
    return time.strftime("%Y-%m-%dT%H:%M:%S")


def log_line(path, message):
    """One timestamped line appended to sweep.log (a single write: lines do not interleave)."""
    line = f"{now()} {message}\n".encode()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)


def atomic_write(path, text):
    """path's content replaced by text at once (a reader sees the old file or the new one)."""
    tmp = f"{path}.tmp.{os.getpid()}"
    with open(tmp, "w", newline="") as fh:
        fh.write(text)
    os.replace(tmp, path)


@contextmanager
def directory_lock(output_dir):
    """An exclusive lock on output_dir/.sweep.lock (lock.PathLock, as every run file has), so
    that two sweeps never share a directory (free again when this process dies). Raises
    ConfigError naming the owner when another sweep holds it."""
    lock = PathLock(os.path.join(output_dir, LOCK))
    try:
        lock.acquire()
    except Busy as e:
        raise ConfigError("output_dir", os.path.dirname(lock.path),
                          f"is in use by another running sweep ({describe(e.owner)})") from None
    try:
        yield lock
    finally:
        lock.release()
