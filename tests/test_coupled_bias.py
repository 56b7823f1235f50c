"""benchmarks/studies/coupled_bias.py: each scheme starts from the snapshot's own state and box,
the reference against itself has no bias, and the verdict against the targets."""

import numpy as np
import pytest
from conftest import load_benchmark


@pytest.fixture(scope="module")
def study():
    return load_benchmark("studies/coupled_bias.py")


@pytest.fixture(scope="module")
def run_file(tmp_path_factory, warm):
    """A short sheared run with three snapshots, written by the driver."""
    from sheargear.config import load_config
    from sheargear.runs import driver
    path = tmp_path_factory.mktemp("coupled") / "run.h5"
    cfg = load_config({"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 24,
                       "phi": 0.6, "gamma_dot": 1e-2, "strain": 0.3, "transient": 0.05,
                       "sample_interval": 0.01, "snapshot_interval": 0.1,
                       "output": str(path)})
    driver.run(cfg, quiet=True)
    return str(path)


def test_every_scheme_starts_from_the_snapshot_and_its_box(study, run_file):
    """Started at a snapshot's time, each scheme's clock gives that snapshot's box strain, and
    with no time advanced its observables are the state's (the same for every scheme)."""
    from sheargear.runs.reader import RunFile
    run = RunFile(run_file)
    snaps, cfg = run.snapshots, run.config
    system = cfg.system()
    for k in range(len(snaps)):
        seen = []
        for spec in ("heun:dt=0.02", "adaptive", "rkc", "rkc:dt=0.5:tol=0.01:norm=p90"):
            sim, _ = study.simulation(system, cfg.gamma_dot, spec, np.array(snaps.pos[k]),
                                      float(snaps.time[k]))
            assert sim.box_strain == pytest.approx(float(snaps.box_strain[k]), abs=1e-12)
            seen.append(study.observe(sim, cfg.gamma_dot))
        for s in seen[1:]:
            assert s == pytest.approx(seen[0], rel=1e-9, abs=1e-12)   # offsets differ by ulps


def test_the_reference_against_itself_has_no_bias(study, run_file, tmp_path):
    """Twice the reference (the second from the cache of the first): every paired difference
    is exactly zero; a scheme's cost is its own (Heun: two evaluations per step)."""
    result = study.study([("0.6", run_file)], ["heun:dt=0.02", "heun:dt=0.02", "adaptive"],
                         span=2.0, states=2, work=str(tmp_path))
    summary = result["runs"]["0.6"]["summary"]["heun:dt=0.02"]
    assert summary["evaluations_per_t0"] == pytest.approx(100.0)
    for obs, _ in study.OBSERVABLES:
        assert summary[obs][1] == 0.0 and summary[obs][2] == 0.0


def test_the_verdict_against_the_targets(study):
    """meets: |bias| + 2 errors below every target; fails: |bias| - 2 errors above one;
    unresolved otherwise (relative targets scale with the reference's mean)."""
    ref = {obs: [10.0, 0.0, 0.0] for obs in study.TARGETS}

    def scheme(**bias):
        return {obs: [10.0, *bias.get(obs, (0.0, 0.0))] for obs in study.TARGETS}

    assert study.verdict(scheme(), ref) == "meets"
    assert study.verdict(scheme(Z=(0.05, 0.02)), ref) == "meets"         # 0.09 < 1 % of 10
    assert study.verdict(scheme(Z=(0.05, 0.03)), ref) == "unresolved"    # 0.11 > 0.1
    assert study.verdict(scheme(Z=(-0.2, 0.04)), ref) == "fails"         # 0.12 > 0.1
    assert study.verdict(scheme(S2=(0.005, 0.002)), ref) == "meets"      # absolute 0.01
    assert study.verdict(scheme(S2=(0.02, 0.004)), ref) == "fails"


def test_a_bad_scheme_spec_names_the_key(study):
    with pytest.raises(SystemExit, match="unknown key 'step'"):
        study.parse_scheme("rkc:step=3")
    assert study.parse_scheme("rkc:dt=3:norm=rms") == ("rkc", {"dt": 3.0, "norm": "rms"})
