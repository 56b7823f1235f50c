"""the sheargear command line, killed by SIGKILL at a chosen point of the run-file protocol.

    python kill_at.py POINT N sheargear-arguments...

The N-th time (1-based) the process reaches POINT, it sends itself SIGKILL there:
  open:<what>      just after a write transaction opened the file (nothing written in it yet);
                   what is the transaction's name in output.transaction: checkpoint, status,
                   analysis
  written:<what>   after the transaction wrote everything, before it closed the file
  append           inside a checkpoint: after the N-th dataset append (rows written, the
                   checkpoint pointer not yet switched)
  append:fields    inside a checkpoint: after the N-th append of a snapshot field's dataset
                   (runs/fields.py: force, torque, z, contact_start, contact_count, then the
                   /contacts columns and their row index), flushed to the file, so that the
                   file holds the positions and some of the fields past the checkpoint, the
                   pointer not yet switched
  nospacecheck     (N ignored) never refuse for lack of space: a full disk is met inside HDF5
  sleep:<what>     (no kill) sleep N/10 s inside every such transaction, the file open: a slow
                   disk, or a run that lasts long enough for a second writer to meet it
"""

import contextlib
import os
import signal
import sys
import time

from sheargear.runs import output

WHAT = {"checkpoint": "a checkpoint", "status": "the run's status", "analysis": "the analysis"}
point, n = sys.argv[1], int(sys.argv[2])
seen = 0


def hit():
    global seen
    seen += 1
    if seen == n:
        os.kill(os.getpid(), signal.SIGKILL)


if point == "nospacecheck":
    from sheargear.runs import transaction as tx
    tx.SPACE_MARGIN = -(1 << 62)
elif point in ("append", "append:fields"):
    from sheargear.runs import fields
    module = fields if point == "append:fields" else output
    real_append = module._append

    def _append(ds, *args):
        real_append(ds, *args)
        if module is fields:
            ds.file.flush()   # the rows appended so far are in the file, not only in HDF5's cache
        hit()
    module._append = _append
else:
    when, what = point.split(":")
    real_transaction = output.transaction

    @contextlib.contextmanager
    def transaction(path, need=0, name="a checkpoint", **kw):
        with real_transaction(path, need, name, **kw) as f:
            if when == "open" and name == WHAT[what]:
                hit()
            if when == "sleep" and name == WHAT[what]:
                time.sleep(n / 10)
            yield f
            if when == "written" and name == WHAT[what]:
                f.flush()   # what the transaction wrote is in the file: only the close is missing
                hit()
    output.transaction = transaction

from sheargear.cli import main

sys.argv = ["sheargear", *sys.argv[3:]]
main()
