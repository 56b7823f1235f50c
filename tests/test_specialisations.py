"""the specialised pair kernel (disks) agrees with the general kernel."""

import numpy as np
import pytest
from conftest import BIDISPERSE, MONO, make_sim
from numba import njit

from sheargear.kernels import arms, contacts, layout, pair, unbranched
from sheargear.kernels.layout import KIND_LARGE


@pytest.mark.parametrize("shape,kind", [
    ("disk", layout.KIND_DISK), ("rod", layout.KIND_GENERAL),
    ("cross0.5", layout.KIND_GENERAL), ("staple", layout.KIND_GENERAL),
    ("custom", layout.KIND_GENERAL),
])
def test_kind_is_chosen_from_the_arm_tables(shape, kind):
    sim = make_sim(shape, N=8, phi=0.1)
    assert sim._kind == kind


def test_pair_kernel_choice_overrides_n():
    from sheargear.model.simulation import Simulation
    system = make_sim("disk", N=40, phi=0.5).system
    assert Simulation(system, gamma_dot=0.0, pair_kernel="unbranched")._kind == \
        layout.KIND_LARGE
    assert Simulation(system, gamma_dot=0.0, pair_kernel="branched")._kind == layout.KIND_DISK
    assert Simulation(system, gamma_dot=0.0)._kind == layout.KIND_DISK
    big = np.repeat(system.body[:1], layout.LARGE_N, axis=0)
    assert contacts.pair_kind(big, np.ones(layout.LARGE_N, np.int64), "branched") == \
        layout.KIND_DISK
    with pytest.raises(ValueError, match="pair_kernel = 'fast'"):
        Simulation(system, gamma_dot=0.0, pair_kernel="fast")


def test_large_systems_take_the_unbranched_kernel():
    body, n_arms = make_sim("cross0.5", N=8, phi=0.1).system.body, np.full(8, 2)
    big = np.repeat(body[:1], layout.LARGE_N, axis=0)
    assert contacts.pair_kind(big, np.full(layout.LARGE_N, 2)) == layout.KIND_LARGE
    assert contacts.pair_kind(big[:-1], np.full(layout.LARGE_N - 1, 2)) == \
        layout.KIND_GENERAL
    assert contacts.pair_kind(body, n_arms) == layout.KIND_GENERAL


def slots_of(sim, kinds):
    """The pair slots of sim's current lists by each pair kernel in kinds."""
    s = sim.system
    n = sim._lists[0][-1]
    out = []
    for kind in kinds:
        pslot = np.full_like(sim._slots[0], np.nan)
        contacts.pair_forces(sim.pos, sim.world, s.pdata, sim._lists, s.L, sim.offset,
                             pslot, kind)
        out.append(pslot[:n])
    return out


@pytest.mark.parametrize("shape,mixture,phi", [
    ("cross0.5", MONO, 0.85), ("cross1", MONO, 0.8), ("staple", MONO, 0.7),
    ("rod", BIDISPERSE, 0.9), ("custom", MONO, 0.6), ("disk", BIDISPERSE, 0.85),
])
def test_large_system_kernel_matches_general(warm, shape, mixture, phi):
    # The unbranched kernel (KIND_LARGE) computes the same closest points and forces with
    # other arithmetic (an extra projection, one division for both force components, arm
    # pairs summed per pair afterwards): slots agree with the general kernel to round-off.
    # Dense states mix every regime: touching or not, clamped ends, parallel rods and
    # point-like disks (redone with branches after the SIMD pass), staple pairs with more
    # than PAIR_SUM_FIXED arm pairs.
    sim = make_sim(shape, N=120, phi=phi, mixture=mixture, gamma_dot=1e-2, seed=4, step=2)
    sim.run(200)
    sim.measure()  # lists at this state
    n = sim._lists[0][-1]
    general, large = slots_of(sim, (layout.KIND_GENERAL, layout.KIND_LARGE))
    scale = np.abs(general).max()
    assert np.count_nonzero(general[:, 0]) > n // 4 and scale > 0
    np.testing.assert_allclose(large, general, rtol=0, atol=1e-12 * scale)
    if shape == "staple":
        assert np.diff(sim._lists[4][:n + 1]).max() > unbranched.PAIR_SUM_FIXED


def test_large_system_kernel_on_crossing_spines(warm):
    # crossing spines (r = 0 < R_MIN) leave the SIMD pass for the explicit branch, whose force
    # acts along the centres' separation: the same as the general kernel's
    sim = make_sim("cross0.5", N=32, phi=0.6, gamma_dot=0.0, seed=2)
    pos = sim.pos.copy()
    for k in range(4):  # four pairs of crosses, 45 degrees apart, almost on the same centre
        pos[2 * k + 1] = pos[2 * k] + [0.3, -0.2, np.pi / 4]
    pos[:, :2] %= sim.system.L
    sim = make_sim("cross0.5", N=32, phi=0.6, gamma_dot=0.0, pos=pos)
    sim.measure()
    assert np.count_nonzero(sim.contacts().r <= pair.R_MIN) >= 4
    general, large = slots_of(sim, (layout.KIND_GENERAL, layout.KIND_LARGE))
    np.testing.assert_allclose(large, general, rtol=0, atol=1e-12 * np.abs(general).max())


@njit
def _compiled_pair_forces(pos, world, pdata, lists, L, offset, pslot, large, kind):
    # pair_forces from compiled code: KIND_LARGE as a constant (a global name, as in
    # dynamics.advance_large), or kind known at run time
    if large:
        contacts.pair_forces(pos, world, pdata, lists, L, offset, pslot, KIND_LARGE)
    else:
        contacts.pair_forces(pos, world, pdata, lists, L, offset, pslot, kind)


def test_compiled_callers_choose_the_kernel_when_compiled(warm):
    # In compiled code the large-system kernel is compiled in only where KIND_LARGE is a
    # constant (dynamics.advance_large); a kind known only at run time takes the branched
    # kernels, and KIND_LARGE at run time is refused rather than silently run by them.
    sim = make_sim("cross0.5", N=120, phi=0.85, gamma_dot=1e-2, seed=4, step=2)
    sim.run(100)
    sim.measure()
    s, n = sim.system, sim._lists[0][-1]
    general, large = slots_of(sim, (layout.KIND_GENERAL, layout.KIND_LARGE))
    assert not np.array_equal(general, large)  # other arithmetic: round-off tells them apart
    args = (sim.pos, sim.world, s.pdata, sim._lists, s.L, sim.offset)
    for as_constant, kind, expected in ((True, 0, large), (False, layout.KIND_GENERAL, general)):
        pslot = np.full_like(sim._slots[0], np.nan)
        _compiled_pair_forces(*args, pslot, as_constant, kind)
        np.testing.assert_array_equal(pslot[:n], expected)
    with pytest.raises(ValueError, match="KIND_LARGE"):
        _compiled_pair_forces(*args, np.zeros_like(sim._slots[0]), False, layout.KIND_LARGE)


def test_pair_sum_ignores_the_padding():
    # pair sums read PAIR_SUM_FIXED columns whatever the pair's count: the columns past it,
    # even non-finite, must not reach the sums
    terms = np.full((unbranched.N_TERMS, 8), np.nan)
    terms[:4, 2:4] = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]]
    pslot = np.zeros((1, layout.N_SLOT))
    unbranched.pair_sum(2, 4, terms, pslot, 0)
    np.testing.assert_array_equal(pslot[0], [3.0, 7.0, 11.0, -15.0])
    terms[:4, 2:8] = 1.0
    unbranched.pair_sum(2, 8, terms, pslot, 0)  # more than PAIR_SUM_FIXED: the plain loop
    np.testing.assert_array_equal(pslot[0], [6.0, 6.0, 6.0, -6.0])


def test_large_system_kernel_run_matches_general(warm):
    # a sheared run with lazy rebuilds: the two kernels stay together to round-off
    out = []
    for kind in (layout.KIND_GENERAL, layout.KIND_LARGE):
        sim = make_sim("cross0.5", N=150, phi=0.75, gamma_dot=1e-2, seed=9)
        sim._kind = kind
        sim.run(400)
        out.append((sim.pos.copy(), sim.measure()))
    assert out[0][1]["n_contacts"] > 100
    np.testing.assert_allclose(out[1][0], out[0][0], rtol=0, atol=1e-9)
    assert out[1][1]["pressure"] == pytest.approx(out[0][1]["pressure"], rel=1e-8)


def run_both(shape, mixture, phi, N=120, steps=400, integrator="heun"):
    out = []
    for general in (False, True):
        sim = make_sim(shape, N=N, phi=phi, mixture=mixture, gamma_dot=1e-2, seed=7,
                       integrator=integrator)
        if general:
            sim._kind = layout.KIND_GENERAL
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
    # kernel's forces are the general kernel's to round-off (one division per contact, not
    # three; no torques, which are zero analytically), so the match is to round-off.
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
        nbr_start = sim._lists[0]
        slots = []
        for kind in (sim._kind, layout.KIND_GENERAL):
            pslot = np.zeros_like(sim._slots[0])
            contacts.pair_forces(sim.pos, sim.world, s.pdata, sim._lists, s.L, sim.offset,
                                 pslot, kind)
            slots.append(pslot[:nbr_start[-1]])
        assert np.count_nonzero(slots[1][:, 0]) > 0
        np.testing.assert_allclose(slots[0], slots[1], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("shape,phi", [("cross0.5", 0.8), ("staple", 0.7), ("rod", 0.85)])
def test_force_kernel_matches_the_kernel_with_extras(warm, shape, phi):
    # The step loop's pair_forces and measure's pair_extras share pair_interaction; the
    # extras only add their own accumulators, so the force slots are the same bits.
    sim = make_sim(shape, N=120, phi=phi, gamma_dot=1e-2, seed=3, step=5)
    sim.measure()
    s = sim.system
    nbr_start = sim._lists[0]
    plain = np.zeros_like(sim._slots[0])
    with_extras = np.zeros_like(sim._slots[0])
    contacts.pair_forces(sim.pos, sim.world, s.pdata, sim._lists, s.L, sim.offset, plain,
                         sim._kind)
    contacts.pair_extras(sim.pos, sim.world, s.pdata, sim._lists, s.L, sim.offset,
                         with_extras, np.zeros_like(sim._slots[1]))
    assert np.count_nonzero(plain[:nbr_start[-1], 0]) > 0
    np.testing.assert_array_equal(plain, with_extras)


def test_turned_orientation_matches_libm():
    # cos, sin of theta + delta by the addition formula and series, against libm: a few ulp
    # over the whole range where it is used, and the libm path beyond it.
    from numba import njit

    @njit
    def both(body, theta, delta):
        trig = np.empty(4)
        world = np.empty((body.shape[0], 4))
        trig[0] = np.cos(theta)
        trig[1] = np.sin(theta)
        arms.orient_turned(body, body.shape[0], theta, delta, trig, 2, world)
        return trig, world

    rng = np.random.default_rng(4)
    body = np.array([[0.3, -0.2, 1.5, 0.5, np.hypot(1.5, 0.5)]])
    lim = arms.TURN_SERIES
    deltas = np.concatenate([rng.uniform(-lim, lim, 300), [0.0, 1e-300, -lim * (1 - 1e-16),
                                                           0.9 * lim, 2 * lim, -3.0, 40.0]])
    for delta in deltas:
        theta = rng.uniform(-np.pi, np.pi)
        trig, world = both(body, theta, delta)
        c, s = np.cos(theta + delta), np.sin(theta + delta)
        # 1e-15: the reference rounds theta + delta itself (2e-16 at |theta| ~ pi); a missing
        # delta^9 term would be 2e-14 at the edge
        assert abs(trig[2] - c) <= 1e-15 and abs(trig[3] - s) <= 1e-15
        mx, my, hx, hy = body[0, :4]
        np.testing.assert_allclose(world[0], [c * mx - s * my, s * mx + c * my,
                                              c * hx - s * hy, s * hx + c * hy], atol=2e-15)
    _, world = both(body, 0.1, np.nan)
    assert np.all(np.isnan(world))


def test_config_pair_kernel_reaches_the_simulation(tmp_path, monkeypatch, warm):
    from sheargear.config import load_config
    from sheargear.runs import driver
    kinds = []

    class Recording(driver.Simulation):
        def __init__(self, *args, **kw):
            super().__init__(*args, **kw)
            kinds.append(self._kind)

    monkeypatch.setattr(driver, "Simulation", Recording)
    base = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16, "phi": 0.5,
            "gamma_dot": 0.01, "dt": 0.02, "strain": 0.02, "integrator": "heun"}
    for name, choice in (("a.h5", None), ("u.h5", "unbranched")):
        cfg = dict(base, output=str(tmp_path / name))
        if choice:
            cfg["pair_kernel"] = choice
        driver.run(load_config(cfg), quiet=True)
    assert kinds == [layout.KIND_GENERAL, layout.KIND_LARGE]
