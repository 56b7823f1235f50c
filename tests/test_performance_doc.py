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


def test_the_scheme_comparison_measures_differences_in_combined_errors(tmp_path):
    """rkc_vs_default on two hand-made tables: the difference in units of the combined error
    sqrt(e_a^2 + e_b^2), only phis present in both, evaluations from the column, Heun's count
    100 strain / gamma_dot."""
    spec = importlib.util.spec_from_file_location("report", ROOT / "benchmarks" / "report.py")
    report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(report)
    study = report.load("studies/rkc_vs_default.py")
    keys = [k for k, _ in study.OBSERVABLES]
    head = ["phi", "shape", "N", "gamma_dot", "strain", "transient", "seed", "integrator",
            "output", "reliable", "force_evaluations", "tol", "error_norm"]
    head += [c for k in keys for c in (k, k + "_err")]

    def table(name, integrator, phis, value, err, evals):
        path = tmp_path / name
        lines = [",".join(head)]
        for phi in phis:
            row = [str(phi), "cross", "512", "1e-05", "30.0", "5.0", "1", integrator,
                   f"phi={phi}.h5", "True", str(evals), "0.03", "max"]
            row += [str(v) for _ in keys for v in (value, err)]
            lines.append(",".join(row))
        path.write_text("\n".join(lines) + "\n")
        return str(path)

    a = study.read_rows(table("a.csv", "adaptive", [0.55, 0.6], 10.0, 0.3, 1000))
    b = study.read_tables([table("b.csv", "rkc", [0.6, 0.7], 11.0, 0.4, 100)])
    pts = study.compare(a, b)
    assert [p["phi"] for p in pts] == [0.6]
    assert pts[0]["evaluations"] == [1000, 100]
    assert abs(pts[0]["heun_evaluations"] - 3e8) < 1e-6 * 3e8
    for k in keys:
        assert abs(pts[0]["observables"][k]["z"] - 1.0 / 0.5) < 1e-12
    text = study.markdown({"points": pts})
    assert "| 0.6 | 1 | 0.03, max | 1e3 / 1e2 | 10× | 3e+06× |" in text
    assert "beyond 2σ at 0 of 1" in text
    # two seeds of one setting: their mean difference and the error of the mean
    twin = [dict(pts[0], seed=1), dict(pts[0], seed=2)]
    twin[1]["observables"] = {k: {"default": [10.0, 0.3], "rkc": [10.0, 0.4], "z": 0.0}
                              for k in keys}
    # a third row of the same tolerance under another norm is a setting of its own, not a seed
    other = dict(twin[1], seed=3, norm=["max", "p99"])
    means = "\n".join(study._seed_means(twin + [other]))
    assert "| 0.6 | 0.03, max | 2 | +0.5 ± 0.35 (+1.4) |" in means   # (1 + 0) / 2, 0.5 sqrt(2) / 2
    assert "p99" not in means


def test_the_slow_rate_point_extrapolates_its_window_to_strain_110():
    """slow_rate_point on a hand-made summary row: 100 s over strain 0.5 is 22 000 s for strain
    110; 2e6 force evaluations over 0.5 / 1e-6 = 5e5 t0 are 4 per t0, 25x fewer than Heun's
    100; 1e5 steps over 5e5 t0 are a mean step of 5 t0."""
    spec = importlib.util.spec_from_file_location("report", ROOT / "benchmarks" / "report.py")
    report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(report)
    study = report.load("studies/slow_rate_point.py")
    row = {"integration_steps": 1e5, "force_evaluations": 2e6, "rejected_steps": 10.0,
           "wall_seconds": 100.0, "p_over_gamma_dot": 1.0, "Z": 5.0}
    p = study.point(row, 0.5, 1, "rkc, max")
    assert abs(p["hours_110"] - 22000 / 3600) < 1e-12
    assert abs(p["evals_per_t0"] - 4.0) < 1e-12 and abs(p["mean_step"] - 5.0) < 1e-12
    text = study.markdown({"machine": "test machine", "phis": {"0.7": {"state": "s",
                                                                        "points": [p]}}})
    assert "| rkc, max | 1 | 4 | 25x | 5 |" in text and "6.11 h" in text


def test_the_slow_rate_point_reports_a_whole_run_from_its_summary():
    """A whole run at 1e-6 over strain 110 is 1.1e8 t0: 1.1e8 force evaluations are 1 per t0,
    100x fewer than Heun's 100; 1.1e7 steps a mean step of 10 t0; 7200 s of wall 2 h."""
    from types import SimpleNamespace
    spec = importlib.util.spec_from_file_location("report", ROOT / "benchmarks" / "report.py")
    report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(report)
    study = report.load("studies/slow_rate_point.py")
    cfg = SimpleNamespace(phi=0.7, N=512, integrator="rkc", rkc_damping=5.0, tol=0.01,
                          error_norm=None, stability=None, threads=1, strain=110.0,
                          transient=10.0, gamma_dot=1e-6)
    row = {"integration_steps": "1.1e7", "force_evaluations": "1.1e8", "rejected_steps": "11000",
           "wall_seconds": "7200"}
    for k, _, _ in study.FULL_OBSERVABLES:
        row[k], row[k + "_err"] = "2.5", "0.125"
    r = study.whole_run("phi=0.7.h5", cfg, row)
    assert abs(r["evals_per_t0"] - 1.0) < 1e-12 and abs(r["mean_step"] - 10.0) < 1e-12
    assert abs(r["hours"] - 2.0) < 1e-12
    assert r["scheme"] == "rkc, damping 5, tol 0.01 D, max norm"
    text = study.markdown({"machine": "test machine", "phis": {}, "full": [r]})
    assert ("| 0.7 | rkc, damping 5, tol 0.01 D, max norm | 1 | 110 (10) | 1 | 100x | 10 | 0.001 "
            "| 2 h |") in text
    assert "2.5 ± 0.12" in text
