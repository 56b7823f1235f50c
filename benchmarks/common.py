"""What every benchmark shares: the machine, sheared states, timing and the result files.

A benchmark prepares its state apart from what it times, calls every timed function once
before timing it (compilation, the thread pool, the first list build), alternates what it
compares so that a slow spell of a shared machine hits all of it, and writes one result:
benchmarks/results/<name>.json (every number) and <name>.md (its tables, rendered from the
JSON); benchmarks/report.py assembles docs/performance.md from the JSON files.
"""

import argparse
import datetime
import json
import os
import platform
import time

import numba
import numpy as np

from sheargear.model import shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")
ROOT = os.path.dirname(HERE)

MONO = (Species(1.0, 1.0),)
BIDISPERSE = (Species(1.0, 0.5), Species(1.4, 0.5))


# --- the machine -----------------------------------------------------------------------------

def cpu_model():
    """The CPU's model name (/proc/cpuinfo), or the architecture off Linux."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine() or "unknown"


def machine():
    """The machine a result was measured on, and when (UTC date)."""
    try:
        layer = numba.threading_layer()
    except ValueError:  # no parallel kernel has run in this process
        layer = "not initialised"
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "numba": numba.__version__,
            "numpy": np.__version__, "python": platform.python_version(),
            "numba_threads": numba.config.NUMBA_NUM_THREADS, "threading_layer": layer,
            "load_average_1min": os.getloadavg()[0],  # other users' work on a shared machine
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")}


def machine_line(m):
    """One line naming the machine of a result (a dict from machine(), or a stored string)."""
    if isinstance(m, str):
        return f"Machine: {m}."
    parts = [m.get("cpu", "unknown CPU")]
    if m.get("cores"):
        parts.append(f"{m['cores']} cores")
    for key, name in (("numba", "numba"), ("numpy", "numpy"), ("python", "Python")):
        if m.get(key):
            layer = m.get("threading_layer") if key == "numba" else None
            layer = None if layer == "not initialised" else layer
            parts.append(f"{name} {m[key]}" + (f" ({layer})" if layer else ""))
    line = "Machine: " + ", ".join(parts)
    if m.get("date"):
        line += f"; measured {m['date']}"
    return line + "."


# --- CPU time stolen by the hypervisor -------------------------------------------------------

def cpu_ticks():
    """(stolen, all) CPU ticks of this machine so far (/proc/stat), or None off Linux."""
    try:
        with open("/proc/stat") as f:
            ticks = [int(v) for v in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    # user nice system idle iowait irq softirq steal [guest guest_nice, already in user]
    return ticks[7] if len(ticks) > 7 else 0, sum(ticks[:8])


class Steal:
    """Percentage of the machine's CPU time stolen by the hypervisor over the timed spans
    (a context manager; every span it is entered for adds up)."""

    def __init__(self):
        self.stolen = self.total = 0

    def __enter__(self):
        self._t0 = cpu_ticks()
        return self

    def __exit__(self, *exc):
        t1 = cpu_ticks()
        if self._t0 and t1:
            self.stolen += t1[0] - self._t0[0]
            self.total += t1[1] - self._t0[1]

    @property
    def percent(self):
        return 100.0 * self.stolen / self.total if self.total else float("nan")


# --- states ----------------------------------------------------------------------------------

def prepared(system, gamma_dot=1e-2, steps=5000, seed=1, skin=None):
    """(N, 3) positions: the random placement of seed sheared for steps Heun steps
    (dt = 0.02) at gamma_dot; 5000 steps at 1e-2 are strain 1."""
    prep = Simulation(system, gamma_dot=gamma_dot, seed=seed, skin=skin)
    prep.run(steps)
    return prep.pos


def at_rate(system, pos, gamma_dot, steps=50, step=0, **kw):
    """A Simulation from pos at clock step and gamma_dot (keywords as Simulation's), run for
    steps untimed: its kernels compiled and its list built."""
    sim = Simulation(system, gamma_dot=gamma_dot, pos=pos, step=step, **kw)
    sim.run(steps)
    return sim


def sheared(system, gamma_dot=1e-4, prep_gamma_dot=1e-2, prep_steps=5000, skin=None,
            warm_steps=50):
    """A Simulation at gamma_dot from a state sheared as prepared() says, ready to time."""
    pos = prepared(system, prep_gamma_dot, prep_steps, skin=skin)
    return at_rate(system, pos, gamma_dot, warm_steps, skin=skin)


def scaling_scene(N, prep_steps=1000):
    """The scene of the N-dependence benchmarks: N beta = 0.5 crosses at phi = 0.72, sheared
    at gamma_dot = 5e-2 for prep_steps steps (1000: strain 1), as a Simulation at 1e-4."""
    system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=N, phi=0.72)
    return at_rate(system, prepared(system, gamma_dot=5e-2, steps=prep_steps), 1e-4, 20)


# --- timing ----------------------------------------------------------------------------------

def timed(f, threads=None):
    """(seconds, value) of one call of f on threads numba threads (None: as set)."""
    if threads is not None:
        numba.set_num_threads(threads)
    t0 = time.perf_counter()
    value = f()
    return time.perf_counter() - t0, value


def windows(runs, reps, threads=(1, 2), warm=True, steal=None):
    """Every timing of each callable of runs (a dict) at each thread count: reps rounds, each
    calling every (thread count, callable) once in turn. With warm, each is called once per
    thread count first, untimed. steal: a Steal that the timed calls add to.
    Returns {(key, threads): [(seconds, value f returned), ...]}; the thread count is reset
    to numba's default."""
    if warm:
        for t in threads:
            for f in runs.values():
                timed(f, t)
    out = {(k, t): [] for k in runs for t in threads}
    try:
        for _ in range(reps):
            for t in threads:
                for k, f in runs.items():
                    if steal is None:
                        out[k, t].append(timed(f, t))
                    else:
                        with steal:
                            out[k, t].append(timed(f, t))
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return out


def best_times(runs, reps, threads=(1, 2), warm=True, steal=None):
    """{(key, threads): the shortest of the windows() timings [s]}: the noise of a shared
    machine only ever slows a run down."""
    return {kt: min(s for s, _ in w)
            for kt, w in windows(runs, reps, threads, warm, steal).items()}


# --- command line and result files -----------------------------------------------------------

def parser(doc):
    """An argument parser described by the first paragraph of doc, with --out."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--out", default=RESULTS, help="directory of the result files")
    return ap


def write_result(name, result, text, out=RESULTS):
    """Write result (JSON-able) to out/<name>.json and text to out/<name>.md."""
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, name + ".json"), "w") as f:
        json.dump(result, f, indent=1)
    with open(os.path.join(out, name + ".md"), "w") as f:
        f.write(text)
    print(f"wrote {os.path.join(out, name)}.json and .md", flush=True)


def cached(path, compute):
    """compute()'s JSON-able result, kept at path (written whole or not at all) and read back
    by later calls, so that a stopped study resumes where it was."""
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    out = compute()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path + ".tmp", "w") as f:
        json.dump(out, f)
    os.replace(path + ".tmp", path)
    return out


def load_result(name, results=RESULTS):
    """The stored result out/<name>.json, or None if there is none."""
    try:
        with open(os.path.join(results, name + ".json")) as f:
            return json.load(f)
    except OSError:
        return None


def sci(x):
    """x in the short scientific form of a rate: 1e-4, 2.5e-5."""
    mantissa, exponent = f"{x:.1e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def signed(x, digits=1):
    """x with its sign, and no sign where it rounds to zero: +0.5, -1.4, 0.0."""
    text = f"{x:+.{digits}f}"
    return text[1:] if float(text) == 0 else text


def table(header, rows):
    """Markdown table lines: header a list of column titles, rows lists of cell strings."""
    return (["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            + ["| " + " | ".join(str(c) for c in r) + " |" for r in rows])
