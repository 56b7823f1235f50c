"""`sheargear run` and `sheargear validate` end to end: files, summary, errors, signals."""

import csv
import glob
import math
import os
import signal
import subprocess
import sys
import threading
import time

import h5py
import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from conftest import wait_for_checkpoint

from sheargear.analysis.observables import SAMPLE_FIELDS
from sheargear.cli import main
from sheargear.config import load_config
from sheargear.runs import output

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

TINY = {
    "shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16, "phi": 0.5,
    "gamma_dot": 0.01, "dt": 0.02, "integrator": "heun", "strain": 0.2, "transient": 0.05,
    "sample_interval": 0.002, "snapshot_interval": 0.05, "seed": 4,
}


def write_config(tmp_path, name="tiny.yaml", **changes):
    cfg = dict(TINY, output=str(tmp_path / "run.h5"))
    cfg.update(changes)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(cfg))
    return path


def config_for(tmp_path, integrator):
    """TINY with this integrator (the adaptive one with dt_max 0.3, below the crosses' bound)."""
    return write_config(tmp_path, integrator=integrator,
                        dt=0.3 if integrator == "adaptive" else 0.02)


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_run_writes_documented_file_and_summary(warm, tmp_path):
    cfg = write_config(tmp_path)
    res = cli("run", cfg, "--quiet")
    assert res.exit_code == 0, res.output
    path = tmp_path / "run.h5"
    with h5py.File(path, "r") as f:
        assert f.attrs["status"] == "complete"
        assert "sheargear_version" in f.attrs and "units" in f.attrs
        assert yaml.safe_load(f.attrs["config"])["phi"] == 0.5
        assert f.attrs["config.phi"] == 0.5
        for name in SAMPLE_FIELDS + ("step",):
            assert f[f"timeseries/{name}"].shape == (101,)
        assert f["snapshots/pos"].shape == (5, 16, 3)
        assert np.allclose(f["snapshots/strain"][...], [0, 0.05, 0.1, 0.15, 0.2])
        for k in ("area", "C", "convexity", "inertia"):
            assert k in f["shape"].attrs
        strain = f["timeseries/strain"][...]
        assert np.allclose(strain, np.arange(101) * 0.002)
        ts = {k: f[f"timeseries/{k}"][...] for k in f["timeseries"]}
    with open(tmp_path / "run.h5.summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 1
    row = rows[0]
    keep = ts["strain"] >= 0.05 - 1e-12
    # the summary's means are the plain means of the stored steady-state samples
    assert float(row["pressure"]) == pytest.approx(ts["pressure"][keep].mean(), rel=1e-12)
    assert float(row["Z"]) == pytest.approx(ts["Z"][keep].mean(), rel=1e-12)
    assert float(row["rotation"]) == pytest.approx(-ts["theta_dot"][keep].mean(), rel=1e-12)
    assert float(row["p_over_gamma_dot"]) == pytest.approx(ts["pressure"][keep].mean() / 0.01)
    c, s = ts["cos2"][keep].mean(), ts["sin2"][keep].mean()
    assert float(row["S2"]) == pytest.approx(np.hypot(c, s), rel=1e-12)
    pxy = 0.5 * (ts["pxy"] + ts["pyx"])[keep].mean()
    sd = np.sqrt(pxy**2 + 0.25 * (ts["pxx"][keep].mean() - ts["pyy"][keep].mean()) ** 2)
    assert float(row["sigma_d"]) == pytest.approx(sd, rel=1e-12)
    assert float(row["mu"]) == pytest.approx(sd / ts["pressure"][keep].mean(), rel=1e-12)
    # time series are consistent with each other: p = (pxx + pyy) / 2, Z from the counts
    assert np.allclose(ts["pressure"], 0.5 * (ts["pxx"] + ts["pyy"]))
    assert np.allclose(ts["Z"], 2 * (ts["n_contacts"] + ts["n_side"]) / 16)


def test_existing_output_is_not_overwritten_without_force(warm, tmp_path):
    cfg = write_config(tmp_path)
    assert cli("run", cfg, "-q").exit_code == 0
    before = (tmp_path / "run.h5").read_bytes()
    res = cli("run", cfg, "-q")
    assert res.exit_code == 2 and "--force" in res.output
    assert (tmp_path / "run.h5").read_bytes() == before
    assert cli("run", cfg, "-q", "--force").exit_code == 0
    # a file sheargear did not write is never overwritten, --force or not
    (tmp_path / "mine.h5").write_bytes(b"precious")
    res = cli("run", cfg, "-q", "--force", "-o", tmp_path / "mine.h5")
    assert res.exit_code == 2 and (tmp_path / "mine.h5").read_bytes() == b"precious"


def test_overrides_reach_the_run(warm, tmp_path):
    cfg = write_config(tmp_path)
    res = cli("run", cfg, "-q", "--phi", "0.45", "--seed", "9", "--set", "shape.beta=0.25",
              "-o", tmp_path / "other.h5")
    assert res.exit_code == 0, res.output
    stored = yaml.safe_load(output.read_attrs(tmp_path / "other.h5")["config"])
    assert stored["phi"] == 0.45 and stored["seed"] == 9 and stored["shape"]["beta"] == 0.25


def test_a_config_without_a_scheme_runs_the_recommended_default(warm, tmp_path):
    # no integrator, no dt: adaptive with its largest step at the stability bound
    from sheargear.model import shapes
    from sheargear.model.limits import stability_bound
    from sheargear.model.system import Species
    cfg = write_config(tmp_path)
    raw = yaml.safe_load(cfg.read_text())
    del raw["integrator"], raw["dt"]
    cfg.write_text(yaml.safe_dump(raw))
    res = cli("run", cfg, "-q")
    assert res.exit_code == 0, res.output
    stored = yaml.safe_load(output.read_attrs(tmp_path / "run.h5")["config"])
    assert stored["integrator"] == "adaptive"
    assert stored["dt"] == stability_bound(shapes.cross(4.0, beta=0.5), (Species(),), "adaptive")
    with open(tmp_path / "run.h5.summary.csv") as f:
        assert next(csv.DictReader(f))["integrator"] == "adaptive"


@pytest.mark.parametrize("path", sorted(glob.glob(os.path.join(ROOT, "configs", "*.yaml"))))
def test_validate_accepts_every_shipped_config(path):
    res = cli("validate", path)
    assert res.exit_code == 0, res.output
    assert "L" in res.output and "integration_steps" in res.output and "tick" not in res.output


def table(output, head):
    """{name: cells} of the table under the line starting with `head` in validate's output
    (cells split at runs of two or more spaces; a blank unit leaves one cell fewer)."""
    import re
    block = output.split("\n" + head, 1)[1].split("\n", 1)[1]
    rows = {}
    for line in block.splitlines():
        if not line.startswith("  "):
            break
        cells = re.split(r"\s{2,}", line.strip())
        rows[cells[0]] = cells
    return rows


def derived_table(output):
    """{name: (value, unit, meaning)} of validate's derived table."""
    rows = table(output, "derived")
    return {k: tuple(c[1:]) if len(c) == 4 else (c[1], "", c[2]) for k, c in rows.items()}


@pytest.mark.parametrize("integrator", ["euler", "heun"])
def test_validate_reports_steps_and_force_evaluations(tmp_path, integrator):
    """TINY: strain 0.2 at gamma_dot 0.01, dt 0.02: 0.2 / (0.01 x 0.02) = 1000 steps, of one
    force evaluation each (Euler) or two (Heun's predictor and corrector)."""
    res = cli("validate", config_for(tmp_path, integrator))
    assert res.exit_code == 0, res.output
    derived = derived_table(res.output)
    assert derived["integration_steps"][0] == "1000"
    assert derived["force_evaluations"][0] == {"euler": "1000", "heun": "2000"}[integrator]
    assert "particle_steps" not in derived and "n_steps" not in derived


@pytest.mark.parametrize("integrator", ["heun", "adaptive", "rkc"])
def test_validate_prints_a_unit_and_a_meaning_for_every_derived_value(tmp_path, integrator):
    """Every quantity derived() returns is a row of the table, with the unit and the meaning
    of derived.QUANTITIES (a controller's meaning for adaptive and rkc)."""
    from sheargear.config import derived as table_of
    path = config_for(tmp_path, integrator)
    res = cli("validate", path)
    assert res.exit_code == 0, res.output
    printed = derived_table(res.output)
    values = load_config(path).derived()
    # all but norm_rank, which is there for a percentile error_norm only
    assert list(printed) == list(values) == [q.name for q in table_of.QUANTITIES
                                             if q.name != "norm_rank"]
    units = {q.name: q.unit for q in table_of.QUANTITIES}
    for name, (value, unit, meaning) in printed.items():
        assert unit == units[name] and meaning == table_of.meaning(name, integrator)
    controller = integrator != "heun"
    # a controller chooses its steps: the fewest it can take, and --estimate for the rest
    assert printed["integration_steps"][0].startswith(">= ") == controller
    assert ("--estimate" in printed["force_evaluations"][2]) == controller
    assert printed["force_evaluations"][0].startswith(">= ") == controller


@pytest.mark.parametrize("integrator, gamma_dot", [("adaptive", 1e-4), ("rkc", 1e-5)])
def test_validate_prints_a_controllers_floor(tmp_path, integrator, gamma_dot):
    """dt left to its default, the stability bound (limits.stability_bound; at these rates
    below the strain-step bound): no step is longer, so the run takes at least
    ceil(strain / (gamma_dot dt_max)) steps, of at least two force evaluations each (adaptive:
    the state and the predictor; rkc: s >= 2 stages). A largest step is a whole number of
    ticks, shorter than dt_max by less than one tick, at most dt_max / layout.TICKED: not
    enough to change the ceiling here. The dry run's floor is the same number."""
    from sheargear.kernels.layout import TICKED
    from sheargear.model.limits import stability_bound, strain_step_bound
    from sheargear.model.shapes import cross
    from sheargear.model.system import Species
    from sheargear.sweep.estimate import point_cost
    strain = 0.02
    shape, mixture = cross(4.0, beta=0.5), (Species(),)
    dt_max = stability_bound(shape, mixture, integrator)
    assert gamma_dot * dt_max < strain_step_bound(shape, mixture)
    x = strain / (gamma_dot * dt_max)
    steps = math.ceil(x)
    assert math.ceil(x / (1 - 1 / TICKED[integrator])) == steps
    path = write_config(tmp_path, integrator=integrator, gamma_dot=gamma_dot, dt=None,
                        strain=strain, transient=0.002, sample_interval=0.001,
                        snapshot_interval=0.01)
    res = cli("validate", path)
    assert res.exit_code == 0, res.output
    printed = derived_table(res.output)
    assert printed["dt_max"][0] == f"{dt_max:.6g}"
    assert printed["integration_steps"][0] == f">= {steps}"
    assert printed["force_evaluations"][0] == f">= {2 * steps}"
    cost = point_cost(load_config(path), None)
    assert cost.floor and (cost.steps, cost.force_evaluations) == (steps, 2 * steps)


def test_validate_shows_the_rkc_damping(tmp_path):
    """The damping as given, or the default it stands for, and the stability bound it sets:
    beta(RKC_STAGES_MAX) at that damping over the a-priori spectral bound."""
    from sheargear.kernels.layout import RKC_DAMPING, RKC_STAGES_MAX
    from sheargear.model.limits import rkc_stage_bound, spectral_bound
    from sheargear.model.shapes import cross
    from sheargear.model.system import Species
    lam = spectral_bound(cross(4.0, beta=0.5), (Species(),))
    for given, shown, source, eps in ((5.0, "5.0", "given", 5.0),
                                      (None, "null: the default 2/13 = 0.153846", "default",
                                       RKC_DAMPING)):
        extra = {} if given is None else {"rkc_damping": given}
        res = cli("validate", write_config(tmp_path, integrator="rkc", dt=None, **extra))
        assert res.exit_code == 0, res.output
        assert table(res.output, "config")["rkc_damping"][1:] == [shown, source]
        dt_max = rkc_stage_bound(RKC_STAGES_MAX, eps) / lam
        assert derived_table(res.output)["dt_max"][0] == f"{dt_max:.6g}"


def test_validate_says_what_a_percentile_norm_means(tmp_path):
    """p99 at N = 512: ceil(512 x 0.99) = ceil(506.88) = 507, the value numpy.percentile(...,
    99, method="inverted_cdf") takes on the errors 1, ..., 512."""
    path = write_config(tmp_path, integrator="adaptive", dt=0.3, N=512, phi=0.6,
                        error_norm="p99")
    res = cli("validate", path)
    assert res.exit_code == 0, res.output
    assert np.percentile(np.arange(1, 513), 99, method="inverted_cdf") == 507
    value, unit, meaning = derived_table(res.output)["norm_rank"]
    assert value == "507" and unit == ""
    assert meaning.startswith("p99 at N = 512: the 507th smallest of the 512 per-particle "
                              "errors; ")


@pytest.mark.parametrize("integrator", ["heun", "adaptive"])
def test_validate_estimate_times_a_calibration(warm, tmp_path, integrator):
    """--estimate: heun's steps exact, 0.2 / (0.01 x 0.02) = 1000, two force evaluations
    each; the adaptive scheme's estimated (~), no fewer than the bound validate prints (every
    step dt_max = 0.3: 0.2 / (0.01 x 0.3) = 66.7, so 67) and at least two evaluations a step
    (its Heun step's two; a rejected try adds one). Both take a positive wall time."""
    res = cli("validate", config_for(tmp_path, integrator), "--estimate")
    assert res.exit_code == 0, res.output
    assert "calibration: 300 steps of" in res.output
    bound = derived_table(res.output)["integration_steps"][0]
    est = table(res.output, "estimate")
    steps, evals, wall = (est[k][1] for k in ("integration_steps", "force_evaluations", "wall"))
    if integrator == "heun":
        assert (bound, steps, evals) == ("1000", "1000", "2000")
        assert "exact" in est["integration_steps"][2]
    else:
        assert bound == ">= 67" and steps.startswith("~") and evals.startswith("~")
        # both printed to 3 digits: their ratio is exact to within 1 %
        assert float(steps[1:]) >= 67 and float(evals[1:]) >= 0.99 * 2 * float(steps[1:])
        assert "estimated" in est["integration_steps"][2]
    assert wall.startswith("~")
    number, unit = wall[1:].split()
    assert float(number) > 0 and unit in ("s", "min", "h", "days")


def test_validate_estimate_of_a_relaxation_counts_time(warm, tmp_path):
    """gamma_dot = 0: heun's steps are time / dt = 1.0 / 0.02 = 50, each of 0.02 t0."""
    path = write_config(tmp_path, gamma_dot=0.0, strain=None, time=1.0, transient=0.2,
                        sample_interval=0.1, snapshot_interval=0.5)
    res = cli("validate", path, "--estimate")
    assert res.exit_code == 0, res.output
    est = table(res.output, "estimate")
    assert (est["integration_steps"][1], est["force_evaluations"][1]) == ("50", "100")
    assert "steps/s, 0.02 t0 and 2 force evaluations per step" in res.output


def test_validate_estimate_refuses_more_threads_than_the_machine_has(tmp_path):
    """As the run does (numba cannot start more threads than NUMBA_NUM_THREADS)."""
    import numba
    most = numba.config.NUMBA_NUM_THREADS
    res = cli("validate", write_config(tmp_path, threads=most + 1), "--estimate")
    assert res.exit_code == 2
    assert res.output.strip() == f"error: threads = {most + 1}: at most {most} on this machine"


def test_validate_without_estimate_says_how_to_get_one(tmp_path):
    res = cli("validate", config_for(tmp_path, "adaptive"))
    assert res.exit_code == 0 and "estimate (" not in res.output
    assert "--estimate" in derived_table(res.output)["force_evaluations"][2]


def test_validate_prints_every_resolved_key(tmp_path):
    from sheargear.config.schema import KEYS
    cfg_path = write_config(tmp_path, dt=None)    # heun's default step
    res = cli("validate", cfg_path, "--phi", "0.55", "--set", "checkpoint.minutes=5")
    assert res.exit_code == 0, res.output
    cfg = load_config(cfg_path, [("phi", 0.55), ("checkpoint.minutes", 5.0)])
    block = res.output.split("config (resolved", 1)[1].split("derived (", 1)[0]
    rows = {line.split()[0]: line.split() for line in block.splitlines()[1:] if line.strip()}
    # every key that applies to a sheared run, none of its sections
    assert set(rows) == {k.name for k in KEYS if k.kind != "section" and k.name != "time"}
    assert rows["phi"] == ["phi", "0.55", "given"]            # the option overrides the file
    assert rows["dt"] == ["dt", "0.02", "t0", "default"] and cfg.dt == 0.02
    assert rows["checkpoint.minutes"][1] == "5.0" and rows["checkpoint.minutes"][-1] == "given"
    assert rows["seed"] == ["seed", "4", "given"] and rows["threads"][-1] == "default"
    assert "L" in derived_table(res.output)


@pytest.mark.parametrize("option", [["-o", "x.h5"], ["--output", "x.h5"], ["--threads", "2"]])
def test_validate_refuses_the_options_of_a_run(tmp_path, option):
    # a check writes nothing and starts no threads: the options would be silently unused
    res = cli("validate", write_config(tmp_path), *option)
    assert res.exit_code == 2 and "No such option" in res.output
    assert len(res.output.strip().splitlines()) == 1 and not (tmp_path / "x.h5").exists()


def test_demo_config_is_the_embedded_default():
    from importlib import resources
    with open(os.path.join(ROOT, "configs", "demo.yaml")) as fh:
        shipped = fh.read()
    assert resources.files("sheargear").joinpath("data", "demo.yaml").read_text() == shipped


@pytest.mark.parametrize("change,key", [
    ({"phi": -0.1}, "phi"), ({"shape": {"name": "star"}}, "shape.name"),
    ({"gamma_dot": -1}, "gamma_dot"), ({"N": 0}, "N"), ({"dt": 0}, "dt"),
    ({"transient": 1.0}, "transient"), ({"gamma_dt": 1}, "gamma_dt"),
])
def test_bad_config_exit_2_names_key(tmp_path, change, key):
    cfg = write_config(tmp_path, **change)
    res = cli("validate", cfg)
    assert res.exit_code == 2
    assert key in res.output and "Traceback" not in res.output
    res = cli("run", cfg, "-q")
    assert res.exit_code == 2 and not (tmp_path / "run.h5").exists()


def _spawn(cfg, *extra):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "sheargear.cli", "run", str(cfg), "-q", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _arrays(path):
    ts = output.read_timeseries(path)
    pos, _strain, _step = output.read_snapshots(path)
    return ts, pos, output.read_checkpoint(path)


# 25 000 steps of 64 crosses: a couple of seconds, long enough to be killed mid-run
LONG = {"strain": 5.0, "gamma_dot": 0.01, "sample_interval": 0.02, "snapshot_interval": 1.0,
        "transient": 1.0, "checkpoint": {"strain": 0.1, "minutes": 10.0}, "N": 64, "phi": 0.6}
LONG_STEPS = 25000


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_killed_run_resumes_bit_identically(warm, tmp_path, sig):
    ref_cfg = write_config(tmp_path, name="ref.yaml", output=str(tmp_path / "ref.h5"), **LONG)
    assert cli("run", ref_cfg, "-q").exit_code == 0
    cfg = write_config(tmp_path, **LONG)
    proc = _spawn(cfg)
    wait_for_checkpoint(tmp_path / "run.h5", 3000, proc)
    proc.send_signal(sig)
    _out, err = proc.communicate(timeout=120)
    if sig == signal.SIGTERM:
        assert proc.returncode == 0, err
        assert "checkpoint" in err and "--resume" in err
        assert output.read_attrs(tmp_path / "run.h5")["status"] == "interrupted"
    else:
        assert proc.returncode == -signal.SIGKILL
    # the file opens and holds every sample up to its checkpoint
    ck = output.read_checkpoint(tmp_path / "run.h5")
    ts = output.read_timeseries(tmp_path / "run.h5")
    assert len(ts["strain"]) == ck["n_samples"] and ck["step"] < LONG_STEPS
    assert np.array_equal(ts["step"], np.arange(ck["n_samples"]) * 100)
    res = cli("run", cfg, "-q", "--resume")
    assert res.exit_code == 0, res.output
    ts_a, pos_a, ck_a = _arrays(tmp_path / "run.h5")
    ts_b, pos_b, ck_b = _arrays(tmp_path / "ref.h5")
    assert set(ts_a) == set(ts_b)
    for k in ts_a:
        assert np.array_equal(ts_a[k], ts_b[k], equal_nan=True), k
    assert np.array_equal(pos_a, pos_b)
    assert np.array_equal(ck_a["pos"], ck_b["pos"]) and ck_a["step"] == ck_b["step"] == LONG_STEPS


def test_resume_refuses_another_config(warm, tmp_path):
    cfg = write_config(tmp_path, **LONG)
    proc = _spawn(cfg)
    wait_for_checkpoint(tmp_path / "run.h5", 1000, proc)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=120)
    before = (tmp_path / "run.h5").read_bytes()
    res = cli("run", cfg, "-q", "--resume", "--phi", "0.61")
    assert res.exit_code == 2 and "phi" in res.output
    assert (tmp_path / "run.h5").read_bytes() == before


def _interrupt_compile(monkeypatch):
    """Simulation.compile raises what Ctrl-C raises while the kernels compile."""
    from sheargear.model.simulation import Simulation

    def interrupted(self):
        raise KeyboardInterrupt
    monkeypatch.setattr(Simulation, "compile", interrupted)


@pytest.mark.parametrize("mode", ["new", "force", "resume"])
def test_ctrl_c_before_the_first_step_leaves_the_output_as_it_was(warm, tmp_path, monkeypatch,
                                                                 mode):
    cfg = write_config(tmp_path)
    path = tmp_path / "run.h5"
    if mode != "new":
        assert cli("run", cfg, "-q").exit_code == 0
        if mode == "resume":
            output.set_status(path, "interrupted")
    before = path.read_bytes() if mode != "new" else None
    _interrupt_compile(monkeypatch)
    res = cli("run", cfg, "-q", *{"new": [], "force": ["--force"], "resume": ["--resume"]}[mode])
    assert res.exit_code == 130, res.output
    assert "stopped before the first step" in res.output
    if mode == "new":
        assert not path.exists() and not (tmp_path / "run.h5.summary.csv").exists()
        assert "not created" in res.output
    else:
        assert path.read_bytes() == before and "unchanged" in res.output
    assert not glob.glob(str(tmp_path / "*.creating"))


def test_a_slow_start_says_that_it_compiles(warm, tmp_path, monkeypatch):
    from sheargear.model.simulation import Simulation
    from sheargear.runs import driver
    cfg = write_config(tmp_path)
    res = cli("run", cfg)   # warm kernels: a start far below COMPILE_NOTE_S, no note
    assert res.exit_code == 0 and "compiling the kernels" not in res.output
    compile_ = Simulation.compile

    def slow(self):
        time.sleep(0.5)
        compile_(self)
    monkeypatch.setattr(Simulation, "compile", slow)
    monkeypatch.setattr(driver, "COMPILE_NOTE_S", 0.05)
    res = cli("run", cfg, "--force")
    assert res.exit_code == 0 and "compiling the kernels" in res.output
    res = cli("run", cfg, "--force", "-q")   # quiet: no note
    assert res.exit_code == 0 and "compiling the kernels" not in res.output


@pytest.mark.parametrize("integrator", ["heun", "adaptive"])
def test_ctrl_c_while_the_output_is_created_checkpoints(warm, tmp_path, monkeypatch,
                                                         integrator):
    """SIGINT that lands while the file is being made (after compilation) is a flag like any
    later one: the run stops after its first chunk with a checkpoint, and resumes. The message
    says where in strain (the checkpoint's, of the total 0.2), never clock ticks."""
    import re

    from sheargear.runs import driver
    create = driver.output.create

    def create_then_sigint(*args, **kw):
        create(*args, **kw)
        os.kill(os.getpid(), signal.SIGINT)
    monkeypatch.setattr(driver.output, "create", create_then_sigint)
    cfg = config_for(tmp_path, integrator)
    res = cli("run", cfg, "-q")
    assert res.exit_code == 130, res.output
    path = tmp_path / "run.h5"
    assert output.read_attrs(path)["status"] == "interrupted"
    step = output.read_checkpoint(path)["step"]
    assert 0 < step < load_config(str(cfg)).n_steps
    m = re.search(r"SIGINT: stopped at strain (\S+) of 0\.2; checkpoint written", res.output)
    assert m and float(m.group(1)) == pytest.approx(load_config(str(cfg)).clock_at(step),
                                                    rel=1e-5), res.output
    assert not re.search(r"\bticks?\b", res.output)
    monkeypatch.setattr(driver.output, "create", create)
    assert cli("run", cfg, "-q", "--resume").exit_code == 0
    assert output.read_attrs(path)["status"] == "complete"


def test_ctrl_c_during_a_first_compile_stops_at_once(tmp_path):
    """A real first run (empty kernel cache): SIGINT while it compiles ends it within seconds,
    exit 130, no output file (it would otherwise compile on for about a minute)."""
    cfg = write_config(tmp_path)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "sheargear.cli", "run", str(cfg)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    guard = threading.Timer(300.0, proc.kill)   # a process that never speaks fails, not hangs
    guard.start()
    try:
        line = proc.stderr.readline()   # the note, COMPILE_NOTE_S into the compilation
    finally:
        guard.cancel()
    assert "compiling the kernels" in line, line
    proc.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    _out, err = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 10.0
    assert proc.returncode == 130, err
    assert "stopped before the first step" in err and "Traceback" not in err
    assert not (tmp_path / "run.h5").exists()


def test_analyze_writes_group_and_summary_columns(warm, tmp_path):
    cfg = write_config(tmp_path)
    assert cli("run", cfg, "-q").exit_code == 0
    res = cli("analyze", tmp_path / "run.h5")
    assert res.exit_code == 0, res.output
    with h5py.File(tmp_path / "run.h5", "r") as f:
        g = f["analysis"]
        for k in ("g_x", "g_y", "G2_x", "G4_y", "contact_g", "contact_G2", "r"):
            assert k in g
        assert g.attrs["n_frames"] == 4  # snapshots at strain 0.05 ... 0.2
        assert "analysis_contact_z" in f["summary"].attrs
    with open(tmp_path / "run.h5.summary.csv", newline="") as fh:
        row = next(iter(csv.DictReader(fh)))
    assert "analysis_contact_z" in row and float(row["analysis_n_frames"]) == 4
    # analysing twice replaces the group rather than failing
    assert cli("analyze", tmp_path / "run.h5").exit_code == 0


def test_jamming_command_on_a_synthetic_table(tmp_path, monkeypatch):
    # Z rises linearly through 6 at phi = 0.75; p/gamma_dot agrees for the two rates up to 0.72
    rows = []
    for gd in (1e-6, 1e-5):
        for phi in (0.66, 0.69, 0.72, 0.75, 0.78):
            p = 10.0 / (0.8 - phi) if phi <= 0.72 or gd == 1e-5 else 30.0 / (0.8 - phi)
            rows.append({"shape": "cross(alpha=4,beta=0.5)", "phi": phi, "gamma_dot": gd,
                         "p_over_gamma_dot": p, "p_over_gamma_dot_err": 0.01 * p,
                         "Z": 6 + 20 * (phi - 0.75), "Z_err": 0.01})
    path = tmp_path / "s.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    res = cli("jamming", path, "-o", tmp_path / "j.csv")
    assert res.exit_code == 0, res.output
    with open(tmp_path / "j.csv", newline="") as fh:
        est = next(iter(csv.DictReader(fh)))
    assert float(est["phi_1"]) == pytest.approx(0.72)
    assert float(est["phi_2"]) == pytest.approx(0.75)
    assert float(est["phi_J"]) == pytest.approx(0.735)
    # a sweep directory stands for its summary.csv; one without it is one line, exit 2
    sweep_dir = tmp_path / "sweep"
    sweep_dir.mkdir()
    (sweep_dir / "summary.csv").write_bytes(path.read_bytes())
    assert cli("jamming", sweep_dir, "-o", tmp_path / "d.csv").exit_code == 0
    assert (tmp_path / "d.csv").read_text() == (tmp_path / "j.csv").read_text()
    empty = tmp_path / "empty"
    empty.mkdir()
    res = cli("jamming", empty, "-o", tmp_path / "e.csv")
    assert res.exit_code == 2 and "without summary.csv" in res.output
    assert not (tmp_path / "e.csv").exists()
    # without -o the table is printed and no file is written, an existing one left as it was
    work = tmp_path / "work"
    work.mkdir()
    (work / "jamming.csv").write_text("mine\n")
    monkeypatch.chdir(work)
    res = cli("jamming", path)
    assert res.exit_code == 0 and "0.7350" in res.output and "wrote" not in res.output
    assert sorted(p.name for p in work.iterdir()) == ["jamming.csv"]
    assert (work / "jamming.csv").read_text() == "mine\n"


@pytest.mark.parametrize("integrator", ["heun", "adaptive"])
def test_the_run_reports_integration_steps_not_clock_ticks(warm, tmp_path, integrator):
    """The closing line gives the integration steps and the strain they covered, never the
    clock's ticks (an adaptive run counts decimal ticks of 1e-7 strain here): heun takes
    0.2 / (0.01 x 0.02) = 1000 steps; the adaptive scheme at least 0.2 / (0.01 x dt_max 0.3)
    = 67 and fewer than one per tick."""
    import re

    cfg = config_for(tmp_path, integrator)
    res = cli("run", cfg)
    assert res.exit_code == 0, res.output
    m = re.search(r"^(\d+) steps over strain (\S+) in \S+ s \((\S+) steps/s\)", res.output,
                  re.MULTILINE)
    assert m, res.output
    steps, strain = int(m.group(1)), float(m.group(2))
    assert strain == 0.2 and float(m.group(3)) > 0
    assert not re.search(r"\bticks?\b", res.output)
    if integrator == "heun":
        assert steps == 1000
    else:
        assert 67 <= steps < round(0.2 / 1e-7)


def test_the_command_list_shows_whole_summaries():
    """`sheargear --help` at 80 columns: every command's one-line summary whole (click cuts a
    line too long for the column, or at its first full stop, with '...')."""
    from sheargear.cli import main
    res = CliRunner().invoke(main, ["--help"], terminal_width=80)
    commands = res.output.split("Commands:")[1].strip().splitlines()
    assert len(commands) >= 8
    for line in commands:
        assert not line.rstrip().endswith("..."), line
