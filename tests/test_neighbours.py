"""the neighbour lists hold exactly what an O(N^2) all-images search finds."""

import numpy as np
import pytest
from conftest import BIDISPERSE, MONO, make_sim
from reference import all_contacts, arm_pairs_within

from sheargear.kernels import neighbours

from sheargear.model import shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import System
from sheargear.kernels import layout


def listed_arm_pairs(sim):
    nbr_start, nbr_j, _, _, arm_start, arm_ab = sim._lists[:6]
    out = set()
    for i in range(sim.system.N):
        for k in range(nbr_start[i], nbr_start[i + 1]):
            for c in arm_ab[arm_start[k]:arm_start[k + 1]]:
                out.add((i, int(nbr_j[k]), int(c) >> layout.ARM_BITS,
                         int(c) & (layout.MAX_ARMS - 1)))
    return out


@pytest.mark.parametrize("shape,mixture,phi,N", [
    ("disk", BIDISPERSE, 0.8, 300), ("rod", BIDISPERSE, 0.8, 200), ("cross0.25", MONO, 0.7, 150),
    ("cross1", MONO, 0.6, 150), ("staple", MONO, 0.5, 120), ("cross0.5", MONO, 0.6, 30),
    ("custom", MONO, 0.5, 60), ("star9", MONO, 0.5, 60),
])
@pytest.mark.parametrize("step", [0, 3, 17, 49, 51])  # strains 0, 0.3, 1.7, 4.9, 5.1 (flips)
def test_list_equals_brute_force(warm, shape, mixture, phi, N, step):
    sim = make_sim(shape, N=N, phi=phi, mixture=mixture, gamma_dot=1.0, dt=0.1, step=step)
    sim.measure()  # builds the lists
    want = arm_pairs_within(sim.system, sim.pos, sim.box_strain, sim.skin)
    got = listed_arm_pairs(sim)
    assert got == want and len(got) > N // 2
    nbr_start, nbr_j, rev_start, rev_k, arm_start, arm_ab, blk_k, blk_i, arm_k, pair_i = \
        sim._lists
    for i in range(sim.system.N):
        # rows sorted by j, arm pairs of a pair by (a, b) (canonical summation order), no
        # listed pair without an arm pair, and the reverse index consistent
        row = nbr_j[nbr_start[i]:nbr_start[i + 1]]
        assert np.all(np.diff(row) > 0) and np.all(row > i)
        for k in range(nbr_start[i], nbr_start[i + 1]):
            codes = arm_ab[arm_start[k]:arm_start[k + 1]]
            assert len(codes) > 0 and np.all(np.diff(codes) > 0)
        assert np.all(nbr_j[rev_k[rev_start[i]:rev_start[i + 1]]] == i)
    # work items: every slot in exactly one, by where its first arm pair falls
    n = nbr_start[-1]
    n_blk = neighbours.n_blocks(arm_start[n])
    assert blk_k[0] == 0 and blk_k[n_blk] == n and np.all(np.diff(blk_k[:n_blk + 1]) >= 0)
    item = arm_start[:n] // layout.ARM_BLOCK
    for b in range(n_blk):
        k0, k1 = blk_k[b], blk_k[b + 1]
        assert np.all(item[k0:k1] == b)
        assert nbr_start[blk_i[b]] <= k0 and (k0 == n or k0 < nbr_start[blk_i[b] + 1])
    # the slot of each arm pair and the row of each slot (KIND_LARGE's flat loop)
    assert np.array_equal(pair_i[:n], np.repeat(np.arange(sim.system.N), np.diff(nbr_start)))
    assert np.array_equal(arm_k[:arm_start[n]], np.repeat(np.arange(n), np.diff(arm_start[:n + 1])))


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


def test_rotation_counts_in_the_rebuild_criterion(warm):
    # A couple spins rod A in place: B presses its right end down, C its left end up, so A's
    # centre hardly moves while its tips sweep. Rod D lies 0.5 D beyond contact below A's right
    # half, outside the skin (0.4 D), so the first list does not hold the pair (A, D); A's tip
    # reaches D within the run. A criterion that counted only translation keeps the old list
    # and misses that contact (it did, from the first step where D touched, with the rotation
    # term removed).
    # At every step the forces of the aged lists must equal those of lists built fresh.
    system = System(shapes.rod(4.0), MONO, N=4, phi=0.05)
    h = system.body[0, 0, 4]
    c = 0.5 * system.L
    pos = np.array([[c, c, 0.0],
                    [c + h - 0.3, c + 0.4 + h, 0.5 * np.pi],
                    [c - h + 0.3, c - 0.4 - h, 0.5 * np.pi],
                    [c + 2 * h - 0.5, c - 1.5, 0.0]])
    sim = Simulation(system, gamma_dot=0.0, pos=pos)
    touched = 0
    for _ in range(300):
        sim.run(1)
        fresh = Simulation(system, gamma_dot=0.0, pos=sim.pos, step=sim.step_count)
        lazy, ref = sim.measure()["forces"], fresh.measure()["forces"]
        np.testing.assert_array_equal(lazy, ref)
        touched += np.any(ref[3] != 0.0)
    assert touched > 50


def test_rebuild_criterion_is_conservative():
    # a pair at distance R_i + R_j + skin (just listed out) cannot close in less than the bound
    R, skin = 2.5, 0.4
    assert not neighbours.needs_rebuild(0.09 ** 2, 0.0, 0.0, R, skin)   # 2*0.09 + 0 < 0.4
    assert neighbours.needs_rebuild(0.21 ** 2, 0.0, 0.0, R, skin)       # 2*0.21 > 0.4
    # affine part: strain 0.08 across contact reach 2R = 5 closes 0.4
    assert neighbours.needs_rebuild(0.0, 0.0, 0.08, R, skin)
    assert not neighbours.needs_rebuild(0.0, 0.0, 0.079, R, skin)


@pytest.mark.parametrize("pairs,arm_pairs", [(16, 100000), (100000, 16), (16, 16)])
def test_lists_that_overflow_grow_and_give_the_same_run(warm, pairs, arm_pairs):
    # A build that does not fit writes nothing and reports the counts it needs; the engine
    # grows the buffers and retries. Starting from buffers far too small for either list
    # (staples: up to 9 arm pairs per pair), the run must match one that never overflowed.
    ref = make_sim("staple", N=60, phi=0.6, gamma_dot=1e-2, seed=4)
    sim = make_sim("staple", N=60, phi=0.6, gamma_dot=1e-2, seed=4)
    sim._allocate(pairs, arm_pairs)
    ref.run(200)
    sim.run(200)
    np.testing.assert_array_equal(sim.pos, ref.pos)
    # both lists hold more than 16 entries, so a 16-entry buffer must have grown to hold them
    n = sim._lists[0][-1]
    assert n > 16 and sim._lists[4][n] > 16
    assert len(sim._lists[1]) >= n and len(sim._lists[5]) >= sim._lists[4][n]
