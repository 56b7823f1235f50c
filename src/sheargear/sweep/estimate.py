"""what a sweep will cost: a calibration run's rate, and the dry run's table and estimate."""

from __future__ import annotations

import math
import os
import time

import click

from sheargear.config import ConfigError
from sheargear.kernels.layout import TICKED
from sheargear.sweep.executor import DaskExecutor, available_cores
from sheargear.sweep.plan import (
    ACTION,
    ladder_root,
    plan_points,
    read_manifest,
    sweep_points,
)
from sheargear.sweep.spec import Sweep, format_value

__all__ = ["calibrate", "dry_run"]


def _duration(seconds):
    if not math.isfinite(seconds):
        return "unknown"
    for unit, size in (("days", 86400), ("h", 3600), ("min", 60)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def calibrate(cfg, steps=300, threads=1):
    """(particle clock units per second, particle-steps per second) of cfg's system at
    `threads` numba threads: a warm-up call (compilation or cache load), then `steps` timed
    integration steps from the point's initial state. The clock unit is a step for fixed-step
    schemes and a tick (config.clock_quantum) for the adaptive one, whose steps grow from
    dt_max / 16 and cover many ticks each: the first rate is what a point's clock (its
    n_steps) costs, the second what its steps do."""
    import numba

    from sheargear.model.preparation import prepare_state
    from sheargear.model.simulation import Simulation
    before = numba.get_num_threads()
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    try:
        system = cfg.system()
        sim = Simulation(system, gamma_dot=cfg.gamma_dot, dt=cfg.dt,
                         integrator=cfg.integrator, pos=prepare_state(system, cfg.seed),
                         skin=cfg.skin, pair_kernel=cfg.pair_kernel,
                         tick=cfg.tick if cfg.integrator in TICKED else None)
        sim.run(5)
        clock0, steps0 = sim.step_count, sim.steps_taken
        tic = time.perf_counter()
        if sim.adaptive:
            while sim.steps_taken - steps0 < steps:
                sim.run(sim.max_ticks)   # at most dt_max of clock: a step or more per call
        else:
            sim.run(steps)
        wall = max(time.perf_counter() - tic, 1e-9)
        return (cfg.N * (sim.step_count - clock0) / wall,
                cfg.N * (sim.steps_taken - steps0) / wall)
    finally:
        numba.set_num_threads(before)


def _table(sw, points, on_disk, echo):
    """Print the sweep's line and its table of points; return (particle-steps in all, to run,
    {ladder root: particle-steps it runs}, points to run)."""
    keys = sw.axis_keys
    rows, total, to_run, chain_cost = [], 0, 0, {}
    for p in points:
        if p.config is None:
            action, ps = "invalid", 0
        else:
            action, ps = ACTION[on_disk[p.index][0]], p.config.N * p.config.n_steps
            total += ps
            if action != "skip":
                to_run += ps
                root = ladder_root(points, p.index)
                chain_cost[root] = chain_cost.get(root, 0) + ps
        rows.append([str(p.index)] + [format_value(p.params[k]) for k in keys]
                    + [os.path.basename(p.file), action, f"{ps:.3g}"])
    head = ["#"] + list(keys) + ["file", "action", "particle_steps"]
    widths = [max(len(r[c]) for r in rows + [head]) for c in range(len(head))]
    echo(f"sweep {sw.path or '(mapping)'}: {len(points)} points ({sw.combine}"
         f"{', ladder ' + sw.ladder if sw.ladder else ''}), output in {sw.output_dir}")
    for r in [head] + rows:
        echo("  " + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    for p in points:
        if p.config is None:
            echo(f"invalid: {p.name}: {p.error}")
        elif p.note:
            echo(f"warning: {p.name}: {p.note}")
    n_run = sum(r[-2] not in ("skip", "invalid") for r in rows)
    return total, to_run, chain_cost, n_run


def _workers(sw, scheduler, scheduler_file):
    """(points run at once, where in words): the Dask cluster's workers, or the local ones."""
    if scheduler or scheduler_file:
        pool = DaskExecutor(scheduler, scheduler_file)
        workers = max(1, pool.n_workers())
        pool.close()
        return workers, f"{workers} dask workers"
    workers = sw.workers or max(1, available_cores() // sw.threads_per_worker)
    return workers, f"{workers} local workers"


def dry_run(sw: Sweep, *, force=False, calibration_steps=300, scheduler=None,
            scheduler_file=None, out=None) -> int:
    """Print the points, their files, the planned action, the particle-steps and a wall time
    estimate; write nothing. Returns the exit code a real run would start with (0, or 2 when
    it would refuse a changed config)."""
    echo = out or (lambda m: click.echo(m))
    points = sweep_points(sw)
    manifest = read_manifest(sw.output_dir)
    refusal = None
    try:
        on_disk = plan_points(sw, points, force, manifest)
    except ConfigError as e:
        refusal = str(e)
        on_disk = plan_points(sw, points, True, manifest)   # the changed points marked
    total, to_run, chain_cost, n_run = _table(sw, points, on_disk, echo)
    echo(f"total: {total:.4g} particle-steps; to run: {n_run} points, {to_run:.4g} "
         "particle-steps")
    workers, where = _workers(sw, scheduler, scheduler_file)
    first = next((p for p in points if p.config is not None), None)
    if calibration_steps > 0 and first is not None and to_run > 0:
        try:
            rate, step_rate = calibrate(first.config, calibration_steps,
                                        sw.threads_per_worker)
        except Exception as e:  # noqa: BLE001 - no estimate, but the table stands
            echo(f"calibration failed ({type(e).__name__}: {e}); no wall time estimate")
        else:
            wall = max(to_run / (rate * workers), max(chain_cost.values()) / rate)
            echo(f"calibration: {calibration_steps} steps of {first.name} (N = {first.config.N}) "
                 f"at {sw.threads_per_worker} thread(s): {step_rate:.3g} particle-steps/s")
            echo(f"estimated wall time: {_duration(wall)} on {where}")
    if refusal:
        echo(f"error: {refusal}")
        return 2
    return 0
