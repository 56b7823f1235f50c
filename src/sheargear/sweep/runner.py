"""the sweep loop: points to an executor in ladder order, retries, Ctrl-C, the summary.

`run_sweep` refuses a sweep with a point that is not a valid run config before anything is
written, then holds the directory's lock for the whole run. In this order: plan every point
from what its file holds (refusing changes), write the manifest and summary.csv, then until
no point is ready or running: submit the ready points the executor has room for, take the
results that arrived (a finished ladder point makes its successor ready, a passing failure is
retried first), rewrite the manifest and summary.csv, and on SIGINT or SIGTERM stop every
running point with its checkpoint. Last, one summary line (exit code in the package
docstring).
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import signal
import sys
import time
from collections import deque

import click

from sheargear.config import ConfigError
from sheargear.sweep.executor import (
    DaskExecutor,
    LocalExecutor,
    available_cores,
    point_spec,
)
from sheargear.sweep.files import (
    LOG,
    SUMMARY,
    atomic_write,
    directory_lock,
    log_line,
    progress_path,
)
from sheargear.sweep.plan import (
    ACTION,
    DONE,
    FAILED,
    INTERRUPTED,
    PENDING,
    RUNNING,
    PointState,
    check_points,
    inspect_file,
    ladder_root,
    manifest_points,
    plan_points,
    read_manifest,
    sweep_points,
    write_manifest,
)
from sheargear.sweep.progress import SweepProgress
from sheargear.sweep.spec import Sweep

__all__ = ["EXIT_SIGNAL", "run_sweep", "write_summary"]

EXIT_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143}


# ----------------------------------------------------------------------------------------------
# summary.csv
# ----------------------------------------------------------------------------------------------

def write_summary(sw: Sweep, points, states):
    """summary.csv: the finished points' rows (point name, axis values, run summary), in sweep
    order; columns are the union of the rows' keys in first-seen order."""
    from sheargear.analysis import summary
    rows = []
    for p in points:
        r = states[p.index].row
        if states[p.index].status == DONE and r is not None:
            out = {"point": p.name}
            out.update(p.params)
            out.update(r)  # the summary's own value wins where a column is both (phi, N)
            for k in summary.FILE_ONLY:   # as in the runs' own CSVs
                out.pop(k, None)
            rows.append(out)
    path = os.path.join(sw.output_dir, SUMMARY)
    if not rows:
        if os.path.exists(path):   # e.g. --force reruns every point: no finished row yet
            os.remove(path)
        return
    fields = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, restval="")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    atomic_write(path, buf.getvalue())


def _stored_row(point):
    """The summary row of a complete file: its .summary.csv, or recomputed from the file."""
    from sheargear.analysis import summary
    from sheargear.runs import driver, output
    try:
        with open(driver.summary_path(point.file), newline="") as fh:
            rows = list(csv.DictReader(fh))
        if len(rows) == 1:
            return rows[0]
    except OSError:
        pass
    cfg = point.config
    row = summary.summarize(output.read_timeseries(point.file), cfg.to_dict(),
                            cfg.transient if cfg.gamma_dot > 0 else 0.0)
    with output.open_run(point.file) as f:
        row.update({k: f["summary"].attrs.get(k, float("nan")) for k in summary.COSTS})
    return {k: v for k, v in row.items() if k not in summary.FILE_ONLY}


def _count(row, key):
    """An integer count of a summary row (numbers, or strings read from a CSV), or '?'."""
    try:
        return str(int(float(row[key])))
    except (KeyError, TypeError, ValueError, OverflowError):
        return "?"


def _done_line(cfg, res):
    """'done in 146.8 s on host: strain 30, 408806 steps, 817612 force evaluations, 2.78e+03
    steps/s': the point's clock, the whole run's integration steps and force evaluations (its
    summary row), the rate of this attempt's steps."""
    row = res.get("summary") or {}
    rate = res["steps"] / max(res["wall"], 1e-9)
    return (f"done in {res['wall']:.1f} s on {res.get('host')}: {cfg.clock} {cfg.total:.6g}, "
            f"{_count(row, 'integration_steps')} steps, {_count(row, 'force_evaluations')} "
            f"force evaluations, {rate:.3g} steps/s")


def _echo(msg, quiet=False):
    if not quiet:
        from tqdm import tqdm
        tqdm.write(msg, file=sys.stderr)


# ----------------------------------------------------------------------------------------------
# The run's bookkeeping
# ----------------------------------------------------------------------------------------------

class _Signals:
    """SIGINT/SIGTERM in the main thread -> counted, the first one remembered."""

    def __init__(self):
        self.count, self.first, self._old = 0, None, {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: no signal handling
                pass
        return self

    def _handle(self, signum, frame):
        self.count += 1
        self.first = self.first or signum

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)


def _initial_states(points, on_disk, manifest, log_path):
    """{index: PointState} before anything runs: done points with their stored rows, invalid
    ones failed, the others pending with their planned action."""
    old = manifest_points(manifest)
    states = {}
    for p in points:
        s = PointState(attempts=int(old.get(p.name, {}).get("attempts") or 0))
        if p.config is None:
            s.status, s.error = FAILED, p.error
        else:
            state, _ = on_disk[p.index]
            s.action = ACTION[state]
            if state == "complete":
                s.status = DONE
                e = old.get(p.name, {})
                s.wall, s.host = e.get("wall_seconds"), e.get("host")
                try:
                    s.row = _stored_row(p)
                except Exception as err:  # noqa: BLE001 - unreadable after all: rerun it
                    s.action, s.status = "rerun", PENDING
                    log_line(log_path, f"{p.name}: complete file has no readable summary "
                                       f"({err}); rerunning")
        states[p.index] = s
    return states


class _Run:
    """One invocation over a sweep's points: their states, the points ready to start (a ladder
    point once its predecessor is done), and what a result does to them."""

    def __init__(self, sw, points, states, log_path, quiet, log_every):
        self.sw, self.points, self.states = sw, points, states
        self.log_path, self.quiet, self.log_every = log_path, quiet, log_every
        self.successors = {p.prev: p.index for p in points if p.prev is not None}
        for p in points:
            if states[p.index].status == FAILED:
                self.block_successors(p.index,
                                      f"not run: its ladder predecessor {p.name} failed")
        self.todo = [p.index for p in points if states[p.index].status == PENDING]
        self.ready = deque(i for i in self.todo if points[i].prev is None
                           or states[i].action == "resume"
                           or states[points[i].prev].status == DONE)
        self.shown = None   # the SweepProgress of the loop

    def log(self, message):
        log_line(self.log_path, message)

    def write(self):
        write_manifest(self.sw, self.points, self.states)
        write_summary(self.sw, self.points, self.states)

    def block_successors(self, i, why):
        """Fail the ladder points after i that needed its final state; return how many."""
        j, n = self.successors.get(i), 0
        while j is not None:
            sj = self.states[j]
            if sj.status == PENDING and sj.action != "resume":
                sj.status, sj.error = FAILED, why
                n += 1
            else:
                break
            j = self.successors.get(j)
        return n

    def start_ready(self, pool):
        """Submit the ready points the executor has room for; return their indices."""
        submitted = []
        while self.ready and pool.has_room():
            i = self.ready.popleft()
            p, s = self.points[i], self.states[i]
            mode = self._mode(p, changed=s.action == "changed")
            s.action = "retry"   # a further attempt goes by what its file holds
            if mode == "skip":  # its file was completed after all (a lost result)
                self.finish(i, {"status": "complete", "wall": 0.0, "steps": 0,
                                "summary": _stored_row(p), "host": s.host}, stopping=False)
                continue
            s.attempts += 1
            s.tries_now += 1
            s.status, s.error = RUNNING, None
            with contextlib.suppress(OSError):   # a stopped sweep's: not this attempt's
                os.remove(progress_path(p.file))
            pool.submit(point_spec(self.sw, p, self.points, mode, s.attempts,
                                   self.log_every))
            submitted.append(i)
        return submitted

    def _mode(self, p, changed=False):
        """The driver mode of the point's next attempt (new, resume, force) from what its file
        holds now, or skip when it is complete; changed: start over whatever the file holds."""
        state, detail = inspect_file(p)
        if changed and state != "corrupt":
            return "force" if state != "missing" else "new"
        if state == "corrupt":
            os.replace(p.file, p.file + ".corrupt")
            self.log(f"{p.name}: unreadable file ({detail}); kept as "
                     f"{os.path.basename(p.file)}.corrupt, rerunning")
            return "new"
        return {"missing": "new", "resumable": "resume", "complete": "skip"}.get(state, "force")

    def finish(self, i, res, stopping):
        """Take point i's result: done (its ladder successor gets ready), not started, stopped,
        retried (a passing failure, within the retries) or failed."""
        p, s = self.points[i], self.states[i]
        s.host = res.get("host")
        status = res["status"]
        with contextlib.suppress(OSError):   # left by a process that died
            os.remove(progress_path(p.file))
        if status == "complete":
            # the run's wall time over all its starts (its summary's), not this attempt's
            wall = (res["summary"] or {}).get("wall_seconds", res["wall"])
            s.status, s.wall, s.row, s.error = DONE, wall, res["summary"], None
            self.log(f"{p.name}: {_done_line(p.config, res)}")
            self.shown.end(i)
            j = self.successors.get(i)
            if (j is not None and self.states[j].status == PENDING and not stopping
                    and j not in self.ready):
                self.ready.append(j)
        elif status == "not_started":   # the stop reached its worker first
            s.attempts -= 1
            s.tries_now -= 1
            s.status = PENDING
        elif status == "interrupted" or (status == "died" and stopping):
            # stopped with its checkpoint written (or killed: the file keeps the last one)
            s.status = INTERRUPTED if os.path.exists(p.file) else PENDING
            self.log(f"{p.name}: {s.status}" + (f" ({res['error']})" if res.get("error")
                                                else ""))
        else:
            self._failed(i, res, stopping)

    def _failed(self, i, res, stopping):
        p, s = self.points[i], self.states[i]
        s.error = res.get("error") or "failed"
        s.wall = res.get("wall")
        if res.get("kind") == "error" and s.tries_now <= self.sw.retries and not stopping:
            s.status = PENDING
            self.log(f"{p.name}: failed (attempt {s.tries_now} of {self.sw.retries + 1}): "
                     f"{s.error}; retrying")
            self.ready.appendleft(i)
            return
        s.status = FAILED
        self.log(f"{p.name}: failed: {s.error}")
        _echo(f"failed: {p.name}: {s.error}", self.quiet)
        self.shown.end(i, 1 + self.block_successors(
            i, f"not run: its ladder predecessor {p.name} failed"))


# ----------------------------------------------------------------------------------------------
# The loop
# ----------------------------------------------------------------------------------------------

def _stop(run, sigs, pool, running, forwarded_at):
    """Forward a stop to the executor: at once on the first signal, repeated every 2 s (a
    signal that landed before a run installed its handler), a kill on the second. Returns
    when it was last forwarded."""
    if forwarded_at is None:
        name = signal.Signals(sigs.first).name
        run.log(f"{name}: stopping; {running} running points write their checkpoints")
        _echo(f"{name}: stopping; waiting for {running} running points to write their "
              "checkpoints (Ctrl-C again to kill them)", run.quiet)
        run.ready.clear()
        pool.interrupt()
        return time.monotonic()
    if sigs.count >= 2:
        pool.kill()
    elif time.monotonic() - forwarded_at > 2.0:
        pool.interrupt()
        return time.monotonic()
    return forwarded_at


def _loop(run, pool):
    """Run the points until none is ready or running; the signal that stopped it, or None."""
    from sheargear.runs.driver import LOG_EVERY_S
    run.shown = SweepProgress(len(run.todo), run.quiet, run.log_path,
                              LOG_EVERY_S if run.log_every is None else run.log_every)
    running = set()
    forwarded_at = None
    sigs = _Signals()
    with sigs:
        while True:
            if sigs.count == 0:
                submitted = run.start_ready(pool)
                if submitted:
                    write_manifest(run.sw, run.points, run.states)
                running.update(submitted)
            finished = pool.poll(0.25)
            for spec, res in finished:
                running.discard(spec["index"])
                run.finish(spec["index"], res, stopping=sigs.count > 0)
            if finished:
                run.write()
            run.shown.poll({i: run.points[i].file for i in running})
            if sigs.count:
                forwarded_at = _stop(run, sigs, pool, len(running), forwarded_at)
            if not pool.busy() and (not run.ready or sigs.count):
                break
    run.shown.close()
    return sigs.first if sigs.count else None


def _report(sw, points, states, n_done_before, quiet, log_path):
    """The closing line (sweep.log, and stderr with the failures unless quiet)."""
    n = {k: sum(s.status == k for s in states.values())
         for k in (DONE, FAILED, INTERRUPTED, PENDING, RUNNING)}
    line = (f"sweep: {len(points)} points: {n[DONE]} done ({n_done_before} before), "
            f"{n[FAILED]} failed, {n[INTERRUPTED]} interrupted, {n[PENDING]} pending; "
            f"{os.path.join(sw.output_dir, SUMMARY)}")
    log_line(log_path, line)
    if not quiet:
        click.echo(line, err=True)
        for p in points:
            s = states[p.index]
            if s.status == FAILED:
                click.echo(f"  failed: {p.name}: {s.error}", err=True)
    return n[DONE]


def _run_locked(sw, points, force, quiet, pool, workers, log_every):
    manifest = read_manifest(sw.output_dir)
    on_disk = plan_points(sw, points, force, manifest)
    log_path = os.path.join(sw.output_dir, LOG)
    states = _initial_states(points, on_disk, manifest, log_path)
    run = _Run(sw, points, states, log_path, quiet, log_every)
    n_done_before = sum(states[p.index].status == DONE for p in points)
    run.write()
    for p in points:
        if p.note and states[p.index].status == PENDING:
            log_line(log_path, f"{p.name}: warning: {p.note}")
            _echo(f"warning: {p.name}: {p.note}", quiet)

    exit_signal = None
    if run.todo:
        own = pool is None
        if own:   # a ladder runs its points one after the other: one worker per ladder
            lanes = len({ladder_root(points, i) for i in run.todo})
            pool = LocalExecutor(min(workers, lanes), sw.threads_per_worker)
        log_line(log_path, f"sweep {sw.path or '(mapping)'}: {len(points)} points, "
                           f"{len(run.todo)} to run, {n_done_before} done before; {pool.kind}")
        try:
            exit_signal = _loop(run, pool)
        finally:
            if own:
                pool.close()
            run.write()

    n_done = _report(sw, points, states, n_done_before, quiet, log_path)
    if exit_signal is not None:
        return EXIT_SIGNAL.get(exit_signal, 1)
    return 0 if n_done == len(points) else 1


def _writable(output_dir):
    """Create output_dir; ConfigError if a file cannot be written there."""
    try:
        os.makedirs(output_dir, exist_ok=True)
        probe = os.path.join(output_dir, f".sweep-probe-{os.getpid()}")
        open(probe, "w").close()
        os.remove(probe)
    except OSError as e:
        raise ConfigError("output_dir", output_dir,
                          f"cannot be written ({e.strerror})") from None


def run_sweep(sw: Sweep, *, scheduler=None, scheduler_file=None, force=False, quiet=False,
              pool=None, log_every=None) -> int:
    """Run every point of the sweep that is not done; return the exit code (package
    docstring).

    scheduler / scheduler_file: a Dask scheduler's address or scheduler file (default: local
    worker processes). pool: an Executor (tests), closed at the end. log_every: seconds
    between progress lines (the sweep's, and each running point's besides one at its
    checkpoints) in sweep.log, and the sweep's on stderr off a terminal unless quiet (None:
    driver.LOG_EVERY_S; inf: only the last). Raises ConfigError for a bad sweep, a point that
    is not a valid run config (plan.InvalidPoints, before anything is written), an
    unreachable scheduler or a refused change (exit code 2: nothing is run).
    """
    points = sweep_points(sw)
    check_points(points)
    local = pool is None and scheduler is None and scheduler_file is None
    cores = available_cores()
    workers = sw.workers or max(1, cores // sw.threads_per_worker)
    if local and workers * sw.threads_per_worker > cores:
        raise ConfigError("workers", workers, f"times threads_per_worker = "
                                              f"{sw.threads_per_worker} must be at most the "
                                              f"{cores} cores available")
    if pool is None and (scheduler or scheduler_file):
        pool = DaskExecutor(scheduler, scheduler_file)   # connected before anything is written
    try:
        _writable(sw.output_dir)
        with directory_lock(sw.output_dir):
            return _run_locked(sw, points, force, quiet, pool, workers, log_every)
    finally:
        if pool is not None:
            pool.close()
