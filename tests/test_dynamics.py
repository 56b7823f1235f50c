"""Eqs. (13)-(14) in motion: isolated rotation, affine flow, relaxation, determinism."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from conftest import BIDISPERSE, MONO, SHAPES, make_sim

from sheargear.kernels import layout
from sheargear.model import shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import System


def isolated(shape_key, gamma_dot=0.1, dt=0.02):
    shape = SHAPES[shape_key]()
    system = System(shape, MONO, N=1, phi=0.01)
    pos = np.array([[system.L / 2, system.L / 2, 0.3]])
    return Simulation(system, gamma_dot=gamma_dot, dt=dt, pos=pos), shape


@pytest.mark.parametrize("shape_key", ["rod", "cross0.25", "cross0.5", "cross1"])
def test_isolated_particle_rotation_and_order(warm, shape_key):
    sim, shape = isolated(shape_key)
    C = shape.C
    root = np.sqrt(1 - C * C)
    # time for theta -> theta - 2 pi: integral of dtheta / (gamma_dot f(theta))
    period = 4 * np.pi / (sim.gamma_dot * root)
    n_turns = 3
    every = 10
    n_samples = int(round(n_turns * period / (sim.dt * every)))
    wdot = np.empty(n_samples)
    c2 = np.empty(n_samples)
    for k in range(n_samples):
        m = sim.measure()
        wdot[k] = m["theta_dot"][0]
        c2[k] = np.cos(2 * sim.pos[0, 2])
        sim.run(every)
    rot = -wdot.mean() / sim.gamma_dot
    S2 = c2.mean()
    # Eqs. (21)-(22)
    assert rot == pytest.approx(0.5 * root, rel=5e-3)
    if C > 1e-9:
        assert S2 == pytest.approx((1 - root) / C, rel=5e-3)
    else:
        assert rot == pytest.approx(0.5, rel=1e-12)  # uniform rotation: theta_dot = -gamma_dot/2
        assert abs(S2) < 5e-3


@pytest.mark.parametrize("shape_key", ["rod", "cross0.5"])
def test_the_unwrapped_angle_counts_every_turn(warm, shape_key):
    """Over n periods of the isolated rotation (theta -> theta - 2 pi each, Eq. (21)) the
    unwrapped angle falls by 2 pi n, while theta itself comes back to where it was: the turns
    removed by its wrap into [-pi, pi) are counted, one by one."""
    sim, shape = isolated(shape_key)
    root = np.sqrt(1 - shape.C ** 2)
    n_turns = 3
    n_steps = int(round(n_turns * 4 * np.pi / (sim.gamma_dot * root) / sim.dt))
    start = sim.theta_unwrapped.copy()
    sim.run(n_steps)
    net = sim.theta_unwrapped - start
    assert net[0] == pytest.approx(-2 * np.pi * n_turns, rel=1e-3)
    assert sim.turns[0] == -n_turns and sim.pos[0, 2] == pytest.approx(0.3, abs=1e-2)


def test_isolated_particle_never_touches_itself_through_the_boundary(warm):
    sim, _ = isolated("staple", gamma_dot=1.0, dt=0.05)
    sim.run(2000)  # strain 100, many offset flips
    m = sim.measure()
    assert m["n_contacts"] == 0 and m["energy"] == 0.0


def test_dilute_system_moves_with_host_flow(warm):
    # particles far apart in y never touch: each must follow x(t) = x0 + gamma (y - L/2),
    # wrapped with Lees-Edwards, exactly up to round-off over strain 50
    system = System(shapes.cross(4.0, beta=0.5), MONO, N=6, phi=0.005)
    L = system.L
    rng = np.random.default_rng(1)
    y = (np.arange(6) + 0.5) * L / 6
    pos = np.column_stack([rng.uniform(0, L, 6), y, np.zeros(6)])
    sim = Simulation(system, gamma_dot=0.01, dt=0.5, pos=pos)
    steps = 10000
    chunk = 500
    prev = sim.pos.copy()
    for k in range(steps // chunk):
        sim.run(chunk)
        p = sim.pos
        assert np.all((p[:, :2] >= 0) & (p[:, :2] < L))
        # no jumps: within a chunk a particle moves by gamma_dot * dt * chunk * |y - L/2| at most
        dx = (p[:, 0] - prev[:, 0] + L / 2) % L - L / 2
        assert np.all(np.abs(dx) <= 0.01 * 0.5 * chunk * L / 2 * (1 + 1e-9))
        prev = p.copy()
    assert sim.strain == pytest.approx(50.0, rel=1e-15)
    x_expected = (pos[:, 0] + sim.strain * (y - L / 2)) % L
    err = (sim.pos[:, 0] - x_expected + L / 2) % L - L / 2
    assert np.abs(err).max() < 1e-9
    assert np.array_equal(sim.pos[:, 1], y)


def test_relaxation_never_raises_the_energy(warm):
    # gamma_dot = 0: the overdamped dynamics is a gradient flow, dU/dt = -sum |v|^2 A <= 0
    sim = make_sim("cross0.5", N=80, phi=0.75, gamma_dot=0.0, dt=0.02)
    U = [sim.energy()]
    for _ in range(20):
        sim.run(25)
        U.append(sim.energy())
    assert np.all(np.diff(U) <= 1e-14)
    assert U[-1] < 0.5 * U[0]


def test_heun_is_second_order(warm):
    # Global error after a fixed time from one relaxed dense state: halving dt cuts it by ~4
    # for Heun and ~2 for Euler. Bidisperse disks: their force is smooth between contact
    # events (arms that pass through exactly parallel make the force of rods jump, which
    # degrades any integrator's order; that is the model, not the scheme).
    from conftest import BIDISPERSE
    base = make_sim("disk", N=60, phi=0.85, mixture=BIDISPERSE, gamma_dot=1e-2, dt=0.02)
    base.run(2000)
    pos0 = base.pos.copy()

    def final(dt, integrator="heun"):
        sim = Simulation(base.system, gamma_dot=1e-2, dt=dt, integrator=integrator, pos=pos0)
        sim.run(int(round(2.0 / dt)))
        return sim.pos

    ref = final(0.000625)
    errs = [np.abs(final(dt) - ref).max() for dt in (0.01, 0.005)]
    assert 3.2 < errs[0] / errs[1] < 4.8
    errs_euler = [np.abs(final(dt, "euler") - ref).max() for dt in (0.01, 0.005)]
    assert 1.6 < errs_euler[0] / errs_euler[1] < 2.4


# the same run on 1 thread, then on 2 in the same process (numba.set_num_threads sets how many
# threads the parallel loops split over; one process compiles the kernels once)
SCRIPT = textwrap.dedent("""
    import hashlib, sys
    import numba
    sys.path.insert(0, {tests!r})
    from conftest import make_sim
    from sheargear.kernels import layout
    for threads in (1, 2):
        numba.set_num_threads(threads)
        sim = make_sim("cross0.5", N=150, phi=0.72, gamma_dot=1e-2, seed=11, **{kw})
        sim._kind = {kind}
        sim.run(300)
        m = sim.measure()
        h = hashlib.sha256(sim.pos.tobytes() + m["forces"].tobytes() + m["stress"].tobytes())
        print(threads, numba.get_num_threads(), h.hexdigest(), sim.rebuilds)
""")


@pytest.mark.parametrize("kw,kind", [
    ("{}", "sim._kind"), ("dict(integrator='adaptive', dt=0.3, tol=1e-3)", "sim._kind"),
    ("{}", "layout.KIND_LARGE"),   # the large-system kernel, forced on a small system
])
def test_same_result_on_one_and_two_threads(warm, kw, kind):
    script = SCRIPT.format(tests=os.path.dirname(__file__), kw=kw, kind=kind)
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env=dict(os.environ, NUMBA_NUM_THREADS="2"), timeout=600)
    assert res.returncode == 0, res.stderr
    one, two = (line.split() for line in res.stdout.splitlines())
    assert one[:2] == ["1", "1"] and two[:2] == ["2", "2"]
    assert one[2:] == two[2:]


@pytest.mark.parametrize("kw", [{}, dict(integrator="adaptive", dt=0.3, tol=1e-3),
                                dict(pair_kernel="unbranched")])
def test_compile_changes_nothing_a_run_computes(warm, kw):
    """Simulation.compile (the driver calls it before writing anything) takes no step: a run
    after it gives the bits of the same run without it, and the step and force counts."""
    plain, compiled = make_sim(N=40, phi=0.7, **kw), make_sim(N=40, phi=0.7, **kw)
    before = compiled.pos.copy()
    compiled.compile()
    assert np.array_equal(compiled.pos, before) and compiled.step_count == 0
    assert compiled.force_evaluations == 0
    for sim in (plain, compiled):
        sim.run(200)
    assert np.array_equal(plain.pos, compiled.pos)
    assert plain.step_count == compiled.step_count
    assert plain.force_evaluations == compiled.force_evaluations
    assert np.array_equal(plain.measure()["forces"], compiled.measure()["forces"])


@pytest.mark.parametrize("shape_key,mixture", [("disk", BIDISPERSE), ("cross0.5", MONO)])
def test_an_euler_step_is_r_plus_dt_v_bit_for_bit(warm, shape_key, mixture):
    """One Euler step is r + dt v(r), with v from Eqs. (13)-(14) written out in NumPy on the
    forces that measure() gathers at r (the same IEEE operations in the same order, so the
    same bits), for every particle that the step leaves inside the box."""
    sim = make_sim(shape_key, N=40, phi=0.75, mixture=mixture, gamma_dot=1e-2,
                   integrator="euler")
    sim.run(40)
    p, L, gd, dt = sim.system.pdata, sim.system.L, sim.gamma_dot, sim.dt
    pos, F = sim.pos.copy(), sim.forces()
    assert np.count_nonzero(F[:, :2]) > 0   # contacts push the particles
    c, s = sim._work.trig[:, 0].copy(), sim._work.trig[:, 1].copy()
    f = 0.5 * (1.0 - p[:, layout.P_C2] * (c * c - s * s) + p[:, layout.P_S2] * (2.0 * s * c))
    v = np.stack([gd * (pos[:, 1] - 0.5 * L) + F[:, 0] * p[:, layout.P_MOBT],
                  F[:, 1] * p[:, layout.P_MOBT],
                  -gd * f + F[:, 2] * p[:, layout.P_MOBR]], axis=1)
    expected = pos + dt * v
    sim.run(1)
    inside = ((expected[:, :2] > 0.0) & (expected[:, :2] < L)).all(axis=1) & (
        np.abs(expected[:, 2]) < np.pi)
    assert inside.sum() >= 30
    assert np.array_equal(sim.pos[inside].view(np.int64), expected[inside].view(np.int64))
