"""golden values: every scene's state, forces and stress, bit for bit, after a short sheared run.

What this guards: a change that is meant to leave the engine's arithmetic untouched (a
refactor, a reorganisation of modules, a rename, a new path that claims the same results)
must leave every result identical to the last bit. Each case builds a small dense system
through the public API, advances it with one `Simulation.run` call, and compares the sha256
of the positions, the forces and torques, the pressure tensor, the elastic energy, the step
counter and the force-evaluation count against `golden.json`.

The stored digests are the engine's own output, so they say nothing about whether the physics
is right (the other test files check that against analytic results, finite differences and
brute force); they say that it has not moved. A change that alters the physics or the
arithmetic on purpose (a new force law, another summation order, a different step controller)
rewrites them with

    PYTHONPATH=src NUMBA_NUM_THREADS=2 python tests/test_golden.py --regenerate

and its commit message says why the numbers changed. Regenerating runs every case at one and
at two Numba threads and refuses to write unless the two agree bit for bit.

Bits also depend on the platform (CPU, numpy, numba, llvmlite, libm): `golden.json` records
the versions it was made with, and a failure names them when they differ from the running ones.
"""

import argparse
import functools
import hashlib
import json
import os
import platform
import sys

import llvmlite
import numba
import numpy as np
import pytest

# The one place that names modules: the public names, from the package top level where it
# exports them, else from the modules that hold them today.
try:
    from sheargear import TICKS, Simulation, Species, System, stability_bound
    from sheargear.model import shapes
except ImportError:
    from sheargear.model import shapes
    from sheargear.kernels.layout import TICKS
    from sheargear.model.limits import stability_bound
    from sheargear.model.simulation import Simulation
    from sheargear.model.system import Species, System

GOLDEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "golden.json")

MONO = (Species(1.0, 1.0),)
BIDISPERSE = (Species(1.0, 0.5), Species(1.4, 0.5))

# name: (shape builder, mixture, phi). Dense enough for several contacts per particle
# (Z > 2 is checked), so that the contact forces, not the host flow alone, set the motion.
SCENES = {
    "rod": (lambda: shapes.rod(4.0), MONO, 0.8),
    "cross0.5": (lambda: shapes.cross(4.0, beta=0.5), MONO, 0.7),
    "cross0.25": (lambda: shapes.cross(4.0, beta=0.25), MONO, 0.75),
    # D_ij != 1 in the general kernel (with one width D_ij = 1, and dividing by it is exact)
    "cross0.5_bidisperse": (lambda: shapes.cross(4.0, beta=0.5), BIDISPERSE, 0.7),
    "staple": (lambda: shapes.staple(4.0), MONO, 0.6),
    "disk": (lambda: shapes.disk(), BIDISPERSE, 0.85),
    "custom": (lambda: shapes.custom([[0, 0, 3, 0], [0, 0, 1, 2], [3, 0, 3.5, -1]]), MONO, 0.7),
}
N = 48
GAMMA_DOT = 1e-2
SEED = 7
HEUN_DT = 0.02
HEUN_STEPS = 300
# adaptive: dt_max is the engine default (the stability bound) and the clock counts ticks of
# dt_max / TICKS; 250 dt_max of clock is 250 to 700 accepted steps in these scenes
ADAPTIVE_SPAN = 250
# rkc: steps of at most RKC_DT (its stage count from the measured spectral radius) over
# RKC_SPAN of them; measured: the adaptive scheme with stability="measured" and dt twice the
# bound, over ADAPTIVE_SPAN of its largest steps
RKC_DT = 1.0
RKC_SPAN = 100
SCHEMES = ("heun", "adaptive", "rkc", "measured")
CASES = [f"{scene}-{scheme}" for scene in SCENES for scheme in SCHEMES]
QUANTITIES = ("pos", "forces", "stress", "energy", "step_count", "force_evaluations")


def digest(value, dtype):
    """sha256 hex digest of value as a little-endian contiguous array of dtype ('<f8', '<i8')."""
    return hashlib.sha256(np.ascontiguousarray(value, dtype=dtype).tobytes()).hexdigest()


def run_case(case, threads):
    """One case's run at a Numba thread count: ({quantity: digest}, Z at the end)."""
    scene, integrator = case.rsplit("-", 1)
    build, mixture, phi = SCENES[scene]
    shape = build()
    system = System(shape, mixture, N=N, phi=phi)
    extra = {}
    if integrator == "heun":
        dt, n = HEUN_DT, HEUN_STEPS
    elif integrator == "rkc":
        dt, n = RKC_DT, None   # RKC_SPAN largest steps, in its ticks
    elif integrator == "measured":
        integrator, extra = "adaptive", {"stability": "measured"}
        dt, n = 2 * stability_bound(shape, mixture, "adaptive"), ADAPTIVE_SPAN * TICKS
    else:
        dt, n = stability_bound(shape, mixture, "adaptive"), ADAPTIVE_SPAN * TICKS
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        sim = Simulation(system, gamma_dot=GAMMA_DOT, dt=dt, integrator=integrator, seed=SEED,
                         **extra)
        sim.run(RKC_SPAN * sim.max_ticks if n is None else n)
        m = sim.measure()
        values = {"pos": (sim.pos, "<f8"), "forces": (sim.forces(), "<f8"),
                  "stress": (sim.stress(), "<f8"), "energy": (m["energy"], "<f8"),
                  "step_count": (sim.step_count, "<i8"),
                  "force_evaluations": (sim.force_evaluations, "<i8")}
    finally:
        numba.set_num_threads(before)
    return {q: digest(*values[q]) for q in QUANTITIES}, m["Z"]


@functools.lru_cache(maxsize=None)
def _cached(case, threads):
    return run_case(case, threads)


def platform_info():
    return {"machine": platform.machine(), "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__,
            "llvmlite": llvmlite.__version__}


@functools.lru_cache(maxsize=None)
def stored():
    with open(GOLDEN) as f:
        return json.load(f)


def check(case, quantity, threads):
    digests, Z = _cached(case, threads)
    assert Z > 2.0, f"{case}: Z = {Z:.3g} at the end; the scene is meant to be dense"
    want = stored()["digests"].get(f"{case}/{quantity}")
    if want is None:
        pytest.fail(f"{case}: no stored digest of {quantity} in {GOLDEN} (--regenerate)",
                    pytrace=False)
    if digests[quantity] != want:
        note = ""
        if stored()["platform"] != platform_info():
            note = (f"; the digests were made on {stored()['platform']}, this is "
                    f"{platform_info()}")
        pytest.fail(f"{case}: {quantity} changed at {threads} thread(s) "
                    f"(sha256 {digests[quantity][:12]}..., stored {want[:12]}...){note}",
                    pytrace=False)


@pytest.mark.parametrize("quantity", QUANTITIES)
@pytest.mark.parametrize("case", CASES)
def test_golden(case, quantity):
    check(case, quantity, 1)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs NUMBA_NUM_THREADS >= 2")
@pytest.mark.parametrize("case", CASES)
def test_golden_two_threads(case):
    for quantity in QUANTITIES:
        check(case, quantity, 2)


def regenerate(path):
    """Run every case at 1 and 2 threads; write the digests only if the two agree."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        print(f"NUMBA_NUM_THREADS = {numba.config.NUMBA_NUM_THREADS}: regenerating needs at "
              f"least 2, to check that 1 and 2 threads give the same bits", file=sys.stderr)
        return 2
    digests = {}
    for case in CASES:
        one, Z = run_case(case, 1)
        two, _ = run_case(case, 2)
        differ = [q for q in QUANTITIES if one[q] != two[q]]
        if differ:
            print(f"{case}: 1 and 2 threads differ in {', '.join(differ)}; nothing written",
                  file=sys.stderr)
            return 1
        if not Z > 2.0:
            print(f"{case}: Z = {Z:.3g} at the end; the scene is meant to be dense; "
                  f"nothing written", file=sys.stderr)
            return 1
        print(f"{case}: Z = {Z:.2f}, 1 and 2 threads agree")
        digests.update({f"{case}/{q}": one[q] for q in QUANTITIES})
    with open(path, "w") as f:
        json.dump({"platform": platform_info(), "digests": digests}, f, indent=1)
        f.write("\n")
    print(f"wrote {len(digests)} digests to {path}")
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="rewrite the golden digests (see the docstring)")
    parser.add_argument("--regenerate", action="store_true", required=True)
    parser.add_argument("--output", default=GOLDEN, help="where to write (default: %(default)s)")
    sys.exit(regenerate(parser.parse_args().output))
