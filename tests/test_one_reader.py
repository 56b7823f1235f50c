"""run files are read in one place: runs/output.py knows the layout, runs/reader.py
(sheargear.open) reads it for everything that comes after a run (analyze, plot, export). No
other module of the package opens an HDF5 file (h5py.File) or calls output's readers
(output.read_*, output.open_run), except the write path, which reads the checkpoint it
resumes from and the summary of the file it writes; the calls each of those makes are listed
below (ALLOWED), so that a new reading of a run file goes through the reader or shows up
here."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "src" / "sheargear"

# modules that read run files however they need to: the layout and the reader
READERS = {"runs/output.py", "runs/reader.py"}

# module -> (the reading calls it makes, why): the write path
ALLOWED = {
    "runs/transaction.py": ({"h5py.File"}, "opens the file for one write"),
    "runs/driver.py": ({"output.read_timeseries", "output.open_run"},
                       "the summary row of the file it has written"),
    "runs/preflight.py": ({"output.read_attrs", "output.read_checkpoint"},
                          "the file a run would overwrite, resume or extend"),
    "sweep/plan.py": ({"output.read_attrs", "output.read_checkpoint",
                       "output.read_timeseries"},
                      "whether a point's file is to be skipped, resumed or rerun"),
    "sweep/runner.py": ({"output.read_timeseries", "output.open_run"},
                        "the summary row of a skipped point's file"),
}

_OUTPUT_READER = re.compile(r"read_\w+|open_run")


def reading_calls(source):
    """{(name, line)} of the run-file readings in a module's source: h5py.File and
    output.read_* / output.open_run, however output or the function was imported (as a
    call or as a name passed on)."""
    tree = ast.parse(source)
    output_names, h5py_names, direct = set(), set(), {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name == "h5py":
                    h5py_names.add(a.asname or "h5py")
                elif a.name.endswith("runs.output") and a.asname:
                    output_names.add(a.asname)
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            for a in node.names:
                local = a.asname or a.name
                if a.name == "output" and (module.endswith("runs") or node.level):
                    output_names.add(local)
                elif module.endswith("output") and _OUTPUT_READER.fullmatch(a.name):
                    direct[local] = f"output.{a.name}"
                elif module == "h5py" and a.name == "File":
                    direct[local] = "h5py.File"
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            if node.value.id in output_names and _OUTPUT_READER.fullmatch(node.attr):
                found.add((f"output.{node.attr}", node.lineno))
            elif node.value.id in h5py_names and node.attr == "File":
                found.add(("h5py.File", node.lineno))
        elif isinstance(node, ast.Name) and node.id in direct:
            found.add((direct[node.id], node.lineno))
    return found


def test_the_detector_sees_every_form():
    """Each way of reaching a reader in a module's source is found, on its line."""
    source = """\
import h5py
from sheargear.runs import output
from .output import read_snapshots as snaps
from h5py import File
h5py.File('x.h5')
output.read_timeseries(p)
snaps(p)
File('y.h5')
with output.open_run(p) as f: pass
output.check_run_file(p); output.commit(p)
"""   # the last line: the gate and a write, no reading of the data
    assert reading_calls(source) == {("h5py.File", 5), ("output.read_timeseries", 6),
                                     ("output.read_snapshots", 7), ("h5py.File", 8),
                                     ("output.open_run", 9)}


def test_run_files_are_read_through_the_reader():
    """Outside output.py and reader.py only the write path reads run files, with the calls
    listed in ALLOWED; analyze, plot's run figures and export use sheargear.open."""
    extra = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel in READERS:
            continue
        allowed = ALLOWED.get(rel, (set(), ""))[0]
        extra += [f"{rel}:{line}: {name}" for name, line in reading_calls(path.read_text())
                  if name not in allowed]
    assert not extra, ("read run files through runs/reader.py (sheargear.open), not here:\n"
                       + "\n".join(sorted(extra)))


def test_the_analysis_and_plotting_modules_use_the_reader():
    """The modules that come after a run reach the file only through the reader."""
    for rel in ("runs/analyze.py", "runs/export.py", "viz/data.py", "viz/runs.py",
                "viz/figures.py", "viz/render.py", "cli/analyze.py", "cli/plot.py",
                "cli/export.py"):
        assert reading_calls((ROOT / rel).read_text()) == set(), rel
        assert rel not in ALLOWED
