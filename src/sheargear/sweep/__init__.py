"""sweeps over parameter grids: many runs from one sweep file, locally or on a Dask cluster.

Sweeps
------
``sheargear sweep sweep.yaml`` runs every point of a parameter grid (or of a few axes zipped
together), one HDF5 run file per point, and collects their summary rows in one CSV. Running
it again picks up where it stopped; ``--dry-run`` shows the points and what they will cost.

Sweep file reference::

    base: cross_beta0.5.yaml     # a run config file (relative to this sweep file), or the
                                 # run config inline as a mapping; its `output` and `threads`
                                 # are ignored (the sweep sets them)
    axes:                        # config key (dotted, as for --set) -> its values
      phi: [0.70, 0.72, 0.74]                     # a list
      gamma_dot: {geom: [1.0e-3, 1.0e-5, 3]}      # geomspace: 1e-3, 1e-4, 1e-5
      shape.beta: {start: 0.25, stop: 1.0, num: 4}  # linspace, both ends included
      seed: {start: 1, stop: 4, step: 1}          # start, start + step, ... up to stop
                                                  # (included when it lies on the grid)
    combine: grid                # grid: every combination, the first axis varying slowest;
                                 # zip: axes of equal length taken side by side
    ladder: null                 # one axis name: its points run in sequence (see Ladders)
    output_dir: sweep            # relative to the current directory, like a run's `output`;
                                 # default: the sweep file's name without .yaml
    workers: null                # local worker processes; default cores // threads_per_worker
    threads_per_worker: 1        # numba threads of each point
    retries: 1                   # extra attempts for a point that failed for a passing reason

Values made from a range are rounded to 12 significant digits, so that a linspace gives 0.725
and not 0.7250000000000001. Each point is the base with its axis values set, checked like a
run config; a point whose values are not allowed (a box too small at this phi, say) refuses
the whole sweep before anything is run or written (plan.InvalidPoints: each such point named
with its one-line error, exit code 2; the dry run prints its table, then the same errors).
``workers``, ``threads_per_worker``, ``retries`` and ``output_dir`` can also be given on the
command line (``--workers 4`` ...), which wins over the file.

Outputs, in output_dir: one run file per point named from its axis values in the order of
``axes``, e.g. ``phi=0.72_gamma_dot=1e-05_shape.beta=0.5.h5`` (numbers written with 12
significant digits, only the characters ``A-Z a-z 0-9 . _ = -``), with the run's own
``.summary.csv`` beside it; ``summary.csv``, one row per finished point (the point's name,
its axis values, then the run's summary row), rewritten atomically whenever a point finishes;
``manifest.yaml``, human-readable: each point's parameters, file, status (pending, running,
done, failed, interrupted), attempts, wall seconds, host and error; ``sweep.log``, a line per
event (start, resume, done, failure, retry) with its time, each running point's progress
lines (at its checkpoints and every --log-every) and the sweep's own; while a point runs,
``<name>.h5.progress`` beside its file (its strain and total, removed when it ends).

Ladders. ``ladder: gamma_dot`` runs the values of gamma_dot in the order listed within each
combination of the other axes, each point starting from the final state (the last
checkpoint) of the one before instead of a random placement: a rate ladder at fixed phi, say
1e-3, 1e-4, 1e-5, where each rate starts from a state already near its steady state. With
``ladder: phi`` the box changes size between points: positions are rescaled affinely by
L_new / L_old = sqrt(phi_old / phi_new), angles kept. This is sound in the quasistatic limit
and for small steps in phi: the affine compression of a steady state is close to the state
the slow flow would reach, and the new point's transient relaxes the rest. It is not sound
for large steps (the affine map creates overlaps of order (L_old / L_new - 1) times the
particle size, large forces and possibly an unstable dt), nor for quenches across jamming
where the history is the physics you want to see. A ladder that would hand positions on
across a change of N, shape or mixture (different particles) is refused, and so is one along
seed (a handed-on state does not use the seed). Also make each point's strain an integer:
the next point starts at strain 0, so the Lees-Edwards offset of the box, (strain mod 1) L,
is reset to 0 and particles near the top and bottom edges would otherwise slip by it; the
sweep warns (manifest note, sweep.log) when that happens. With ``combine: zip`` the whole
zipped sequence is one ladder. A rerun point of a ladder (its file lost) starts again from
its predecessor's final state; since runs are bit-for-bit deterministic it reproduces the
same trajectory, so the points after it stay valid.

Local runs (the default). ``workers`` processes each run one point at a time with
``threads_per_worker`` numba threads (NUMBA_NUM_THREADS is set in each worker before numba
loads); workers x threads_per_worker must not exceed the cores this process may use
(os.sched_getaffinity). A progress bar counts points done, each running one by the fraction
of its strain done (sweep.progress), and estimates the time left.
Ctrl-C (or SIGTERM) stops the sweep: every running point writes its checkpoint and is marked
interrupted; a second Ctrl-C kills the workers at once (their files keep the last
checkpoint). Run the same command again to continue.

Clusters. ``--scheduler tcp://host:8786`` (or ``--scheduler-file scheduler.json``) sends the
points to a running Dask distributed scheduler instead (``pip install "sheargear[sweep]"``).
Every worker must have sheargear installed, and **output_dir must be on a filesystem shared
by this machine and every worker, mounted at the same path** (the workers write the run files,
their progress files and sweep.log there; this machine writes the manifest and the summary
and reads the run and progress files back). Each point runs in a fresh child process of its Dask worker, with NUMBA_NUM_THREADS =
threads_per_worker, so give each Dask worker one thread (one point at a time) and a budget of
threads_per_worker cores. On a workstation with 4 cores and threads_per_worker: 2::

    dask scheduler                                   # prints tcp://192.168.1.5:8786
    dask worker tcp://192.168.1.5:8786 --nworkers 2 --nthreads 1
    sheargear sweep sweep.yaml --scheduler tcp://192.168.1.5:8786

On a SLURM cluster, with dask-jobqueue, from a login node (in tmux or screen: the sweep
lives as long as this script)::

    from dask_jobqueue import SLURMCluster
    from sheargear.sweep import load_sweep, run_sweep

    # 8 points per job, each with threads_per_worker = 2 numba threads: 16 cores per job
    cluster = SLURMCluster(cores=8, processes=8, job_cpu=16, memory="32GB",
                           walltime="2-00:00:00",
                           job_script_prologue=["source ~/venvs/sheargear/bin/activate"])
    cluster.scale(jobs=4)
    raise SystemExit(run_sweep(load_sweep("sweep.yaml"),
                               scheduler=cluster.scheduler_address))

A point whose worker dies (node failure, preemption, walltime) is retried up to ``retries``
times, resuming from its last checkpoint; one failing point never stops the others, and the
failures are listed at the end. Points that fail for a reason that would repeat (a config
value not allowed, an unstable integration) are not retried. Ctrl-C asks every running point
to checkpoint and stop, as locally.

Resume. Running a sweep again skips the points whose file is complete with the same config
(RunConfig.result_key: output, threads and checkpoint settings do not count), resumes the
interrupted ones from their checkpoints, and reruns the failed, missing or unreadable ones (an
unreadable file is kept as ``<name>.h5.corrupt``). A point whose file holds another config,
or whose results the last run recorded in manifest.yaml says would change (its stored base
with the point's values gives another config, or the point's initial state changed: a ladder
added, removed or reordered), is refused with exit code 2 and one line naming what changed;
``--force`` reruns those points from scratch (points that still match are kept).

Dry run. ``sheargear sweep sweep.yaml --dry-run`` prints the table of points, their files,
what a run would do with each (new, skip, resume, rerun, or changed: refused without
--force), their integration steps, force evaluations and wall time, and the totals of the
points to run. A fixed-step scheme's steps are exact (total / (gamma_dot dt)) and so are its
evaluations (Euler one a step, Heun two); a step controller's (adaptive, rkc) are estimates,
marked ~, from a short calibration run of each point's system (``--calibration-steps``
integration steps, 0 to skip) in this process at threads_per_worker threads, which also gives
the wall times (for fixed-step points the first point to run stands for all); without a
calibration (0 steps, or a failed one) their floors, marked >= (every step dt, two force
evaluations each), and no wall time. The total wall time shares the points among the
workers, or is the longest ladder if that takes longer. The calibration runs from the random
initial state, whose contact count (and so a controller's step) differs from the steady
state's: treat the estimate as a factor-of-two guide.

Exit codes: 0 every point is done, 1 some point failed, 2 a bad sweep file, a point that is
not a valid run config or a refused change (one line naming the key, a line for each invalid
point), 130 stopped by Ctrl-C, 143 stopped by SIGTERM.

The modules, one job each: spec (the sweep file), plan (its points, what their files hold,
the manifest), executor (where points run), runner (the loop), progress (how far the
running points are, and what the sweep shows), estimate (the dry run), files (the sweep
directory).
"""

from sheargear.sweep.estimate import calibrate, dry_run, point_cost
from sheargear.sweep.executor import (
    DaskExecutor,
    Executor,
    LocalExecutor,
    available_cores,
    execute_point,
    point_main,
    point_result,
    point_spec,
)
from sheargear.sweep.plan import (
    InvalidPoints,
    check_points,
    inspect_file,
    plan_points,
    read_manifest,
    sweep_points,
    write_manifest,
)
from sheargear.sweep.runner import run_sweep, write_summary
from sheargear.sweep.spec import (
    SWEEP_KEYS,
    Point,
    Sweep,
    axis_values,
    format_value,
    load_sweep,
    point_name,
)

__all__ = [
    "SWEEP_KEYS",
    "DaskExecutor",
    "Executor",
    "InvalidPoints",
    "LocalExecutor",
    "Point",
    "Sweep",
    "available_cores",
    "axis_values",
    "calibrate",
    "check_points",
    "dry_run",
    "execute_point",
    "format_value",
    "inspect_file",
    "load_sweep",
    "plan_points",
    "point_cost",
    "point_main",
    "point_name",
    "point_result",
    "point_spec",
    "read_manifest",
    "run_sweep",
    "sweep_points",
    "write_manifest",
    "write_summary",
]
