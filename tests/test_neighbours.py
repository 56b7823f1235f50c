"""the cell/Verlet list finds exactly what an O(N^2) all-images search finds."""

import numpy as np
import pytest
from conftest import BIDISPERSE, MONO, make_sim
from reference import all_contacts

from sheargear import neighbours


def listed_pairs(sim):
    nbr_start, nbr_j = sim._lists[0], sim._lists[1]
    return {(i, int(j)) for i in range(sim.system.N) for j in nbr_j[nbr_start[i]:nbr_start[i + 1]]}


@pytest.mark.parametrize("shape,mixture,phi,N", [
    ("disk", BIDISPERSE, 0.8, 300), ("rod", BIDISPERSE, 0.8, 200), ("cross0.25", MONO, 0.7, 150),
    ("cross1", MONO, 0.6, 150), ("staple", MONO, 0.5, 120), ("cross0.5", MONO, 0.6, 30),
])
@pytest.mark.parametrize("step", [0, 3, 17, 49, 51])  # strains 0, 0.3, 1.7, 4.9, 5.1 (flips)
def test_list_equals_brute_force(warm, shape, mixture, phi, N, step):
    sim = make_sim(shape, N=N, phi=phi, mixture=mixture, gamma_dot=1.0, dt=0.1, step=step)
    sim.measure()  # builds the list
    ref = neighbours.brute_force_pairs(sim.pos, sim.system.pdata[:, 1].copy(), sim.skin,
                                       sim.system.L, sim.offset)
    assert listed_pairs(sim) == {tuple(p) for p in ref}
    # rows sorted (canonical summation order) and the reverse index consistent
    nbr_start, nbr_j, rev_start, rev_k = sim._lists
    for i in range(sim.system.N):
        row = nbr_j[nbr_start[i]:nbr_start[i + 1]]
        assert np.all(np.diff(row) > 0) and np.all(row > i)
        assert np.all(nbr_j[rev_k[rev_start[i]:rev_start[i + 1]]] == i)


def test_contacts_survive_a_sheared_run_without_rebuild_misses(warm):
    # after many steps with lazy rebuilds, every contact of the all-images brute force is found
    sim = make_sim("cross0.5", N=60, phi=0.65, gamma_dot=0.05, dt=0.02)
    for _ in range(6):
        sim.run(400)
        con = sim.contacts()
        ref = all_contacts(sim.system, sim.pos, sim.box_strain)
        got = sorted(zip(con.i.tolist(), con.j.tolist(), np.round(con.r, 9).tolist()))
        want = sorted((c["i"], c["j"], round(c["r"], 9)) for c in ref)
        assert got == want
    assert sim.strain > 0.5 and 1 < sim.rebuilds < 2400


def test_rebuild_criterion_is_conservative():
    # a pair at distance R_i + R_j + skin (just listed out) cannot close in less than the bound
    R, skin = 2.5, 0.4
    assert not neighbours.needs_rebuild(0.09 ** 2, 0.0, 0.0, R, skin)   # 2*0.09 + 0 < 0.4
    assert neighbours.needs_rebuild(0.21 ** 2, 0.0, 0.0, R, skin)       # 2*0.21 > 0.4
    # affine part: strain 0.08 across contact reach 2R = 5 closes 0.4
    assert neighbours.needs_rebuild(0.0, 0.0, 0.08, R, skin)
    assert not neighbours.needs_rebuild(0.0, 0.0, 0.079, R, skin)
