"""one writer per path: an exclusive lock file beside it, naming its owner.

`PathLock(path + ".lock")` holds an OS lock (flock) on the lock file for as long as it is open,
and writes the owner into it (pid, host, since). The kernel drops the OS lock when the owner
dies, however it dies, so a lock file left behind by a killed process is free: the next owner
takes it over. A lock file is removed by its owner on release; the owner checks after locking
that the path still names the file it locked, so that two processes never hold locks on two
different files of the same name.

Used for run files (driver.run, sheargear analyze) and for sweep directories (sweep/files.py). An
flock is per open file, so also two owners in one process exclude each other.
"""

import fcntl
import json
import os
import socket
import time

# [s] how long an acquire retries before it calls the path busy: another process may be
# looking at the lock (holder, below) at that very moment
RETRY = 0.5


class Busy(RuntimeError):
    """The path is locked by a live process; owner: {'pid', 'host', 'since'} (or {})."""

    def __init__(self, path, owner):
        self.path, self.owner = path, owner
        super().__init__(f"{path} is locked by {describe(owner)}")


def describe(owner):
    """'pid 123 on host h since 2026-01-01 12:00:00' (or 'another process' if unknown)."""
    if not owner or "pid" not in owner:
        return "another process"
    return (f"pid {owner['pid']} on host {owner.get('host', '?')} since "
            f"{owner.get('since', '?')}")


def _read(fd):
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        doc = json.loads(os.read(fd, 4096).decode() or "{}")
        return doc if isinstance(doc, dict) else {}
    except (OSError, ValueError):
        return {}


def flocked(path, exclusive=False):
    """Does a program hold an flock on path that excludes a shared one (or, if exclusive, any
    one)? Probed without waiting, and released at once; False when path cannot be opened."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return False
    try:
        fcntl.flock(fd, (fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH) | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False
    finally:
        os.close(fd)   # closing drops a lock taken above
    return False


def holder(lock_path):
    """The owner of lock_path's lock if a live process holds it, else None (never waits)."""
    if not flocked(lock_path):
        return None
    try:
        fd = os.open(lock_path, os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return {}
    try:
        return _read(fd)
    finally:
        os.close(fd)


class PathLock:
    """An exclusive lock on lock_path (a context manager); raises Busy when it is held.

    previous: the owner recorded by a process that died holding it (taken over), or None.
    """

    def __init__(self, lock_path):
        self.path = lock_path
        self.fd = None
        self.previous = None

    def acquire(self):
        t0 = time.monotonic()
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = _read(fd)
                os.close(fd)
                if time.monotonic() - t0 > RETRY:
                    raise Busy(self.path, owner) from None
                time.sleep(0.02)
                continue
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(self.path))
            except FileNotFoundError:   # released and removed between our open and flock
                same = False
            if not same:
                os.close(fd)
                continue
            break
        self.previous = _read(fd) or None
        me = {"pid": os.getpid(), "host": socket.gethostname(),
              "since": time.strftime("%Y-%m-%d %H:%M:%S")}
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps(me).encode(), 0)
        except OSError:   # a full disk: the lock holds all the same, its owner unnamed
            pass
        self.fd = fd
        return self

    def release(self):
        if self.fd is None:
            return
        try:
            os.unlink(self.path)   # while locked: a waiting process then retries on a new file
        except OSError:
            pass
        os.close(self.fd)
        self.fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
