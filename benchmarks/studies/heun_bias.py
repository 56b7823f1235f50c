"""The steady-state bias of fixed-step Heun against its step dt: it should scale like dt^2.

A check of the method of the accuracy studies: for smooth forces the bias of a second-order
scheme in a steady-state average is C dt^2 + o(dt^2), so |bias| against dt on log-log axes is
a line of slope 2, and the paper's dt = 0.02 sits (0.02 / dt)^2 below the bias measured at a
larger dt. Where a force or torque jumps as the configuration moves, the order of the
trajectory's error can drop below 2: the coupled check below measures it.

Scene: N = 64 beta = 0.5 crosses (the accuracy studies' shape) at phi = 0.75, above phi_J,
sheared at gamma_dot = 1e-2, where a strain costs little (5 t0 per 0.05 of strain). The steps
run from 0.02 to the stability bound (dt_max = 0.3324, model.limits.stability_bound) and two
past it, 0.45 and 0.64, where Heun is still stable: the bound assumes Z_MAX stiff contacts at
once, about 3x the spectral radius of sheared states, and inside it the bias stays below the
noise that the budget buys. Per seed: a random placement sheared for strain `--prep` with
Heun dt = 0.02 (common.prepared); from that one state every dt of `--dt` runs a transient
(`--transient`, discarded), then `--blocks` blocks of `--block-strain` each, with a sample
every strain `--every`. Per block: the means of p/gamma_dot, Z, cos 2 theta and sin 2 theta,
and -<theta_dot>/gamma_dot as the net rotation -(Theta(end) - Theta(start)) / strain span
(the summaries' rotation_net); S2 from the seed's means of cos and sin.

The bias of dt is the mean over seeds of the paired difference (that seed's mean at dt minus
its mean at the reference dt, the first of `--dt`), from the same prepared states (common
random numbers); its error is the spread of the paired differences across the independent
seeds / sqrt(seeds), with the block-averaging error of the same differences beside it as a
check. Fit per observable: the seeds' mean at dt as a + c dt^p by weighted least squares
(1/err^2 of each mean; the offset a takes up the reference's own noise, which every paired
difference shares), p free (its error from a delete-one-seed jackknife of the whole fit) and
p = 2, over every dt and over dt <= dt_max alone; then the bias at dt = 0.02 against dt -> 0,
c 0.02^p, from the fit. An exponent counts only where the bias at the largest dt is RESOLVED
sigma from 0.

The coupled check: the same prepared states run SHORT_TIME = 2.56 t0 (strain 0.0256) at every
dt that is 0.02 times a power of 2 (a whole number of steps of each), so that the runs are
still coupled, and the rms over seeds of the paired difference of p/gamma_dot, S2 (at that
instant) and the net rotation (over it) is fitted as above: the order of the integrator's own
error in these observables. The same on N = 64 bidisperse rods (alpha = 4) and disks at
phi = 0.85 (CHECK_SCENES), to see whether an order below 2 is the crosses' or every shape's.

Every (dt, seed) point is cached as a small JSON file under --work (outside the repository), so
a stopped study resumes where it was. One thread. Writes benchmarks/results/heun_bias.json,
.md and .png.

    python benchmarks/studies/heun_bias.py --work /work/runs/heun_bias   # ~30 CPU minutes
    python benchmarks/studies/heun_bias.py --work ... --seeds 4 --blocks 4 --out /tmp/x  # ~1 min
    python benchmarks/studies/heun_bias.py --work ... --collect-only        # tables, plot only
"""

import json
import os
import sys
import time

if __name__ == "__main__":   # one thread as a script; imported (the report) it changes nothing
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # common
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # its render; power_fit
from common import BIDISPERSE, MONO, machine, parser, prepared, sci, write_result
from heun_bias_render import COUPLED, NAME, OBSERVABLES, PAPER_DT, markdown, plot
from power_fit import fit_observable, paired

from sheargear.analysis.observables import sample
from sheargear.model import shapes
from sheargear.model.limits import stability_bound
from sheargear.model.simulation import Simulation, Unstable
from sheargear.model.system import System

# up to the stability bound (0.3324 here), and two steps past it, where Heun is still stable
# (the bound assumes Z_MAX stiff contacts at once: about 3x the spectral radius measured in
# sheared states) and its bias grows large enough to be seen
DTS = (0.02, 0.04, 0.08, 0.11, 0.16, 0.22, 0.32, 0.45, 0.64)
# the block series of each point (S2 is formed from cos2 and sin2)
SERIES = ("p_over_gamma_dot", "Z", "cos2", "sin2", "rotation_net")
# the coupled check: every dyadic dt from the same state over SHORT_TIME [t0], a whole number
# of steps of each, so all end at the same clock
SHORT_TIME = 2.56


# --- the runs --------------------------------------------------------------------------------

# the shapes of the scenes: (the shape, its mixture); a config without a shape is of crosses
SHAPES = {"cross0.5": (lambda: shapes.cross(4.0, beta=0.5), MONO),
          "rods4": (lambda: shapes.rod(4.0), BIDISPERSE),
          "disks": (shapes.disk, BIDISPERSE)}
# the coupled check on other shapes too, each near its phi_J (as speed_vs_error's rods):
# whether an order below 2 is the crosses' or every shape's
CHECK_SCENES = (("rods4", 0.85), ("disks", 0.85))


def scene(cfg):
    make, mixture = SHAPES[cfg.get("shape", "cross0.5")]
    return System(make(), mixture, N=cfg["N"], phi=cfg["phi"])


def run_point(system, pos, cfg, dt):
    """One (dt, seed) point from the prepared state pos: block series of SERIES, the clock and
    its cost. A run that goes unstable returns unstable=True."""
    gd = cfg["gamma_dot"]
    sim = Simulation(system, gamma_dot=gd, dt=dt, integrator="heun", pos=pos)
    every = max(1, round(cfg["every"] / (gd * dt)))          # steps between samples
    per_block = max(1, round(cfg["block_strain"] / cfg["every"]))
    t0 = time.process_time()
    blocks = {k: [] for k in SERIES}
    try:
        sim.run(round(cfg["transient"] / (gd * dt)))
        for _ in range(cfg["blocks"]):
            start, theta0 = sim.strain, sample(sim)["theta_unwrapped"]
            rows = []
            for _ in range(per_block):
                sim.run(every)
                rows.append(sample(sim))
            for k in ("cos2", "sin2", "Z"):
                blocks[k].append(float(np.mean([r[k] for r in rows])))
            blocks["p_over_gamma_dot"].append(float(np.mean([r["pressure"] for r in rows]) / gd))
            blocks["rotation_net"].append(-(rows[-1]["theta_unwrapped"] - theta0)
                                          / (sim.strain - start))
    except Unstable as e:
        return {"dt": dt, "unstable": True, "why": str(e), "cpu": time.process_time() - t0}
    return {"dt": dt, "unstable": False, "blocks": blocks, "strain_per_block": sim.strain - start,
            "steps": sim.step_count, "cpu": time.process_time() - t0}


def run_short(system, pos, cfg, dt):
    """The observables after SHORT_TIME from pos: the trajectory's error, before the runs of
    different dt decorrelate (p/gamma_dot, Z and S2 at that instant, the net rotation over it).
    """
    gd = cfg["gamma_dot"]
    sim = Simulation(system, gamma_dot=gd, dt=dt, integrator="heun", pos=pos)
    theta0 = float(sim.theta_unwrapped.mean())
    try:
        sim.run(round(cfg["short_time"] / dt))
    except Unstable as e:
        return {"dt": dt, "unstable": True, "why": str(e)}
    r = sample(sim)
    return {"dt": dt, "unstable": False, "p_over_gamma_dot": r["pressure"] / gd, "Z": r["Z"],
            "rotation_net": -(r["theta_unwrapped"] - theta0) / sim.strain, "S2": r["S2"]}


def dyadic(dts):
    """The dts that are the reference times a power of 2."""
    return [dt for dt in dts if abs(np.log2(dt / dts[0]) - round(np.log2(dt / dts[0]))) < 1e-9]


def config_key(cfg):
    """The folder of a configuration's points under --work."""
    shape = f"{cfg['shape']}_" if "shape" in cfg else ""
    return (f"{shape}N{cfg['N']}_phi{cfg['phi']:g}_gd{cfg['gamma_dot']:g}_prep{cfg['prep']:g}"
            f"_tr{cfg['transient']:g}_b{cfg['blocks']}x{cfg['block_strain']:g}_ev{cfg['every']:g}")


def point_path(work, cfg, dt, seed, short=None):
    name = f"dt{dt:g}_seed{seed}.json"
    if short is not None:
        name = f"short{short:g}_" + name
    return os.path.join(work, config_key(cfg), name)


def load_point(path, cfg):
    try:
        with open(path) as fh:
            point = json.load(fh)
    except (OSError, ValueError):
        return None
    return point if point.get("config") == cfg else None


def store_point(path, point):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(point, fh)
    os.replace(tmp, path)   # a point is on disk whole or not at all


def prepare(system, cfg, seed):
    """(the prepared state of seed, its CPU seconds)."""
    t0 = time.process_time()
    gd = cfg["gamma_dot"]
    pos = prepared(system, gamma_dot=gd, steps=round(cfg["prep"] / (gd * PAPER_DT)), seed=seed)
    return pos, time.process_time() - t0


def short_todo(cfg, work, seed, dts):
    short = dict(cfg, short_time=SHORT_TIME)
    return [dt for dt in dyadic(dts)
            if load_point(point_path(work, cfg, dt, seed, SHORT_TIME), short) is None]


def run_short_points(system, pos, cfg, work, seed, todo):
    short = dict(cfg, short_time=SHORT_TIME)
    for dt in todo:
        point = dict(run_short(system, pos, short, dt), seed=seed, config=short)
        store_point(point_path(work, cfg, dt, seed, SHORT_TIME), point)


def run_all(cfg, work, seeds, dts):
    """Every missing (dt, seed) point, seed by seed (so that a stopped study has whole seeds),
    and the coupled check's."""
    system = scene(cfg)
    for seed in seeds:
        todo = [dt for dt in dts if load_point(point_path(work, cfg, dt, seed), cfg) is None]
        todo_short = short_todo(cfg, work, seed, dts)
        if not todo and not todo_short:
            continue
        pos, prep_cpu = prepare(system, cfg, seed)
        for dt in todo:
            point = dict(run_point(system, pos, cfg, dt), seed=seed, config=cfg,
                         prep_cpu=prep_cpu)
            store_point(point_path(work, cfg, dt, seed), point)
            print(f"seed {seed} dt {dt:g}: {point['cpu']:.1f} s CPU"
                  + (" unstable" if point["unstable"] else ""), flush=True)
        run_short_points(system, pos, cfg, work, seed, todo_short)


def check_configs(cfg):
    """{shape: the config of its coupled check} for CHECK_SCENES."""
    return {shape: dict(cfg, shape=shape, phi=phi) for shape, phi in CHECK_SCENES}


def run_checks(cfg, work, seeds, dts):
    """The coupled check on the shapes of CHECK_SCENES."""
    for shape, c in check_configs(cfg).items():
        system = scene(c)
        for seed in seeds:
            todo = short_todo(c, work, seed, dts)
            if todo:
                run_short_points(system, prepare(system, c, seed)[0], c, work, seed, todo)
        print(f"coupled check of {shape}: done", flush=True)


# --- the paired differences ------------------------------------------------------------------

def seed_values(point):
    """{observable: (seed mean, (blocks,) block values)}: S2 linearised per block about the
    seed's own means, (C cos_b + S sin_b) / hypot(C, S), whose mean is exactly hypot(C, S)."""
    b = {k: np.asarray(v) for k, v in point["blocks"].items()}
    out = {k: (float(b[k].mean()), b[k]) for k in ("p_over_gamma_dot", "Z", "rotation_net")}
    C, S = b["cos2"].mean(), b["sin2"].mean()
    out["S2"] = (float(np.hypot(C, S)), (C * b["cos2"] + S * b["sin2"]) / np.hypot(C, S))
    return out


def read_points(cfg, work, seeds, dts):
    """(seeds whose every dt is on disk, {dt: [points of those seeds]}, unstable dts)."""
    points = {(dt, s): load_point(point_path(work, cfg, dt, s), cfg) for dt in dts for s in seeds}
    whole = [s for s in seeds if all(points[dt, s] is not None for dt in dts)]
    unstable = sorted({dt for (dt, s), p in points.items() if p and p["unstable"]})
    return whole, {dt: [points[dt, s] for s in whole] for dt in dts}, unstable


def collect(cfg, work, seeds, dts):
    """The result: per dt the seed means and paired differences of every observable, per
    observable the fits; None while fewer than 3 seeds are whole."""
    whole, points, unstable = read_points(cfg, work, seeds, dts)
    dts = [dt for dt in dts if dt not in unstable]
    if len(whole) < 3:
        return None
    sv = {dt: [seed_values(p) for p in points[dt]] for dt in dts}
    bound = stability_bound(scene(cfg).shape, scene(cfg).mixture, "heun")
    result = {"machine": machine(), "config": cfg, "seeds": whole, "dts": dts,
              "unstable_dts": unstable, "stability_bound": bound, "rows": [], "fits": {},
              "fits_within_bound": {}, "per_seed": {},
              "cpu_seconds": sum(p["cpu"] for dt in dts for p in points[dt])
              + sum(p["prep_cpu"] for p in points[dts[0]])}
    for dt in dts:
        result["rows"].append({"dt": dt, "of_bound": dt / bound,
                               "cpu": sum(p["cpu"] for p in points[dt]),
                               "strain_per_block": points[dt][0]["strain_per_block"]})
    for key, _ in OBSERVABLES:
        values = np.array([[v[key][0] for v in sv[dt]] for dt in dts])
        blocks = np.array([[v[key][1] for v in sv[dt]] for dt in dts])
        d, seed_err, block_err = paired(values, blocks)
        for row, v, x, e, be in zip(result["rows"], values, d, seed_err, block_err):
            row[key] = {"mean": float(v.mean()),
                        "mean_err": float(v.std(ddof=1) / np.sqrt(v.size)),
                        "bias": float(x), "bias_err": float(e), "bias_block_err": float(be)}
        mean_err = values.std(axis=1, ddof=1) / np.sqrt(values.shape[1])
        result["fits"][key] = fit_observable(dts, values, mean_err, PAPER_DT)
        inside = [k for k, dt in enumerate(dts) if dt <= bound]
        if len(inside) >= 4 and len(inside) < len(dts):   # the fit without the steps past it
            result["fits_within_bound"][key] = fit_observable(
                [dts[k] for k in inside], values[inside], mean_err[inside], PAPER_DT)
        result["per_seed"][key] = values.tolist()
    return result



def rms(d):
    """Root mean square over seeds of the paired differences d (dts, seeds)."""
    return np.sqrt((d ** 2).mean(axis=1))


def collect_short(cfg, work, seeds, dts):
    """The coupled check: per observable the rms over seeds of the paired difference after
    SHORT_TIME (error by the delta method, sd(d^2) / (2 rms sqrt(n))), the mean difference,
    and the power-law fit of the rms; None while fewer than 3 seeds have every dyadic dt."""
    short = dict(cfg, short_time=SHORT_TIME)
    dts = dyadic(dts)
    pts = {(dt, s): load_point(point_path(work, cfg, dt, s, SHORT_TIME), short)
           for dt in dts for s in seeds}
    whole = [s for s in seeds if all(pts[dt, s] is not None and not pts[dt, s]["unstable"]
                                     for dt in dts)]
    if len(whole) < 3:
        return None
    n = len(whole)
    out = {"time": SHORT_TIME, "strain": SHORT_TIME * cfg["gamma_dot"], "dts": dts,
           "seeds": n, "observables": {}}
    for key in COUPLED:
        values = np.array([[pts[dt, s][key] for s in whole] for dt in dts])
        d = values - values[0]
        r = rms(d)
        err = (d ** 2).std(axis=1, ddof=1) / (2 * np.maximum(r, 1e-300) * np.sqrt(n))
        out["observables"][key] = {
            "rms": r.tolist(), "rms_err": err.tolist(), "mean": d.mean(axis=1).tolist(),
            "mean_err": (d.std(axis=1, ddof=1) / np.sqrt(n)).tolist(),
            "fit": fit_observable(dts, values, err, PAPER_DT, statistic=rms)}
    return out


# --- command line ----------------------------------------------------------------------------

def command(args):
    """The command that measures the result again."""
    return ("python benchmarks/studies/heun_bias.py --work WORK"
            f" --N {args.N} --phi {args.phi:g} --gamma-dot {sci(args.gamma_dot)}"
            " --dt " + " ".join(f"{dt:g}" for dt in args.dt)
            + f" --seeds {args.seeds} --prep {args.prep:g} --transient {args.transient:g}"
            f" --blocks {args.blocks} --block-strain {args.block_strain:g}"
            f" --every {args.every:g}")


def arguments():
    ap = parser(__doc__)
    ap.add_argument("--work", required=True,
                    help="directory of the cached (dt, seed) points (outside the repository)")
    ap.add_argument("--N", type=int, default=64)
    ap.add_argument("--phi", type=float, default=0.75)
    ap.add_argument("--gamma-dot", type=float, default=1e-2)
    ap.add_argument("--dt", type=float, nargs="+", default=list(DTS),
                    help="the steps [t0], the first the reference")
    ap.add_argument("--seeds", type=int, default=48)
    ap.add_argument("--prep", type=float, default=3.0, help="strain of the preparation")
    ap.add_argument("--transient", type=float, default=1.0, help="strain discarded per run")
    ap.add_argument("--blocks", type=int, default=15)
    ap.add_argument("--block-strain", type=float, default=10.0)
    ap.add_argument("--every", type=float, default=0.05, help="strain between samples")
    ap.add_argument("--collect-only", action="store_true",
                    help="no runs: the result from the points on disk")
    return ap.parse_args()


def main():
    args = arguments()
    cfg = {"N": args.N, "phi": args.phi, "gamma_dot": args.gamma_dot, "prep": args.prep,
           "transient": args.transient, "blocks": args.blocks,
           "block_strain": args.block_strain, "every": args.every}
    seeds = list(range(1, args.seeds + 1))
    if not args.collect_only:
        run_all(cfg, args.work, seeds, args.dt)
        run_checks(cfg, args.work, seeds, args.dt)
    result = collect(cfg, args.work, seeds, args.dt)
    if result is None:
        print("fewer than 3 seeds have every dt on disk: nothing to write")
        return
    result["short"] = collect_short(cfg, args.work, result["seeds"], args.dt)
    result["short_shapes"] = {shape: dict(collect_short(c, args.work, seeds, args.dt) or {},
                                          phi=c["phi"])
                              for shape, c in check_configs(cfg).items()}
    result["command"] = command(args)
    write_result(NAME, result, markdown(result, image=NAME + ".png"), args.out)
    plot(result, args.out)


if __name__ == "__main__":
    main()
