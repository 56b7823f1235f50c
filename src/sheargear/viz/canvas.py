"""matplotlib, loaded when a figure is drawn: a missing install says how to get it; figures
are drawn without pyplot and written by suffix."""

import os

# the installed package's extra, and the same from a source checkout (an editable install)
INSTALL_HINT = ('plotting needs matplotlib: pip install "sheargear[plot]" '
                '(in a source checkout: pip install -e ".[plot]")')
SUFFIXES = (".png", ".pdf", ".svg")


class MissingMatplotlib(ImportError):
    """matplotlib is not installed; the message is the install hint."""


def require_matplotlib():
    """The matplotlib module, or MissingMatplotlib with the install hint."""
    try:
        import matplotlib
    except ImportError:
        raise MissingMatplotlib(INSTALL_HINT) from None
    return matplotlib


def new_figure(width, height, **kw):
    """A matplotlib Figure (constrained layout, no pyplot)."""
    require_matplotlib()
    from matplotlib.figure import Figure
    return Figure(figsize=(width, height), layout="constrained", **kw)


def save_figure(fig, path, dpi=200):
    """Write fig to path; the format follows the suffix (.png, .pdf, .svg)."""
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in SUFFIXES:
        raise ValueError(f"-o = {str(path)!r}: the suffix must be one of {', '.join(SUFFIXES)}")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=dpi, format=ext[1:], bbox_inches="tight", pad_inches=0.05)
    return path
