"""Regenerate the figures and tables of docs/reproduction.md from results/reproduction/*.csv.

    python docs/reproduction/make_reproduction.py        # a few seconds

Every figure is drawn by `sheargear plot` from the sweep summaries in results/reproduction, as
anyone can draw it; the tables (the points each shape has, phi_1 / phi_2 / phi_J / mu_J per
shape against the paper, the Fig. 5 line, the two rotation estimators side by side) go to
docs/reproduction/tables.md. A figure the data cannot make yet is listed there with the reason.
"""

import math
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
OUT = Path(__file__).resolve().parent
RESULTS = REPO / "results" / "reproduction"
DPI = 150

# (file prefix, the paper's phi_J where its text gives one: Sec. 5.1 and Fig. 5)
SHAPES = (("rods", 0.906), ("cross_beta0.25", 0.78), ("cross_beta0.5", None),
          ("cross_beta1", 0.67), ("staples", None))
# Fig. 5: phi_J linear in A/A_env, through the rods (1, 0.906) with intercept ~ 0.28
PAPER_INTERCEPT, PAPER_RODS = 0.28, 0.906
# (figure, paper figure, which sweeps)
FIGURES = (("rheology", "Fig. 4", "cross_"), ("flow", "flow curves (not a paper figure)", ""),
           ("jamming", "Fig. 5", ""),
           ("friction", "Figs. 6-7", ""), ("rotation", "Fig. 9", ""), ("order", "Fig. 10", ""),
           ("rotation-order", "Fig. 11", ""), ("director", "Fig. 12", ""))


SWEEPS = REPO / "configs" / "sweeps" / "reproduction"


def _sweep(stem):
    import yaml
    with open(SWEEPS / f"{stem}.yaml") as fh:
        return yaml.safe_load(fh)


def _complete(stem):
    """Whether results/reproduction/STEM.csv holds every point of its sweep file."""
    path = RESULTS / f"{stem}.csv"
    if not path.exists():
        return False
    with open(path) as fh:
        return sum(1 for _ in fh) - 1 == len(_sweep(stem)["axes"]["phi"])


def _data_set(stem):
    """The shape, mixture and rate of a sweep file: the sweeps of one shape at one rate (split
    over schemes, NAME.yaml and NAME_measured.yaml) make one data set."""
    base = _sweep(stem)["base"]
    return repr((base["shape"], base.get("mixture"), float(base["gamma_dot"])))


def finished(path):
    """Whether the CSV's data set is whole: it and every other sweep of its shape and rate hold
    all their points (a sweep still running has fewer)."""
    mine = _data_set(Path(path).stem)
    return all(_complete(p.stem) for p in SWEEPS.glob("*.yaml") if _data_set(p.stem) == mine)


def csvs(prefix="", every=False):
    """The result CSVs whose name starts with prefix: the finished sweeps (every: all)."""
    paths = sorted(str(p) for p in RESULTS.glob(f"{prefix}*.csv"))
    return paths if every else [p for p in paths if finished(p)]


def plot(figure, prefix):
    """`sheargear plot` of the sweeps whose file starts with prefix: (ok, message)."""
    out = OUT / f"{figure}.png"
    cmd = [sys.executable, "-m", "sheargear", "plot", *csvs(prefix), "--figure", figure,
           "-o", str(out), "--dpi", str(DPI)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        out.unlink(missing_ok=True)
        return False, (res.stderr.strip().splitlines() or ["failed"])[-1]
    return True, " ".join(res.stdout.split())


def cell(label):
    """A shape label as a markdown table cell (a mixture's label holds '|')."""
    return label.replace("|", "\\|")


def fmt(x, digits=3):
    return "–" if not (isinstance(x, float) and math.isfinite(x)) else f"{x:.{digits}f}"


def scheme(path):
    """The integration scheme of a sweep's rows, as its summary CSV records it."""
    import csv

    from sheargear.kernels.layout import DEFAULT_TOL, TICKED   # TICKED: dt is the largest step

    def extras(r):
        """The keys set away from their defaults (rows of older versions leave them empty)."""
        out = []
        if r.get("rkc_damping") not in (None, "", "nan"):
            out.append(f"damping {float(r['rkc_damping']):g}")
        if r.get("tol") and float(r["tol"]) != DEFAULT_TOL:
            out.append(f"tol {float(r['tol']):g} D")
        if r.get("error_norm") not in (None, "", "max"):
            out.append(f"{r['error_norm']} norm")
        if r.get("stability") == "measured":
            out.append("stability: measured")
        return "".join(f"{x}, " for x in out)

    with open(path, newline="") as fh:
        seen = {(r["integrator"], extras(r), float(r["dt"])) for r in csv.DictReader(fh)}
    return ", ".join(f"{i} ({extra}dt {'≤' if i in TICKED else '='} {dt:.3g})"
                     for i, extra, dt in sorted(seen))


def inventory(rows):
    """Which points each shape has: rate -> (n phi, phi range, N, strain)."""
    lines = ["| sweep | γ̇ | φ points | φ range | N | strain (transient) | scheme | finished |",
             "|---|---|---|---|---|---|---|---|"]
    for path in csvs(every=True):
        from sheargear.viz.data import read_summaries
        sub = read_summaries([path])
        if not sub:
            continue
        phis = sorted(r["phi"] for r in sub)
        r0 = sub[0]
        lines.append(f"| {Path(path).stem} | {r0['gamma_dot']:g} | {len(sub)} | "
                     f"{phis[0]:g}–{phis[-1]:g} | {r0['N']:g} | {r0['strain']:g} "
                     f"({r0['transient']:g}) | {scheme(path)} | "
                     f"{'yes' if finished(path) else 'running'} |")
    return lines


def jamming_table(rows, notes):
    from sheargear.analysis.jamming import estimate_jamming
    from sheargear.analysis.shape_trends import (
        friction_at_jamming,
        linear_fit,
        shape_of,
    )
    first = {}
    for r in rows:
        first.setdefault(r["shape"], r)
    mu = {p["shape"]: p for p in friction_at_jamming(rows, notes)}
    lines = ["| shape | A/A_env | γ̇₁ / γ̇₂ | φ₁ | φ₂ | φ_J | μ_J | paper φ_J | Fig. 5 line | note |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    slope = (PAPER_RODS - PAPER_INTERCEPT)
    pts = []
    for est in estimate_jamming(rows):
        shape = shape_of(first[est.shape])
        conv = shape.convexity if shape is not None else math.nan
        paper = dict(SHAPES).get(_prefix(first[est.shape]))
        line = PAPER_INTERCEPT + slope * conv
        m = mu.get(est.shape, {}).get("mu_J", math.nan)
        lines.append(f"| {cell(est.shape)} | {fmt(conv)} | "
                     f"{est.gamma_dot_1:g} / {est.gamma_dot_2:g} | {fmt(est.phi_1)} | "
                     f"{fmt(est.phi_2)} | {fmt(est.phi_J)} | {fmt(m)} | "
                     f"{fmt(paper) if paper else '–'} | {fmt(line)} | {est.note or ''} |")
        if math.isfinite(est.phi_J) and math.isfinite(conv):
            pts.append((conv, est.phi_J))
    fit = ["", "Fig. 5 line, phi_J = intercept + slope A/A_env, least squares over the shapes "
           f"with a finite phi_J ({len(pts)}):"]
    if len(pts) >= 2:
        s, c, e = linear_fit([p[0] for p in pts], [p[1] for p in pts])
        fit.append(f"slope {s:.3f}, intercept {c:.3f}"
                   + (f" ± {e:.3f}" if math.isfinite(e) else "")
                   + f" (paper: intercept ≈ {PAPER_INTERCEPT}, slope ≈ {slope:.3f} "
                   "through the rods)")
    else:
        fit.append("not yet: fewer than two shapes have a finite phi_J.")
    return lines + fit


def _prefix(row):
    name = row.get("shape_name") or row["shape"].split("(")[0]
    if name == "cross":
        return f"cross_beta{row['beta']:g}"
    return {"rod": "rods", "staple": "staples"}.get(name, name)


def rotation_table(rows):
    """Both estimators of -<theta_dot>/gamma_dot at each shape's smallest rate."""
    lines = ["| shape | γ̇ | φ | time average of θ̇ | net angles | difference / combined error |",
             "|---|---|---|---|---|---|"]
    by = defaultdict(list)
    for r in rows:
        by[r["shape"]].append(r)
    for shape, sub in by.items():
        g = min(r["gamma_dot"] for r in sub)
        for r in sorted((r for r in sub if r["gamma_dot"] == g), key=lambda r: r["phi"]):
            a, ea = r["rotation"], r["rotation_err"]
            b, eb = r["rotation_net"], r["rotation_net_err"]
            z = (a - b) / math.hypot(ea, eb) if ea > 0 or eb > 0 else math.nan
            lines.append(f"| {cell(shape)} | {g:g} | {r['phi']:g} | {a:.4f} ± {ea:.4f} | "
                         f"{b:.4f} ± {eb:.4f} | {fmt(z, 1)} |")
    return lines


def main():
    from sheargear.viz.data import read_summaries
    rows = read_summaries(csvs())
    notes = []
    out = ["# Reproduction tables", "",
           "Generated by `python docs/reproduction/make_reproduction.py` from "
           "`results/reproduction/*.csv`; do not edit by hand. The estimates and figures use the "
           "finished sweeps only, a shape's rate counting once all its sweeps are (a running "
           "sweep's CSV holds the points done so far).", "",
           "## Points", "", *inventory(rows), "",
           "## Jamming per shape (Sec. 5.1, Figs. 5 and 7)", "",
           "φ₁: the largest φ where p/γ̇ agrees within 2 combined errors at the two smallest "
           "rates; φ₂: Z = Z_iso = 6 at the smallest rate, interpolated; φ_J = (φ₁ + φ₂)/2; "
           "μ_J = μ(φ_J) at the smallest rate. 'Fig. 5 line': 0.28 + (0.906 − 0.28) A/A_env, "
           "the paper's line through the rods.", "",
           *jamming_table(rows, notes), "",
           "## Figures", ""]
    for figure, paper, prefix in FIGURES:
        ok, msg = plot(figure, prefix)
        out.append(f"- {paper}, `{figure}`: " + (f"![{figure}]({figure}.png)" if ok
                                                  else f"not drawn: {msg}"))
    out += ["", "## The rotation rate, both estimators (Sec. 5.2)", "",
            "The time average of the instantaneous θ̇ and each particle's net unwrapped rotation "
            "over the steady window (`rotation_net`); the figures use the second.", "",
            *rotation_table(rows), ""]
    if notes:
        out += ["## Notes", "", *[f"- {n}" for n in dict.fromkeys(notes)], ""]
    (OUT / "tables.md").write_text("\n".join(out))
    print(f"wrote {OUT.relative_to(REPO) / 'tables.md'}")


if __name__ == "__main__":
    main()
