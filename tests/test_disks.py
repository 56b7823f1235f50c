"""disks: an exactly isotropic drag term, no torque, and a step that ignores their orientation."""

import dataclasses

import numba
import numpy as np
import pytest
import reference
from conftest import BIDISPERSE

from sheargear.kernels import contacts, disks, layout
from sheargear.model import shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import Species, System


def test_point_arms_at_the_centre_have_no_anisotropy():
    # one point-like arm, or several on the same point: one disk, the same about every axis
    for shape in (shapes.disk(), shapes.rod(0.0)):
        assert (shape.c2, shape.s2, shape.delta_inertia) == (0.0, 0.0, 0.0)
        assert shape.inertia == 0.125  # R^2 / 2, R = 1/2
    assert shapes.f_theta(shapes.disk(), np.linspace(-7.0, 7.0, 101)).tolist() == [0.5] * 101


def _run(shape, integrator, steps, threads=None, **kw):
    system = System(shape, BIDISPERSE, N=80, phi=0.84)
    sim = Simulation(system, gamma_dot=1e-2, dt=0.02, integrator=integrator, seed=5, **kw)
    sim.run(steps)
    return sim


@pytest.mark.parametrize("integrator,steps", [("euler", 300), ("heun", 300),
                                              ("adaptive", 60 * 4096)])
def test_disk_motion_does_not_depend_on_the_drag_anisotropy(warm, integrator, steps):
    # Invariance: a disk's arm sits at its centre whatever theta is, so x, y and the forces
    # cannot depend on how theta turns. A disk with the anisotropy c2 = 1.7e-16 (the round-off
    # the polygon integration leaves) must move exactly as the exactly isotropic one; only
    # theta may differ, and only by round-off.
    exact = shapes.disk()
    noisy = dataclasses.replace(exact, c2=1.6653345369377348e-16)
    a = _run(exact, integrator, steps)
    b = _run(noisy, integrator, steps)
    assert a.measure()["n_contacts"] > 40
    np.testing.assert_array_equal(a.pos[:, :2], b.pos[:, :2])
    np.testing.assert_array_equal(a.forces()[:, :2], b.forces()[:, :2])
    np.testing.assert_array_equal(a.stress(), b.stress())
    assert a.step_count == b.step_count and a.force_evaluations == b.force_evaluations
    np.testing.assert_allclose(a.theta_unwrapped, b.theta_unwrapped, rtol=0, atol=1e-12)


@pytest.mark.parametrize("integrator", ["euler", "heun"])
def test_free_disks_turn_at_half_the_shear_rate(warm, integrator):
    # Eq. (14) with no torque and f = 1/2: theta' = -gamma_dot / 2 exactly, so each step
    # adds dt (-gamma_dot / 2) to theta (for Heun the mean of two equal rates, the same
    # number), wrapped into [-pi, pi) once |theta| reaches 3.1 (dynamics.place). Disks in a
    # row at y = L/2, where the host flow is zero, 2.4 D apart: no contact ever.
    system = System(shapes.disk(), BIDISPERSE, N=16, phi=0.01)
    L = system.L
    rng = np.random.default_rng(1)
    pos = np.column_stack([np.arange(16) * L / 16, np.full(16, 0.5 * L),
                           rng.uniform(-np.pi, np.pi, 16)])
    sim = Simulation(system, gamma_dot=0.3, dt=0.05, integrator=integrator, pos=pos)
    assert sim.measure()["n_contacts"] == 0
    theta = sim.pos[:, 2].copy()
    turns = np.zeros(16, np.int64)
    dth = 0.05 * (-0.3 * 0.5)
    for _ in range(1000):   # 1000 steps turn by 7.5 rad: every disk passes -pi
        theta = theta + dth
        wrap = np.abs(theta) >= 3.1
        n = np.floor(theta / (2.0 * np.pi) + 0.5)
        theta = np.where(wrap, theta - 2.0 * np.pi * n, theta)
        turns += np.where(wrap, n, 0.0).astype(np.int64)
    sim.run(1000)
    assert sim.measure()["n_contacts"] == 0
    np.testing.assert_array_equal(sim.pos[:, 2], theta)
    np.testing.assert_array_equal(sim.turns, turns)
    assert np.all(sim.turns != 0)
    np.testing.assert_array_equal(sim.measure()["theta_dot"], np.full(16, -0.15))


# A dense sheared bidisperse packing, long enough for contacts to form and break, lists to be
# rebuilt and disks to cross the Lees-Edwards boundary.
DENSE = {"euler": 400, "heun": 400, "adaptive": 80 * 4096}


def _dense(integrator, threads, kind=None, cuts=1):
    """(pos, forces, rebuilds, force evaluations) after DENSE[integrator] of clock at a thread
    count, the run cut into `cuts` calls; kind replaces the pair kernel."""
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        system = System(shapes.disk(), BIDISPERSE, N=150, phi=0.86)
        kw = {} if integrator == "adaptive" else {"dt": 0.02}
        sim = Simulation(system, gamma_dot=1e-2, integrator=integrator, seed=3, **kw)
        if kind is not None:
            sim._kind = kind
        n = DENSE[integrator]
        for k in range(cuts):
            sim.run(n * (k + 1) // cuts - n * k // cuts)
        return sim.pos.copy(), sim.forces(), sim.rebuilds, sim.force_evaluations
    finally:
        numba.set_num_threads(before)


def _disk_path_forces(sim):
    """(N, 2) [k_e/D] the disk path's forces at sim's state: its pair kernel into the slots,
    summed per disk as the parallel passes sum them (disks.gather_disk)."""
    s, lists = sim.system, sim._lists
    pslot = sim._slots.pslot.copy()
    contacts.pair_forces(sim.pos, sim.world, s.pdata, lists, s.L, sim.offset, pslot,
                         np.int64(layout.KIND_DISK))
    return np.array([disks.gather_disk(i, pslot, lists.nbr_start, lists.rev_start, lists.rev_k)
                     for i in range(s.N)])


def test_disk_forces_match_the_general_kernel_and_brute_force(warm):
    # References: the general kernel (arms, closest points, torques) at the same sheared
    # state, and Eq. (1) over all pairs and images (tests/reference.py). The disk path takes
    # one division per contact instead of three and sums in another order: round-off apart,
    # within 1e-12 of the largest force. Its torques are zero; the general kernel's are zero
    # analytically, and round-off there.
    system = System(shapes.disk(), BIDISPERSE, N=80, phi=0.84)
    sim = Simulation(system, gamma_dot=1e-2, dt=0.02, integrator="heun", seed=5)
    sim.run(300)
    assert sim.measure()["n_contacts"] > 40 and sim.box_strain != 0.0
    got = _disk_path_forces(sim)
    general = sim.forces()
    _, brute, _ = reference.energy_forces_stress(system, sim.pos, sim.box_strain)
    scale = np.abs(brute[:, :2]).max()
    np.testing.assert_allclose(got, brute[:, :2], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(got, general[:, :2], rtol=0, atol=1e-12 * scale)
    assert np.abs(general[:, 2]).max() < 1e-12 * scale
    np.testing.assert_allclose(general[:, 2], brute[:, 2], rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("integrator", ["euler", "heun", "adaptive"])
def test_disk_path_matches_the_general_kernel(warm, integrator):
    # Reference: the general kernel and stages (arms, cos and sin of theta, torques) on the
    # same scene, through contacts forming and breaking, list rebuilds and the Lees-Edwards
    # boundary. The disk path's forces differ from the general kernel's by round-off (above),
    # so the trajectories part by round-off, which a dense packing amplifies but, over this
    # short run, to far below 1e-10 D (and rad: the general kernel's theta turns by its
    # round-off torques). On one thread (forces and stages fused) and on more.
    general = _dense(integrator, 1, kind=layout.KIND_GENERAL)
    assert general[2] > 1   # the lists were rebuilt on the way
    scale = np.abs(general[1][:, :2]).max()
    for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
        disk = _dense(integrator, threads)
        np.testing.assert_allclose(disk[0], general[0], rtol=0, atol=1e-10)
        np.testing.assert_allclose(disk[1][:, :2], general[1][:, :2], rtol=0,
                                   atol=1e-10 * scale)
        assert disk[2:] == general[2:]


@pytest.mark.parametrize("threads", sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}))
@pytest.mark.parametrize("integrator", ["euler", "heun", "adaptive"])
def test_dense_disks_turn_at_half_the_shear_rate(warm, integrator, threads):
    # Eq. (14) with f = 1/2 and no torque (a contact force passes through both centres):
    # theta' = -gamma_dot / 2 whatever the contacts. Euler and Heun add dt (-gamma_dot / 2)
    # each step (Heun: dt/2 times twice the rate, the same number), wrapped as in
    # test_free_disks_turn_at_half_the_shear_rate: exactly that sequence. The adaptive
    # scheme's steps vary; its net rotation is -strain / 2 to round-off.
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        system = System(shapes.disk(), BIDISPERSE, N=150, phi=0.86)
        kw = {} if integrator == "adaptive" else {"dt": 0.02}
        sim = Simulation(system, gamma_dot=1e-2, integrator=integrator, seed=3, **kw)
        theta0 = sim.theta_unwrapped.copy()
        n = DENSE[integrator]
        sim.run(n)
    finally:
        numba.set_num_threads(before)
    assert sim.measure()["n_contacts"] > 100
    if integrator == "adaptive":
        np.testing.assert_allclose(sim.theta_unwrapped - theta0, -0.5 * sim.strain, rtol=0,
                                   atol=1e-11)
        return
    theta = theta0.copy()
    turns = np.zeros(system.N, np.int64)
    for _ in range(n):
        theta = theta + 0.02 * (-1e-2 * 0.5)
        wrap = np.abs(theta) >= 3.1
        k = np.floor(theta / (2.0 * np.pi) + 0.5)
        theta = np.where(wrap, theta - 2.0 * np.pi * k, theta)
        turns += np.where(wrap, k, 0.0).astype(np.int64)
    np.testing.assert_array_equal(sim.pos[:, 2], theta)
    np.testing.assert_array_equal(sim.turns, turns)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs NUMBA_NUM_THREADS >= 2")
@pytest.mark.parametrize("integrator", ["euler", "heun", "adaptive"])
def test_disk_path_is_thread_independent_and_cut_independent(warm, integrator):
    # one thread (one fused pass) against two (parallel passes), in one call and in many
    ref = _dense(integrator, 1)
    for threads, cuts in ((2, 1), (1, 7), (2, 7)):
        got = _dense(integrator, threads, cuts=cuts)
        np.testing.assert_array_equal(got[0], ref[0])
        np.testing.assert_array_equal(got[1], ref[1])
        if cuts == 1:   # (an adaptive call that ends between steps branches off: more work)
            assert got[3] == ref[3]


@pytest.mark.parametrize("integrator", ["euler", "heun", "adaptive"])
def test_disk_state_continues_exactly(warm, integrator):
    # Simulation(state=...) goes on bit for bit, on one thread, as the run it came from
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        system = System(shapes.disk(), BIDISPERSE, N=150, phi=0.86)
        kw = {} if integrator == "adaptive" else {"dt": 0.02}
        sim = Simulation(system, gamma_dot=1e-2, integrator=integrator, seed=3, **kw)
        n = DENSE[integrator] // 2 + 17
        sim.run(n)
        again = Simulation(system, gamma_dot=1e-2, integrator=integrator,
                           state=sim.state(), **kw)
        np.testing.assert_array_equal(again.pos, sim.pos)
        sim.run(n)
        again.run(n)
        np.testing.assert_array_equal(again.pos, sim.pos)
        np.testing.assert_array_equal(again.turns, sim.turns)
        np.testing.assert_array_equal(again.forces(), sim.forces())
    finally:
        numba.set_num_threads(before)


@pytest.mark.parametrize("threads", sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}))
@pytest.mark.parametrize("integrator", ["euler", "heun", "adaptive", "rkc"])
def test_one_disk_rides_the_host_flow(warm, integrator, threads):
    # N = 1: the disk path with an empty neighbour list (the one-thread fused pass and the
    # parallel passes alike). No contact, so Eqs. (13)-(14) are the host flow alone: y fixed
    # exactly, x advanced by strain (y - L/2) (mod L), theta by -strain / 2, to round-off.
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        system = System(shapes.disk(), (Species(),), N=1, phi=0.1)
        kw = {"dt": 0.05} if integrator in ("euler", "heun") else {"dt": 5.0}
        sim = Simulation(system, gamma_dot=1e-2, integrator=integrator, seed=2, **kw)
        assert sim._kind == layout.KIND_DISK
        x0, y0 = sim.pos[0, :2].copy()
        theta0 = sim.theta_unwrapped.copy()
        sim.run(400 if integrator in ("euler", "heun") else 400 * sim.max_ticks // 7)
    finally:
        numba.set_num_threads(before)
    L, strain = system.L, sim.strain
    assert strain > 0.1 and sim.measure()["n_contacts"] == 0
    assert np.all(sim.forces() == 0.0)
    assert sim.pos[0, 1] == y0
    drift = x0 + strain * (y0 - 0.5 * L) - sim.pos[0, 0]
    assert abs(drift - L * np.round(drift / L)) < 1e-12 * L
    np.testing.assert_allclose(sim.theta_unwrapped - theta0, -0.5 * strain, rtol=0, atol=1e-12)
