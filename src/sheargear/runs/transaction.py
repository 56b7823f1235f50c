"""one crash-safe write transaction on a run file: open, check, write, close or abandon.

A run file (output.py) is open only during a transaction and closed in between. Every
transaction of a run (checkpoints, status, summary) opens the file directly in HDF5's
SWMR-write mode (libver "latest"; open_for_writing), whose ordered metadata writes keep the
file valid at every instant: there is no moment at which a killed writer leaves a file that
HDF5 refuses. Killed between transactions (nearly always), the file is closed and opens with
plain h5py; killed inside one, it keeps HDF5's "open for writing" flags: readers open it with
`h5py.File(path, "r", swmr=True, locking=False)` (what output.open_run does), and the next
writer clears the flags (clear_stale_flags: the superblock's consistency flags byte, as
`h5clear -s` does, superblock.py) and goes on from the last checkpoint. A program that writes
the file outside SWMR mode and dies (a killed `sheargear analyze`, which must create groups; a
user's h5py.File(path, "a")) leaves a flag that also SWMR readers refuse: output.open_run
reads such a file through a view with the flag cleared (superblock.cleared_view), and the
next sheargear writer clears it in place, when neither a sheargear process (its lock) nor
another program (HDF5's file lock) has the file open.

One writer. A writer holds the file's lock (lock(path): run.h5.lock beside it, lock.py) for
the whole run, so that a second run, --resume or --force on the same path is refused (naming
the owner) instead of mixing samples; a lock left by a dead process is free.

Full disk, moved file. Before each transaction the free space is checked against what it
writes plus SPACE_MARGIN, so that a full disk stops the run (WriteFailed) before HDF5 meets
ENOSPC; a write that fails anyway abandons the file handle (abandon: nothing more is written,
no crash at exit), the file keeping its last checkpoint. A writer checks that the path still
names the file it created (device and inode, identity; never creating one), else WriteFailed.

Readers and a running writer. A program holding the file open with HDF5's default file lock
(a plain `h5py.File(path)`) makes opening it for writing fail at once; sheargear's readers open
it without the lock (`locking=False`: SWMR's ordered writes keep what they read valid), and a
transaction that finds a foreign lock waits for it (up to LOCK_WAIT) instead of failing the run.

These are shown by tests/test_file_protocol.py (SIGKILL at chosen points of every transaction,
a full tmpfs, two writers, a moved file; each resumed run equals an uninterrupted one bit for
bit) and tests/test_reproducible.py (kills at random moments).
"""

import contextlib
import errno
import os
import re
import sys
import time

import h5py

from . import superblock
from .lock import PathLock, flocked

LOCK_WAIT = 60.0  # [s] how long a transaction waits for another program to release the file
# [bytes] free beyond what a transaction writes (HDF5's own metadata, other writers on the disk)
SPACE_MARGIN = 256 * 1024


class WriteFailed(RuntimeError):
    """A write transaction did not happen (no space, an I/O error, the file moved or deleted);
    the file keeps its last checkpoint. Its message names the file, what went wrong and what to
    do."""


def note(msg):
    """What a transaction tells the user by default: a line on stderr."""
    print(msg, file=sys.stderr)


def lock_path(path):
    """The lock file that a writer of the run file at path holds (lock.py): run.h5.lock."""
    return f"{path}.lock"


def lock(path):
    """The exclusive lock of the run file at path (a context manager; raises lock.Busy)."""
    return PathLock(lock_path(path))


def identity(path):
    """(device, inode) of the file at path: a writer checks that the path still names it."""
    st = os.stat(path)
    return st.st_dev, st.st_ino


def hdf5_in_use(path):
    """Does a program hold path open with HDF5's file lock (a plain h5py.File, a non-SWMR
    writer)?"""
    return flocked(path, exclusive=True)


def clear_stale_flags(path, say=note):
    """Clear the consistency flags left in path's superblock by a writer that died (what
    `h5clear -s` does), if they are set and no program holds the file open; True if cleared.

    Only for a caller that holds the file's lock (lock()): no sheargear process writes the
    file then, so set flags can only be a dead writer's, unless a program outside sheargear
    holds the file, which HDF5's own file lock tells.
    """
    try:
        flags = superblock.flags(path)
    except OSError:
        return False
    if not flags or hdf5_in_use(path):
        return False
    superblock.clear(path)
    say(f"{path}: cleared HDF5's 'open for writing' flag, left by a program that stopped while "
        "writing it (as h5clear -s does); the file's content is kept")
    return True


def gone(path, ident):
    """Why path no longer names the file ident (None if it does)."""
    try:
        now = identity(path)
    except FileNotFoundError:
        return f"{path} was deleted or moved away while the run was writing it"
    return None if now == ident else f"{path} was replaced by another file during the run"
def open_for_writing(path, swmr=True, ident=None, say=note):
    """The existing run file at path open for writing (never created), in SWMR mode unless
    swmr is False (to create groups, which SWMR forbids).

    Opened directly in SWMR-write mode (libver "latest"): HDF5 then never holds the file in a
    state that readers or a later writer refuse, however the process ends. Waits while another
    program holds HDF5's file lock on it (up to LOCK_WAIT); clears flags left by a dead writer
    (clear_stale_flags: the caller holds the file's lock). ident: the (device, inode) the path
    must still name, else WriteFailed.
    """
    fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
    fapl.set_libver_bounds(h5py.h5f.LIBVER_LATEST, h5py.h5f.LIBVER_LATEST)
    mode = h5py.h5f.ACC_RDWR | (h5py.h5f.ACC_SWMR_WRITE if swmr else 0)
    t0 = time.monotonic()
    delay = 0.005
    cleared = False
    while True:
        if ident is not None and (why := gone(path, ident)):
            raise WriteFailed(why)
        try:
            fid = h5py.h5f.open(os.fsencode(str(path)), mode, fapl)
            break
        except BlockingIOError:
            if time.monotonic() - t0 > LOCK_WAIT:
                raise BlockingIOError(
                    errno.EAGAIN, f"{path} stayed locked by another program for {LOCK_WAIT:.0f} "
                    "s; close it there, or open it with h5py.File(path, 'r', swmr=True, "
                    "locking=False)") from None
            time.sleep(delay)
            delay = min(2.0 * delay, 0.5)
        except FileNotFoundError:
            if ident is not None:
                raise WriteFailed(f"{path} was deleted or moved away while the run was writing "
                                  "it") from None
            raise
        except OSError:
            if ident is not None and (why := gone(path, ident)):   # went during the open
                raise WriteFailed(why) from None
            if cleared or not clear_stale_flags(path, say):
                raise
            cleared = True
    if ident is not None:
        # the path can go between the open and this check, as at any other moment of the run
        try:
            same = os.path.samestat(os.fstat(fid.get_vfd_handle()), os.stat(path))
            why = None if same else f"{path} was replaced by another file during the run"
        except FileNotFoundError:
            why = f"{path} was deleted or moved away while the run was writing it"
        if why:
            fid.close()
            raise WriteFailed(why)
    return h5py.File(fid)


def _free_bytes(path):
    st = os.statvfs(os.path.dirname(os.path.abspath(path)))
    return st.f_bavail * st.f_frsize


def check_space(path, need, what):
    """WriteFailed unless the file system of path has need bytes free beyond SPACE_MARGIN."""
    free = _free_bytes(path)
    if free < need + SPACE_MARGIN:
        raise WriteFailed(
            f"no space left for {what} of {path}: {free / 1024:.0f} KiB free on its file system, "
            f"{(need + SPACE_MARGIN) / 1024:.0f} KiB needed")


def abandon(f):
    """Close a file whose transaction failed without writing anything more into it: its
    descriptor is pointed at /dev/null first, so what HDF5 still holds (half a transaction) is
    flushed into nothing. (An HDF5 file whose close failed also crashes the interpreter at
    exit.) The file keeps its last checkpoint and its SWMR flags, which the next writer clears."""
    try:
        fd = f.id.get_vfd_handle()
        null = os.open(os.devnull, os.O_RDWR)
        os.dup2(null, fd)
        os.close(null)
    except Exception:   # noqa: BLE001, S110 - nothing more can be done for a broken handle
        pass
    try:
        f.close()
    except Exception:   # noqa: BLE001, S110 - its writes go nowhere: nothing to report
        pass


@contextlib.contextmanager
def transaction(path, need=0, what="a checkpoint", swmr=True, ident=None, say=note):
    """A file open for one write transaction (open_for_writing), closed at the end.

    Checks first that need bytes (plus SPACE_MARGIN) are free, so that a full disk stops the
    run before HDF5 meets it. Raises WriteFailed, the file keeping its last checkpoint, when
    space is short, the path no longer names the file (ident), or a write fails (ENOSPC met
    anyway, an I/O error): the file is then abandoned (abandon), never closed half-written.
    """
    check_space(path, need, what)
    with _unraisable() as unraised:
        f = open_for_writing(path, swmr=swmr, ident=ident, say=say)
        try:
            yield f
            if unraised:   # a write failed where h5py could only print it
                raise unraised[0]
        except (OSError, RuntimeError) as e:   # what h5py raises for a failed write
            abandon(f)
            raise WriteFailed(f"cannot write {what} of {path} ({reason(e)})") from None
        except KeyError as e:
            f.close()
            raise WriteFailed(f"{path} is corrupted: it lacks the dataset {e} ({what} not "
                              "written)") from None
        except BaseException:
            f.close()
            raise
        try:
            f.close()
            if unraised:
                raise unraised[0]
        except (OSError, RuntimeError) as e:
            abandon(f)
            raise WriteFailed(f"cannot write {what} of {path} ({reason(e)})") from None


@contextlib.contextmanager
def _unraisable():
    """The errors raised where Python can only print them (h5py closing an object whose cached
    writes fail) while this is open, collected instead of printed."""
    errors = []
    old = sys.unraisablehook
    sys.unraisablehook = lambda u: errors.append(u.exc_value)
    try:
        yield errors
    finally:
        sys.unraisablehook = old


def reason(e):
    """The operating system's words for a failed HDF5 write (h5py buries them)."""
    text = str(e)
    m = re.search(r"error message = '([^']*)'", text)
    return m.group(1) if m else " ".join(text.split())[:200]

