"""hard cases: jammed, exactly parallel, crossing spines, huge strain, gamma_dot = 0, N = 1, 2,
the box corner, an unstable run, and threads changing across a resume.

Every state checked by `assert_sane`: positions, forces and stress finite; ΣF = 0 to
round-off (each pair's force enters i and j as +F and -F from one slot, so the sum cancels up
to the summation order: ~N ε Σ|F|); every particle in [0, L)²; the strain equal to
step × γ̇ × dt from the integer step, and the box strain the one of box.box_strain at that
step. Expected values come from the all-images brute force of tests/reference.py, mirror
symmetry (parallel stacks), exact rational arithmetic (box strain), the host flow (affine
motion) and bit-identity with an uninterrupted run.
"""

import itertools
import math
import os
import select
import signal
import subprocess
import sys
import textwrap
import time
from decimal import Decimal
from fractions import Fraction

import numba
import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from conftest import wait_for_checkpoint
from reference import (
    _segments_intersect,
    energy_forces_stress,
    segment_distance,
    world_arms,
)

from sheargear.cli import main
from sheargear.config import load_config
from sheargear.kernels import box
from sheargear.kernels.geometry import BRANCH_PARALLEL, segment_closest
from sheargear.model import shapes
from sheargear.model.simulation import IntegratorState, Simulation
from sheargear.model.system import Species, System
from sheargear.runs import driver, output

MONO = (Species(),)
ROD = shapes.rod(4.0)
CROSS = shapes.cross(4.0, beta=0.5)


@pytest.fixture
def one_thread():
    """Tiny systems on one thread: the kernels give the same bits on any thread count, and a
    few particles spend most of a multi-threaded step waking threads."""
    n = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(n)


def assert_sane(sim, m=None):
    m = sim.measure() if m is None else m
    pos, L = sim.pos, sim.system.L
    assert np.all(np.isfinite(pos))
    assert np.all(np.isfinite(m["forces"])) and np.all(np.isfinite(m["stress"]))
    assert math.isfinite(m["energy"])
    F = m["forces"][:, :2]
    assert np.all(np.abs(F.sum(axis=0)) <= 1e-12 * max(1.0, np.abs(F).sum()))
    assert np.all(pos[:, :2] >= 0.0) and np.all(pos[:, :2] < L)
    assert sim.strain == sim.step_count * sim.gamma_dot * sim.dt
    assert sim.box_strain == box.box_strain(sim.step_count, sim.gamma_dot * sim.dt)
    assert -0.5 <= sim.box_strain < 0.5
    return m


def crossing_pairs(sim):
    """Arm pairs of different particles whose spines cross (segments intersect), by brute
    force over all pairs at the minimum image (L > 4 R_max, so one image is enough)."""
    system, pos, L = sim.system, sim.pos, sim.system.L
    out = []
    for i, j in itertools.combinations(range(system.N), 2):
        d = pos[j, :2] - pos[i, :2]
        ny = np.floor(d[1] / L + 0.5)
        d = d - [ny * sim.offset, ny * L]
        d[0] -= np.floor(d[0] / L + 0.5) * L
        if np.hypot(*d) > 2 * system.R_max:
            continue
        for a, b in itertools.product(world_arms(system, pos, i), world_arms(system, pos, j)):
            if _segments_intersect(a[0], a[1], b[0] + d, b[1] + d):
                out.append((i, j))
    return out


def spine_distance(sim, i, j):
    system, pos = sim.system, sim.pos
    d = pos[j, :2] - pos[i, :2]  # the pairs below never straddle a boundary
    return min(segment_distance(a[0], a[1], b[0] + d, b[1] + d)
               for a in world_arms(system, pos, i) for b in world_arms(system, pos, j))


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def write_config(d, name="run.yaml", **cfg):
    cfg.setdefault("output", str(d / "run.h5"))
    path = d / name
    path.write_text(yaml.safe_dump(cfg))
    return path


def final_sim(path):
    """The Simulation at the last checkpoint of a run file."""
    cfg = load_config(yaml.safe_load(output.read_attrs(path)["config"]))
    ck = output.read_checkpoint(path)
    return Simulation(cfg.system(), gamma_dot=cfg.gamma_dot, dt=cfg.dt, pos=ck["pos"],
                      step=ck["step"]), cfg


def _decimal_grid(interval, n):
    """0, interval, 2 interval, ... as the decimal numbers they are written as (0.012, not
    0.012000000000000002), each rounded once to a float."""
    return np.array([float(Decimal(repr(interval)) * k) for k in range(n)])


def assert_run_file_sane(path):
    sim, cfg = final_sim(path)
    assert output.read_attrs(path)["status"] == "complete"
    assert sim.step_count == cfg.n_steps
    assert_sane(sim)
    ts = output.read_timeseries(path)
    # samples and snapshots sit exactly at the strains asked for, stored as those decimals
    if cfg.gamma_dot > 0:
        assert np.array_equal(ts["strain"], _decimal_grid(cfg.sample_interval, len(ts["strain"])))
    for k in ("pxx", "pxy", "pyx", "pyy", "pressure", "energy", "Z"):
        assert np.all(np.isfinite(ts[k])), k
    snaps, strain, step = output.read_snapshots(path)
    assert np.all(np.isfinite(snaps))
    assert np.all(snaps[:, :, :2] >= 0) and np.all(snaps[:, :, :2] < sim.system.L)
    if cfg.gamma_dot > 0:
        assert np.array_equal(strain, _decimal_grid(cfg.snapshot_interval, len(strain)))
    return sim, cfg, ts, snaps


# ----------------------------------------------------------------------------------------------
# Dense, parallel, crossing
# ----------------------------------------------------------------------------------------------

def test_jammed_crosses(warm, one_thread):
    system = System(CROSS, MONO, N=64, phi=0.9)   # far above phi_J ~ 0.74 (beta = 0.5)
    sim = Simulation(system, gamma_dot=1e-2, dt=0.02, seed=5)
    assert_sane(sim)
    for _ in range(8):
        sim.run(500, check_every=1)
        m = assert_sane(sim)
    assert sim.step_count == 4000
    assert m["energy"] > 0 and m["pressure"] > 0 and m["Z"] > 4


def stacked_rods(x, y0, n=8, spacing=0.8, phi=0.2):
    system = System(ROD, MONO, N=n, phi=phi)
    L = system.L
    pos = np.array([[x * L, (y0 * L + spacing * k) % L, 0.0] for k in range(n)])
    return system, pos


@pytest.mark.parametrize("x, y0", [(0.5, 0.2), (0.43, 0.9)], ids=["inside", "across-y"])
def test_stacked_exactly_parallel_rods(warm, one_thread, x, y0):
    system, pos = stacked_rods(x, y0)
    sim = Simulation(system, gamma_dot=0.0, dt=0.02, pos=pos)
    # each neighbour pair overlaps by 0.2 along its whole length: the parallel branch
    s, t, branch = segment_closest(-2.0, 0.0, 4.0, 0.0, -2.0, 0.8, 4.0, 0.0)
    assert branch == BRANCH_PARALLEL and s == t == 0.5
    m = assert_sane(sim)
    c = sim.contacts()
    assert len(c) == system.N - 1 and np.all(c.side)
    U, F, P = energy_forces_stress(system, pos, 0.0)
    assert m["energy"] == pytest.approx(U, rel=1e-12) and U == pytest.approx(7 * 0.5 * 0.2**2)
    assert np.allclose(m["forces"][:, :2], F[:, :2], rtol=1e-12, atol=1e-14)
    assert np.allclose(m["stress"], P, rtol=1e-12, atol=1e-14)
    # the middle of the overlap lies above the centres: no torque, exactly (the reference
    # takes an end point of the overlap, whose torques are the two one-sided limits)
    assert np.all(m["forces"][:, 2] == 0.0)
    # relaxing, the stack keeps its mirror symmetry exactly: no x motion, no rotation
    U0 = m["energy"]
    sim.run(500, check_every=1)
    m = assert_sane(sim)
    assert np.all(sim.pos[:, 0] == pos[0, 0]) and np.all(sim.pos[:, 2] == 0.0)
    assert m["energy"] < U0
    # sheared, the symmetry breaks; everything stays finite
    sheared = Simulation(system, gamma_dot=1e-2, dt=0.02, pos=pos)
    for _ in range(4):
        sheared.run(250, check_every=1)
        assert_sane(sheared)


@pytest.mark.parametrize("offset", [(0.0, 0.0), (1.0, 0.3)], ids=["centres", "off-centre"])
def test_crossing_spines_separate(warm, one_thread, offset):
    system = System(ROD, MONO, N=2, phi=2 * ROD.area / 12.0**2)
    L = system.L
    pos = np.array([[L / 2, L / 2, 0.0],
                    [L / 2 + offset[0], L / 2 + offset[1], np.pi / 2]])
    sim = Simulation(system, gamma_dot=0.0, dt=0.02, pos=pos)
    assert spine_distance(sim, 0, 1) == 0.0 and crossing_pairs(sim) == [(0, 1)]
    m = assert_sane(sim)
    U0 = m["energy"]
    assert U0 == pytest.approx(0.5)   # r = 0: (1 - 0)^2 / 2
    # the push along the centres' separation (or x for coincident centres) slides them apart
    sim.run(1000, check_every=1)
    m = assert_sane(sim)
    assert crossing_pairs(sim) == [] and spine_distance(sim, 0, 1) > 0.5
    assert m["energy"] < 0.1 * U0
    assert abs(sim.pos[0, 1] - sim.pos[1, 1]) < 2.0   # slid along the arms, not around


def test_crossing_spines_separate_under_shear(warm, one_thread):
    system = System(CROSS, MONO, N=32, phi=0.6)
    L = system.L
    pos = Simulation(system, gamma_dot=0.0, seed=2).pos
    for k in range(4):   # four pairs of crosses, 45 degrees apart, almost on the same centre
        pos[2 * k + 1] = pos[2 * k] + [0.3, -0.2, np.pi / 4]
    pos[:, :2] %= L
    sim = Simulation(system, gamma_dot=1e-2, dt=0.02, pos=pos)
    crossed = crossing_pairs(sim)
    assert {(0, 1), (2, 3), (4, 5), (6, 7)} <= set(crossed)
    assert_sane(sim)
    for _ in range(6):
        sim.run(500, check_every=1)
        assert_sane(sim)
    assert crossing_pairs(sim) == []


# ----------------------------------------------------------------------------------------------
# Long strain, no strain, few particles
# ----------------------------------------------------------------------------------------------

def four_rods():
    """Rows at y = 1 and 7 of a box L = 12, two rods per row 6 apart: rows are more than
    2 R = 5 apart (also through the boundary) and rods in a row move and turn alike, so no
    two rods ever touch."""
    system = System(ROD, MONO, N=4, phi=4 * ROD.area / 12.0**2)
    assert system.L == pytest.approx(12.0)
    pos = np.array([[1.0, 1.0, 0.3], [7.0, 1.0, 0.3], [2.0, 7.0, -1.0], [8.0, 7.0, -1.0]])
    return system, pos


def exact_box_strain(step, strain_per_step):
    g = step * Fraction(strain_per_step)
    return float(g - math.floor(g + Fraction(1, 2)))


def run_to_strain(sim, total, chunk, x0, y0):
    """Run to `total` strain in chunks, checking the box strain and the affine motion."""
    L = sim.system.L
    n = math.ceil(total / (sim.gamma_dot * sim.dt))
    while sim.step_count < n:
        sim.run(min(chunk, n - sim.step_count), check_every=1)
        m = assert_sane(sim)
        assert m["n_contacts"] == 0 and m["energy"] == 0.0 and np.all(m["forces"] == 0.0)
        assert sim.box_strain == pytest.approx(
            exact_box_strain(sim.step_count, sim.gamma_dot * sim.dt), abs=1e-9)
        assert np.all(sim.pos[:, 1] == y0)       # no contact: no y motion at all
        drift = x0 + sim.strain * (y0 - L / 2) - sim.pos[:, 0]
        drift -= L * np.floor(drift / L + 0.5)
        assert np.all(np.abs(drift) < 1e-6)
    return n


def test_strain_ten_thousand(warm, one_thread):
    # gamma_dot dt = 0.274: ~36 500 steps to strain 1e4, the offset flipping at every unit
    system, pos = four_rods()
    sim = Simulation(system, gamma_dot=13.7, dt=0.02, pos=pos)
    n = run_to_strain(sim, 1e4, 101, pos[:, 0], pos[:, 1])
    assert sim.step_count == n and sim.strain >= 1e4


@pytest.mark.slow
def test_strain_ten_thousand_at_unit_rate(warm, one_thread):
    system, pos = four_rods()
    sim = Simulation(system, gamma_dot=1.0, dt=0.02, pos=pos)   # 500 000 steps
    run_to_strain(sim, 1e4, 4999, pos[:, 0], pos[:, 1])


def test_pure_relaxation_through_the_cli(warm, one_thread, tmp_path):
    cfg = write_config(tmp_path, shape={"name": "cross", "beta": 0.5}, N=32, phi=0.8,
                       gamma_dot=0.0, time=10.0, sample_interval=0.2, snapshot_interval=2.0,
                       integrator="heun", dt=0.02,
                       seed=3)
    res = cli("run", cfg, "-q")
    assert res.exit_code == 0, res.output
    sim, c, ts, snaps = assert_run_file_sane(tmp_path / "run.h5")
    assert c.n_steps == 500 and len(ts["step"]) == 51 and snaps.shape == (6, 32, 3)
    assert np.all(ts["strain"] == 0.0) and np.all(np.isnan(ts["theta_dot"]))
    # gradient flow: the energy falls (Heun far below its bound keeps it monotone)
    assert ts["energy"][-1] < 0.5 * ts["energy"][0]
    assert np.all(np.diff(ts["energy"]) <= 1e-12 * ts["energy"][0])
    assert (tmp_path / "run.h5.summary.csv").exists()


TINY_RUN = dict(shape={"name": "cross", "beta": 0.5}, gamma_dot=0.01, dt=0.02, integrator="heun",
                strain=0.4, transient=0.1, sample_interval=0.004, snapshot_interval=0.04, seed=7)


def test_one_particle_through_the_cli(warm, one_thread, tmp_path):
    cfg = write_config(tmp_path, N=1, phi=0.05, **TINY_RUN)
    res = cli("run", cfg, "-q")
    assert res.exit_code == 0, res.output
    sim, c, ts, snaps = assert_run_file_sane(tmp_path / "run.h5")
    # a box larger than 4 R_max: the particle never touches its own images
    assert np.all(ts["energy"] == 0.0) and np.all(ts["n_contacts"] == 0)
    assert np.all(sim.forces() == 0.0)
    # pure host flow: y fixed, x = x0 + gamma (y - L/2) mod L
    L = sim.system.L
    _, strain, _ = output.read_snapshots(tmp_path / "run.h5")
    assert np.all(snaps[:, 0, 1] == snaps[0, 0, 1])
    drift = snaps[0, 0, 0] + strain * (snaps[0, 0, 1] - L / 2) - snaps[:, 0, 0]
    assert np.all(np.abs(drift - L * np.round(drift / L)) < 1e-9)


def test_two_particles_through_the_cli(warm, one_thread, tmp_path):
    cfg = write_config(tmp_path, N=2, phi=0.12, **dict(TINY_RUN, strain=4.0, transient=1.0,
                                                       sample_interval=0.01,
                                                       snapshot_interval=0.4))
    res = cli("run", cfg, "-q")
    assert res.exit_code == 0, res.output
    sim, c, ts, snaps = assert_run_file_sane(tmp_path / "run.h5")
    assert np.any(ts["n_contacts"] > 0)   # they do meet (L = 10.5 D, 2 R_max = 5 D)
    F = sim.forces()
    assert np.array_equal(F[0, :2], -F[1, :2])


# ----------------------------------------------------------------------------------------------
# The box corner
# ----------------------------------------------------------------------------------------------

TINY = 1e-12
# Neighbours of the corner particle (dx, dy, theta), overlapping it without crossing spines: up
# right, up left (across x), down right (across y, where the offset shifts them), down left
# (across the corner).
AROUND = np.array([[2.26, 0.59, -1.01], [-2.37, 1.65, 2.35], [1.55, -2.03, -0.51],
                   [-1.91, -1.76, -2.63]])


@pytest.mark.parametrize("corner", [(0.0, 0.0), (-TINY, 0.0), (0.0, -TINY), (-TINY, -TINY)],
                         ids=["0,0", "L-tiny,0", "0,L-tiny", "L-tiny,L-tiny"])
@pytest.mark.parametrize("strain_per_step, step", [(1e-2 * 0.02, 1500), (2.0**-7, 64)],
                         ids=["box-strain-0.3", "box-strain-minus-half"])
def test_particle_on_the_box_corner(warm, one_thread, corner, strain_per_step, step):
    system = System(CROSS, MONO, N=6, phi=6 * CROSS.area / 12.0**2)
    L = system.L
    sim = Simulation(system, gamma_dot=strain_per_step / 0.02, dt=0.02,
                     pos=np.full((6, 3), L / 2), step=step)
    bs = sim.box_strain
    assert bs == pytest.approx(0.3 if step == 1500 else -0.5)
    x0, y0 = (L - TINY if c < 0 else 0.0 for c in corner)
    assert 0.0 <= x0 < L and 0.0 <= y0 < L
    pos = [[x0, y0, 0.3]]
    for dx, dy, theta in AROUND:   # placed through the Lees-Edwards boundaries
        pos.append([*box.wrap(x0 + dx, y0 + dy, L, bs * L), theta])
    pos = np.array(pos + [[L / 2, L / 2, 0.0]])
    sim.set_positions(pos)
    assert crossing_pairs(sim) == []
    m = assert_sane(sim)
    U, F, P = energy_forces_stress(system, pos, bs)
    assert U > 0 and m["energy"] == pytest.approx(U, rel=1e-12)
    assert np.allclose(m["forces"], F, rtol=1e-10, atol=1e-12)
    assert np.allclose(m["stress"], P, rtol=1e-10, atol=1e-14)
    c = sim.contacts()
    assert {1, 2, 3, 4} <= set(c.j[c.i == 0]) | set(c.i[c.j == 0])
    sim.run(200, check_every=1)
    assert_sane(sim)


# ----------------------------------------------------------------------------------------------
# An unstable run
# ----------------------------------------------------------------------------------------------

class _Poisoned(Simulation):
    """A Simulation whose particle 0 gets a NaN angle once step POISON_STEP is reached: the
    next step spreads NaN to it and its contacts, which the step's check must catch (and
    name particle 0, the first in index order)."""

    POISON_STEP = 600

    def run(self, n_steps, check_every=0):
        if self.step_count >= self.POISON_STEP and np.isfinite(self.pos[0, 2]):
            self.pos[0, 2] = np.nan
        super().run(n_steps, check_every)


def test_unstable_run_stops_keeping_its_last_checkpoint(warm, one_thread, tmp_path, monkeypatch):
    cfg = write_config(tmp_path, N=32, phi=0.8, **dict(TINY_RUN, checkpoint={"strain": 0.08}))
    monkeypatch.setattr(driver, "Simulation", _Poisoned)
    res = cli("run", cfg, "-q")
    assert res.exit_code == 1, res.output
    assert "Traceback" not in res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1, res.output
    # checkpoints and snapshots every 400 and 200 steps: the last good checkpoint is at step
    # 400; chunks stop at samples (every 20 steps): the poison enters at 600, caught at 601
    assert lines[0] == ("error: the integration went unstable at step 601 (strain 0.1202): "
                        f"particle 0 got a non-finite coordinate or moved more than half a "
                        f"particle width in one step; lower dt; "
                        f"{tmp_path / 'run.h5'} keeps its last checkpoint")
    path = tmp_path / "run.h5"
    assert output.read_attrs(path)["status"] == "failed"
    ck = output.read_checkpoint(path)
    assert ck["step"] == 400 and np.all(np.isfinite(ck["pos"]))
    snaps, strain, step = output.read_snapshots(path)
    assert step[-1] == 400 and np.array_equal(snaps[-1], ck["pos"])
    assert len(output.read_timeseries(path)["step"]) == ck["n_samples"] == 21


FAR_TOO_LARGE_DT = textwrap.dedent("""
    import dataclasses, sys
    from sheargear.runs import driver
    from sheargear.model import shapes
    from sheargear.config import load_config
    from sheargear.model.simulation import Simulation, Unstable
    from sheargear.model.system import Species, System
    system = System(shapes.cross(4.0, beta=0.5), (Species(),), N=64, phi=0.9)
    jammed = Simulation(system, gamma_dot=1e-2, dt=0.02, seed=1)
    jammed.run(200)
    print("ready", flush=True)
    sim = Simulation(system, gamma_dot=1e-2, dt=1e300, pos=jammed.pos, step=200)
    try:
        sim.run(10, check_every=1)
        print("no Unstable", flush=True)
    except Unstable as e:
        print("simulation:", e.step, e.particle, e, flush=True)
    cfg = dataclasses.replace(load_config(sys.argv[1]), dt=1e300)   # past validation
    try:
        driver.run(cfg, quiet=True)
        print("no RunError", flush=True)
    except driver.RunError as e:
        print("driver:", e, flush=True)
""")


def _read_lines(proc, timeouts):
    """One line of proc's stdout per timeout [s], or None for a line that did not come."""
    fd, buf, lines = proc.stdout.fileno(), b"", []
    for timeout in timeouts:
        deadline = time.monotonic() + timeout
        while b"\n" not in buf:
            ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
            chunk = os.read(fd, 4096) if ready else b""
            if not chunk:
                break
            buf += chunk
        if b"\n" not in buf:
            return lines + [None] * (len(timeouts) - len(lines))
        line, buf = buf.split(b"\n", 1)
        lines.append(line.decode())
    return lines


def test_far_too_large_dt_stops_with_unstable(warm, tmp_path):
    # dt = 50, 150 times the bound, stays finite (contact forces saturate at 1/D_ij): only an
    # absurd dt overflows to a non-finite coordinate, which the step check must catch
    cfg = write_config(tmp_path, N=64, phi=0.9, **TINY_RUN)
    script = tmp_path / "unstable.py"
    script.write_text(FAR_TOO_LARGE_DT)
    proc = subprocess.Popen([sys.executable, str(script), str(cfg)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    try:
        lines = _read_lines(proc, [120, 10, 10])
    finally:
        proc.kill()
        proc.communicate()
    assert lines[0] == "ready", proc.stderr
    assert lines[1] is not None, "Simulation.run with dt = 1e300 hung"
    assert lines[1].startswith("simulation: 201 ") and "at step 201" in lines[1]
    assert "strain" in lines[1] and "particle" in lines[1]
    assert lines[2] is not None, "driver.run with dt = 1e300 hung"
    assert lines[2].startswith("driver: the integration went unstable at step 1 ")
    ck = output.read_checkpoint(tmp_path / "run.h5")
    assert ck["step"] == 0 and np.all(np.isfinite(ck["pos"]))


# ----------------------------------------------------------------------------------------------
# Threads and resume
# ----------------------------------------------------------------------------------------------

def _spawn(cfg, threads, *extra):
    env = dict(os.environ, PYTHONUNBUFFERED="1", NUMBA_NUM_THREADS=str(threads))
    return subprocess.Popen([sys.executable, "-m", "sheargear.cli", "run", str(cfg), "-q",
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)


def _contents(path):
    ts = output.read_timeseries(path)
    snaps, strain, step = output.read_snapshots(path)
    return ts, snaps, output.read_checkpoint(path)


def _assert_identical(a, b):
    ts_a, pos_a, ck_a = _contents(a)
    ts_b, pos_b, ck_b = _contents(b)
    assert set(ts_a) == set(ts_b)
    for k in ts_a:
        assert np.array_equal(ts_a[k], ts_b[k], equal_nan=True), k
    assert np.array_equal(pos_a, pos_b)
    assert ck_a["step"] == ck_b["step"] and np.array_equal(ck_a["pos"], ck_b["pos"])


# 20 000 steps of 64 crosses: a second or two on 2 threads, long enough to be stopped mid-run
RESUMED = dict(shape={"name": "cross", "beta": 0.5}, N=64, phi=0.7, gamma_dot=0.01, dt=0.02,
               integrator="heun",
               strain=4.0, transient=1.0, sample_interval=0.02, snapshot_interval=0.5,
               checkpoint={"strain": 0.02}, seed=11)


def test_same_seed_on_one_and_two_threads_through_a_resume(warm, tmp_path):
    ref = write_config(tmp_path, "ref.yaml", output=str(tmp_path / "ref.h5"), **RESUMED)
    cfg = write_config(tmp_path, **RESUMED)
    ref_proc = _spawn(ref, 1)
    proc = _spawn(cfg, 2)
    wait_for_checkpoint(tmp_path / "run.h5", 500, proc)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    ck = output.read_checkpoint(tmp_path / "run.h5")
    assert 500 <= ck["step"] < 20000
    resumed = _spawn(cfg, 1, "--resume")
    out, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    out, err = ref_proc.communicate(timeout=300)
    assert ref_proc.returncode == 0, err
    _assert_identical(tmp_path / "run.h5", tmp_path / "ref.h5")


class _Killed(BaseException):
    """Stands for SIGKILL: nothing in the driver catches it."""


def test_run_killed_before_its_second_checkpoint_resumes_identically(warm, one_thread,
                                                                    tmp_path, monkeypatch):
    # killed right after the first checkpoint (step 0): the resumed file must still hold the
    # sample and snapshot of step 0, as an uninterrupted run does
    run = dict(TINY_RUN, N=16, phi=0.6)
    ref = write_config(tmp_path, "ref.yaml", output=str(tmp_path / "ref.h5"), **run)
    cfg = write_config(tmp_path, **run)
    assert cli("run", ref, "-q").exit_code == 0

    def killed(self, *args, **kwargs):
        raise _Killed
    with monkeypatch.context() as mp:
        mp.setattr(Simulation, "run", killed)
        with pytest.raises(_Killed):
            cli("run", cfg, "-q")
    ck = output.read_checkpoint(tmp_path / "run.h5")
    assert ck["step"] == 0
    res = cli("run", cfg, "-q", "--resume")
    assert res.exit_code == 0, res.output
    _assert_identical(tmp_path / "run.h5", tmp_path / "ref.h5")


def _committed_file(tmp_path):
    """A run file with one checkpoint, as the driver leaves it between transactions."""
    system = System(ROD, MONO, N=4, phi=0.1)
    path = tmp_path / "run.h5"
    output.create(path, {"N": 4}, system, 10)
    pos = np.zeros((4, 3))
    output.commit(path, [], [], pos, NO_TURNS, _state(pos, 0), 0)
    return path, pos


NO_TURNS = np.zeros(4, np.int64)


def _state(pos, step):
    return IntegratorState(pos=pos, step=step, shown_step=step, controller=0,
                           force_evaluations=0, rejected_steps=0, turns=NO_TURNS)


def _reader(path, how, hold):
    """Another process that opens path (how: "sheargear" = output.open_run, "plain" =
    h5py.File(path, "r"), which takes HDF5's file lock) and holds it for `hold` seconds."""
    opener = {"sheargear": "from sheargear.runs import output; f = output.open_run(p)",
              "plain": "import h5py; f = h5py.File(p, 'r')"}[how]
    code = f"import sys, time; p = sys.argv[1]; {opener}; print('open', flush=True); " \
           f"time.sleep({hold}); f.close()"
    proc = subprocess.Popen([sys.executable, "-c", code, str(path)], stdout=subprocess.PIPE,
                            text=True)
    assert proc.stdout.readline().strip() == "open"
    return proc


def test_sheargear_readers_never_block_a_commit(tmp_path):
    # HDF5's file lock would make the writer's open fail at once while a reader holds the
    # file (the cause of a rare failure of the kill-and-resume tests, whose poller reads the
    # file while the run commits); sheargear's readers take no lock
    path, pos = _committed_file(tmp_path)
    proc = _reader(path, "sheargear", 30)
    t = time.monotonic()
    output.commit(path, [], [], pos + 1.0, NO_TURNS, _state(pos + 1.0, 5), 0)
    assert time.monotonic() - t < 10.0 and proc.poll() is None
    proc.kill()
    proc.wait()
    assert output.read_checkpoint(path)["step"] == 5


def test_a_commit_waits_for_a_foreign_reader_to_release_the_file(tmp_path):
    import h5py
    path, pos = _committed_file(tmp_path)
    proc = _reader(path, "plain", 1.0)
    with pytest.raises(BlockingIOError):
        h5py.File(path, "a", libver="latest").close()  # what an immediate open runs into
    output.commit(path, [], [], pos + 1.0, NO_TURNS, _state(pos + 1.0, 7), 0)
    assert proc.wait() == 0
    assert output.read_checkpoint(path)["step"] == 7


def test_a_commit_gives_up_on_a_file_locked_for_good(tmp_path, monkeypatch):
    path, pos = _committed_file(tmp_path)
    from sheargear.runs import transaction
    monkeypatch.setattr(transaction, "LOCK_WAIT", 0.3)
    proc = _reader(path, "plain", 30)
    with pytest.raises(BlockingIOError, match="locked by another program"):
        output.commit(path, [], [], pos + 1.0, NO_TURNS, _state(pos + 1.0, 9), 0)
    proc.kill()
    proc.wait()
    assert output.read_checkpoint(path)["step"] == 0   # the committed state is untouched
