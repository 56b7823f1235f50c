"""What the error norm and the tolerance cost: max, rms and p99 under the two controlled schemes.

The step controllers of the adaptive and the rkc scheme hold a norm over particles of the
per-particle local errors at tol [D] (kernels.norms): the largest, the root mean square, or the
99th percentile. Above jamming the max norm is set by the few fastest particles of a plastic
event; rms and p99 let those few exceed tol. This study measures only the cost side, from the
same states: force evaluations per t0 (the engine's count, whatever the load of the machine),
the mean accepted step and the fraction of tries rejected. What the norms do to the
steady-state observables is what the sweeps configs/sweeps/studies/norm_*.yaml measure over
strain 30 (results/studies/README.md says whether they have been run).

Scenes: N = 512 beta = 0.5 crosses at gamma_dot = 1e-5, phi = 0.55 (below phi_J), 0.70 (near),
0.78 (above). Per phi: the state of benchmarks/common.prepared (random placement, strain 1 of
Heun at gamma_dot = 1e-2), then `--settle` of strain at 1e-5 by the default scheme (adaptive,
max, tol 0.03 D), shared by every run of that phi. Each run (scheme x norm x tol) starts from
that state with its default largest step (the config's: the stability bound, lowered to
strain_step_bound / gamma_dot), runs `--warm` of strain uncounted (its controller leaves its
first short step) and is counted over the next `--window` of strain. One thread.

Also timed: one call of the norm itself on 512 errors (the adaptive scheme's strided column
and rkc's contiguous vector), against the wall time per force evaluation of the same runs.

    # ~30 min on a 2-core machine loaded by other jobs (counted: strain 0.2 to 0.5)
    python benchmarks/studies/error_norms.py [--settle 0.19] [--warm 0.01] [--window 0.3]
"""

import argparse
import os
import sys
import time

if __name__ == "__main__":   # one thread as a script; imported (the report) it changes nothing
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np
from numba import njit

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from common import machine, machine_line, prepared, table, write_result

from sheargear.kernels import layout
from sheargear.kernels.norms import error_norm
from sheargear.model import shapes
from sheargear.model.limits import stability_bound, strain_step_bound
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System

SCHEMES = ("rkc", "adaptive")
NORMS = ("max", "rms", "p99")
TOLS = (0.03, 0.01, 0.003)   # [D]
PHIS = (0.55, 0.70, 0.78)
GAMMA_DOT = 1e-5
N = 512


def make(system, pos, scheme, norm=None, tol=None):
    """The scheme's Simulation at the config's default largest step, from pos."""
    dt = min(stability_bound(system.shape, system.mixture, scheme),
             strain_step_bound(system.shape, system.mixture) / GAMMA_DOT)
    return Simulation(system, gamma_dot=GAMMA_DOT, dt=dt, integrator=scheme, pos=pos,
                      tol=tol, error_norm=norm)


def settled(phi, settle, seed):
    """(system, positions): the prepared state, then `settle` of strain by the default."""
    system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=N, phi=phi)
    sim = make(system, prepared(system, seed=seed), "adaptive")
    sim.run(round(settle / GAMMA_DOT / sim.dt))
    return system, sim.pos.copy()


def measure(system, pos, scheme, norm, tol, warm, window):
    """One run's counts over the window (strain), after warm (strain) uncounted."""
    sim = make(system, pos, scheme, norm, tol)
    sim.run(round(warm / GAMMA_DOT / sim.dt))
    evals, steps, rejected = sim.force_evaluations, sim.steps_taken, sim.rejected_steps
    ticks = round(window / GAMMA_DOT / sim.dt)
    t = time.perf_counter()
    sim.run(ticks)
    wall = time.perf_counter() - t
    T = ticks * sim.dt
    evals, steps = sim.force_evaluations - evals, sim.steps_taken - steps
    rejected = sim.rejected_steps - rejected
    return {"scheme": scheme, "norm": norm, "tol": tol, "time": T, "dt_max": sim.dt_max,
            "force_evaluations": evals, "steps": steps, "rejected": rejected,
            "evals_per_t0": evals / T, "mean_step": T / max(steps, 1),
            "rejected_fraction": rejected / max(steps + rejected, 1), "wall": wall,
            "wall_per_eval": wall / max(evals, 1)}


@njit(cache=False)
def _repeat(base, target, code, repeats, with_norm):
    """repeats x (refill target from base, then the norm if with_norm): compiled, so that
    no Python call overhead is timed."""
    total = 0.0
    for _ in range(repeats):
        target[:] = base          # a fresh order each call, as after a step
        if with_norm:
            total += error_norm(target, 0.03, code)
    return total


def norm_cost(repeats=20000):
    """Seconds per call of each norm on 512 heavy-tailed errors: rkc's contiguous vector and
    the adaptive scheme's strided column (the best of 5 rounds of `repeats` calls, less the
    refill of the vector alone)."""
    rng = np.random.default_rng(1)
    base = rng.pareto(1.5, N) * 1e-3
    out = {}
    for name in NORMS:
        code = layout.norm_code(name, N)
        for where in ("contiguous", "column"):
            target = np.zeros(N) if where == "contiguous" else np.zeros((N, 4))[:, 3]
            best = {}
            for with_norm in (True, False):
                _repeat(base, target, code, 1, with_norm)   # compile
                best[with_norm] = np.inf
                for _ in range(5):
                    t = time.perf_counter()
                    _repeat(base, target, code, repeats, with_norm)
                    best[with_norm] = min(best[with_norm], (time.perf_counter() - t) / repeats)
            out[f"{name}_{where}"] = max(best[True] - best[False], 0.0)
    return out


def _savings(result):
    """Per scheme and phi: how many times fewer force evaluations p99 and rms need than max
    at the same tolerance."""
    runs = {(r["scheme"], r["phi"], r["norm"], r["tol"]): r for r in result["runs"]}
    lines = ["## Same tolerance, other norm", "",
             ("Force evaluations of the max norm over those of p99 and of rms at the same "
              "tolerance and scheme (above 1: the norm is cheaper than max)."), ""]
    header = ["scheme", "tol [D]"] + [f"{phi:g}: max/p99, max/rms" for phi in PHIS]
    rows = []
    for scheme in SCHEMES:
        for tol in TOLS:
            row = [scheme, f"{tol:g}"]
            for phi in PHIS:
                m, p, q = (runs.get((scheme, phi, n, tol)) for n in ("max", "p99", "rms"))
                row.append("-" if None in (m, p, q) else
                           f"{m['evals_per_t0'] / p['evals_per_t0']:.2g}, "
                           f"{m['evals_per_t0'] / q['evals_per_t0']:.2g}")
            rows.append(row)
    return lines + table(header, rows)


def markdown(result):
    a = result["args"]
    lines = ["# Error norms: what max, rms and p99 cost", "",
             machine_line(result["machine"]), "",
             (f"N = {N} beta = 0.5 crosses at gamma_dot = {GAMMA_DOT:g}; per phi the state of "
              f"benchmarks/common.prepared, settled by strain {a['settle']:g} of the default "
              f"scheme; each run from it, strain {a['warm']:g} uncounted, then counted over "
              f"strain {a['window']:g} ({a['window'] / GAMMA_DOT:g} t0). One thread. "
              "evals/t0: force evaluations per unit time (the engine's count); rejected: "
              "the fraction of tries rejected; the paper's Heun needs 100 evals/t0, the "
              "default (adaptive, max, 0.03 D) is the first adaptive row. Only cost: what "
              "the norms do to the observables is what the sweeps "
              "configs/sweeps/studies/norm_*.yaml measure (results/studies/README.md)."), ""]
    for scheme in SCHEMES:
        lines += [f"## {scheme}", ""]
        header = ["norm", "tol [D]"]
        for phi in PHIS:
            header += [f"{phi:g}: evals/t0", "mean step [t0]", "rejected"]
        rows = []
        for norm in NORMS:
            for tol in TOLS:
                row = [norm, f"{tol:g}"]
                for phi in PHIS:
                    r = next((r for r in result["runs"] if r["phi"] == phi
                              and r["scheme"] == scheme and r["norm"] == norm
                              and r["tol"] == tol), None)
                    row += (["-"] * 3 if r is None else
                            [f"{r['evals_per_t0']:.3g}", f"{r['mean_step']:.3g}",
                             f"{r['rejected_fraction']:.2f}"])
                rows.append(row)
        lines += table(header, rows) + [""]
    lines += _savings(result) + [""]
    c = result["norm_cost"]
    per_eval = np.median([r["wall_per_eval"] for r in result["runs"]])
    lines += ["## The norm's own cost", "",
              (f"One call on {N} errors, microseconds (best of 5 x 20000 calls in a compiled loop; the column is "
               "the adaptive scheme's strided error column), against the median wall time "
               f"per force evaluation of the runs above, {1e6 * per_eval:.0f} us (a step "
               "takes one norm and at least two force evaluations)."), ""]
    lines += table(["norm", "contiguous (rkc) [us]", "column (adaptive) [us]",
                    "of one force evaluation"],
                   [[n, f"{1e6 * c[n + '_contiguous']:.2f}", f"{1e6 * c[n + '_column']:.2f}",
                     f"{100 * max(c[n + '_contiguous'], c[n + '_column']) / per_eval:.1f} %"]
                    for n in NORMS])
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--settle", type=float, default=0.19, help="strain of the shared settle")
    ap.add_argument("--warm", type=float, default=0.01, help="strain of each run uncounted")
    ap.add_argument("--window", type=float, default=0.3, help="strain counted per run")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--phi", type=float, nargs="+", default=list(PHIS))
    args = ap.parse_args()
    result = {"machine": machine(), "args": vars(args), "runs": [], "norm_cost": norm_cost()}
    for phi in args.phi:
        system, pos = settled(phi, args.settle, args.seed)
        for scheme in SCHEMES:
            for norm in NORMS:
                for tol in TOLS:
                    r = dict(phi=phi, **measure(system, pos, scheme, norm, tol, args.warm,
                                                args.window))
                    result["runs"].append(r)
                    print(f"phi {phi:g} {scheme} {norm} {tol:g}: {r['evals_per_t0']:.3g} "
                          f"evals/t0, step {r['mean_step']:.3g}, rejected "
                          f"{r['rejected_fraction']:.2f}, {r['wall']:.0f} s", flush=True)
        write_result("error_norms", result, markdown(result))   # after each phi: partial
    print(markdown(result))


if __name__ == "__main__":
    main()
