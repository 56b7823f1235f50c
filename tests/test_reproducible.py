"""a run depends only on its config and seed: not on thread count, wall time, how its clock is
cut into calls, or interruptions. Every integrator, the default (adaptive) first.

The adaptive scheme is the hard case: its steps are chosen by a controller, so a trajectory
that depended on where a call ends (a step clipped to land there), or a controller that
restarted from scratch on resume, would give a different run. Each test compares against an
uninterrupted run of the same config, bit for bit.
"""

import os
import signal
import subprocess
import sys
import time

import numba
import numpy as np
import pytest
from conftest import assert_same_run, make_sim, wait_for_checkpoint

from sheargear.config import load_config
from sheargear.kernels import adaptive, rkc
from sheargear.model.limits import stability_bound
from sheargear.model.shapes import rod
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species
from sheargear.runs import driver, output

INTEGRATORS = ["adaptive", "heun", "euler", "rkc"]   # the default first
CONTROLLED = ("adaptive", "rkc")   # steps chosen by a controller, the clock in ticks
# the controlled schemes under a percentile error norm as well ("scheme/norm"): p90, whose
# order statistic over these 48 rods is not the largest (p99 of 48 would be the max), so that
# the selection itself decides the steps
NORMED = [f"{i}/p90" for i in CONTROLLED]
# the adaptive scheme with its steps limited by the measured spectral radius: at dt = 4x the
# a-priori bound and tol = 0.3 the radius is estimated, sets most steps' length, and the
# controller still rejects some
MEASURED = "adaptive/measured"
CASES = INTEGRATORS + NORMED + [MEASURED]
# rkc under a stronger damping (another stage count at every step, other coefficients)
DAMPED = CASES + ["rkc/damping=5"]

# Dense rods: the adaptive controller rejects steps here (one in five), the hardest case for a
# trajectory that must not depend on where calls end.
RODS = {"shape_key": "rod", "N": 48, "phi": 0.8, "gamma_dot": 1e-2, "seed": 7}
ROD_DT = {"adaptive": stability_bound(rod(4.0), (Species(),), "adaptive"), "heun": 0.02,
          "euler": 0.02, "rkc": 1.0}
MEASURED_SETTINGS = {"stability": "measured", "tol": 0.3, "dt": 4.0 * ROD_DT["adaptive"]}


def _scheme(case):
    """(integrator, settings) of a case "integrator", "integrator/error_norm" or
    "rkc/damping=eps" or MEASURED (settings with dt)."""
    integrator, _, setting = case.partition("/")
    if case == MEASURED:
        return integrator, dict(MEASURED_SETTINGS)
    if setting.startswith("damping="):
        return integrator, {"rkc_damping": float(setting.partition("=")[2])}
    return integrator, ({"error_norm": setting} if setting else {})


def _sim(case, **kw):
    integrator, norm = _scheme(case)
    norm.setdefault("dt", ROD_DT[integrator])
    return make_sim(integrator=integrator, **dict(RODS, **norm, **kw))


def _clock_span(sim, dt_max_units):
    """A stretch of clock covering dt_max_units largest steps (ticks for adaptive)."""
    return int(dt_max_units * sim.max_ticks) if sim.adaptive else int(dt_max_units)


@pytest.mark.parametrize("case", DAMPED)
def test_one_long_call_equals_many_short_ones(warm, case):
    integrator, _ = _scheme(case)
    one = _sim(case)
    # measured: long enough for the cut-up stretch to hold estimates after the first one
    n = _clock_span(one, 400 if case == MEASURED else 120)
    one.run(n)
    many = _sim(case)
    cuts = np.sort(np.random.default_rng(5).choice(np.arange(1, n), 40, replace=False))
    for k in np.diff(np.concatenate([[0], cuts, [n]])):
        many.run(int(k))
    assert many.step_count == one.step_count == n
    assert np.array_equal(many.pos, one.pos) and np.array_equal(many.turns, one.turns)
    if integrator in CONTROLLED:
        assert one.rejected_steps > 0   # the controller was at work
    if case == MEASURED:
        # the radius was measured, below the a-priori bound, and steps went beyond that bound;
        # more than REFRESH steps, so estimates came after the first one
        assert rkc.unpack(one.state().controller)[1] > 0
        assert one.steps_taken * ROD_DT["adaptive"] < n * one.dt
        assert one.steps_taken > 2 * adaptive.REFRESH
    # and they go on together: the trajectory, the controller and the lists all agree
    one.run(n // 3)
    many.run(n // 3)
    assert np.array_equal(many.pos, one.pos)
    assert np.array_equal(many.forces(), one.forces())


@pytest.mark.parametrize("case", DAMPED)
def test_a_state_continues_exactly(warm, case):
    """Simulation(state=sim.state()) goes on bit for bit as sim does, also from a state that
    the adaptive scheme reached by a branch off its trajectory (what a checkpoint holds)."""
    integrator, norm = _scheme(case)
    sim = _sim(case)
    n = _clock_span(sim, 50) + 17   # ends between two adaptive steps
    sim.run(n)
    state = sim.state()
    assert state.shown_step == n
    if integrator in CONTROLLED:
        assert state.step < n and state.controller >= 1
    else:
        assert state.step == n and state.controller == 0
    norm.pop("dt", None)
    again = Simulation(sim.system, gamma_dot=sim.gamma_dot, dt=sim.dt_max,
                       integrator=integrator, state=state, **norm)
    assert np.array_equal(again.pos, sim.pos) and again.step_count == sim.step_count
    # the cost counters go on from the state's (a resumed run's summary counts the whole run)
    assert again.force_evaluations == sim.force_evaluations
    assert again.steps_taken == sim.steps_taken > 0
    m = _clock_span(sim, 40)
    sim.run(m)
    again.run(m)
    assert np.array_equal(again.pos, sim.pos)


@pytest.mark.parametrize("integrator", CONTROLLED)
def test_a_branch_finds_every_contact(warm, integrator):
    """The state shown after a branch has the forces of a fresh simulation at the same
    positions (which builds its lists from scratch): the lists were valid there."""
    sim = _sim(integrator)
    scale = sim.max_ticks // 4096   # the same stretches of time for either clock
    for k in (1000, 3001, 77777, 5):
        sim.run(k * scale)
        fresh = Simulation(sim.system, gamma_dot=sim.gamma_dot, dt=sim.dt_max,
                           integrator=integrator, pos=sim.pos, step=sim.step_count)
        assert np.array_equal(fresh.forces(), sim.forces())


# ----------------------------------------------------------------------------------------------
# Runs through the driver
# ----------------------------------------------------------------------------------------------

def _config(tmp_path, case, name, **changes):
    integrator, norm = _scheme(case)
    norm.setdefault("dt", None if integrator in CONTROLLED else ROD_DT[integrator])
    raw = dict(shape={"name": "rod", "alpha": 4.0}, N=48, phi=0.8, gamma_dot=0.01,
               integrator=integrator,
               strain=0.6, transient=0.1, sample_interval=0.01, snapshot_interval=0.1,
               checkpoint={"strain": 0.2}, seed=3, output=str(tmp_path / f"{name}.h5"), **norm)
    raw.update(changes)
    return load_config(raw)


class _JitteryClock:
    """A wall clock whose every reading jumps by 0.001-1 s: the driver's chunks (sized to a
    quarter second of work) and its wall-time checkpoints then fall at random ticks."""

    def __init__(self, seed):
        self.t = 0.0
        self.rng = np.random.default_rng(seed)

    def __call__(self):
        self.t += 10.0 ** self.rng.uniform(-3, 0)
        return self.t


@pytest.mark.parametrize("case", DAMPED)
def test_wall_time_and_threads_do_not_change_a_run(warm, tmp_path, monkeypatch, case):
    """The same config at 1 thread and at 2 threads with a jittery wall clock (other chunk
    boundaries, wall-time checkpoints every few chunks): identical files."""
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        driver.run(_config(tmp_path, case, "a"), quiet=True)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        monkeypatch.setattr(driver.time, "monotonic", _JitteryClock(1))
        cfg = _config(tmp_path, case, "b", checkpoint={"strain": 0.2, "minutes": 0.05})
        driver.run(cfg, quiet=True)
    finally:
        numba.set_num_threads(threads)
    assert_same_run(tmp_path / "a.h5", tmp_path / "b.h5")


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_stored_strains_are_the_ones_asked_for(warm, tmp_path, integrator):
    """Samples every 0.01 and snapshots every 0.1 of strain are stored as exactly those
    decimals (k x 0.01 read as a decimal, once rounded), for every scheme's clock."""
    from decimal import Decimal
    cfg = _config(tmp_path, integrator, "a")
    driver.run(cfg, quiet=True)
    ts = output.read_timeseries(tmp_path / "a.h5")
    _, strain, _ = output.read_snapshots(tmp_path / "a.h5")
    assert ts["strain"].tolist() == [float(Decimal("0.01") * k) for k in range(61)]
    assert strain.tolist() == [float(Decimal("0.1") * k) for k in range(7)]
    assert 0.3 in ts["strain"] and 0.6 in strain


# ----------------------------------------------------------------------------------------------
# Real processes, really stopped
# ----------------------------------------------------------------------------------------------

def _spawn(cfg_path, *extra, threads=1):
    env = dict(os.environ, PYTHONUNBUFFERED="1", NUMBA_NUM_THREADS=str(threads))
    return subprocess.Popen([sys.executable, "-m", "sheargear.cli", "run", str(cfg_path), "-q",
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)


def _write(tmp_path, cfg, name):
    path = tmp_path / f"{name}.yaml"
    path.write_text(cfg.to_yaml())
    return path


# Long enough to be stopped several times (1-2 s per run on one thread), checkpoints often.
STOPPED = {"strain": 3.0, "transient": 1.0, "sample_interval": 0.01, "snapshot_interval": 0.5,
           "checkpoint": {"strain": 0.05}}


@pytest.fixture(scope="module")
def uninterrupted(warm, tmp_path_factory):
    """case -> the file of an uninterrupted 1-thread run of STOPPED (made once)."""
    d = tmp_path_factory.mktemp("uninterrupted")
    made = {}

    def get(case):
        if case not in made:
            threads = numba.get_num_threads()
            numba.set_num_threads(1)
            try:
                driver.run(_config(d, case, case.replace("/", "-"), **STOPPED), quiet=True)
            finally:
                numba.set_num_threads(threads)
            made[case] = d / f"{case.replace('/', '-')}.h5"
        return made[case]
    return get


@pytest.mark.parametrize("case", CASES)
def test_killed_at_random_moments_resumes_bit_identically(uninterrupted, tmp_path, case):
    """SIGKILL three times at random moments (some land inside a checkpoint transaction),
    resuming after each, then run to the end: the file equals an uninterrupted run's."""
    cfg = _config(tmp_path, case, "run", **STOPPED)
    path = _write(tmp_path, cfg, "run")
    rng = np.random.default_rng(CASES.index(case) + 1)
    last = -1

    def complete():
        return os.path.exists(driver.summary_path(tmp_path / "run.h5")) and \
            output.read_attrs(tmp_path / "run.h5")["status"] == "complete"

    for attempt in range(3):
        # killed after its end, or after its last checkpoint: the resume would only finish it
        if attempt and (complete() or last == cfg.n_steps):
            break
        proc = _spawn(path, *(("--resume",) if attempt else ()))
        ck = wait_for_checkpoint(tmp_path / "run.h5", last + 1, proc)
        time.sleep(rng.uniform(0.0, 0.4))
        proc.kill()
        proc.communicate(timeout=60)
        if proc.returncode == 0:      # finished before the kill: nothing more to test
            break
        assert proc.returncode == -signal.SIGKILL
        last = output.read_checkpoint(tmp_path / "run.h5")["step"]
        assert last >= ck["step"]
    if not complete():
        res = _spawn(path, "--resume")
        _out, err = res.communicate(timeout=300)
        assert res.returncode == 0, err
    assert_same_run(tmp_path / "run.h5", uninterrupted(case))


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
@pytest.mark.parametrize("integrator", INTEGRATORS + [MEASURED])
def test_stopped_by_a_signal_resumes_bit_identically(uninterrupted, tmp_path, integrator, sig):
    """SIGTERM (exit 0) or SIGINT (exit 130) stop the run with a checkpoint at the tick it
    reached, between two adaptive steps as likely as not; resumed on 2 threads, the file
    equals an uninterrupted 1-thread run's."""
    cfg = _config(tmp_path, integrator, "run", **STOPPED)
    path = _write(tmp_path, cfg, "run")
    proc = _spawn(path)
    wait_for_checkpoint(tmp_path / "run.h5", 1, proc)
    time.sleep(0.2)
    proc.send_signal(sig)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == (0 if sig == signal.SIGTERM else 130), err
    assert output.read_attrs(tmp_path / "run.h5")["status"] == "interrupted"
    assert "--resume" in err
    res = _spawn(path, "--resume", threads=2)
    _out, err = res.communicate(timeout=300)
    assert res.returncode == 0, err
    assert_same_run(tmp_path / "run.h5", uninterrupted(integrator))

