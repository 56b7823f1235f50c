"""The recommended default against the paper's scheme, with error bars from independent runs.

The work-precision study (speed_vs_error.py) compares every setting on one ramp per scene,
whose block-averaging error bars are too small near jamming.
Here the two settings that matter, the paper's Heun dt = 0.02 and the default (adaptive, max
norm, tol 0.03, dt up to the scene's stability bound: what a config without a scheme runs),
run from `--seeds` independently prepared states of each scene (seed k: random placement,
strain 1 at gamma_dot = 1e-2, strain 0.2 at the study's rate, as in speed_vs_error.py), each
over the same strain ramp. Per observable (p/gamma_dot, Z, -<theta_dot>/gamma_dot, S2 or S4):
the mean over seeds of each setting with its standard error from the seed-to-seed spread
(independent runs: no correlation time to estimate), and the paired difference (both
settings start from the same state, so part of the run-to-run spread cancels) in units of its
own standard error. Force evaluations are the engine's count (Simulation.force_evaluations).
Runs one (scene, seed) per worker process, 1 thread each.
Writes benchmarks/results/default_vs_paper.json and .md.

    # 34 min on 2 cores
    python benchmarks/studies/default_vs_paper.py [--seeds 16] [--strain 2] [--gamma-dot 1e-4]
"""

import multiprocessing
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)  # speed_vs_error
sys.path.insert(0, os.path.dirname(HERE))  # common
from common import machine, machine_line, parser, sci, signed, table, write_result  # noqa: E402
from sheargear.kernels import layout  # noqa: E402

OBSERVABLES = ("p_over_gamma_dot", "Z", "rotation")  # and S2 or S4, by the shape


def settings(system):
    from speed_vs_error import resolve
    paper = dict(integrator="heun", dt=0.02)
    default = dict(integrator="adaptive", dt="bound", tol=layout.DEFAULT_TOL,
                   norm=layout.DEFAULT_NORM)
    return resolve([paper, default], system)


def one_seed(task):
    """Both settings from the state prepared with this seed: observables and force evaluations."""
    scene, seed, N, gamma_dot, strain = task
    from speed_vs_error import prepared_state, steady_observables
    t0 = time.perf_counter()
    system, pos = prepared_state(scene, N, gamma_dot, seed=seed)
    fourfold = system.shape.C < 1e-9
    runs = [steady_observables(system, pos, gamma_dot, strain, 0.01, s, fourfold)
            for s in settings(system)]
    return dict(scene=scene, seed=seed, runs=runs, seconds=time.perf_counter() - t0)


def se(x):
    """Standard error of the mean of independent values."""
    return float(x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else float("nan")


def summarise(results):
    """Per scene and observable: each setting's mean and standard error over seeds, and the
    paired difference default - paper with its standard error."""
    out = {}
    for scene in sorted({r["scene"] for r in results}):
        rows = sorted((r for r in results if r["scene"] == scene), key=lambda r: r["seed"])
        ok = [r for r in rows if not any(run.get("unstable") for run in r["runs"])]
        names = list(ok[0]["runs"][0]["observables"]) if ok else []
        K = len(ok)
        obs = {}
        for name in names:
            a = np.array([r["runs"][0]["observables"][name][0] for r in ok])  # paper
            b = np.array([r["runs"][1]["observables"][name][0] for r in ok])  # default
            d = b - a
            obs[name] = dict(paper=float(a.mean()), paper_se=se(a), default=float(b.mean()),
                             default_se=se(b), diff=float(d.mean()), diff_se=se(d),
                             z_paired=float(d.mean() / se(d)) if se(d) > 0 else float("nan"),
                             z_unpaired=float((b.mean() - a.mean()) / np.hypot(se(a), se(b))))
        fe = [r["runs"][0]["force_evals"] / r["runs"][1]["force_evals"] for r in ok]
        out[scene] = dict(seeds=K, unstable=len(rows) - K, observables=obs,
                          force_eval_ratio_min=float(min(fe)) if fe else float("nan"),
                          force_eval_ratio_max=float(max(fe)) if fe else float("nan"),
                          default_setting=rows[0]["runs"][1]["setting"] if rows else None,
                          wall_paper=float(sum(r["runs"][0].get("wall", 0.0) for r in ok)),
                          wall_default=float(sum(r["runs"][1].get("wall", 0.0) for r in ok)))
    return out


def markdown(report):
    lines = ["# The default scheme against the paper's, over independent runs", ""]
    lines += header(report)
    for scene, s in report["scenes"].items():
        lines += [f"## {scene}", "",
                  f"Default: {s['default_setting']}; {s['seeds']} seeds"
                  + (f" ({s['unstable']} unstable, left out)" if s["unstable"] else "")
                  + f"; force evaluations saved: {s['force_eval_ratio_min']:.1f}-"
                  f"{s['force_eval_ratio_max']:.1f}x; wall time of the runs: paper "
                  f"{s['wall_paper']:.0f} s, default {s['wall_default']:.0f} s.", "",
                  "| observable | paper (Heun dt = 0.02) | default | paired difference | z |",
                  "|---|---|---|---|---|"]
        for name, o in s["observables"].items():
            lines.append(f"| {name} | {o['paper']:.5g} +- {o['paper_se']:.2g} | "
                         f"{o['default']:.5g} +- {o['default_se']:.2g} | "
                         f"{o['diff']:.3g} +- {o['diff_se']:.2g} | {o['z_paired']:.2f} |")
        lines.append("")
    return "\n".join(lines)


def header(report):
    return [machine_line(report["machine"]) + f" N = {report['N']}; gamma_dot = "
            f"{sci(report['gamma_dot'])}; strain {report['strain']:g} per run after the "
            f"preparation; {report['seeds']} seeds per scene, 1 thread per run. Mean over "
            "seeds +- its standard error (seed-to-seed spread); the paired difference "
            "default - paper over seeds, in units of its standard error (z).", "",
            f"Regenerate: `python benchmarks/studies/default_vs_paper.py --seeds "
            f"{report['seeds']} --strain {report['strain']:g} --gamma-dot "
            f"{sci(report['gamma_dot'])} --N {report['N']} --scenes "
            + " ".join(report["scenes"]) + "`.", ""]


def summary(report):
    """One table: per scene, the force evaluations saved and each observable's paired
    difference default - paper in units of its standard error, and relative to the paper's."""
    names = []
    for s in report["scenes"].values():
        names += [n for n in s["observables"] if n not in names]
    rows = []
    for scene, s in report["scenes"].items():
        lo, hi = f"{s['force_eval_ratio_min']:.1f}", f"{s['force_eval_ratio_max']:.1f}"
        saved = f"{lo}x" if lo == hi else f"{lo}-{hi}x"
        cells = []
        for n in names:
            o = s["observables"].get(n)
            cells.append("-" if o is None else
                         f"{signed(o['z_paired'], 2)} sigma "
                         f"({signed(100 * o['diff'] / o['paper'])} %)")
        rows.append([scene, s["seeds"], saved] + cells)
    z = [abs(o["z_paired"]) for s in report["scenes"].values() for o in s["observables"].values()]
    lines = ["# The default scheme against the paper's Heun dt = 0.02, over independent runs",
             ""] + header(report)
    lines += table(["scene", "seeds", "force evaluations saved"] + names, rows)
    lines += ["", f"{sum(v < 2 for v in z)} of {len(z)} differences lie within 2 sigma (at these "
              "error bars; the coupled checks, \"Each scheme's bias\" and the sections after it, "
              "resolve a 1 % bias). Every mean and error: benchmarks/results/default_vs_paper.md."]
    return "\n".join(lines) + "\n"


def main():
    ap = parser(__doc__)
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--strain", type=float, default=2.0)
    ap.add_argument("--gamma-dot", type=float, default=1e-4)
    ap.add_argument("--N", type=int, default=256)
    ap.add_argument("--scenes", nargs="+",
                    default=["cross0.5_phi0.65", "cross0.5_phi0.78", "rods4_phi0.85"])
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    args = ap.parse_args()
    from speed_vs_error import SCENES
    for sc in args.scenes:
        if sc not in SCENES:
            ap.error(f"--scenes: {sc!r} is not one of {', '.join(SCENES)}")
    tasks = [(sc, seed, args.N, args.gamma_dot, args.strain) for sc in args.scenes
             for seed in range(1, args.seeds + 1)]
    os.environ["NUMBA_NUM_THREADS"] = "1"  # inherited by the workers, before numba loads there
    results = []
    t0 = time.perf_counter()
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        for r in pool.imap_unordered(one_seed, tasks):
            results.append(r)
            print(f"{r['scene']} seed {r['seed']}: {r['seconds']:.0f} s "
                  f"({len(results)}/{len(tasks)}, {time.perf_counter() - t0:.0f} s)", flush=True)
    report = dict(machine=machine(), N=args.N, gamma_dot=args.gamma_dot, strain=args.strain,
                  seeds=args.seeds, scenes=summarise(results), runs=results)
    text = markdown(report)
    write_result("default_vs_paper", report, text, args.out)
    print(text)


if __name__ == "__main__":
    main()
