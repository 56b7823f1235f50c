"""forces are gradients of the energy, obey Newton's third law, and match a brute force."""

import numpy as np
import pytest
from conftest import BIDISPERSE, MONO, make_sim
from reference import energy_forces_stress

CASES = [
    ("disk", MONO, 0.7), ("disk", BIDISPERSE, 0.8), ("rod", MONO, 0.7), ("rod", BIDISPERSE, 0.7),
    ("cross0.25", MONO, 0.7), ("cross0.5", MONO, 0.65), ("cross1", MONO, 0.6),
    ("staple", MONO, 0.55), ("custom", MONO, 0.6), ("cross0.5", BIDISPERSE, 0.6),
]
# box strain 0, and Lees-Edwards strains 0.3 and 1.7 (the latter flipped to -0.3)
STRAINS = [0, 3, 17]


def dense(shape, mixture, phi, step, N=24, seed=5):
    sim = make_sim(shape, N=N, phi=phi, mixture=mixture, seed=seed, gamma_dot=1.0, dt=0.1,
                   step=step)
    return sim


def energy_at(sim, pos):
    sim.set_positions(pos)
    return sim.energy()


@pytest.mark.parametrize("shape,mixture,phi", CASES)
@pytest.mark.parametrize("step", STRAINS)
def test_forces_are_minus_gradient(warm, shape, mixture, phi, step):
    sim = dense(shape, mixture, phi, step)
    pos0 = sim.pos.copy()
    F = sim.forces()
    assert sim.measure()["n_contacts"] > 0
    h = 1e-6
    num = np.zeros_like(F)
    for i in range(sim.system.N):
        for c in range(3):
            p = pos0.copy()
            p[i, c] += h
            up = energy_at(sim, p)
            p[i, c] -= 2 * h
            um = energy_at(sim, p)
            num[i, c] = -(up - um) / (2 * h)
    np.testing.assert_allclose(F, num, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("shape,mixture,phi", CASES)
@pytest.mark.parametrize("step", [0, 17])
def test_against_brute_force_all_images(warm, shape, mixture, phi, step):
    sim = dense(shape, mixture, phi, step)
    m = sim.measure()
    U, F, P = energy_forces_stress(sim.system, sim.pos, sim.box_strain)
    assert m["energy"] == pytest.approx(U, rel=1e-12)
    np.testing.assert_allclose(m["forces"], F, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(m["stress"], P, rtol=1e-9, atol=1e-14)
    # Newton's third law
    assert np.abs(m["forces"][:, :2].sum(0)).max() < 1e-12 * max(1.0, np.abs(F).max() * sim.system.N)
    # the contact list agrees with the totals
    con = sim.contacts()
    assert len(con) == m["n_contacts"]
    assert (1 - con.r / 1.0).size == len(con)


def test_pair_with_several_contacts():
    # Fig. 2b: one arm of cross 2 touches both arms of cross 1; each contact counts
    from sheargear.model import shapes
    from sheargear.model.simulation import Simulation
    from sheargear.model.system import Species, System
    system = System(shapes.cross(4.0, beta=1.0), (Species(),), N=2, phi=0.02)
    L = system.L
    # cross 2 rotated by 45 degrees about (2, 2): the end of its arm 0 sits at (0.586, 0.586),
    # 0.586 from both arms of cross 1; its arm 1 stays 1.53 away from every arm of cross 1
    pos = np.array([[L / 2, L / 2, 0.0], [L / 2 + 2.0, L / 2 + 2.0, np.pi / 4]])
    sim = Simulation(system, gamma_dot=0.0, pos=pos)
    con = sim.contacts()
    assert sorted(zip(con.a.tolist(), con.b.tolist())) == [(0, 0), (1, 0)]
    assert con.r == pytest.approx([2 - np.sqrt(2)] * 2)
    U, F, P = energy_forces_stress(system, pos, 0.0)
    np.testing.assert_allclose(sim.forces(), F, atol=1e-12)


def test_crossing_spines_give_finite_force():
    from sheargear.model import shapes
    from sheargear.model.simulation import Simulation
    from sheargear.model.system import Species, System
    system = System(shapes.rod(4.0), (Species(),), N=2, phi=0.05)
    L = system.L
    pos = np.array([[L / 2, L / 2, 0.0], [L / 2 + 0.3, L / 2, np.pi / 2]])  # spines cross
    sim = Simulation(system, gamma_dot=0.0, pos=pos)
    F = sim.forces()
    assert np.all(np.isfinite(F))
    # full overlap r = 0: |F| = k_e / D along the centre separation, pushing them apart
    assert F[0, :2] == pytest.approx([-1.0, 0.0]) and F[1, :2] == pytest.approx([1.0, 0.0])
