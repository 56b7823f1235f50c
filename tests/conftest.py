import os
import sys
import time

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))

from sheargear.model import shapes  # noqa: E402
from sheargear.model.simulation import Simulation  # noqa: E402
from sheargear.model.system import Species, System  # noqa: E402

MONO = (Species(1.0, 1.0),)
BIDISPERSE = (Species(1.0, 0.5), Species(1.4, 0.5))

# Every built-in shape plus an asymmetric custom one (non-principal body axis).
SHAPES = {
    "disk": lambda: shapes.disk(),
    "rod": lambda: shapes.rod(4.0),
    "cross0.25": lambda: shapes.cross(4.0, beta=0.25),
    "cross0.5": lambda: shapes.cross(4.0, beta=0.5),
    "cross1": lambda: shapes.cross(4.0, beta=1.0),
    "staple": lambda: shapes.staple(4.0),
    "custom": lambda: shapes.custom([[0, 0, 3, 0], [0, 0, 1, 2], [3, 0, 3.5, -1]]),
    # nine arms: A^2 > 64 arm pairs per pair, past the list build's bit masks
    "star9": lambda: shapes.custom([[0, 0, 1.5 * np.cos(2 * np.pi * k / 9),
                                     1.5 * np.sin(2 * np.pi * k / 9)] for k in range(9)]),
}


def make_sim(shape_key="cross0.5", N=40, phi=0.6, mixture=MONO, seed=3, gamma_dot=1e-3,
             dt=0.02, integrator="heun", **kw):
    system = System(SHAPES[shape_key](), mixture, N=N, phi=phi)
    return Simulation(system, gamma_dot=gamma_dot, dt=dt, integrator=integrator, seed=seed, **kw)


def jacobian_eigenvalues(sim, pos, h=1e-6):
    """The eigenvalues of the central-difference Jacobian of Eqs. (13)-(14) at pos (sim's
    positions are left at pos)."""
    def velocities(q):
        sim.set_positions(q)
        m = sim.measure()
        pd = sim.system.pdata
        v = np.empty((sim.system.N, 3))
        v[:, 0] = sim.gamma_dot * (q[:, 1] - 0.5 * sim.system.L) + m["forces"][:, 0] * pd[:, 2]
        v[:, 1] = m["forces"][:, 1] * pd[:, 2]
        v[:, 2] = m["theta_dot"]
        return v.ravel()
    n = pos.size
    J = np.empty((n, n))
    for c in range(n):
        d = np.zeros(n)
        d[c] = h
        J[:, c] = (velocities(pos + d.reshape(pos.shape))
                   - velocities(pos - d.reshape(pos.shape))) / (2 * h)
    sim.set_positions(pos)
    return np.linalg.eigvals(J)


def load_benchmark(script):
    """The module of benchmarks/<script>, imported the way benchmarks/report.py imports it."""
    import importlib.util
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("report", root / "benchmarks" / "report.py")
    report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(report)
    return report.load(script)

@pytest.fixture(scope="session")
def warm():
    """Compile the kernels once per test run (cache=True makes later runs fast)."""
    sim = make_sim(N=20, phi=0.3)
    sim.run(2)
    sim.measure()
    sim.contacts()
    return True


@pytest.fixture(scope="session")
def run_file(tmp_path_factory, warm):
    """A tiny complete run (16 crosses, strain 0.2, snapshots every 0.05) for the file readers."""
    from sheargear.config import load_config
    from sheargear.runs.driver import run
    path = tmp_path_factory.mktemp("run") / "tiny.h5"
    cfg = load_config({"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16,
                       "phi": 0.5, "gamma_dot": 0.01, "dt": 0.02, "strain": 0.2,
                       "transient": 0.05, "sample_interval": 0.002, "snapshot_interval": 0.05,
                       "output": str(path)})
    run(cfg, quiet=True)
    return str(path)


def wait_for_checkpoint(path, min_step, proc, timeout=120):
    """Poll a running `sheargear run` subprocess's file until its checkpoint reaches min_step.

    Fails at once, with the run's stderr, if the process ends first."""
    from sheargear.runs import output
    t = time.time()
    while time.time() - t < timeout:
        if proc.poll() is not None:
            raise AssertionError(f"the run ended (exit {proc.returncode}) before it could be "
                                 f"stopped: {proc.stderr.read() if proc.stderr else ''}")
        try:
            ck = output.read_checkpoint(path)
            if ck is not None and ck["step"] >= min_step:
                return ck
        except (OSError, output.CorruptCheckpoint):
            pass
        time.sleep(0.02)
    raise AssertionError(f"no checkpoint at step >= {min_step} after {timeout} s")


def assert_same_run(a, b):
    """Two run files hold the same run bit for bit: every committed sample and snapshot, and
    the checkpoint with the integrator's state."""
    from sheargear.runs import output

    def contents(path):
        ts = output.read_timeseries(path)
        snaps, strain, step = output.read_snapshots(path)
        return ts, snaps, strain, step, output.read_checkpoint(path)

    ts_a, snaps_a, strain_a, step_a, ck_a = contents(a)
    ts_b, snaps_b, strain_b, step_b, ck_b = contents(b)
    assert set(ts_a) == set(ts_b)
    for k in ts_a:
        assert np.array_equal(ts_a[k], ts_b[k], equal_nan=True), k
    assert np.array_equal(snaps_a, snaps_b)
    assert np.array_equal(strain_a, strain_b) and np.array_equal(step_a, step_b)
    assert ck_a["step"] == ck_b["step"] and np.array_equal(ck_a["pos"], ck_b["pos"])
    assert ck_a["state"].step == ck_b["state"].step
    assert np.array_equal(ck_a["state"].pos, ck_b["state"].pos)
