"""where points run: one point in a process, and the executors that feed points to processes.

A point travels as a spec (point_spec: a plain dict, so that it pickles and goes through
JSON) and comes back as a result (point_result). Every executor has the interface of
Executor; LocalExecutor runs points in worker processes of this machine, DaskExecutor on a
Dask distributed cluster, each point there in a child process of its Dask worker.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from typing import Protocol

from sheargear.config import ConfigError, load_config
from sheargear.sweep.files import LOG, log_line, progress_path
from sheargear.sweep.progress import PointWatch

__all__ = [
    "RESULT_MARK",
    "DaskExecutor",
    "Executor",
    "LocalExecutor",
    "available_cores",
    "execute_point",
    "point_main",
    "point_result",
    "point_spec",
]

RESULT_MARK = "SHEARGEAR-POINT-RESULT "

_STOP = False   # set in a worker by SIGINT/SIGTERM outside a run: start no more points


def _note_stop(signum, frame):
    global _STOP
    _STOP = True


# ----------------------------------------------------------------------------------------------
# One point
# ----------------------------------------------------------------------------------------------

def point_spec(sw, p, points, mode, attempt, log_every=None):
    """The spec of point p's next attempt: index, name, config (RunConfig.to_dict), mode (the
    driver's: new, resume or force), attempt, threads, log (sweep.log), initial_from (the
    ladder predecessor's file or None), scale (L_new / L_old of a phi ladder) and log_every
    (seconds between the run's progress lines in sweep.log, besides one at each checkpoint;
    None: the driver's default)."""
    return {"index": p.index, "name": p.name, "config": p.config.to_dict(), "mode": mode,
            "attempt": attempt, "threads": sw.threads_per_worker,
            "log": os.path.join(sw.output_dir, LOG),
            "initial_from": points[p.prev].file if p.prev is not None else None,
            "scale": p.scale, "log_every": log_every}


def point_result(spec, status, **kw):
    """The result of spec's attempt: index, status (complete, interrupted, not_started,
    failed, or died: its process was lost), host, pid, wall [s], summary (the run's summary
    row), steps, error and kind (config, unstable or error for failures); kw sets any."""
    out = {"index": spec["index"], "status": status, "host": socket.gethostname(),
           "pid": os.getpid(), "wall": 0.0, "summary": None, "steps": 0, "error": None,
           "kind": None}
    out.update(kw)
    return out


def _start(spec):
    """The start.Start of a ladder point: its predecessor's final checkpoint, mapped onto this
    box by L_new / L_old for a phi ladder (start.handed_on)."""
    from sheargear.runs import start
    return start.Start(start.read_source(spec["initial_from"]), scale=spec["scale"])


def execute_point(spec):
    """Run one point from its spec (point_spec) in this process; return its point_result
    (status complete, interrupted, not_started or failed; kind config, unstable or error for
    failures). Never raises."""
    global _STOP
    t0 = time.monotonic()
    name, log_path = spec["name"], spec["log"]
    if _STOP:
        return point_result(spec, "not_started")
    try:
        log_line(log_path, f"{name}: started on {socket.gethostname()} (pid {os.getpid()}), "
                           f"attempt {spec['attempt']}, {spec['mode']}")
        from sheargear.runs import driver
        cfg = load_config(spec["config"])
        handed_on = spec["mode"] != "resume" and spec.get("initial_from")
        watch = PointWatch(progress_path(cfg.output))
        try:
            res = driver.run(cfg, resume=spec["mode"] == "resume",
                             force=spec["mode"] == "force", quiet=True,
                             log=lambda m: log_line(log_path, f"{name}: {m}"),
                             start=_start(spec) if handed_on else None,
                             log_every=spec.get("log_every"), watch=watch)
        finally:
            watch.close()
    except Exception as e:  # noqa: BLE001 - a point's failure is reported, never raised
        from sheargear.runs.driver import RunError
        kind = ("config" if isinstance(e, ConfigError) else
                "unstable" if isinstance(e, RunError) else "error")
        msg = str(e) if kind != "error" else f"{type(e).__name__}: {e}"
        return point_result(spec, "failed", kind=kind, error=" ".join(msg.split()),
                            wall=time.monotonic() - t0)
    if res.status == "interrupted":
        _STOP = True
        return point_result(spec, "interrupted", wall=res.wall, steps=res.steps)
    return point_result(spec, "complete", wall=res.wall, steps=res.steps, summary=res.summary)


def point_main():
    """`python -m sheargear.sweep`: run the spec read from stdin, print the result (the child
    process of a Dask task)."""
    signal.signal(signal.SIGINT, _note_stop)
    signal.signal(signal.SIGTERM, _note_stop)
    spec = json.loads(sys.stdin.read())
    res = execute_point(spec)
    sys.stdout.write(RESULT_MARK + json.dumps(res) + "\n")
    sys.stdout.flush()
    return 0


# ----------------------------------------------------------------------------------------------
# The interface
# ----------------------------------------------------------------------------------------------

class Executor(Protocol):
    """Where a sweep's points run (the runner calls nothing else).

    kind: where, in words, for sweep.log. A point is submitted as its spec; its result comes
    back from poll exactly once, whatever happens to its process (status died when the
    process was lost); interrupt and kill cancel the points that run, close ends the
    executor's processes and connections.
    """

    kind: str

    def has_room(self) -> bool:
        """A point submitted now would start at once."""

    def busy(self) -> bool:
        """Some submitted point has not given its result yet."""

    def submit(self, spec) -> None:
        """Start the point of this spec (point_spec)."""

    def poll(self, timeout) -> list:
        """[(spec, result)] of the points that finished, waiting up to timeout [s] for one."""

    def interrupt(self) -> None:
        """Ask every running point to write its checkpoint and stop (its result follows);
        points not yet started give not_started. Repeatable."""

    def kill(self) -> None:
        """Stop every running point at once (its file keeps its last checkpoint)."""

    def close(self) -> None:
        """End the workers (after their points)."""


def available_cores():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


# ----------------------------------------------------------------------------------------------
# Local worker processes
# ----------------------------------------------------------------------------------------------

def _die_with_parent(parent):
    """Linux: SIGTERM this worker when the sweep process dies, so that its run checkpoints
    and stops instead of running on unwatched."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:   # it died before prctl
        sys.exit(0)


def _worker_loop(conn, threads, parent):
    """A local worker: run the specs that arrive on conn, one at a time, in this main thread
    (so that the run driver's SIGINT/SIGTERM handlers, which checkpoint, are installed)."""
    os.environ["NUMBA_NUM_THREADS"] = str(threads)   # before numba loads in this process
    signal.signal(signal.SIGINT, _note_stop)
    signal.signal(signal.SIGTERM, _note_stop)
    _die_with_parent(parent)
    while True:
        try:
            spec = conn.recv()
        except (EOFError, OSError):
            return
        if spec is None:
            return
        conn.send(execute_point(spec))


class _Slot:
    def __init__(self, proc, conn):
        self.proc, self.conn, self.spec = proc, conn, None


class LocalExecutor(Executor):
    """`workers` spawned processes, each fed one point at a time through its own pipe.

    Not concurrent.futures.ProcessPoolExecutor: a worker that dies there breaks the whole pool
    and fails every point in flight, and tasks are queued ahead into workers; here a dead
    worker fails only the point it held (and is replaced), and the executor knows which
    process runs which point, so that a stop can be forwarded to exactly those. Not dask's
    LocalCluster: Dask runs tasks in worker threads, where the driver cannot install the
    signal handlers that make a run checkpoint on Ctrl-C, and local runs should not need dask.
    """

    def __init__(self, workers, threads):
        import multiprocessing
        self._ctx = multiprocessing.get_context("spawn")
        self.threads = threads
        self.slots = [self._spawn() for _ in range(workers)]
        self.stopping = False

    @property
    def kind(self):
        return f"local pool of {len(self.slots)} workers x {self.threads} threads"

    def _spawn(self):
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(target=_worker_loop, args=(child, self.threads, os.getpid()),
                                 daemon=True, name="sheargear-sweep-worker")
        proc.start()
        child.close()
        return _Slot(proc, parent)

    def has_room(self):
        return any(s.spec is None for s in self.slots)

    def busy(self):
        return any(s.spec is not None for s in self.slots)

    def submit(self, spec):
        slot = next(s for s in self.slots if s.spec is None)
        slot.conn.send(spec)
        slot.spec = spec

    def _lost(self, s):
        """The result of the point whose process died; the slot gets a new process."""
        s.proc.join(1.0)
        res = point_result(s.spec, "died", kind="error",
                           error=f"worker process died (exit code {s.proc.exitcode})")
        i = self.slots.index(s)
        if not self.stopping:
            self.slots[i] = self._spawn()
        else:
            self.slots[i].spec = None
        return res

    def poll(self, timeout):
        from multiprocessing.connection import wait
        busy = [s for s in self.slots if s.spec is not None]
        if not busy:
            time.sleep(timeout)
            return []
        ready = set(wait([s.conn for s in busy] + [s.proc.sentinel for s in busy], timeout))
        done = []
        for s in busy:
            if s.conn not in ready and s.proc.sentinel not in ready:
                continue
            res = None
            try:
                if s.conn.poll():
                    res = s.conn.recv()
            except (EOFError, OSError):
                res = None
            if res is None and s.proc.is_alive():
                continue
            spec = s.spec   # _lost frees the slot of a stopping pool
            if res is None:  # the process died holding the point
                res = self._lost(s)
            done.append((spec, res))
            s.spec = None
        return done

    def interrupt(self):
        """Forward SIGINT to every worker: a running point checkpoints and returns."""
        self.stopping = True
        for s in self.slots:
            if s.proc.is_alive():
                try:
                    os.kill(s.proc.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass

    def kill(self):
        self.stopping = True
        for s in self.slots:
            if s.proc.is_alive():
                s.proc.kill()

    def close(self):
        for s in self.slots:
            try:
                s.conn.send(None)
            except (OSError, ValueError):
                pass
        deadline = time.monotonic() + 10.0
        for s in self.slots:
            s.proc.join(max(0.1, deadline - time.monotonic()))
            if s.proc.is_alive():
                s.proc.kill()
                s.proc.join(1.0)


# ----------------------------------------------------------------------------------------------
# A Dask cluster
# ----------------------------------------------------------------------------------------------

def _dask_task(spec, stop_name):
    """A Dask task: run the point in a child process (its main thread gets the signals that
    make the driver checkpoint; a crash cannot take the Dask worker down), stopping it with
    SIGTERM when the sweep's stop event is set."""
    from dask.distributed import Event
    stop = Event(stop_name)
    if stop.is_set():
        return point_result(spec, "not_started")
    env = dict(os.environ, NUMBA_NUM_THREADS=str(spec["threads"]))
    proc = subprocess.Popen([sys.executable, "-m", "sheargear.sweep"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    payload, signalled = json.dumps(spec), None
    while True:
        try:
            out, err = proc.communicate(payload, timeout=0.5)
            break
        except subprocess.TimeoutExpired:
            payload = None
            # resend now and then: a signal that lands before the driver's handler only
            # stops the next point
            if stop.is_set() and (signalled is None or time.monotonic() - signalled > 2.0):
                proc.send_signal(signal.SIGTERM)
                signalled = time.monotonic()
    for line in reversed(out.splitlines()):
        if line.startswith(RESULT_MARK):
            return json.loads(line[len(RESULT_MARK):])
    tail = " | ".join(err.strip().splitlines()[-3:])
    status = "interrupted" if signalled is not None and os.path.exists(spec["config"]["output"]) \
        else "failed"
    return point_result(spec, status, kind="error",
                        error=f"the point's process exited with code {proc.returncode}: {tail}")


class DaskExecutor(Executor):
    """Points sent to a running Dask distributed scheduler (see the package docstring)."""

    def __init__(self, address=None, scheduler_file=None):
        import uuid
        key, value = ("--scheduler-file", scheduler_file) if scheduler_file else \
            ("--scheduler", address)
        try:
            from dask.distributed import Client, Event
        except ImportError:
            raise ConfigError(key, value, 'needs dask distributed: pip install '
                              '"sheargear[sweep]" (in a source checkout: pip install -e '
                              '".[sweep]")') from None
        try:
            self.client = (Client(scheduler_file=scheduler_file, timeout=30)
                           if scheduler_file else Client(address, timeout=30))
        except (OSError, ValueError) as e:   # TimeoutError is an OSError
            raise ConfigError(key, value, f"cannot connect to the scheduler "
                                          f"({type(e).__name__}: {e})") from None
        self.kind = f"dask scheduler {self.client.scheduler.address}"
        self.stop_name = f"sheargear-sweep-stop-{uuid.uuid4().hex}"
        self.stop = Event(self.stop_name, client=self.client)
        self.futures = {}
        self._uuid = uuid.uuid4().hex[:8]

    def n_workers(self):
        return len(self.client.scheduler_info().get("workers", {}))

    def has_room(self):
        return True      # the scheduler queues them

    def busy(self):
        return bool(self.futures)

    def submit(self, spec):
        key = f"sheargear-{spec['name']}-{spec['attempt']}-{self._uuid}"
        fut = self.client.submit(_dask_task, spec, self.stop_name, key=key, pure=False)
        self.futures[key] = (spec, fut)

    def poll(self, timeout):
        deadline = time.monotonic() + timeout
        while True:
            done = [k for k, (_, f) in self.futures.items() if f.done()]
            if done or time.monotonic() >= deadline:
                break
            time.sleep(0.05)
        out = []
        for k in done:
            spec, fut = self.futures.pop(k)
            if fut.status == "finished":
                res = fut.result()
            elif fut.status == "cancelled":
                res = point_result(spec, "died", kind="error", error="cancelled")
            else:
                exc = fut.exception()
                res = point_result(spec, "died", kind="error",
                                   error=f"{type(exc).__name__}: {exc}")
            out.append((spec, res))
        return out

    def interrupt(self):
        self.stop.set()

    def kill(self):
        self.client.cancel([f for _, f in self.futures.values()], force=True)

    def close(self):
        with contextlib.suppress(Exception):   # closing a lost connection
            self.client.close()
