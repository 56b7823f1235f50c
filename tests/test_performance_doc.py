"""docs/performance.md is what benchmarks/report.py assembles from benchmarks/results."""

import importlib.util
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_performance_doc_is_the_text_generated_from_the_stored_results():
    spec = importlib.util.spec_from_file_location("report", ROOT / "benchmarks" / "report.py")
    report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(report)
    doc = (ROOT / "docs" / "performance.md").read_text()
    assert doc == report.render(), "docs/performance.md is stale: run python benchmarks/report.py"
