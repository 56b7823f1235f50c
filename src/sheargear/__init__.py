"""sheargear: athermal, overdamped 2D spherocylinder-union particles in steady Lees-Edwards shear.

The public API, loaded on first use (so that `import sheargear` and reading a config load no
numba):

    >>> from sheargear import Shape, System, Species, Simulation, load_config, run, shapes
    >>> system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=64, phi=0.6)
    >>> sim = Simulation(system, gamma_dot=1e-3, seed=1)
    >>> sim.run(100)

`sheargear.open(path)` reads a run file: its config, time series (xarray or pandas),
snapshots, summary and boxes (runs/reader.py).

Sub-packages, one layer each (ARCHITECTURE.md): kernels, model, config, analysis, runs, sweep,
viz, cli.
"""

import importlib

from sheargear import _startup
from sheargear._version import __version__

__all__ = [
    "ConfigError",
    "IntegratorState",
    "RunConfig",
    "Shape",
    "Simulation",
    "Species",
    "System",
    "__version__",
    "load_config",
    "run",
    "shapes",
]
# sheargear.open(path) reads a run file (run.reader); left out of __all__ so that
# `from sheargear import *` never hides the built-in open

# public name -> (module, attribute); attribute None: the module itself
_API = {
    "Shape": ("sheargear.model.shapes", "Shape"),
    "shapes": ("sheargear.model.shapes", None),
    "System": ("sheargear.model.system", "System"),
    "Species": ("sheargear.model.system", "Species"),
    "Simulation": ("sheargear.model.simulation", "Simulation"),
    "IntegratorState": ("sheargear.model.simulation", "IntegratorState"),
    "load_config": ("sheargear.config", "load_config"),
    "RunConfig": ("sheargear.config", "RunConfig"),
    "ConfigError": ("sheargear.config", "ConfigError"),
    "run": ("sheargear.runs.driver", "run"),
    "open": ("sheargear.runs.reader", "open"),
}


def __getattr__(name):
    if name not in _API:
        raise AttributeError(f"module 'sheargear' has no attribute {name!r}")
    module, attr = _API[name]
    value = importlib.import_module(module)
    return value if attr is None else getattr(value, attr)


def __dir__():
    return sorted(set(globals()) | set(_API))


_startup.install()
