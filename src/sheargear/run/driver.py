"""one run: a strain ramp from a config to its HDF5 file and summary row.

`run(config)` compiles the kernels (or loads them from the cache) before it writes anything,
then is a plain loop. In this order, until the planned number of steps is done:
  1. advance the simulation to the next event (sample, snapshot, checkpoint, end), in chunks
     short enough for the progress bar and for signals to be seen (~0.25 s of work; where
     chunks end never changes the trajectory, see Simulation.run);
  2. on a sample step, record observables.sample (which never changes the state);
  3. on a snapshot step, keep a copy of (x, y, theta);
  4. every checkpoint_strain of strain or checkpoint_minutes of wall time, and on SIGINT or
     SIGTERM, commit the buffered rows and the state to the file (output.commit);
  5. at the end, commit, summarise the steady state, write the CSV, then mark the file
     complete (so that a complete file always has its CSV).
The whole run holds the output's lock (output.lock): one writer per file. A transaction that
cannot be written (disk full, the file moved or deleted) stops the run with RunError, the file
keeping its last checkpoint.
The run's clock is the integer tick counter (config.RunConfig.per_step); the strain (time for
gamma_dot = 0, a pure relaxation) stored with each sample and snapshot is the exact decimal
value of its tick (RunConfig.clock_at). A checkpoint holds the integrator's whole state
(simulation.IntegratorState), so a resumed run goes on bit for bit as if never stopped.
"""

import contextlib
import errno
import os
import signal
import sys
import tempfile
import threading
import time
from dataclasses import dataclass

import numpy as np

from . import output
from .config import ConfigError
from sheargear.model.initial import PlacementError
from sheargear.model.preparation import prepare_state
from sheargear.analysis.observables import sample
from sheargear.kernels import rkc
from sheargear.kernels.layout import TICKED
from sheargear.model.simulation import BoxTooSmall, Simulation, Unstable
from sheargear.analysis.summary import COSTS, format_table, summarize, write_csv

COMPLETE, INTERRUPTED, FAILED = "complete", "interrupted", "failed"

# Seconds of start-up (placement, compilation or cache load) after which a run says that it is
# compiling: a warm start takes ~0.5 s, a cold one about a minute of silence otherwise.
COMPILE_NOTE_S = 2.0

# What h5py raises for a file that is not HDF5, truncated or corrupted.
_UNREADABLE = (OSError, RuntimeError, KeyError, ValueError)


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


def _can_create_in(d):
    """Can a file be created in directory d? Tried, not asked: os.access answers yes to root
    in a read-only directory and for pseudo file systems such as /proc."""
    if not os.access(d, os.W_OK | os.X_OK):
        return False
    try:
        fd, probe = tempfile.mkstemp(prefix=".sheargear-probe-", dir=d)
    except OSError:
        return False
    os.close(fd)
    os.unlink(probe)
    return True


def _check_dir(path):
    """ConfigError unless a run file can be written at path (checked before its lock is taken)."""
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise ConfigError("output", path, f"the directory {d} does not exist")
    if not _can_create_in(d):
        raise ConfigError("output", path, f"the directory {d} is not writable")
    if os.path.isdir(path):
        raise ConfigError("output", path, "is a directory; give a file path such as run.h5")
    if os.path.isdir(summary_path(path)):
        raise ConfigError("output", path, f"its summary CSV {summary_path(path)} would "
                          "overwrite a directory; choose another output")


def _take_lock(path):
    """The output's lock (output.lock), or ConfigError naming the process that holds it."""
    from sheargear.run.lock import Busy, describe
    try:
        held = output.lock(path).acquire()
    except Busy as e:
        raise ConfigError("output", path, f"is being written by another sheargear process "
                          f"({describe(e.owner)}); wait for it to end or stop it (two writers "
                          "would mix their samples)") from None
    except OSError as e:
        raise ConfigError("output", path, f"its lock file {output.lock_path(path)} cannot be "
                          f"created ({e.strerror}); remove what is there") from None
    return held


def _check_output(config, resume, force):
    """What to do with the output path (its lock held): 'new', 'resume', or 'csv' (a complete
    run whose summary CSV is missing: write it); raise ConfigError otherwise."""
    path = str(config.output)
    if not os.path.exists(path):
        if resume:
            raise ConfigError("output", path, "nothing to resume there (no such file); check "
                              "the path, or leave out --resume to start a new run")
        return "new"
    try:
        attrs = output.read_attrs(path)
    except OSError as e:
        if e.errno == errno.EBUSY:   # another program writes it (output.open_run)
            raise ConfigError("output", path, f"{e.strerror}; close it there first") from None
        attrs = None
    except _UNREADABLE:
        attrs = None
    if attrs is None:
        raise ConfigError("output", path, "exists and cannot be read as a sheargear HDF5 file "
                          "(another file, or a corrupted one); choose another output (it is "
                          "never overwritten)")
    if "sheargear_version" not in attrs:
        raise ConfigError("output", path, "exists and is not a sheargear run file; "
                          "choose another output (it is never overwritten)")
    status = attrs.get("status", "")
    if force:
        return "new"
    if resume and status == COMPLETE and not os.path.exists(summary_path(path)):
        _check_same_config(config, attrs, path)
        return "csv"
    if resume and status != COMPLETE:
        try:   # tried, not asked: root passes os.access on an immutable file
            open(path, "r+b").close()
        except OSError as e:
            raise ConfigError("output", path, f"cannot be written ({e.strerror}); make it "
                              "writable to resume it (it is left as it is)") from None
        _check_same_config(config, attrs, path)
        return "resume"
    if status == COMPLETE:
        raise ConfigError("output", path, "holds a complete run; use --force to overwrite it "
                          "or choose another output")
    raise ConfigError("output", path, f"holds an unfinished run (status {status!r}); use "
                      "--resume to continue it or --force to start over")


def _check_same_config(config, attrs, path):
    import yaml
    from .config import load_config
    try:
        stored = yaml.safe_load(attrs["config"])
        old = load_config(stored).result_key()
    except (KeyError, TypeError, yaml.YAMLError, ConfigError) as e:
        raise ConfigError("output", path, f"corrupted: its stored config cannot be read "
                          f"({' '.join(str(e).split())}); use --force to start over") from None
    new = config.result_key()
    diff = [k for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
    if diff:
        what = ", ".join(f"{k}: {old.get(k)!r} there, {new.get(k)!r} here" for k in diff)
        raise ConfigError("output", path, f"its checkpoint is from another config ({what}); "
                          "use --force to start over or choose another output")


def _checkpoint_to_resume(config, system, path):
    """The output's last checkpoint (None if it has none), checked against the run before
    anything is written: ConfigError when it cannot be read or cannot be this run's."""
    def corrupted(why):
        return ConfigError("output", path, f"corrupted checkpoint: {why}; use --force to "
                           "start over")
    try:
        ck = output.read_checkpoint(path)
    except output.CorruptCheckpoint as e:
        raise corrupted(str(e).removeprefix(f"{path}: ")) from None
    if ck is None:
        return None
    pos, step = ck["pos"], ck["step"]
    if pos.shape != (system.N, 3):
        raise corrupted(f"positions of shape {pos.shape}, not ({system.N}, 3)")
    # outside the box the cell lists of the kernels would index out of bounds
    if not (np.all(pos[:, :2] >= 0.0) and np.all(pos[:, :2] <= system.L)):
        raise corrupted(f"positions outside the box [0, {system.L:.6g}]^2")
    if step > config.n_steps:
        raise corrupted(f"step {step} is beyond the run's {config.n_steps} steps")
    largest = int(config.dt // config.tick)   # Simulation.max_ticks
    k = ck["state"].controller
    if config.integrator == "rkc":   # the step is one field of the RKC controller's word
        k = int(rkc.unpack(k)[0])
    if config.integrator in TICKED and not 1 <= k <= largest:
        raise corrupted(f"an adaptive step of {k} ticks, outside [1, {largest}]")
    # a checkpoint at step s holds every sample and snapshot of the steps 0..s
    snap = config.snapshot_steps
    expected = (step // config.sample_steps + 1, step // snap + 1 if snap else 0)
    if (ck["n_samples"], ck["n_snapshots"]) != expected:
        raise corrupted(f"{ck['n_samples']} samples and {ck['n_snapshots']} snapshots at step "
                        f"{step}, where the run takes {expected[0]} and {expected[1]}")
    return ck


def _start_state(pos, system):
    """run()'s initial_pos as a float array, or ConfigError when it cannot be this system's."""
    pos = np.asarray(pos, dtype=np.float64)
    if (pos.shape != (system.N, 3) or not np.all(np.isfinite(pos))
            or not (np.all(pos[:, :2] >= 0.0) and np.all(pos[:, :2] <= system.L))):
        raise ConfigError("initial_pos", f"array of shape {pos.shape}",
                          f"must be finite ({system.N}, 3) positions inside the box "
                          f"[0, {system.L:.6g}]^2")
    return pos


def _not_started(path):
    return (f"SIGINT: stopped before the first step; {path} "
            + ("unchanged" if os.path.exists(path) else "not created"))


@contextlib.contextmanager
def _exit_on_sigint(enabled, say):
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


def _clock(sim):
    """The unit of the run's clock (step_count): an adaptive run counts ticks of dt_max / TICKS."""
    return "tick" if sim.adaptive else "step"


class _Signals:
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


def run(config, resume=False, force=False, quiet=False, log=None, initial_pos=None,
        exit_at_start=False):
    """Run the config's strain ramp to its output file; see the module docstring for the order.

    Raises ConfigError for anything wrong with the input or the output path (nothing written;
    also when another process writes the output: its lock, output.lock, is held for the whole
    run), RunError when the integration goes unstable or the file cannot be written (disk
    full, moved or deleted: it keeps its last checkpoint).
    initial_pos: (N, 3) [D, D, rad] state inside the box that a new run starts from at step 0
    instead of a random placement (sweep ladders); a resumed run continues its checkpoint.
    exit_at_start: SIGINT before the first step ends the process (exit 130) instead of raising
    KeyboardInterrupt (the command line; see _exit_on_sigint).
    """
    log = log or (lambda msg: print(msg, file=sys.stderr))
    path = str(config.output)
    _check_dir(path)
    held = _take_lock(path)
    try:
        return _run(config, resume, force, quiet, log, initial_pos, exit_at_start, held)
    finally:
        held.release()


def _stored_row(config, path):
    """The summary row of a complete run file, as the run wrote it into its CSV: recomputed
    from the time series, with the run's wall time and any analysis_* values from /summary."""
    ts = output.read_timeseries(path)
    row = summarize(ts, config.to_dict(), config.transient if config.gamma_dot > 0 else 0.0)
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


def _run(config, resume, force, quiet, log, initial_pos, exit_at_start, held):
    from tqdm import tqdm

    from sheargear.run.lock import describe
    path = str(config.output)
    mode = _check_output(config, resume, force)
    if held.previous and held.previous.get("pid") != os.getpid():
        log(f"{path}: took over the lock left by {describe(held.previous)}, no longer running")
    if mode == "csv":
        try:
            row = _stored_row(config, path)
        except output.CorruptCheckpoint as e:
            raise ConfigError("output", path, f"corrupted: {e}; use --force to start "
                              "over") from None
        _write_summary(row, path)
        log(f"{path} holds a complete run whose summary CSV was missing: wrote "
            f"{summary_path(path)}")
        return RunResult(COMPLETE, path, row, 0, 0.0)
    if config.threads:
        import numba
        if config.threads > numba.config.NUMBA_NUM_THREADS:
            raise ConfigError("threads", config.threads,
                              f"at most {numba.config.NUMBA_NUM_THREADS} on this machine")
        numba.set_num_threads(config.threads)
    system = config.system()
    total, every_sample = config.n_steps, config.sample_steps
    every_snap, every_ckpt = config.snapshot_steps, config.checkpoint_steps or total
    kw = dict(gamma_dot=config.gamma_dot, dt=config.dt, integrator=config.integrator,
              skin=config.skin, tol=config.tol, error_norm=config.error_norm,
              pair_kernel=config.pair_kernel,
              tick=config.tick if config.integrator in TICKED else None)
    # read and checked before the file is touched
    ck = _checkpoint_to_resume(config, system, path) if mode == "resume" else None
    ident = output.identity(path) if mode == "resume" else None
    # kernels compile (or load from the cache) here, before anything is written: Ctrl-C during
    # a first run's minute of compilation stops at once, the file not yet created or changed
    note = threading.Timer(COMPILE_NOTE_S, log, (
        "compiling the kernels for this run (about a minute on the first run of this version; "
        "cached for later runs)",))
    note.daemon = True
    if not quiet:
        note.start()

    def stopped_at_start():
        log(_not_started(path))
        held.release()   # exits at once next: no lock file is left behind

    try:
        with _exit_on_sigint(exit_at_start, stopped_at_start):
            if ck is None and initial_pos is not None:
                sim = Simulation(system, pos=_start_state(initial_pos, system), step=0, **kw)
            elif ck is None:
                sim = Simulation(system, pos=prepare_state(system, config.seed), **kw)
            else:
                sim = Simulation(system, state=ck["state"], **kw)
            sim.compile()
        note.cancel()
    except PlacementError as e:
        raise ConfigError("phi", config.phi, f"cannot be reached without crossing spines "
                          f"({e.reason}); lower it") from None
    except BoxTooSmall as e:
        raise ConfigError("N", config.N, str(e)) from None
    except KeyboardInterrupt:
        log(_not_started(path))
        return RunResult(INTERRUPTED, path, None, 0, 0.0, signal.SIGINT)
    finally:
        note.cancel()

    def failed(e):
        """RunError for a transaction that did not happen (output.WriteFailed)."""
        return RunError(f"{e} (stopped at {_clock(sim)} {sim.step_count})")

    # from here on SIGINT and SIGTERM are flags that the loop checks (the kernels are compiled:
    # no step is long), so the file is never left half-made, up to the summary and its CSV
    with _Signals() as sigs:
        if mode == "new":
            tmp = f"{path}.creating"
            try:
                output.create(tmp, config.to_dict(), system, total)
                os.replace(tmp, path)
            except output.WriteFailed as e:
                raise RunError(f"{e}; nothing was run") from None
            finally:
                if os.path.exists(tmp):
                    os.remove(tmp)
            ident = output.identity(path)
        else:
            try:
                if output.begin_resume(path, ident, log):
                    log(f"{path}: dropped the analysis of the partial run (run sheargear "
                        "analyze again when it is complete)")
            except output.WriteFailed as e:
                raise failed(e) from None
            except BlockingIOError as e:
                raise RunError(f"{e.strerror}; nothing was run") from None
            log(f"resuming {path} at {_clock(sim)} {sim.step_count} ({config.clock} "
                f"{config.clock_at(sim.step_count):.6g})")
            if not (np.array_equal(sim.pos, ck["pos"])
                    and np.array_equal(sim.turns, ck["turns"])):
                log(f"the resumed state differs from the checkpoint's by up to "
                    f"{np.abs(sim.pos - ck['pos']).max():.3g} (another machine or numba "
                    "version?): the run goes on from its stored trajectory, but no longer bit "
                    "for bit as an uninterrupted run here")

        samples, snaps = [], []
        t0 = time.monotonic()
        last_ckpt_wall = t0
        last_ckpt_step = sim.step_count
        ckpt_seconds = 60.0 * config.checkpoint_minutes  # inf: never by wall time
        step0, taken0 = sim.step_count, sim.steps_taken
        chunk = 64
        bar = tqdm(total=total, initial=sim.step_count, unit=_clock(sim), dynamic_ncols=True,
                   disable=quiet or not sys.stderr.isatty(), file=sys.stderr)

        def record():
            s = sim.step_count
            if s % every_sample == 0:
                row = sample(sim)
                row["strain"] = config.clock_at(s) if config.gamma_dot > 0 else 0.0
                row["step"] = s
                samples.append(row)
            if every_snap and s % every_snap == 0:
                snaps.append((s, config.clock_at(s) if config.gamma_dot > 0 else 0.0,
                              sim.pos.copy()))

        def commit():
            nonlocal samples, snaps, last_ckpt_wall, last_ckpt_step
            try:
                output.commit(path, samples, snaps, sim.pos, sim.turns, sim.state(),
                              sim.rebuilds, ident=ident, say=log)
            except BlockingIOError as e:
                raise RunError(f"{e.strerror}; it keeps its last checkpoint (continue with "
                               "--resume)") from None
            except output.WriteFailed as e:
                raise failed(e) from None
            samples, snaps = [], []
            last_ckpt_wall = time.monotonic()
            last_ckpt_step = sim.step_count

        def mark(status, summary=None):
            try:
                output.set_status(path, status, summary, ident=ident, say=log)
            except output.WriteFailed as e:
                raise failed(e) from None

        try:
            if ck is None:
                # the first checkpoint holds the step-0 sample and snapshot: a checkpoint at
                # step s then always holds those of steps 0..s, so a resume never records one
                # twice or never
                record()
                commit()

            status, caught = COMPLETE, None
            try:
                while sim.step_count < total:
                    s = sim.step_count
                    nxt = min(total, (s // every_sample + 1) * every_sample, s + chunk)
                    if every_snap:
                        nxt = min(nxt, (s // every_snap + 1) * every_snap)
                    nxt = min(nxt, last_ckpt_step + every_ckpt)
                    tic = time.monotonic()
                    # checked every step: a non-finite coordinate carried into the next step's
                    # neighbour-list build would index its cells out of bounds
                    sim.run(nxt - s, check_every=1)
                    elapsed = time.monotonic() - tic
                    # aim at ~0.25 s per chunk: responsive to signals, negligible call overhead
                    if elapsed > 0:
                        chunk = int(min(max(16, chunk * 0.25 / elapsed), 1 << 20))
                    record()
                    bar.update(sim.step_count - s)
                    bar.set_postfix_str(f"strain {sim.strain:.4g}", refresh=False)
                    if sigs.caught is not None:
                        status, caught = INTERRUPTED, sigs.caught
                        break
                    if (sim.step_count - last_ckpt_step >= every_ckpt
                            or time.monotonic() - last_ckpt_wall >= ckpt_seconds):
                        commit()
            except Unstable as e:
                bar.close()
                samples, snaps = [], []
                mark(FAILED)
                raise RunError(f"{e}; {path} keeps its last checkpoint") from None
            bar.close()
            commit()
            wall = time.monotonic() - t0
            if status == INTERRUPTED:
                mark(INTERRUPTED)
            else:
                ts = output.read_timeseries(path)
                transient = config.transient if config.gamma_dot > 0 else 0.0
                row = summarize(ts, config.to_dict(), transient)
                row.update(integration_steps=sim.steps_taken,
                           force_evaluations=sim.force_evaluations,
                           rejected_steps=sim.rejected_steps, wall_seconds=wall)
                # the CSV first: a file marked complete always has its CSV beside it (killed
                # in between, the file is still "running" at its last step: --resume ends it)
                _write_summary(row, path)
                mark(COMPLETE, {k: v for k, v in row.items() if v is not None})
        finally:
            bar.close()
        late = sigs.caught   # a signal after the last step: the run is whole, say so
    if status == INTERRUPTED:
        name = signal.Signals(caught).name
        log(f"{name}: stopped at {_clock(sim)} {sim.step_count} (strain {sim.strain:.6g}); "
            f"checkpoint written to {path}; continue with --resume")
        return RunResult(INTERRUPTED, path, None, sim.steps_taken - taken0, wall, caught)
    done = sim.steps_taken - taken0
    if late is not None:
        log(f"{signal.Signals(late).name}: the run had ended; wrote {path} and "
            f"{summary_path(path)}")
    elif not quiet:
        how = (f" (adaptive; {sim.step_count - step0} ticks of {config.per_step:g} "
               f"{config.clock})"
               if sim.adaptive else "")
        log(f"{done} steps{how} in {wall:.1f} s ({done * system.N / max(wall, 1e-9):.3g} "
            f"particle-steps/s); neighbour-list builds: {sim.rebuilds}")
        print(format_table(row))
        print(f"wrote {path} and {summary_path(path)}")
    return RunResult(COMPLETE, path, row, done, wall, late)
