"""random initial states: spatial numbering within each species, and its physics invariance."""

import numpy as np
import pytest
from conftest import BIDISPERSE, SHAPES

from sheargear.model import initial
from sheargear.model.simulation import Simulation
from sheargear.model.system import System


def test_spatial_order_is_a_permutation_within_each_species():
    rng = np.random.default_rng(1)
    pos = rng.random((50, 3)) * 10
    D = np.repeat([1.0, 1.4, 1.0], [20, 25, 5])  # runs of equal D, one species twice
    order = initial.spatial_order(pos, D, band=2.0)
    assert sorted(order) == list(range(50))
    np.testing.assert_array_equal(D[order], D)  # a particle keeps a slot of its own width
    for a, b in ((0, 20), (20, 45), (45, 50)):
        key = np.c_[np.floor(pos[order[a:b], 1] / 2.0), pos[order[a:b], 0]]
        assert all(tuple(key[k]) <= tuple(key[k + 1]) for k in range(len(key) - 1))


@pytest.mark.parametrize("shape", ["cross0.5", "disk"])
def test_placed_state_is_numbered_in_bands(shape):
    system = System(SHAPES[shape](), BIDISPERSE, N=80, phi=0.5)
    pos = initial.random_state(system, seed=5)
    order = initial.spatial_order(pos, system.D, 2.0 * system.R_max)
    np.testing.assert_array_equal(order, np.arange(80))  # already in order


def test_numbering_does_not_change_the_physics(warm):
    # Forces are equivariant under relabelling particles of one species: the same state
    # numbered at random gives the same forces (to round-off: sums run in another order),
    # energy and stress.
    system = System(SHAPES["cross0.5"](), BIDISPERSE, N=60, phi=0.8)
    sim = Simulation(system, gamma_dot=1e-3, seed=2)
    perm = np.r_[np.random.default_rng(3).permutation(30), 30 + np.random.default_rng(4)
                 .permutation(30)]
    other = Simulation(system, gamma_dot=1e-3, pos=sim.pos[perm])
    a, b = sim.measure(), other.measure()
    assert a["n_contacts"] > 0 and a["n_contacts"] == b["n_contacts"]
    np.testing.assert_allclose(b["forces"], a["forces"][perm], rtol=1e-12, atol=1e-13)
    assert b["energy"] == pytest.approx(a["energy"], rel=1e-12)
    np.testing.assert_allclose(b["stress"], a["stress"], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("shape", ["staple", "disk"])
def test_clearance_one_places_without_any_overlap(shape):
    # Brute force over all pairs, arm pairs and Lees-Edwards images: with clearance 1 no two
    # spines come closer than D_ij (no overlap at all), also across the sheared boundary; the
    # default clearance 0 at the same phi does leave overlaps, so the check can fail.
    import reference as ref
    system = System(SHAPES[shape](), BIDISPERSE, N=48, phi=0.3)
    for clearance, overlapping in ((1.0, False), (0.0, True)):
        pos = initial.random_state(system, seed=2, box_strain=0.25, clearance=clearance)
        close = ref.spine_distances(system, pos, 0.25, cut=1.4)
        found = any(r < 0.5 * (system.D[i] + system.D[j]) for i, j, a, b, r in close)
        assert found == overlapping
