"""one run: a strain ramp from a config to its HDF5 file and summary row.

`run(config)` checks its input and output and takes the output's lock (preflight.py), builds
the simulation and compiles its kernels (or loads them from the cache) before it writes
anything, creates the file or marks it resumed, and then is a plain loop (_loop). In this
order, until the planned number of ticks is done:
  1. advance the simulation to the next event tick: the next sample, snapshot or clock
     checkpoint, the end, or a chunk of ~0.25 s of work, whichever comes first (short enough
     for the progress bar and for signals to be seen; where chunks end never changes the
     trajectory, see Simulation.run);
  2. on a sample tick, record observables.sample; on a snapshot tick, keep a copy of
     (x, y, theta) (the writer, _RunFile, reads the state and never changes it);
  3. on SIGINT or SIGTERM, stop;
  4. on a checkpoint tick (every checkpoint_strain of clock, at its multiples) or after
     checkpoint_minutes of wall time since the last checkpoint, commit the buffered rows and
     the state to the file (output.commit).
Ticks fire by the triggers of triggers.py, which depend on the tick alone. At the end (or the
stop) the buffered rows and the state are committed; a complete run then summarises the
steady state, writes the CSV, and only then marks the file complete (so that a complete file
always has its CSV); a stopped one is marked interrupted.
The whole run holds the output's lock (transaction.lock): one writer per file. A transaction
that cannot be written (disk full, the file moved or deleted) stops the run with RunError, the
file keeping its last checkpoint.
The run's clock is the integer tick counter (config.RunConfig.per_step); the strain (time for
gamma_dot = 0, a pure relaxation) stored with each sample and snapshot is the exact decimal
value of its tick (RunConfig.clock_at). A checkpoint holds the integrator's whole state
(simulation.IntegratorState), so a resumed run goes on bit for bit as if never stopped.
"""

import os
import signal
import sys
import time
from dataclasses import dataclass

import numpy as np

from sheargear.analysis.observables import sample
from sheargear.analysis.summary import COSTS, summarize, write_csv
from sheargear.config import ConfigError
from sheargear.kernels.layout import TICKED
from sheargear.model.initial import PlacementError
from sheargear.model.preparation import prepare_state
from sheargear.model.simulation import BoxTooSmall, Simulation, Unstable

from . import fields, output, preflight, progress, signals, transaction, triggers
from .output import COMPLETE, FAILED, INTERRUPTED

# Seconds of start-up (placement, compilation or cache load) after which a run says that it is
# compiling: a warm start takes ~0.5 s, a cold one about a minute of silence otherwise.
COMPILE_NOTE_S = 2.0
# Wall seconds between progress lines of a run whose stderr is not a terminal (batch jobs).
LOG_EVERY_S = 600.0
# The longest chunk of the step loop: CHUNK_STEPS of the scheme's largest steps, or
# CHUNK_TICKS ticks where that is more (the fixed-step schemes, one tick a step) (_chunk_after).
CHUNK_STEPS = 1024
CHUNK_TICKS = 1 << 20


class RunError(RuntimeError):
    """A run that cannot go on (unstable integration); the last checkpoint is kept."""


@dataclass
class RunResult:
    status: str            # COMPLETE or INTERRUPTED
    path: str
    summary: dict | None
    steps: int             # integration steps this call took (adaptive: accepted steps)
    wall: float
    signal: int | None = None


def summary_path(path):
    """The CSV beside the HDF5 file: run.h5 -> run.h5.summary.csv (the whole file name, so
    that run.h5 and run.hdf5 never share one)."""
    return f"{path}.summary.csv"


def _not_started(path):
    return (f"SIGINT: stopped before the first step; {path} "
            + ("unchanged" if os.path.exists(path) else "not created"))


def run(config, resume=False, force=False, quiet=False, log=None, initial_pos=None,
        exit_at_start=False, log_every=None, extend=False, start=None, watch=None):
    """Run the config's strain ramp to its output file; see the module docstring for the order.

    Raises ConfigError for anything wrong with the input or the output path (nothing written;
    also when another process writes the output: its lock, transaction.lock, is held for the
    whole run), RunError when the integration goes unstable or the file cannot be written (disk
    full, moved or deleted: it keeps its last checkpoint).
    initial_pos: (N, 3) [D, D, rad] state inside the box that a new run starts from at step 0
    instead of a random placement (sweep ladders); a resumed run continues its checkpoint.
    start: a start.Start, another run's state for a new run (positions made at start-up).
    exit_at_start: SIGINT before the first step ends the process (exit 130) instead of raising
    KeyboardInterrupt (the command line; see signals.exit_on_sigint).
    log_every: seconds of wall time between progress lines when stderr is not a terminal
    (None: LOG_EVERY_S; inf: none; a line at each checkpoint all the same).
    extend: continue the complete run at the output (this config to a smaller total:
    preflight.check_extend) to the config's total, bit for bit as if asked for it at once.
    watch: told the clock after every advance, watch(clock, total) (a sweep's point reports
    its progress with it); a watched run writes its batch lines to log even when quiet
    (progress.Progress).
    """
    log = log or (lambda msg: print(msg, file=sys.stderr))
    path = str(config.output)
    preflight.check_dir(path, summary_path(path))
    held = preflight.take_lock(path)
    try:
        return _run(config, resume, force, quiet, log, (initial_pos, start), exit_at_start,
                    held, LOG_EVERY_S if log_every is None else float(log_every), extend,
                    watch)
    finally:
        held.release()


def _summarise(config, path, sim=None, wall=float("nan")):
    """The steady-state summary row of the file's time series, ending with the run's costs
    (summary.COSTS: the simulation's step and force-evaluation counters, the wall time)."""
    ts = output.read_timeseries(path)
    row = summarize(ts, config.to_dict(), config.transient if config.gamma_dot > 0 else 0.0)
    nan = float("nan")
    row.update(integration_steps=sim.steps_taken if sim is not None else nan,
               force_evaluations=sim.force_evaluations if sim is not None else nan,
               rejected_steps=sim.rejected_steps if sim is not None else nan,
               wall_seconds=wall)
    return row


def _stored_row(config, path):
    """The summary row of a complete run file, as the run wrote it into its CSV: recomputed
    from the time series, with the run's wall time and any analysis_* values from /summary."""
    row = _summarise(config, path)
    with output.open_run(path) as f:
        stored = dict(f["summary"].attrs)
    row.update({k: stored.get(k, float("nan")) for k in COSTS})
    row["wall_seconds"] = float(row["wall_seconds"])
    row.update({k: repr(float(v)) for k, v in stored.items() if k.startswith("analysis_")})
    return row


def _write_summary(row, path):
    """The summary CSV, written whole (summary.write_csv: a temporary file, then a rename);
    RunError when it cannot be written."""
    try:
        write_csv([row], summary_path(path))
    except OSError as e:
        raise RunError(f"cannot write the summary {summary_path(path)} ({e.strerror}); {path} "
                       "holds the whole run: run again with --resume to write it") from None


def _write_missing_csv(config, path, log):
    """A complete run whose summary CSV is missing: write it, run nothing."""
    try:
        row = _stored_row(config, path)
    except output.CorruptCheckpoint as e:
        raise ConfigError("output", path, f"corrupted: {e}; use --force to start "
                          "over") from None
    _write_summary(row, path)
    log(f"{path} holds a complete run whose summary CSV was missing: wrote "
        f"{summary_path(path)}")
    return RunResult(COMPLETE, path, row, 0, 0.0)


def _set_threads(threads):
    """Numba's thread count for the run (0: leave it), or ConfigError beyond the machine's."""
    if not threads:
        return
    import numba
    if threads > numba.config.NUMBA_NUM_THREADS:
        raise ConfigError("threads", threads,
                          f"at most {numba.config.NUMBA_NUM_THREADS} on this machine")
    numba.set_num_threads(threads)


def _simulation(config, system, ck, initial_pos):
    """The run's Simulation: at the checkpoint ck, at initial_pos (step 0), or from a prepared
    state (preparation.prepare_state from the config's seed)."""
    kw = {"gamma_dot": config.gamma_dot, "dt": config.dt, "integrator": config.integrator,
          "skin": config.skin, "tol": config.tol, "error_norm": config.error_norm,
          "pair_kernel": config.pair_kernel, "rkc_damping": config.rkc_damping,
          "stability": config.stability,
          "tick": config.tick if config.integrator in TICKED else None}
    if ck is not None:
        return Simulation(system, state=ck["state"], **kw)
    if initial_pos is not None:
        return Simulation(system, pos=preflight.start_state(initial_pos, system), step=0, **kw)
    return Simulation(system, pos=prepare_state(system, config.seed), **kw)


def _start_up(config, system, ck, initial, quiet, log, exit_at_start, held):
    """The Simulation, its kernels compiled (or loaded from the cache) before anything is
    written: Ctrl-C during a first run's minute of compilation stops at once, the file not yet
    created or changed; initial: run()'s (initial_pos, start). None when SIGINT came first
    (KeyboardInterrupt, not exit_at_start)."""
    path = str(config.output)
    note = progress.compile_note(COMPILE_NOTE_S, log, quiet)

    def stopped_at_start():
        log(_not_started(path))
        held.release()   # exits at once next: no lock file is left behind

    try:
        with signals.exit_on_sigint(exit_at_start, stopped_at_start):
            initial_pos, start = initial
            if start is not None and ck is None:
                initial_pos = start.positions(system, log)
            sim = _simulation(config, system, ck, initial_pos)
            sim.compile()
    except PlacementError as e:
        raise ConfigError("phi", config.phi, f"cannot be reached without crossing spines "
                          f"({e.reason}); lower it") from None
    except BoxTooSmall as e:
        raise ConfigError("N", config.N, str(e)) from None
    except KeyboardInterrupt:
        log(_not_started(path))
        return None
    finally:
        note.cancel()
    return sim


def _create(config, system, origin):
    """The new run file, made under a temporary name and renamed into place; its identity."""
    path = str(config.output)
    tmp = f"{path}.creating"
    try:
        output.create(tmp, config.to_dict(), system, config.n_steps, origin)
        os.replace(tmp, path)
    except output.WriteFailed as e:
        raise RunError(f"{e}; nothing was run") from None
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return transaction.identity(path)


def _resume(config, sim, ck, ident, log):
    """Mark the run file running again (output.begin_resume) and say where the run goes on."""
    path = str(config.output)
    try:
        if output.begin_resume(path, ident, log):
            log(f"{path}: dropped the analysis of the partial run (run sheargear "
                "analyze again when it is complete)")
    except output.WriteFailed as e:
        raise RunError(f"{e} (stopped at {progress.position(config, sim)})") from None
    except BlockingIOError as e:
        raise RunError(f"{e.strerror}; nothing was run") from None
    log(f"resuming {path} at {progress.position(config, sim)}")
    if not (np.array_equal(sim.pos, ck["pos"]) and np.array_equal(sim.turns, ck["turns"])):
        log(f"the resumed state differs from the checkpoint's by up to "
            f"{np.abs(sim.pos - ck['pos']).max():.3g} (another machine or numba "
            "version?): the run goes on from its stored trajectory, but no longer bit "
            "for bit as an uninterrupted run here")


def _extend(config, system, sim, ident, log):
    """Rewrite the complete run file's config for the longer run (output.begin_extend): the
    same file, its datasets grown from its last checkpoint, the run's final state."""
    try:
        output.begin_extend(str(config.output), config.to_dict(), system, config.n_steps,
                            ident, log)
    except output.WriteFailed as e:
        raise RunError(f"{e}; nothing was run") from None
    log(f"extending {config.output} from {config.clock} {config.clock_at(sim.step_count):.6g} "
        f"to {config.total:.6g}")


class _RunFile:
    """The run's writer: buffers samples and snapshots read from the simulation and commits
    them with its state to the file (output.commit). It reads the simulation, never changes
    it. Every failed transaction becomes a RunError naming where the run stopped."""

    def __init__(self, config, ident, log, wall=0.0):
        self.config, self.path, self.ident, self.log = config, str(config.output), ident, log
        self.samples, self.snapshots = [], []
        self.wall0, self.started = wall, time.monotonic()

    def wall(self):
        """The run loop's wall seconds over all the run's starts: the earlier ones' up to
        their last checkpoint (stored with it), and this one's so far."""
        return self.wall0 + time.monotonic() - self.started

    def _clock_at(self, n):
        return self.config.clock_at(n) if self.config.gamma_dot > 0 else 0.0

    def sample(self, sim):
        """Buffer observables.sample at the state, with its tick and exact clock value."""
        row = sample(sim)
        row["strain"] = self._clock_at(sim.step_count)
        row["step"] = sim.step_count
        self.samples.append(row)

    def snapshot(self, sim):
        """Buffer a copy of (x, y, theta) with its tick and exact clock value, and the
        config's snapshot_fields measured there (fields.measure: sim is not changed)."""
        n = sim.step_count
        extra = ((fields.measure(sim, self.config.snapshot_fields),)
                 if self.config.snapshot_fields else ())
        self.snapshots.append((n, self._clock_at(n), sim.pos.copy(), *extra))

    def drop(self):
        """Forget the buffered rows (a failed integration: they are not the run's)."""
        self.samples, self.snapshots = [], []

    def commit(self, sim):
        """One checkpoint: the buffered rows and the state at sim's clock."""
        try:
            output.commit(self.path, self.samples, self.snapshots, sim.pos, sim.turns,
                          sim.state(), sim.rebuilds, ident=self.ident, say=self.log,
                          wall=self.wall())
        except BlockingIOError as e:
            raise RunError(f"{e.strerror}; it keeps its last checkpoint (continue with "
                           "--resume)") from None
        except output.WriteFailed as e:
            raise self._failed(e, sim) from None
        self.drop()

    def summarise(self, sim, wall):
        """The steady-state summary row of the file (_summarise); RunError if the path no
        longer names the run's file (deleted or moved since the last checkpoint)."""
        try:
            return _summarise(self.config, self.path, sim, wall)
        except (OSError, output.CorruptCheckpoint):
            why = transaction.gone(self.path, self.ident)
            if why is None:
                raise
            raise RunError(f"{why} (stopped at {progress.position(self.config, sim)})") from None

    def mark(self, sim, status, summary=None):
        """The file's status (and the summary's scalars), output.set_status."""
        try:
            output.set_status(self.path, status, summary, ident=self.ident, say=self.log)
        except output.WriteFailed as e:
            raise self._failed(e, sim) from None

    def _failed(self, e, sim):
        return RunError(f"{e} (stopped at {progress.position(self.config, sim)})")


@dataclass(frozen=True)
class _Triggers:
    """When the loop samples, snapshots and checkpoints (triggers.py)."""
    sample: triggers.Periodic
    snapshot: triggers.Periodic | triggers.Never
    checkpoint: triggers.Periodic | triggers.Never   # by the clock
    wall: triggers.WallClock                         # by wall time

    @classmethod
    def of(cls, config):
        return cls(triggers.every(config.sample_steps), triggers.every(config.snapshot_steps),
                   triggers.every(config.checkpoint_steps),
                   triggers.WallClock(60.0 * config.checkpoint_minutes))

    def next_event(self, n):
        """The first tick after n at which the run samples, snapshots or checkpoints by clock."""
        return min(t.next_after(n) for t in (self.sample, self.snapshot, self.checkpoint))


def _record(sim, when, writer, shown=None):
    """Sample and snapshot at sim's tick, as the triggers say (a sample also to the
    progress display, shown, for its lines)."""
    n = sim.step_count
    if when.sample(n):
        writer.sample(sim)
        if shown is not None:
            shown.sampled(writer.samples[-1])
    if when.snapshot(n):
        writer.snapshot(sim)


def _chunk_after(chunk, elapsed, step_ticks):
    """The next chunk's ticks: ~0.25 s of work, from the last chunk's elapsed seconds
    (responsive to signals and the progress bar, negligible call overhead), at least 16
    ticks, at most CHUNK_STEPS of the scheme's largest steps (step_ticks) or CHUNK_TICKS,
    whichever is more. Where chunks end never changes the trajectory (Simulation.run), so wall
    time may decide it; but a chunk that ends inside a step of a scheme with a step controller
    is reached by a branch of extra steps, so the cap lets a chunk span many of its steps."""
    if elapsed > 0:
        cap = max(CHUNK_TICKS, CHUNK_STEPS * step_ticks)
        return int(min(max(16, chunk * 0.25 / elapsed), cap))
    return chunk


def _loop(sim, total, when, writer, sigs, shown):
    """Advance sim to tick total; the caught signal's number if one stopped it, else None.

    Each pass, in this order: advance to the next event tick (the next sample, snapshot or
    clock checkpoint, the end, or a chunk's worth of ticks, whichever comes first); sample and
    snapshot there as the triggers say; show the progress (progress.Progress); stop if a
    signal came; checkpoint if the clock or the wall-clock trigger fires.
    """
    chunk = 64
    while sim.step_count < total:
        s = sim.step_count
        target = min(total, s + chunk, when.next_event(s))
        tic = time.monotonic()
        # checked every step: a non-finite coordinate carried into the next step's
        # neighbour-list build would index its cells out of bounds
        sim.run(target - s, check_every=1)
        chunk = _chunk_after(chunk, time.monotonic() - tic, sim.max_ticks)
        _record(sim, when, writer, shown)
        shown.advanced(sim)
        if sigs.caught is not None:
            return sigs.caught
        if when.checkpoint(sim.step_count) or when.wall():
            writer.commit(sim)
            when.wall.reset()
            shown.checkpoint(sim)
    return None


def _ramp(config, sim, writer, sigs, fresh, shown):
    """The strain ramp into the run file: (caught signal or None, summary row or None, this
    start's wall seconds).

    A fresh run's first checkpoint holds the step-0 sample and snapshot: a checkpoint at step s
    then always holds those of steps 0..s, so a resume never records one twice or never. At
    the end: commit; then, for a complete run, the summary CSV first and the status complete
    after it (a file marked complete always has its CSV beside it; killed in between, the file
    is still "running" at its last step: --resume ends it). An unstable integration marks the
    file failed, its last checkpoint kept, and raises RunError.
    """
    path, t0 = str(config.output), time.monotonic()
    when = _Triggers.of(config)
    try:
        if fresh:
            _record(sim, when, writer, shown)
            writer.commit(sim)
            when.wall.reset()
        try:
            caught = _loop(sim, config.n_steps, when, writer, sigs, shown)
        except Unstable as e:
            shown.close()
            writer.drop()
            writer.mark(sim, FAILED)
            raise RunError(f"{e}; {path} keeps its last checkpoint") from None
        shown.close()
        writer.commit(sim)
        wall = time.monotonic() - t0
        if caught is not None:
            writer.mark(sim, INTERRUPTED)
            return caught, None, wall
        row = writer.summarise(sim, writer.wall())
        _write_summary(row, path)
        writer.mark(sim, COMPLETE, {k: v for k, v in row.items() if v is not None})
        return None, row, wall
    finally:
        shown.close()


def _run(config, resume, force, quiet, log, initial, exit_at_start, held, log_every,
         extend, watch):
    """run() with the output's lock held: set-up, the ramp (_ramp, its loop _loop), the
    closing lines."""
    from sheargear.runs.lock import describe
    path, start = str(config.output), initial[1]
    mode = preflight.check_output(config, resume, force, summary_path(path), extend)
    if held.previous and held.previous.get("pid") != os.getpid():
        log(f"{path}: took over the lock left by {describe(held.previous)}, no longer running")
    if mode == "csv":
        return _write_missing_csv(config, path, log)
    _set_threads(config.threads)
    system = config.system()
    # read and checked before the file is touched
    goes_on = mode in ("resume", "extend")
    ck = preflight.checkpoint_to_resume(config, system, path) if goes_on else None
    ident = transaction.identity(path) if goes_on else None
    sim = _start_up(config, system, ck, initial, quiet, log, exit_at_start, held)
    if sim is None:
        return RunResult(INTERRUPTED, path, None, 0, 0.0, signal.SIGINT)
    tick0, taken0 = sim.step_count, sim.steps_taken
    # from here on SIGINT and SIGTERM are flags that the loop checks (the kernels are compiled:
    # no step is long), so the file is never left half-made, up to the summary and its CSV
    with signals.Signals() as sigs:
        if mode == "new":
            ident = _create(config, system, None if start is None else start.attrs())
        else:
            if mode == "extend":
                _extend(config, system, sim, ident, log)
            _resume(config, sim, ck, ident, log)
        shown = progress.Progress(config, sim, quiet, log, log_every, watch=watch)
        writer = _RunFile(config, ident, log, 0.0 if ck is None else ck["wall"])
        caught, row, wall = _ramp(config, sim, writer, sigs, ck is None, shown)
        late = sigs.caught   # a signal after the last step: the run is whole, say so
    done = sim.steps_taken - taken0
    if caught is not None:
        progress.stopped(config, sim, caught, log)
        return RunResult(INTERRUPTED, path, None, done, wall, caught)
    progress.finished(sim, config, row, done, sim.step_count - tick0, wall, late, quiet, log,
                      summary_path(path))
    return RunResult(COMPLETE, path, row, done, wall, late)
