"""what a run tells its user: the compile note, the progress bar and the closing lines.

Everything here reads the simulation and writes to the terminal; nothing changes the state
or the run file.
"""

import signal
import sys
import threading

from sheargear.analysis.summary import format_table


def clock_unit(sim):
    """The unit of the run's clock (step_count): an adaptive run counts ticks of dt_max / TICKS."""
    return "tick" if sim.adaptive else "step"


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


def bar(total, sim, quiet):
    """The progress bar over the run's clock, from where sim stands; shown only on a terminal."""
    from tqdm import tqdm
    return tqdm(total=total, initial=sim.step_count, unit=clock_unit(sim), dynamic_ncols=True,
                disable=quiet or not sys.stderr.isatty(), file=sys.stderr)


def advanced(progress, sim, ticks):
    """Move the bar by the ticks just run; its note shows the strain reached."""
    progress.update(ticks)
    progress.set_postfix_str(f"strain {sim.strain:.4g}", refresh=False)


def stopped(sim, signum, path, log):
    """The line of a run stopped by a signal, its checkpoint written."""
    log(f"{signal.Signals(signum).name}: stopped at {clock_unit(sim)} {sim.step_count} (strain "
        f"{sim.strain:.6g}); checkpoint written to {path}; continue with --resume")


def finished(sim, config, row, done, ticks, wall, late, quiet, log, csv_path):
    """The closing lines of a complete run: its speed and summary table, or, when a signal
    came after the last step (late), that the run is whole all the same.

    done: integration steps this call took; ticks: clock ticks it advanced; wall [s].
    """
    path = str(config.output)
    if late is not None:
        log(f"{signal.Signals(late).name}: the run had ended; wrote {path} and {csv_path}")
        return
    if quiet:
        return
    how = (f" (adaptive; {ticks} ticks of {config.per_step:g} {config.clock})"
           if sim.adaptive else "")
    log(f"{done} steps{how} in {wall:.1f} s ({done * sim.system.N / max(wall, 1e-9):.3g} "
        f"particle-steps/s); neighbour-list builds: {sim.rebuilds}")
    print(format_table(row))
    print(f"wrote {path} and {csv_path}")
