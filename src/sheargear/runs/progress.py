"""what a run tells its user: the compile note, its progress (a bar or batch lines), the
closing lines.

Everything here reads the simulation and writes to the terminal; nothing changes the state
or the run file.
"""

import math
import signal
import sys
import threading
import time

from sheargear.analysis.summary import format_table

from . import triggers


def position(config, sim):
    """Where the run is on its clock, for the log lines: "strain 22 of 30" (time when
    relaxing), never ticks."""
    return f"{config.clock} {config.clock_at(sim.step_count):.6g} of {config.total:.6g}"


def compile_note(seconds, log, quiet):
    """A timer that says, after `seconds` of start-up, that the kernels are compiling (a warm
    start takes ~0.5 s, a cold one about a minute of silence otherwise); cancel() it when
    start-up is done. Started unless quiet."""
    text = ("compiling the kernels for this run (about a minute on the first run of this "
            "version; cached for later runs)")
    note = threading.Timer(seconds, log, (text,))
    note.daemon = True
    if not quiet:
        note.start()
    return note


def symbol(config):
    """The clock's symbol on the bar and in the log lines: γ when shearing, t when relaxing."""
    return "γ" if config.gamma_dot > 0.0 else "t"


def duration(seconds):
    """seconds as h:mm:ss ("?" when unknown or infinite)."""
    if not math.isfinite(seconds) or seconds < 0:
        return "?"
    s = round(seconds)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


# The bar shows the clock, never ticks: "γ 3.37/8.00 |####  | 42% [00:12<00:17, 9.1 γ/min,
# 4.1e+03 steps/s]"; {postfix} carries the rates, computed here over the whole call.
BAR_FORMAT = ("{desc} {n:.2f}/{total:.2f} |{bar}| {percentage:3.0f}% "
              "[{elapsed}<{remaining}{postfix}]")


class Progress:
    """What a run shows while it goes: on a terminal, a tqdm bar over its clock (strain, or
    time when relaxing); otherwise (batch jobs, pipes) one log line at each checkpoint and
    one every `every` seconds of wall time. Nothing when quiet. It reads the simulation and
    never changes it.

    config: the RunConfig; sim: the Simulation, where the run starts from; tty: whether
    stderr is a terminal (None: ask it); every: seconds between wall-time lines (inf: none);
    watch: None, or a callable told the clock after every advance, watch(clock, total)
    [strain, or time]; a watched run (a sweep's point) writes the batch lines to log even when
    quiet or on a terminal, and never draws the bar.
    """

    def __init__(self, config, sim, quiet, log, every, tty=None, file=None, watch=None):
        from tqdm import tqdm
        self.config, self.log, self.watch = config, log, watch
        self.tty = (sys.stderr.isatty() if tty is None else tty) and watch is None
        self.batch = watch is not None or (not quiet and not self.tty)
        self.start = time.monotonic()
        self.clock0, self.steps0 = self._clock(sim), sim.steps_taken
        self.wall = triggers.WallClock(every if self.batch else math.inf)
        self.last = None   # the latest sample row (observables.sample), for p and Z
        self.bar = tqdm(total=config.total, initial=self.clock0, desc=symbol(config),
                        bar_format=BAR_FORMAT, dynamic_ncols=True, file=file or sys.stderr,
                        disable=quiet or not self.tty)

    def _clock(self, sim):
        return self.config.clock_at(sim.step_count)

    def rates(self, sim):
        """(clock per minute, integration steps per second, seconds left) since the start."""
        wall = max(time.monotonic() - self.start, 1e-9)
        clock = self._clock(sim)
        per_s = (clock - self.clock0) / wall
        left = (self.config.total - clock) / per_s if per_s > 0 else math.inf
        return 60.0 * per_s, (sim.steps_taken - self.steps0) / wall, left

    def sampled(self, row):
        """Keep the latest sample row: the log lines show its pressure and Z."""
        self.last = row

    def advanced(self, sim):
        """The clock moved: move the bar (its rates as the postfix); a batch line when the
        wall-time interval has passed."""
        per_min, steps_s, _ = self.rates(sim)
        self.bar.set_postfix_str(f"{per_min:.3g} {symbol(self.config)}/min, {steps_s:.3g} "
                                 "steps/s", refresh=False)
        self.bar.update(self._clock(sim) - self.bar.n)
        if self.watch is not None:
            self.watch(self._clock(sim), self.config.total)
        if self.wall():
            self.line("progress", sim)
            self.wall.reset()

    def checkpoint(self, sim):
        """A checkpoint was written: its batch line."""
        if self.batch:
            self.line("checkpoint", sim)

    def line(self, what, sim):
        """One parseable batch line: what, then key=value fields (strain or time as
        reached/total, p and Z of the latest sample, the clock's rate, steps/s, ETA)."""
        per_min, steps_s, left = self.rates(sim)
        clock, row = self.config.clock, self.last or {}
        p, z = row.get("pressure", math.nan), row.get("Z", math.nan)
        self.log(f"{what} {clock}={self._clock(sim):.6g}/{self.config.total:.6g} p={p:.6g} "
                 f"Z={z:.4g} {clock}_per_min={per_min:.4g} steps_per_s={steps_s:.4g} "
                 f"eta={duration(left)}")

    def close(self):
        self.bar.close()


def stopped(config, sim, signum, log):
    """The line of a run stopped by a signal, its checkpoint written."""
    log(f"{signal.Signals(signum).name}: stopped at {position(config, sim)}; checkpoint "
        f"written to {config.output}; continue with --resume")


def finished(sim, config, row, done, ticks, wall, late, quiet, log, csv_path):
    """The closing lines of a complete run: its speed and summary table, or, when a signal
    came after the last step (late), that the run is whole all the same.

    done: integration steps this call took; ticks: clock ticks it advanced (said as the
    strain, or time, they cover); wall [s].
    """
    path = str(config.output)
    if late is not None:
        log(f"{signal.Signals(late).name}: the run had ended; wrote {path} and {csv_path}")
        return
    if quiet:
        return
    log(f"{done} steps over {config.clock} {config.clock_at(ticks):.6g} in {wall:.1f} s "
        f"({done / max(wall, 1e-9):.3g} steps/s); neighbour-list builds: {sim.rebuilds}")
    print(format_table(row))
    print(f"wrote {path} and {csv_path}")
