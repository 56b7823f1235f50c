"""the public API at the top level: every name resolves, and to the same object however much of
the package was imported before."""

import subprocess
import sys

import sheargear

CODE = """
import sheargear.config, sheargear.runs.output, sheargear.runs.driver, sheargear.model.shapes
import sheargear
from sheargear import Shape, Simulation, Species, System, load_config, open, run, shapes
assert callable(run) and run.__module__ == "sheargear.runs.driver", run
assert callable(open) and open.__module__ == "sheargear.runs.reader", open
assert callable(load_config) and shapes.__name__ == "sheargear.model.shapes"
print("ok")
"""


def test_names_resolve_after_any_import():
    res = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.strip() == "ok", res.stderr


def test_every_public_name_is_there():
    for name in sheargear.__all__ + ["open"]:
        assert getattr(sheargear, name) is not None, name
    assert set(sheargear.__all__) <= set(dir(sheargear))
