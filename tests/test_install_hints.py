"""the install hints of the optional extras name both ways to get them: the installed
package's extra and, in a source checkout, the editable install of the same extra."""

import sys

import pytest

from sheargear.config.errors import ConfigError
from sheargear.runs import export
from sheargear.sweep.executor import DaskExecutor
from sheargear.viz.canvas import INSTALL_HINT


def both_ways(message, extra):
    """Whether message gives pip install "sheargear[extra]" and pip install -e ".[extra]"."""
    return (f'pip install "sheargear[{extra}]"' in message
            and f'pip install -e ".[{extra}]"' in message)


def hide(monkeypatch, package):
    """Make `import package` (and its submodules) fail as if it were not installed."""
    for name in [m for m in sys.modules if m == package or m.startswith(package + ".")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, package, None)


def test_plot_hint():
    assert both_ways(INSTALL_HINT, "plot")


def test_export_hint(monkeypatch, tmp_path):
    hide(monkeypatch, "gsd")
    with pytest.raises(export.MissingGsd) as e:
        export.write_gsd(tmp_path / "x.gsd", None, [])
    assert both_ways(str(e.value), "export")
    assert not (tmp_path / "x.gsd").exists()


def test_sweep_hint(monkeypatch):
    hide(monkeypatch, "dask")
    with pytest.raises(ConfigError) as e:
        DaskExecutor(address="tcp://127.0.0.1:1")
    assert both_ways(str(e.value), "sweep")
    assert str(e.value).startswith("--scheduler = ")
