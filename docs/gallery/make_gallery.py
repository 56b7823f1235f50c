"""Regenerate every image of README.md and docs/ from the current engine.

    python docs/gallery/make_gallery.py            # about a minute or two on two cores

What it does, in order:
  1. runs the demo (configs/demo.yaml) with `sheargear run` into a temporary directory (never
     into the repository) and analyses it with `sheargear analyze`;
  2. draws every figure that `sheargear plot` has (its FIGURES table): the run figures
     (timeseries, contacts, correlations) and a snapshot (`render`) of that run, the summary
     figures (rheology, flow, jamming, friction, rotation, order, rotation-order, director) of
     results/reproduction/*.csv, and the isolated-particle curves, with the functions that
     `sheargear plot` and `sheargear render` call;
  3. writes docs/gallery/demo_summary.txt: the demo's wall time and steady-state results,
     the only source of demo numbers quoted in the documentation.

Every text of a figure is raised to at least MIN_PT points (the plot command's legends and
panel titles use 6.5-8 pt), so that the images stay legible where the documentation shows them
at their size in inches (96 px per inch on screen; the PNGs are DPI px per inch). A PNG larger
than MAX_BYTES is stored with a 256-colour palette. A figure that the inputs cannot make at all
is skipped with a note, and an old image of it removed.
"""

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
OUT = Path(__file__).resolve().parent
DPI = 150
MIN_PT = 9.0
MAX_BYTES = 200_000
# the demo's observables quoted in demo_summary.txt: (column, meaning)
QUOTED = (("p_over_gamma_dot", "p / gamma_dot [k_e t0 / D^2]"),
          ("Z", "contacts per particle"),
          ("rotation", "-<theta_dot> / gamma_dot"),
          ("S2", "nematic order S_2"))


def sheargear(*args):
    """Run the command line in this interpreter; its output goes to this terminal."""
    cmd = [sys.executable, "-m", "sheargear", *map(str, args)]
    print("$ sheargear " + " ".join(map(str, args)), flush=True)
    subprocess.run(cmd, check=True)


def legible(fig, min_pt=MIN_PT):
    """Raise every text of fig below min_pt points to min_pt."""
    from matplotlib.text import Text
    for text in fig.findobj(Text):
        if text.get_fontsize() < min_pt:
            text.set_fontsize(min_pt)
    return fig


def save(fig, name):
    """fig as OUT/name.png at DPI, palette-compressed when larger than MAX_BYTES."""
    from PIL import Image

    from sheargear.viz.canvas import save_figure
    path = OUT / f"{name}.png"
    save_figure(legible(fig), path, DPI)
    if path.stat().st_size > MAX_BYTES:
        with Image.open(path) as im:
            rgb = im.convert("RGB")
        rgb.quantize(colors=256).save(path, optimize=True, dpi=(DPI, DPI))
    with Image.open(path) as im:
        w, h = im.size
    print(f"wrote {path.relative_to(REPO)}: {w} x {h} px ({w / DPI:.1f} x {h / DPI:.1f} in), "
          f"{path.stat().st_size / 1000:.0f} kB", flush=True)


def figure(kind, sources):
    """One figure of `sheargear plot`, or None (with its notes) when the inputs cannot make it."""
    from sheargear.viz.figures import make_figure
    notes = []
    try:
        fig = make_figure(kind, [str(s) for s in sources], notes)
    except ValueError as e:
        print(f"skipped {kind}: {e}", flush=True)
        (OUT / f"{kind}.png").unlink(missing_ok=True)
        return None
    for note in notes:
        print(f"  note ({kind}): {note}")
    return fig


def demo_summary(csv_path, seconds, load, path):
    """demo_summary.txt: the wall time of `sheargear run` and the quoted observables."""
    with open(csv_path, newline="") as fh:
        row = next(csv.DictReader(fh))
    lines = [
        "sheargear demo (configs/demo.yaml), made by docs/gallery/make_gallery.py",
        f"machine: {os.cpu_count()} cores, load average {load:.1f} when the run started",
        (f"sheargear run, whole command: {seconds:.1f} s (including compilation when the "
         "kernel cache was empty)"),
        f"the run loop, after compilation (wall_seconds): {float(row['wall_seconds']):.1f} s",
        (f"N = {row['N']}, phi = {row['phi']}, gamma_dot = {row['gamma_dot']}, "
         f"strain = {row['strain']}, integrator = {row['integrator']}"),
        "steady state (strain >= transient), mean +- standard error:",
    ]
    for col, meaning in QUOTED:
        lines.append(f"  {col:<17} {float(row[col]):.4g} +- {float(row[col + '_err']):.2g}"
                     f"   {meaning}")
    lines.append(f"errors reliable: {row['reliable']}"
                 + (f" ({row['notes']})" if row["notes"] else ""))
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path.relative_to(REPO)}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workdir", help="directory for the demo's run files (default: a "
                   "temporary directory, removed at the end)")
    args = p.parse_args(argv)
    from sheargear.viz.figures import FIGURES
    from sheargear.viz.render import read_run, snapshot_figure

    with tempfile.TemporaryDirectory(prefix="sheargear-gallery-") as tmp:
        work = Path(args.workdir or tmp)
        work.mkdir(parents=True, exist_ok=True)
        run_file = work / "demo.h5"
        for stale in (run_file, Path(f"{run_file}.summary.csv")):
            stale.unlink(missing_ok=True)
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        sheargear("run", REPO / "configs" / "demo.yaml", "-o", run_file, "-q")
        seconds = time.perf_counter() - t0
        sheargear("analyze", run_file)
        demo_summary(f"{run_file}.summary.csv", seconds, load, OUT / "demo_summary.txt")

        run = read_run(run_file)
        save(snapshot_figure(run.frame(-1), "orientation"), "snapshot")
        results = sorted((REPO / "results" / "reproduction").glob("*.csv"))
        inputs = {"run": [run_file], "summary": results, "none": []}
        figures = [(name, inputs[spec.kind]) for name, spec in FIGURES.items()]
        for kind, sources in figures:
            fig = figure(kind, sources)
            if fig is not None:
                save(fig, kind)
    return 0


if __name__ == "__main__":
    os.chdir(REPO)
    raise SystemExit(main())
