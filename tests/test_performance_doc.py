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


def test_the_lammps_comparison_skips_lammps_where_it_is_absent(tmp_path):
    spec = importlib.util.spec_from_file_location("report", ROOT / "benchmarks" / "report.py")
    report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(report)
    study = report.load("studies/disks_vs_lammps.py")
    python, why = study.lammps_python(str(tmp_path / "no-such-python"))
    assert python is None and "no LAMMPS Python" in why
    from common import load_result
    res = load_result("disks_vs_lammps")
    res.update(lammps=None, lammps_skipped=why)
    text = study.markdown(res)
    assert f"LAMMPS was not measured ({why})" in text and "LAMMPS section" not in text
