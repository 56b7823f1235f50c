"""what a sweep will cost: each point's integration steps, force evaluations and wall time
(exact from its config, or from a short calibration run), and the dry run's table."""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass

import click

from sheargear.config import ConfigError
from sheargear.config.derived import (
    EVALUATIONS_PER_STEP,
    fewest_evaluations,
    fewest_steps,
)
from sheargear.kernels.layout import TICKED
from sheargear.sweep.executor import DaskExecutor, available_cores
from sheargear.sweep.plan import (
    ACTION,
    InvalidPoints,
    check_points,
    ladder_root,
    plan_points,
    read_manifest,
    sweep_points,
)
from sheargear.sweep.spec import Sweep, format_value

__all__ = ["EVALUATIONS_PER_STEP", "Calibration", "Cost", "calibrate", "calibration_line",
           "cost_rows", "dry_run", "point_cost"]


def _duration(seconds):
    if not math.isfinite(seconds):
        return "?"
    for unit, size in (("days", 86400), ("h", 3600), ("min", 60)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


@dataclass(frozen=True)
class Calibration:
    """A short timed run of one point's system: step_rate [integration steps/s] at the
    sweep's threads per point; ticks_per_step and evaluations_per_step, the clock ticks and
    force evaluations of a step on average (1 and EVALUATIONS_PER_STEP for the fixed-step
    schemes, measured for a controller's)."""

    step_rate: float
    ticks_per_step: float
    evaluations_per_step: float


@dataclass(frozen=True)
class Cost:
    """What one point costs: integration steps, force evaluations, wall [s] on this machine
    (nan when unknown); estimated: the steps come from a calibration (a controller chooses
    them), not from the config alone; floor: a controller's point without a calibration,
    whose counts are the fewest it can take (config.derived.fewest_steps and
    fewest_evaluations, which `sheargear validate` prints too)."""

    steps: float
    force_evaluations: float
    wall: float
    estimated: bool
    floor: bool = False


def calibrate(cfg, steps=300, threads=1) -> Calibration:
    """The Calibration of cfg's system at `threads` numba threads: a warm-up call (compilation
    or cache load), then `steps` timed integration steps from the point's initial state (the
    random placement, whose contacts differ from the steady state's: a controller's steps
    there may differ from the run's)."""
    import numba

    from sheargear.model.preparation import prepare_state
    from sheargear.model.simulation import Simulation
    before = numba.get_num_threads()
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    try:
        system = cfg.system()
        sim = Simulation(system, gamma_dot=cfg.gamma_dot, dt=cfg.dt,
                         integrator=cfg.integrator, pos=prepare_state(system, cfg.seed),
                         skin=cfg.skin, tol=cfg.tol, error_norm=cfg.error_norm,
                         pair_kernel=cfg.pair_kernel, rkc_damping=cfg.rkc_damping,
                         stability=cfg.stability,
                         tick=cfg.tick if cfg.integrator in TICKED else None)
        sim.run(5)
        clock0, steps0, evals0 = sim.step_count, sim.steps_taken, sim.force_evaluations
        tic = time.perf_counter()
        if sim.adaptive:
            # calls of growing length, as the driver's chunks: a call ends with a step cut
            # short to land on its tick, so calls of dt_max each (the first chunk) would
            # count half-length steps
            chunk = sim.max_ticks
            while sim.steps_taken - steps0 < steps:
                taken = sim.steps_taken
                sim.run(chunk)
                if sim.steps_taken - taken < max(steps // 8, 1):
                    chunk *= 2
        else:
            sim.run(steps)
        wall = max(time.perf_counter() - tic, 1e-9)
        taken = max(sim.steps_taken - steps0, 1)
        return Calibration(taken / wall, (sim.step_count - clock0) / taken,
                           (sim.force_evaluations - evals0) / taken)
    finally:
        numba.set_num_threads(before)


def point_cost(cfg, cal: Calibration | None) -> Cost:
    """cfg's cost: a fixed-step scheme's steps exactly (its clock's ticks: total /
    (gamma_dot dt)) and EVALUATIONS_PER_STEP of them each; a controller's from the
    calibration (ticks / ticks per step, at least fewest_steps: a step ends cut short at the
    end of a call, so the calibration's mean step can fall below dt), or without one its
    floor (fewest_steps and fewest_evaluations; wall unknown). Wall time from the
    calibration's step rate."""
    nan = float("nan")
    if cfg.integrator in EVALUATIONS_PER_STEP:
        steps = cfg.n_steps
        wall = steps / cal.step_rate if cal is not None else nan
        return Cost(steps, steps * EVALUATIONS_PER_STEP[cfg.integrator], wall, False)
    if cal is None:
        return Cost(fewest_steps(cfg), fewest_evaluations(cfg), nan, True, floor=True)
    steps = max(cfg.n_steps / cal.ticks_per_step, fewest_steps(cfg))
    return Cost(steps, steps * cal.evaluations_per_step, steps / cal.step_rate, True)


def _system_key(cfg):
    """What a calibration depends on: the config without its length, sampling and seed."""
    d = cfg.result_key()
    for k in ("strain", "time", "transient", "sample_interval", "snapshot_interval", "seed"):
        d.pop(k, None)
    return repr(d)


def _count(value, estimated, floor=False):
    """A step or evaluation count: exact as an integer, an estimate as ~3 digits, a floor as
    >= and 3 digits (rounded down, so that it stays one)."""
    if not math.isfinite(value):
        return "?"
    if floor:
        return ">=" + _down(value)
    return f"~{value:.3g}" if estimated else str(int(value))


def _down(value):
    """An integer count to 3 significant digits, rounded down (a floor stays a floor)."""
    n = int(value)
    drop = max(len(str(n)) - 3, 0)
    return f"{n // 10**drop * 10**drop:.3g}"


def _calibrations(points, to_run, steps, threads, say):
    """{system key: Calibration or None} for the points to run: one per system of a
    controller's scheme (its steps depend on the point), one for all the fixed-step points
    (their steps are exact; the first stands for the others' speed). Each said in a line."""
    cals = {}
    for p in points:
        if p.index not in to_run or steps <= 0:
            continue
        cfg = p.config
        key = "fixed" if cfg.integrator in EVALUATIONS_PER_STEP else _system_key(cfg)
        if key in cals:
            continue
        try:
            cal = calibrate(cfg, steps, threads)
        except Exception as e:  # noqa: BLE001 - no estimate, but the table stands
            say(f"calibration of {p.name} failed ({type(e).__name__}: {e}); no estimate "
                "from it (a step controller's counts shown as their floors)")
            cal = None
        else:
            say(calibration_line(p.name, cfg, cal, steps, threads))
        cals[key] = cal
    return cals


def calibration_line(name, cfg, cal, steps, threads):
    """The line that says what a calibration of `name` (a point, a config file) measured."""
    per_step = cal.ticks_per_step * cfg.per_step
    unit = "strain" if cfg.clock == "strain" else "t0"   # of time, for a relaxation
    return (f"calibration: {steps} steps of {name} (N = {cfg.N}, {cfg.integrator}) at "
            f"{threads} thread(s): {cal.step_rate:.3g} steps/s, {per_step:.3g} "
            f"{unit} and {cal.evaluations_per_step:.3g} force evaluations per step")


def cost_rows(cfg, cal):
    """(name, value text, meaning) of cfg's Cost from the Calibration cal, as `sheargear
    validate --estimate` prints them: counts exact (fixed-step schemes) or marked ~
    (estimated: a controller chooses its steps), the wall time always estimated."""
    cost = point_cost(cfg, cal)
    how = (f"estimated from the calibration (the {cfg.integrator} controller chooses its "
           "steps; the calibration starts from the random initial state)" if cost.estimated
           else "exact, from the config")
    wall = ("the step loop on this machine at the calibration's rate, under the load of "
            "the moment (compilation, sampling and writing not counted)")
    return [("integration_steps", _count(cost.steps, cost.estimated, cost.floor), how),
            ("force_evaluations", _count(cost.force_evaluations, cost.estimated, cost.floor),
             how),
            ("wall", ("~" if math.isfinite(cost.wall) else "") + _duration(cost.wall), wall)]


def _costs(points, cals):
    """{index: Cost} of every valid point (a controller's point without a calibration of its
    system: unknown)."""
    out = {}
    for p in points:
        if p.config is None:
            continue
        fixed = p.config.integrator in EVALUATIONS_PER_STEP
        out[p.index] = point_cost(p.config, cals.get("fixed" if fixed
                                                     else _system_key(p.config)))
    return out


def _table(sw, points, on_disk, costs, echo):
    """Print the sweep's line and its table of points (their costs)."""
    keys = sw.axis_keys
    rows = []
    for p in points:
        if p.config is None:
            cells = ["invalid", "", "", ""]
        else:
            c = costs[p.index]
            cells = [ACTION[on_disk[p.index][0]], _count(c.steps, c.estimated, c.floor),
                     _count(c.force_evaluations, c.estimated, c.floor),
                     ("~" if math.isfinite(c.wall) else "") + _duration(c.wall)]
        rows.append([str(p.index)] + [format_value(p.params[k]) for k in keys]
                    + [os.path.basename(p.file)] + cells)
    head = ["#"] + list(keys) + ["file", "action", "steps", "force_evaluations", "wall"]
    widths = [max(len(r[c]) for r in rows + [head]) for c in range(len(head))]
    echo(f"sweep {sw.path or '(mapping)'}: {len(points)} points ({sw.combine}"
         f"{', ladder ' + sw.ladder if sw.ladder else ''}), output in {sw.output_dir}")
    for r in [head] + rows:
        echo("  " + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    for p in points:
        if p.config is not None and p.note:
            echo(f"warning: {p.name}: {p.note}")


def _workers(sw, scheduler, scheduler_file):
    """(points run at once, where in words): the Dask cluster's workers, or the local ones."""
    if scheduler or scheduler_file:
        pool = DaskExecutor(scheduler, scheduler_file)
        workers = max(1, pool.n_workers())
        pool.close()
        return workers, f"{workers} dask workers"
    workers = sw.workers or max(1, available_cores() // sw.threads_per_worker)
    return workers, f"{workers} local workers"


def _totals(points, to_run, costs, workers, where, echo):
    """The points to run in all: steps, force evaluations (sums over the table's rows) and
    the wall time (the points shared among the workers, or the longest ladder if longer)."""
    run = [costs[i] for i in sorted(to_run)]
    floor = any(c.floor for c in run)
    estimated = any(c.estimated and not c.floor for c in run)
    steps = sum(c.steps for c in run)
    evals = sum(c.force_evaluations for c in run)
    if estimated:   # a sum with an estimate in it: about; and at least, with a floor in it
        mark = ">=~" if floor else "~"
        total = f"{mark}{steps:.3g} steps, {mark}{evals:.3g} force evaluations"
    elif floor:
        total = f">={_down(steps)} steps, >={_down(evals)} force evaluations"
    else:
        total = f"{steps} steps, {evals} force evaluations"
    echo(f"to run: {len(run)} points, {total}")
    if estimated:
        echo("~: estimated from a calibration of the point's system (a step controller "
             "chooses its steps; the calibration starts from the random initial state)")
    if floor:
        echo(">=: the fewest a step controller can take without a calibration of the "
             "point's system: every step its largest, dt, and two force evaluations each")
    chains = {}
    for i in to_run:
        root = ladder_root(points, i)
        chains[root] = chains.get(root, 0.0) + costs[i].wall
    wall = max(sum(c.wall for c in run) / workers, max(chains.values(), default=0.0))
    if run and math.isfinite(wall):
        echo(f"estimated wall time: {_duration(wall)} on {where}")


def dry_run(sw: Sweep, *, force=False, calibration_steps=300, scheduler=None,
            scheduler_file=None, out=None) -> int:
    """Print the points, their files, the planned action, their integration steps, force
    evaluations and wall time, and the totals of the points to run; write nothing. Returns
    the exit code a real run would start with (0, or 2 when it would refuse a changed
    config or a point that is not a valid run config: each such point's error is printed
    after the totals, as plan.InvalidPoints.lines)."""
    echo = out or (lambda m: click.echo(m))
    points = sweep_points(sw)
    try:
        check_points(points)
        invalid = []
    except InvalidPoints as e:
        invalid = e.lines()
    manifest = read_manifest(sw.output_dir)
    refusal = None
    try:
        on_disk = plan_points(sw, points, force, manifest)
    except ConfigError as e:
        refusal = str(e)
        on_disk = plan_points(sw, points, True, manifest)   # the changed points marked
    to_run = {p.index for p in points
              if p.config is not None and ACTION[on_disk[p.index][0]] != "skip"}
    workers, where = _workers(sw, scheduler, scheduler_file)
    said = []
    cals = _calibrations(points, to_run, calibration_steps, sw.threads_per_worker, said.append)
    costs = _costs(points, cals)
    _table(sw, points, on_disk, costs, echo)
    for line in said:
        echo(line)
    _totals(points, to_run, costs, workers, where, echo)
    for line in invalid:
        echo(f"error: {line}")
    if refusal:
        echo(f"error: {refusal}")
    return 2 if refusal or invalid else 0
