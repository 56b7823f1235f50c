"""every kernel a run uses is compiled once: one signature per compiled function.

Numba compiles a function once per argument-type signature, and two habits of its typing
multiply kernels silently (contacts, dynamics.ensure_list): a prange index is int64 in the
host function and uint64 in the parallel body, and a constant argument is a literal type of
its own. Each extra copy is seconds of the cold compile. A fresh process with an empty
kernel cache (code loaded from a cache would not show the parallel bodies' copies) runs what
a user's runs run (Heun, Euler and adaptive, both pair kernels, measure and contacts) and
lists the compiled functions that hold more than one signature. It compiles everything:
~40-60 s.
"""

import json
import os
import subprocess
import sys

import pytest

CHILD = r"""
import json
import numba
from sheargear.kernels import adaptive, box, contacts, dynamics, geometry, neighbours
from sheargear.model import shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System
system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=32, phi=0.5)
for kernel in ("branched", "unbranched"):
    for integrator in ("heun", "euler", "adaptive"):
        sim = Simulation(system, gamma_dot=1e-2, integrator=integrator, seed=1,
                         pair_kernel=kernel)
        sim.run(5)
        sim.measure()
        sim.contacts()
twins = {}
for mod in (adaptive, box, contacts, dynamics, geometry, neighbours):
    for name in dir(mod):
        f = getattr(mod, name)
        if isinstance(f, numba.core.registry.CPUDispatcher) and len(f.signatures) > 1:
            twins[mod.__name__ + "." + name] = [str(s) for s in f.signatures]
print(json.dumps(twins))
"""


@pytest.mark.slow
def test_each_kernel_compiles_once(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    res = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                         check=True, env=env)
    twins = json.loads(res.stdout.strip().splitlines()[-1])
    assert twins == {}
