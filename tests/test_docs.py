"""the documentation's examples run: every ```python block of README.md and docs/*.md, and the
doctest of the `sheargear` package docstring.

The blocks of one file run in order in one namespace (a later block may use what an earlier
one made), in a fresh temporary directory, so that the files they write stay out of the
repository. Shell blocks (```bash, ```text, ```yaml) are not run. The examples use small
systems so that each file takes seconds once the kernels are compiled.
"""

import doctest
import re
from pathlib import Path

import pytest

import sheargear

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# a fence opening a python block at the start of a line, up to the next closing fence
FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
# an image, as Markdown ![alt](path) or HTML <img src="path">
IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)|<img[^>]*\ssrc=\"([^\"]+)\"")


def python_blocks(text):
    """The source of every ```python block of a Markdown text, in order."""
    return [m.group(1) for m in FENCE.finditer(text)]


def test_python_blocks_are_found_and_nothing_else():
    text = ("intro\n```python\nx = 1\n```\n```bash\nrm -rf /\n```\n"
            "```python\ny = x + 1\n\n```\ntext ```python inline``` text\n")
    assert python_blocks(text) == ["x = 1\n", "y = x + 1\n\n"]


def test_the_readme_has_examples():
    # the README's Python API section is the one every user reads
    assert len(python_blocks((ROOT / "README.md").read_text())) >= 1


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_image_shown_exists(doc):
    shown = [a or b for a, b in IMAGE.findall(doc.read_text())]
    missing = [s for s in shown if not (doc.parent / s).is_file()]
    assert not missing, f"{doc.name} shows images that are not there: {missing}"


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_python_examples_run(warm, doc, tmp_path, monkeypatch):
    blocks = python_blocks(doc.read_text())
    if not blocks:
        pytest.skip(f"{doc.name} has no python blocks")
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__docs__"}
    for k, block in enumerate(blocks, 1):
        code = compile(block, f"{doc.relative_to(ROOT)}, python block {k}", "exec")
        exec(code, namespace)  # noqa: S102 - running the documentation's examples is the test


def test_package_docstring(warm):
    result = doctest.testmod(sheargear, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0
    assert result.failed == 0


def test_the_reproduction_tables_name_each_sweeps_scheme(tmp_path):
    """The points table of docs/reproduction/tables.md says the keys a sweep set away from
    their defaults (rkc's damping, a tolerance other than 0.03 D, a norm other than max, the
    measured stability), and nothing for rows that left them at the defaults or empty."""
    import csv
    import importlib.util
    path = ROOT / "docs" / "reproduction" / "make_reproduction.py"
    spec = importlib.util.spec_from_file_location("make_reproduction", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    rows = [{"integrator": "rkc", "dt": "296", "rkc_damping": "5.0", "tol": "0.01",
             "error_norm": "max", "stability": ""},
            {"integrator": "adaptive", "dt": "0.332", "rkc_damping": "nan", "tol": "0.03",
             "error_norm": "max", "stability": "bound"},
            {"integrator": "adaptive", "dt": "0.577", "rkc_damping": "", "tol": "0.03",
             "error_norm": "p99", "stability": "measured"}]
    out = tmp_path / "s.csv"
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    assert module.scheme(out) == ("adaptive (dt ≤ 0.332), adaptive (p99 norm, stability: "
                                  "measured, dt ≤ 0.577), rkc (damping 5, tol 0.01 D, dt ≤ 296)")
