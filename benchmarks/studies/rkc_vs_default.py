"""The rkc scheme against the default, point by point, on the reproduction's own runs.

The same sweep points (shape, N, phi, gamma_dot, seed, strain, transient, sampling: so the same
prepared states) run once with the default scheme (adaptive) and once with integrator rkc; their
summary rows are compared observable by observable: the difference in units of the combined
standard error sqrt(err_a^2 + err_b^2) of the two independent steady states. Costs are the
engine's force-evaluation counts (independent of the machine's load), read from the summary's
`force_evaluations` column or, for rows written without it, from each run file's checkpoint;
the paper's Heun at dt = 0.02 needs 100 evaluations per t0, i.e. 100 strain / gamma_dot.

Inputs are the summary CSVs of results/; with run directories given, the run files supply the
counts the CSVs lack. Writes benchmarks/results/rkc_vs_default.json and .md.

    python benchmarks/studies/rkc_vs_default.py \\
        --default results/reproduction/cross_beta0.5_1e-5.csv results/studies/default_seed2_1e-5_cross_beta0.5.csv \\
        --rkc results/studies/rkc_1e-5_cross_beta0.5.csv results/studies/rkc_tol_1e-5_cross_beta0.5.csv results/studies/rkc_seed2_1e-5_cross_beta0.5.csv results/studies/rkc_seed3_1e-5_cross_beta0.5.csv results/studies/rkc_damping*_1e-5_cross_beta0.5.csv results/studies/norm_*1e-5_cross_beta0.5.csv results/studies/measured_1e-5_cross_beta0.5.csv \\
        [--default-runs RUNS/cross_beta0.5_1e-5] [--rkc-runs RUNS/rkc_1e-5_cross_beta0.5]
"""

import argparse
import csv
import math
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from common import sci, write_result

from sheargear.kernels.layout import RKC_DAMPING

ROOT = os.path.dirname(os.path.dirname(HERE))
OBSERVABLES = (("p_over_gamma_dot", "p/γ̇"), ("Z", "Z"), ("rotation_net", "−⟨θ̇⟩/γ̇"),
               ("S2", "S₂"), ("mu", "μ"))
HEUN_PER_T0 = 100.0   # the paper's Heun: two force evaluations per step of 0.02 t0


def state_key(row):
    """The prepared state a row starts from: (phi, seed)."""
    return round(float(row["phi"]), 6), int(row["seed"])


def read_rows(paths):
    """The default's rows by (phi, seed), from one or more summary CSVs."""
    return {state_key(r): r for r in read_tables([paths] if isinstance(paths, str) else paths)}


def read_tables(paths):
    """The rkc tables' rows, every one (several tolerances may share a phi)."""
    rows = []
    for path in paths:
        with open(path, newline="") as f:
            rows += list(csv.DictReader(f))
    return rows


def setting(row):
    """The scheme's setting of a row: its tolerance [D] and norm (with rkc's damping where the
    row sets it: rkc_damping), the defaults (0.03 D, max)
    where a controlled scheme's row does not say (rkc rows written before the summary
    recorded rkc's tolerance), '' for a fixed-step scheme."""
    tol, norm = row.get("tol") or "nan", row.get("error_norm") or ""
    named = re.search(r"(?:^|_)tol=([^_]+)", row.get("point", ""))   # sweep.spec.point_name
    if tol == "nan" and named:
        tol = named.group(1)
    damping = row.get("rkc_damping") or ""
    if row["integrator"] in ("adaptive", "rkc"):
        norm = norm or "max"
        if damping and damping != "nan" and float(damping) != RKC_DAMPING:
            norm += f", damping {float(damping):g}"
        if row.get("stability") == "measured":
            norm += ", adaptive with stability: measured"
        return (tol if tol != "nan" else "0.03"), norm
    return "", ""


def evaluations(row, runs):
    """The row's force evaluations: its column, else its run file's checkpoint, else None."""
    value = row.get("force_evaluations", "")
    if value not in ("", None):
        return int(float(value))
    if runs is None:
        return None
    from sheargear.runs import output
    path = os.path.join(runs, os.path.basename(row["output"]))
    try:
        return int(output.read_checkpoint(path)["state"].force_evaluations)
    except (OSError, TypeError, KeyError, ValueError):
        return None


def compare(default, rkc, default_runs=None, rkc_runs=None):
    """One dict per rkc row whose (phi, seed) the default's rows have, by phi, seed and
    tolerance."""
    points = []
    rkc = sorted((r for r in rkc if state_key(r) in default),
                 key=lambda r: (*state_key(r), -float(setting(r)[0] or 0)))
    for b in rkc:
        phi = state_key(b)[0]
        a = default[state_key(b)]
        for key in ("shape", "N", "gamma_dot", "strain", "transient", "seed"):
            if a[key] != b[key]:
                raise SystemExit(f"phi = {phi}: {key} differs ({a[key]} against {b[key]})")
        span = float(a["strain"]) / float(a["gamma_dot"])
        p = {"phi": phi, "seed": state_key(b)[1], "shape": a["shape"], "N": int(a["N"]),
             "gamma_dot": float(a["gamma_dot"]), "strain": float(a["strain"]),
             "integrators": [a["integrator"], b["integrator"]],
             "tol": [setting(a)[0], setting(b)[0]], "norm": [setting(a)[1], setting(b)[1]],
             "evaluations": [evaluations(a, default_runs), evaluations(b, rkc_runs)],
             "heun_evaluations": HEUN_PER_T0 * span,
             "reliable": [a["reliable"], b["reliable"]], "observables": {}}
        for key, _ in OBSERVABLES:
            va, ea, vb, eb = (float(x) for x in (a[key], a[key + "_err"], b[key],
                                                  b[key + "_err"]))
            sigma = math.hypot(ea, eb)
            p["observables"][key] = {"default": [va, ea], "rkc": [vb, eb],
                                     "z": (vb - va) / sigma if sigma > 0 else math.nan}
        points.append(p)
    return points


def _ratio(num, den):
    return f"{num / den:.3g}×" if num and den else "–"


def markdown(res):
    pts = res["points"]
    lines = ["# The rkc scheme against the default on the same prepared states", ""]
    if not pts:
        return "\n".join(lines + ["No point is in both tables yet.", ""])
    p0 = pts[0]
    about = (f"{p0['shape']}, N = {p0['N']}, γ̇ = {sci(p0['gamma_dot'])}, strain "
             f"{p0['strain']:g} per point (the reproduction's sweep points; the rkc run of each "
             "starts from the same seed's placement). Each difference is in units of the "
             "combined standard error of the two independent steady states; force "
             "evaluations are the engine's counts.")
    regenerate = ("Regenerate: `python benchmarks/studies/rkc_vs_default.py` (its docstring has "
                  "the inputs); the rkc points come from "
                  "`configs/sweeps/studies/rkc_1e-5_cross_beta0.5.yaml` (the default tolerance), "
                  "`rkc_tol_1e-5_cross_beta0.5.yaml` (tighter ones) and other seeds "
                  "`rkc_seed2_…`, `rkc_seed3_…` against `default_seed2_…`; the damping eps = 5 from "
                  "`rkc_damping_…`, `rkc_damping_seeds_…` and `rkc_damping_tol_…` (tol 0.01 D); "
                  "the adaptive scheme with stability: measured in the rkc columns, from "
                  "`measured_1e-5_cross_beta0.5.yaml`; "
                  "other error "
                  "norms from `norm_1e-5_cross_beta0.5.yaml`, `norm_max_…`, `norm_jammed_…` "
                  "and `norm_seeds_…`, whose rows join the tables when their CSVs are in "
                  "results/studies (its README says which are).")
    lines += [about, "", regenerate, ""]
    head = ("| φ | seed | rkc tol [D], norm | force evaluations default / rkc | rkc fewer than default "
            "| than Heun dt 0.02 |")
    lines += [head + "".join(f" {label}: default, rkc (Δ/σ) |" for _, label in OBSERVABLES),
              "|" + "---|" * (6 + len(OBSERVABLES))]
    for p in pts:
        ev_a, ev_b = p["evaluations"]
        tol, norm = p["tol"][1], p["norm"][1]
        row = (f"| {p['phi']:g} | {p['seed']} | {tol or '–'}, {norm or '–'} "
               f"| {sci(ev_a) if ev_a else '–'} / {sci(ev_b) if ev_b else '–'} "
               f"| {_ratio(ev_a, ev_b)} | {_ratio(p['heun_evaluations'], ev_b)} |")
        for key, _ in OBSERVABLES:
            o = p["observables"][key]
            (va, ea), (vb, eb) = o["default"], o["rkc"]
            row += f" {va:.4g} ± {ea:.2g}, {vb:.4g} ± {eb:.2g} ({o['z']:+.1f}) |"
        lines.append(row)
    lines += ["", _verdict(pts), ""]
    lines += _seed_means(pts)
    return "\n".join(lines)


def _seed_means(pts):
    """Where a (phi, tolerance, norm) has several seeds: the mean difference rkc - default of
    each observable over the seeds, with the error of that mean (the seeds are independent)."""
    groups = {}
    for p in pts:
        groups.setdefault((p["phi"], p["tol"][1], p["norm"][1]), []).append(p)
    many = {k: v for k, v in groups.items() if len(v) > 1}
    if not many:
        return []
    out = ["Over the seeds (mean difference rkc − default ± its error, and in units of it):", "",
           "| φ | rkc tol [D], norm | seeds |" + "".join(f" {label} |" for _, label in OBSERVABLES),
           "|" + "---|" * (3 + len(OBSERVABLES))]
    for (phi, tol, norm), group in sorted(many.items(),
                                          key=lambda kv: (kv[0][0], kv[0][2], -float(kv[0][1]))):
        row = f"| {phi:g} | {tol}, {norm} | {len(group)} |"
        for key, _ in OBSERVABLES:
            d = [p["observables"][key]["rkc"][0] - p["observables"][key]["default"][0]
                 for p in group]
            e = [math.hypot(p["observables"][key]["rkc"][1], p["observables"][key]["default"][1])
                 for p in group]
            mean, err = sum(d) / len(d), math.sqrt(sum(x * x for x in e)) / len(e)
            row += f" {mean:+.3g} ± {err:.2g} ({mean / err:+.1f}) |"
        out.append(row)
    return out + [""]


def _verdict(pts):
    """One line per observable: the largest |Δ|/σ and how many points lie beyond 2σ."""
    out = []
    for key, label in OBSERVABLES:
        z = [abs(p["observables"][key]["z"]) for p in pts]
        out.append(f"{label}: largest |Δ|/σ {max(z):.1f}, beyond 2σ at {sum(v > 2 for v in z)} "
                   f"of {len(z)} points")
    flagged = sum(1 for p in pts for r in p["reliable"] if r != "True")
    tail = (f" {flagged} of {2 * len(pts)} rows flag their errors as not reliable (the "
            "steady state spans fewer correlation times than the block tests ask), so σ may be "
            "underestimated there." if flagged else "")
    return "; ".join(out) + "." + tail


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--default", nargs="+", default=[
        os.path.join(ROOT, "results", "reproduction", "cross_beta0.5_1e-5.csv"),
        os.path.join(ROOT, "results", "studies", "default_seed2_1e-5_cross_beta0.5.csv")],
                    help="the default scheme's summary CSVs")
    ap.add_argument("--rkc", nargs="+", default=[os.path.join(
        ROOT, "results", "studies", f"rkc_{name}1e-5_cross_beta0.5.csv")
        for name in ("", "tol_", "seed2_", "seed3_", "damping_", "damping_seeds_", "damping_tol_")] + [os.path.join(
        ROOT, "results", "studies", f"norm_{name}1e-5_cross_beta0.5.csv")
        for name in ("", "max_", "jammed_", "seeds_")] + [os.path.join(
        ROOT, "results", "studies", "measured_1e-5_cross_beta0.5.csv")],
        help="the rkc sweeps' summary CSVs (those that exist)")
    ap.add_argument("--default-runs", default=None,
                    help="the default sweep's directory (counts for rows without them)")
    ap.add_argument("--rkc-runs", default=None, help="an rkc sweep's directory")
    args = ap.parse_args()
    defaults = [path for path in args.default if os.path.exists(path)]
    tables = [path for path in args.rkc if os.path.exists(path)]
    points = compare(read_rows(defaults), read_tables(tables), args.default_runs,
                     args.rkc_runs)
    res = {"default": [os.path.relpath(path, ROOT) for path in defaults],
           "rkc": [os.path.relpath(path, ROOT) for path in tables], "points": points}
    write_result("rkc_vs_default", res, markdown(res))


if __name__ == "__main__":
    main()
