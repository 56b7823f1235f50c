"""Disks against LAMMPS on one core: force evaluations x particles per second, same scene, same run.

The scene: N = 1024 bidisperse disks (D 1:1.4, half each), phi = 0.80, sheared at gamma_dot =
1e-4 after strain 1 at 1e-2 (common.prepared), Euler steps of dt = 0.02, list skin 0.4 D in
both codes. sheargear runs its disk path (contacts.KIND_DISK); LAMMPS (lammps_disks.py, in a
Python environment of its own, driven over a pipe) runs harmonic/cut with sheargear's Eq. (1),
fix brownian with the noise off and gamma_t = A_i, and fix deform for the shear. Both codes
start from the same state, and their forces on it are compared before anything is timed.

One core each: NUMBA_NUM_THREADS = OMP_NUM_THREADS = 1, one MPI rank. The machine is shared,
so the two codes are timed in alternated rounds (which goes first alternates too), each round
timing `--steps` steps of each; a rate is steps x N over the process's CPU time (what a
descheduled process waits for is not counted; wall time is stored too), and the ratio is
taken round by round, its median reported. sheargear's Heun and adaptive (the default) steps
on the same scene are timed too, per force evaluation. Then the disk step is taken apart: each
stage of the step loop timed alone on copies of the state (its own compiled loop, CPU time,
best of the rounds), beside LAMMPS's own timing breakdown of one run.

Without LAMMPS (no --lammps-python, no SHEARGEAR_LAMMPS_PYTHON, nothing at
/work/venv-lammps, or a Python there that cannot import lammps) the LAMMPS columns are
skipped and say why. Writes benchmarks/results/disks_vs_lammps.json and .md.

    python benchmarks/studies/disks_vs_lammps.py [--reps 9] [--steps 2000] [--lammps-python PY]
"""

import json
import os
import subprocess
import sys
import time

if __name__ == "__main__":   # one core: set before numba is imported (not when imported)
    os.environ["NUMBA_NUM_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"

import numba
import numpy as np
from numba import njit

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))  # common
from common import (
    BIDISPERSE,
    machine,
    machine_line,
    parser,
    prepared,
    table,
    write_result,
)

from sheargear.kernels import contacts, disks, dynamics, layout, neighbours
from sheargear.model import shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import System

N, PHI, GAMMA_DOT, DT, SKIN = 1024, 0.80, 1e-4, 0.02, 0.4
DEFAULT_LAMMPS_PYTHON = "/work/venv-lammps/bin/python"
MOTION_STEPS = 500   # steps of both codes from the common start before their positions are compared


# --- LAMMPS, in its own process -------------------------------------------------------------

class Lammps:
    """lammps_disks.py in a subprocess of python (one JSON line each way per command)."""

    def __init__(self, python):
        env = dict(os.environ, OMP_NUM_THREADS="1")
        lib = os.path.join(os.path.dirname(os.path.dirname(python)), "lib")
        # the mpich wheel puts libmpi.so.12 there, where the lammps wheel's library looks
        env["LD_LIBRARY_PATH"] = os.pathsep.join(p for p in (lib, env.get("LD_LIBRARY_PATH"))
                                                 if p)
        self.proc = subprocess.Popen([python, os.path.join(HERE, "lammps_disks.py")],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, env=env)

    def ask(self, **msg):
        self.proc.stdin.write(json.dumps(msg) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("LAMMPS stopped: " + self.proc.stderr.read().strip()[-500:])
        return json.loads(line)

    def close(self):
        try:
            self.proc.stdin.write(json.dumps({"cmd": "quit"}) + "\n")
            self.proc.stdin.close()
            self.proc.wait(timeout=30)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()


def lammps_python(choice):
    """(python, None) of an environment with lammps, or (None, why not)."""
    python = choice or os.environ.get("SHEARGEAR_LAMMPS_PYTHON") or DEFAULT_LAMMPS_PYTHON
    if not os.path.exists(python):
        return None, f"no LAMMPS Python at {python}"
    lib = os.path.join(os.path.dirname(os.path.dirname(python)), "lib")
    env = dict(os.environ, LD_LIBRARY_PATH=lib)
    code = "import lammps; lammps.lammps(cmdargs=['-screen', 'none', '-log', 'none']).close()"
    probe = subprocess.run([python, "-c", code], capture_output=True, text=True, env=env,
                           check=False)
    if probe.returncode != 0:
        return None, f"{python} cannot run lammps: " + probe.stderr.strip().splitlines()[-1]
    return python, None


# --- the stages of sheargear's disk step ------------------------------------------------------

@njit(cache=False)
def _stage(which, reps, pos, world, body, pdata, n_arms, lists, pslot, L, offset, gamma_dot,
           dt, work, ints, skin, R_max):
    nbr_start, rev_start, rev_k = lists.nbr_start, lists.rev_start, lists.rev_k
    vel, pred, _world_pred, u, motion, _trig, turns, force = work
    D, R = pdata[:, layout.P_D].copy(), pdata[:, layout.P_R].copy()
    for _ in range(reps):
        if which == 0:
            disks.sweep_disks(np.int64(disks.SWEEP_EULER), pos, pdata, lists, L, offset, force,
                              gamma_dot, dt, offset, pos, vel, pred, u, motion, turns, vel)
        elif which == 1:
            contacts.pair_forces(pos, world, pdata, lists, L, offset, pslot,
                                 np.int64(layout.KIND_DISK))
        elif which == 2:
            disks.correct_disks(pos, pdata, pslot, nbr_start, rev_start, rev_k, gamma_dot, L,
                                dt, offset, vel, pred, u, motion, turns,
                                np.int64(layout.EULER), vel)
        elif which == 3:
            motion[:, layout.M_SINCE] = 0.0
            dynamics.ensure_list(pos, world, body, pdata, n_arms, lists, u, motion, ints, L,
                                 offset, skin, np.int64(0), gamma_dot * dt, R_max, np.int64(1),
                                 1.0)
        else:
            neighbours.build(pos, world, body, n_arms, D, R, skin, L, offset, lists)


# (key, what it is, calls per timing, times per step: a number, "build" for the fraction of
# steps rebuilding, or None for a part of the step timed on its own)
STAGES = [("sweep", ("one pass: pair forces, each added to both disks as its row goes, and "
                     "the Euler step of each disk as its forces complete (disks.sweep_disks): "
                     "Eqs. (13)-(14), motion bookkeeping, wrap"), 1000, 1),
          ("check", "list check (no rebuild)", 1000, 1),
          ("build", "list build, per build", 20, "build"),
          ("forces", ("on more threads, one pass's work in two: the pair forces into the "
                      "slots (contacts.pair_forces, disk kernel)"), 1000, None),
          ("stage", ("on more threads: the Euler step from the slots (disks.correct_disks)"),
           1000, None)]


def stage_times(sim, rounds):
    """{stage: best CPU microseconds per call}, each stage on copies of sim's arrays (dt = 0,
    so that every call sees the same state)."""
    s = sim.system
    work = type(sim._work)(*(w.copy() for w in sim._work))
    lists = type(sim._lists)(*(a.copy() for a in sim._lists))
    ints = sim._ints.copy()
    ints[layout.I_BUILD_STEP] = 0
    args = (sim.pos.copy(), sim.world.copy(), s.body, s.pdata, s.n_arms, lists,
            sim._slots.pslot.copy(), s.L, sim.offset, sim.gamma_dot, 0.0, work, ints,
            sim.skin, float(s.pdata[:, layout.P_R].max()))
    which = {"sweep": 0, "forces": 1, "stage": 2, "check": 3, "build": 4}
    calls = {key: (lambda w=which[key], reps=reps: _stage(w, reps, *args), reps)
             for key, _, reps, _ in STAGES}
    for w in which.values():
        _stage(w, 1, *args)
    best = {k: float("inf") for k in calls}
    for _ in range(rounds):
        for k, (f, reps) in calls.items():
            c0 = time.process_time()
            f()
            best[k] = min(best[k], (time.process_time() - c0) / reps * 1e6)
    return best


def other_schemes(system, pos, reps, steps):
    """{integrator: best force evaluations x particles per CPU second}, Heun (dt as Euler's)
    and adaptive (its default dt_max and tolerance), from the common start."""
    out = {}
    for integrator in ("heun", "adaptive"):
        kw = {"dt": DT} if integrator == "heun" else {}
        sim = Simulation(system, gamma_dot=GAMMA_DOT, integrator=integrator, pos=pos,
                         skin=SKIN, **kw)
        span = steps if integrator == "heun" else steps * sim.max_ticks // 4
        sim.run(span // 10)
        best = 0.0
        for _ in range(reps):
            f0, c0 = sim.force_evaluations, time.process_time()
            sim.run(span)
            best = max(best, (sim.force_evaluations - f0) * N / (time.process_time() - c0))
        out[integrator] = best
    return out


# --- the run -----------------------------------------------------------------------------------

def scene():
    """(system, sheared positions at box strain 0, species index 1 or 2 of each particle)."""
    system = System(shapes.disk(), BIDISPERSE, N=N, phi=PHI)
    pos = prepared(system)   # strain 1 at 1e-2: box strain 0, as a new LAMMPS box has
    types = np.where(system.pdata[:, layout.P_D] > 1.0, 2, 1)
    return system, pos, types


def compare_forces(sim, lmp, system, pos, types):
    """Largest difference of the two codes' forces on the starting state, over the largest
    force (round-off: the same scene), and the forces' scale."""
    got = lmp.ask(cmd="setup", L=system.L, pos=pos[:, :2].tolist(), types=types.tolist(),
                  D=[1.0, 1.4], gamma_dot=GAMMA_DOT, dt=DT, skin=SKIN)
    F = sim.forces()[:, :2]
    G = np.asarray(got["forces"])[:, :2]
    scale = float(np.abs(F).max())
    return float(np.abs(F - G).max()) / scale, scale, got["version"]


def compare_motion(sim, lmp, steps):
    """Largest distance [D] between the two codes' particles after steps steps from the common
    start. LAMMPS's deform moves the host flow gamma_dot y, sheargear's gamma_dot (y - L/2):
    its x are ahead by gamma_dot t L/2, taken off before the Lees-Edwards minimum image."""
    sim.run(steps)
    lmp.ask(cmd="run", steps=steps)
    got = lmp.ask(cmd="positions")
    L = sim.system.L
    d = np.asarray(got["pos"]) - sim.pos[:, :2]
    d[:, 0] -= sim.gamma_dot * sim.step_count * sim.dt * 0.5 * L
    n_y = np.round(d[:, 1] / L)
    d[:, 1] -= n_y * L
    d[:, 0] -= n_y * sim.offset
    d[:, 0] -= np.round(d[:, 0] / L) * L
    return float(np.sqrt((d ** 2).sum(axis=1)).max())


def rounds(sim, lmp, reps, steps):
    """Alternated timings: {"sheargear": [...], "lammps": [...]}, each {"wall", "cpu"} [s]."""
    out = {"sheargear": [], "lammps": []}

    def ours():
        t0, c0 = time.perf_counter(), time.process_time()
        sim.run(steps)
        return {"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0}

    for r in range(reps):
        order = ["sheargear", "lammps"] if r % 2 == 0 else ["lammps", "sheargear"]
        for code in order:
            if code == "sheargear":
                out[code].append(ours())
            elif lmp is not None:
                t = lmp.ask(cmd="run", steps=steps)
                out[code].append({"wall": t["wall"], "cpu": t["cpu"]})
        print(f"round {r + 1}/{reps}: " + ", ".join(
            f"{c} {steps * N / out[c][-1]['cpu']:.3g}" for c in order if out[c]), flush=True)
    return out


def main():
    ap = parser(__doc__)
    ap.add_argument("--reps", type=int, default=9, help="alternated rounds")
    ap.add_argument("--steps", type=int, default=2000, help="steps per code and round")
    ap.add_argument("--lammps-python", default=None, help="a Python that has lammps")
    args = ap.parse_args()
    numba.set_num_threads(1)
    python, why = lammps_python(args.lammps_python)
    if why:
        print("LAMMPS skipped: " + why, flush=True)
    system, pos, types = scene()
    sim = Simulation(system, gamma_dot=GAMMA_DOT, dt=DT, integrator="euler", pos=pos,
                     skin=SKIN)
    lmp = Lammps(python) if python else None
    res = {"machine": machine(), "N": N, "phi": PHI, "gamma_dot": GAMMA_DOT, "dt": DT,
           "skin": SKIN, "steps": args.steps, "reps": args.reps, "lammps": None,
           "lammps_skipped": why}
    try:
        if lmp is not None:
            diff, scale, version = compare_forces(sim, lmp, system, pos, types)
            res["lammps"] = {"version": version, "force_difference": diff, "force_scale": scale}
            print(f"LAMMPS {version}: forces agree to {diff:.2g} of the largest", flush=True)
            res["lammps"]["motion_steps"] = MOTION_STEPS
            res["lammps"]["motion_difference"] = compare_motion(sim, lmp, MOTION_STEPS)
            print(f"positions after {MOTION_STEPS} steps agree to "
                  f"{res['lammps']['motion_difference']:.2g} D", flush=True)
            lmp.ask(cmd="run", steps=args.steps)   # warm, untimed
        sim.run(args.steps)
        b0 = sim.rebuilds
        timings = rounds(sim, lmp, args.reps, args.steps)
        res["rebuild_fraction"] = (sim.rebuilds - b0) / (args.reps * args.steps)
        res["pairs"] = int(sim._ints[layout.I_PAIRS])
        res["timings"] = timings
        if lmp is not None:
            res["lammps"]["sections"] = lmp.ask(cmd="sections", steps=args.steps)
    finally:
        if lmp is not None:
            lmp.close()
    res["stages"] = stage_times(sim, 7)
    res["other_schemes"] = other_schemes(system, pos, 3, args.steps)
    write_result("disks_vs_lammps", res, markdown(res), args.out)


# --- the section of docs/performance.md --------------------------------------------------------

def _rates(res, code, key="cpu"):
    return np.array([res["steps"] * res["N"] / t[key] for t in res["timings"][code]])


def markdown(res):
    ours = _rates(res, "sheargear")
    lam = res.get("lammps")
    lines = [(f"# Disks against LAMMPS, one core (N = {res['N']} bidisperse disks, "
              f"phi = {res['phi']:.2f}, Euler)"), "",
             machine_line(res["machine"]) + (
                 f" Scene: D 1:1.4 (half each), sheared at gamma_dot = {res['gamma_dot']:g} "
                 f"after strain 1 at 1e-2, dt = {res['dt']:g}, skin {res['skin']:g} D in both "
                 f"codes; {res['pairs']} listed pairs, {100 * res['rebuild_fraction']:.2f} % of "
                 f"steps rebuilding. {res['reps']} alternated rounds of {res['steps']} steps "
                 "per code; rates over each process's CPU time (the machine is shared: time "
                 "spent descheduled is not counted; wall-clock medians beside them), the ratio "
                 "taken round by round. A force evaluation is one Euler step."), "",
             (f"Regenerate: `python benchmarks/studies/disks_vs_lammps.py --reps {res['reps']} "
              f"--steps {res['steps']}` (LAMMPS: `pip install lammps mpich` in an environment "
              "of its own, `--lammps-python` its Python)."), ""]
    header = ["code", "force evaluations x particles / s, median", "best",
              "median, wall clock", "sheargear / LAMMPS"]
    rows = [["sheargear (disk kernel)", f"{np.median(ours):.3g}", f"{ours.max():.3g}",
             f"{np.median(_rates(res, 'sheargear', 'wall')):.3g}", "-"]]
    if lam is None:
        lines += [*table(header, rows), "", f"LAMMPS was not measured ({res['lammps_skipped']})."]
    else:
        theirs = _rates(res, "lammps")
        ratio = ours / theirs
        rows.append([f"LAMMPS {lam['version']} (harmonic/cut, fix brownian, fix deform)",
                     f"{np.median(theirs):.3g}", f"{theirs.max():.3g}",
                     f"{np.median(_rates(res, 'lammps', 'wall')):.3g}",
                     f"{np.median(ratio):.2f} (rounds: {ratio.min():.2f} to {ratio.max():.2f})"])
        lines += [*table(header, rows), "",
                  (f"Forces on the common starting state agree to {lam['force_difference']:.1g} "
                   f"of the largest ({lam['force_scale']:.2g}), and the positions after "
                   f"{lam['motion_steps']} steps of both (host flows of the two frames "
                   f"compared) to {lam['motion_difference']:.1g} D: the same scene.")]
    other = res.get("other_schemes")
    if other:
        lines += ["", ("sheargear's other schemes on the same scene, force evaluations x "
                       "particles per CPU second (best of 3): Heun (dt = "
                       f"{res['dt']:g}) {other['heun']:.3g}, adaptive (the default: dt_max "
                       f"the stability bound, tol 0.03 D) {other['adaptive']:.3g}.")]
    lines += ["", "## Where a disk step's time goes (1 thread)", "",
              ("Each stage of sheargear's Euler step timed alone on copies of the state, in its "
               "own compiled loop (CPU time, best of 7). On one thread a step is a list check, "
               "one pass that computes each row of pair forces, adds each pair's force to both "
               "disks (Newton's third law) and moves each disk as soon as its forces are "
               "complete (no cos or sin of theta, no arms, no torques: a disk's drag term is "
               "exactly 1/2 and a contact force passes through its centre), and a build on "
               "the fraction of steps above; the two parallel kernels that do the pass's work "
               "on more threads (pairs into slots, then each disk sums its own) are timed on "
               "one thread too. LAMMPS: its own breakdown of one run (wall time)."), ""]
    st = res["stages"]
    step_us = 1e6 * res["N"] / np.median(ours)
    rows = []
    for key, label, _, times in STAGES:
        if times is None:
            rows.append([label, f"{st[key]:.2f}", "-", "-"])
            continue
        per_step = st[key] * (res["rebuild_fraction"] if times == "build" else times)
        rows.append([label, f"{st[key]:.2f}", f"{per_step:.2f}",
                     f"{100 * per_step / step_us:.0f} %"])
    rows.append(["whole step (the median rate above)", "-", f"{step_us:.2f}", "100 %"])
    lines += table(["sheargear stage", "us per call", "us per step", "of the step"], rows)
    if lam is not None and lam.get("sections"):
        sec = lam["sections"]
        lam_us = 1e6 * sec["wall"] / res["steps"]
        rows = [[name.capitalize(), f"{1e6 * s / res['steps']:.2f}",
                 f"{100 * 1e6 * s / res['steps'] / lam_us:.0f} %"]
                for name, s in sec["sections"].items()]
        rows.append(["whole step (wall time of that run)", f"{lam_us:.2f}", "100 %"])
        lines += ["", *table(["LAMMPS section", "us per step", "of the step"], rows)]
        lines += ["", limits(res, step_us, np.median(_rates(res, "lammps")))]
    return "\n".join(lines) + "\n"


def limits(res, step_us, lammps_rate):
    """What the stage times say about the two codes' steps, in one paragraph."""
    st = res["stages"]
    lam_cpu = 1e6 * res["N"] / lammps_rate
    sec = res["lammps"]["sections"]
    lam_pair = sec["sections"].get("pair", 0.0) / sec["wall"] * lam_cpu
    reached = step_us <= lam_cpu
    return (f"Per step, sheargear's one pass takes {st['sweep']:.1f} us and its whole step "
            f"{step_us:.1f} us, against LAMMPS's {lam_cpu:.1f} us of CPU time: `Pair` about "
            f"{lam_pair:.1f} us (its share of that run's wall time, applied to the CPU time), "
            f"the rest, {lam_cpu - lam_pair:.1f} us, its two fixes (brownian, deform) and "
            "bookkeeping. As in harmonic/cut, a contact costs one square root and one "
            "division, and each pair's force goes into both particles as it is computed "
            "(LAMMPS's newton on); sheargear's pairs also take the Lees-Edwards minimum image, "
            "where LAMMPS has ghost atoms, and its pass moves each disk as soon as its forces "
            "are complete, where LAMMPS takes a second trip through the particles. The two "
            f"kernels of more threads take {st['forces']:.1f} us (pairs into slots) and "
            f"{st['stage']:.1f} us (the Euler step from the slots) on one thread: "
            f"{st['forces'] + st['stage']:.1f} us for the pass's work. "
            + (f"The target, at least LAMMPS's rate, is reached: sheargear's step takes "
               f"{step_us / lam_cpu:.2f}x LAMMPS's time." if reached else
               f"The target, at least LAMMPS's rate, is not reached: the step is "
               f"{step_us / lam_cpu:.2f}x LAMMPS's."))


if __name__ == "__main__":
    main()
