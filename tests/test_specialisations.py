"""the specialised pair kernel (disks) agrees with the general kernel."""

import numpy as np
import pytest
from conftest import BIDISPERSE, MONO, make_sim

from sheargear import contacts


@pytest.mark.parametrize("shape,kind", [
    ("disk", contacts.KIND_DISK), ("rod", contacts.KIND_GENERAL),
    ("cross0.5", contacts.KIND_GENERAL), ("staple", contacts.KIND_GENERAL),
])
def test_kind_is_chosen_from_the_arm_tables(shape, kind):
    sim = make_sim(shape, N=8, phi=0.1)
    assert sim._kind == kind


def run_both(shape, mixture, phi, N=120, steps=400, integrator="heun"):
    out = []
    for general in (False, True):
        sim = make_sim(shape, N=N, phi=phi, mixture=mixture, gamma_dot=1e-2, seed=7,
                       integrator=integrator)
        if general:
            sim._kind = contacts.KIND_GENERAL
        sim.run(steps)
        out.append((sim.pos.copy(), sim.measure(), sim.rebuilds))
    return out


@pytest.mark.parametrize("shape,mixture,phi", [
    ("disk", BIDISPERSE, 0.84), ("disk", MONO, 0.9),
])
@pytest.mark.parametrize("integrator", ["heun", "euler"])
def test_specialised_run_matches_general(warm, shape, mixture, phi, integrator):
    # Reference: the general kernel on the same scene. A sheared dense run mixes every branch
    # (contacts forming and breaking, list rebuilds, boundary crossings); the specialised
    # kernel does the same arithmetic on the non-zero terms, so the match is to round-off
    # (in practice bit for bit).
    (p_s, m_s, rb_s), (p_g, m_g, rb_g) = run_both(shape, mixture, phi, integrator=integrator)
    assert m_g["n_contacts"] > 0
    assert rb_s == rb_g
    np.testing.assert_allclose(p_s, p_g, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(m_s["forces"], m_g["forces"], rtol=1e-10, atol=1e-12)
    assert m_s["energy"] == pytest.approx(m_g["energy"], rel=1e-10)


def test_specialised_kernels_directly_match_general_on_one_state(warm):
    # one dense state, every listed pair: the slots themselves agree
    for shape, mixture, phi in [("disk", BIDISPERSE, 0.84), ("disk", MONO, 0.9)]:
        sim = make_sim(shape, N=150, phi=phi, mixture=mixture, gamma_dot=1e-2, seed=2, step=3)
        sim.measure()  # builds the list
        s = sim.system
        nbr_start, nbr_j = sim._lists[0], sim._lists[1]
        slots = []
        for kind in (sim._kind, contacts.KIND_GENERAL):
            pslot = np.zeros_like(sim._slots[0])
            contacts.pair_forces(sim.pos, sim.world, s.body, s.pdata, s.n_arms, nbr_start, nbr_j,
                                 s.L, sim.offset, pslot, sim._slots[1], False, kind)
            slots.append(pslot[:nbr_start[-1]])
        assert np.count_nonzero(slots[1][:, 0]) > 0
        np.testing.assert_allclose(slots[0], slots[1], rtol=1e-12, atol=1e-15)
