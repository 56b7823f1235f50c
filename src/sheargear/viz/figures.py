"""the paper's figures (Marschall & Teitel, Figs. 3-7, 9-12, 14-16) by name, from summaries and
run files.

Summary figures (rheology.py, orientation.py) read one or more summary CSVs (analysis.summary,
one row per run) or sweep directories (their summary.csv) and draw each shape with its own
marker and colour at every strain rate (curves.py). Run figures (runs.py) read one or more run
files (run.output layout). `isolated` needs no input.

    >>> fig = make_figure("rheology", ["sweep/a.h5.summary.csv", "sweep/b.h5.summary.csv"])
    >>> save_figure(fig, "fig4.pdf")
    >>> isolated_curves()["rotation"]          # Eq. (21) on a grid of C

matplotlib is imported lazily (`require_matplotlib`), and figures are drawn with the Agg
canvas through matplotlib.figure.Figure: no pyplot, no global backend state, no display.
"""

from dataclasses import dataclass

from sheargear.analysis.shape_trends import (
    friction_at_jamming,
    isolated_curves,
    jamming_points,
    linear_fit,
    shape_of,
)
from sheargear.sweep.files import summary_sources

from .canvas import MissingMatplotlib, require_matplotlib, save_figure
from .data import display_label, is_run_file, read_summaries, run_analysis
from .orientation import (
    fig_director,
    fig_isolated,
    fig_order,
    fig_rotation,
    fig_rotation_order,
)
from .rheology import fig_flow, fig_friction, fig_jamming, fig_rheology
from .runs import fig_contacts, fig_correlations, fig_timeseries

__all__ = [
    "FIGURES",
    "MissingMatplotlib",
    "display_label",
    "friction_at_jamming",
    "isolated_curves",
    "jamming_points",
    "linear_fit",
    "make_figure",
    "read_summaries",
    "require_matplotlib",
    "run_analysis",
    "save_figure",
    "shape_of",
]


@dataclass(frozen=True)
class _Figure:
    build: object
    kind: str   # "summary" (CSV rows), "run" (run files) or "none"
    paper: str


FIGURES = {
    "rheology": _Figure(fig_rheology, "summary", "Fig. 4"),
    "flow": _Figure(fig_flow, "summary", "-"),
    "jamming": _Figure(fig_jamming, "summary", "Fig. 5"),
    "friction": _Figure(fig_friction, "summary", "Figs. 6-7"),
    "rotation": _Figure(fig_rotation, "summary", "Fig. 9"),
    "order": _Figure(fig_order, "summary", "Fig. 10"),
    "rotation-order": _Figure(fig_rotation_order, "summary", "Fig. 11"),
    "director": _Figure(fig_director, "summary", "Fig. 12"),
    "isolated": _Figure(fig_isolated, "none", "Fig. 3"),
    "timeseries": _Figure(fig_timeseries, "run", "-"),
    "contacts": _Figure(fig_contacts, "run", "Fig. 14"),
    "correlations": _Figure(fig_correlations, "run", "Figs. 15-16"),
}


def make_figure(name, sources=(), notes=None):
    """The Figure `name` (a key of FIGURES) from summary CSVs, sweep directories or run files.

    notes (a list) collects what was left out and why. Raises ValueError for the wrong
    kind or number of inputs, MissingMatplotlib without matplotlib.
    """
    require_matplotlib()
    notes = [] if notes is None else notes
    if name not in FIGURES:
        raise ValueError(f"--figure = {name!r}: must be one of {', '.join(FIGURES)}")
    spec = FIGURES[name]
    sources = summary_sources([str(s) for s in sources])
    if spec.kind == "none":
        if sources:
            notes.append(f"--figure {name} is drawn from the shapes alone: inputs ignored")
        return spec.build(notes)
    runs = [s for s in sources if is_run_file(s)]
    if spec.kind == "run":
        if not sources or len(runs) != len(sources):
            raise ValueError(f"--figure {name}: give one or more run files (.h5), got "
                             f"{sources or 'none'}")
        from sheargear.runs.output import check_run_file
        for path in runs:
            check_run_file(path)   # NotARun, a ValueError naming the file
        return spec.build(runs, notes)
    if not sources or runs:
        raise ValueError(f"--figure {name}: give one or more summary CSVs, got "
                         f"{sources or 'none'}")
    rows = read_summaries(sources)
    if not rows:
        raise ValueError(f"--figure {name}: the summaries hold no rows")
    return spec.build(rows, notes)
