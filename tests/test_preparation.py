"""initial states at dense phi: exact box, uncrossed spines (brute force), determinism."""

import numba
import numpy as np
import pytest
import reference as ref
from conftest import BIDISPERSE, MONO, SHAPES

from sheargear.model import initial, preparation
from sheargear.kernels.placement import CROSS_TOL
from sheargear.model.initial import PlacementError
from sheargear.model.simulation import Simulation, Unstable
from sheargear.model.system import System

# the paper's scenes: bidisperse rods (and disks), monodisperse crosses and staples
SCENES = {"disk": BIDISPERSE, "rod": BIDISPERSE, "cross0.25": MONO, "cross0.5": MONO,
          "cross1": MONO, "staple": MONO}
N, PHI, SEED = 64, 0.9, 1


def scene(shape, phi=PHI, n=N):
    return System(SHAPES[shape](), SCENES[shape], N=n, phi=phi)


def compressed(system, seed, phi0=preparation.PHI0):
    """compress's result from prepare_state's start: a non-overlapping placement at phi0."""
    start = System(system.shape, system.mixture, N=system.N, phi=phi0)
    pos = initial.random_state(start, seed, clearance=1.0)
    return preparation.compress(system, pos, start.L)


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    """64 particles on one thread: the kernels give the same bits on any thread count, and a
    tiny system spends most of a multi-threaded step waking threads (10x slower on a busy
    2-core machine)."""
    n = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(n)


@pytest.fixture(scope="module")
def states(warm):
    """Every scene compressed from PHI0 to PHI, N = 64: {shape: (system, pos, stats)}."""
    out = {}
    for shape in SCENES:
        system = scene(shape)
        pos, stats = compressed(system, SEED)
        out[shape] = system, pos, stats
    return out


def crossed_pairs(system, pos):
    """Arm pairs of different particles whose spines cross (or come within CROSS_TOL), by the
    O(N^2) reference over all Lees-Edwards images at box strain 0."""
    return ref.spine_distances(system, pos, 0.0, cut=CROSS_TOL)


@pytest.mark.parametrize("shape", SCENES)
def test_the_state_has_exactly_the_requested_phi(states, shape):
    system, pos, stats = states[shape]
    # the box reached is the one a fresh System builds for this N and phi, bit for bit
    assert stats["L"] == System(SHAPES[shape](), SCENES[shape], N=N, phi=PHI).L
    assert pos.shape == (N, 3) and np.isfinite(pos).all()
    assert (pos[:, :2] >= 0.0).all() and (pos[:, :2] < system.L).all()
    # prepare_state with phi0 is this compression
    np.testing.assert_array_equal(preparation.prepare_state(system, SEED, phi0=preparation.PHI0),
                                  pos)


@pytest.mark.parametrize("shape", SCENES)
def test_no_spines_cross(states, shape):
    system, pos, _ = states[shape]
    assert crossed_pairs(system, pos) == []
    # the compression's own check (Simulation.contacts) sees the same smallest spine distance
    # as the brute force: it is a sound crossing detector, not a looser one
    close = ref.spine_distances(system, pos, 0.0, cut=float(system.D.min()))
    r_ref = min(r for *_, r in close)
    r_sim, n_crossed = preparation.spine_gap(Simulation(system, gamma_dot=0.0, pos=pos))
    assert n_crossed == 0
    assert r_sim == pytest.approx(r_ref, abs=1e-12)


def test_the_crossing_check_counts_what_the_brute_force_counts(states):
    # a state that has crossings: 40 steps at full width from the phi = 0.9 staples (their
    # soft force cannot hold dense staples apart, see the preparation module docstring)
    system, pos, _ = states["staple"]
    sim = Simulation(system, gamma_dot=0.0, dt=0.02, pos=pos)
    sim.run(40)
    n_ref = len(crossed_pairs(system, sim.pos))
    assert n_ref > 0
    r_min, n_crossed = preparation.spine_gap(sim)
    assert n_crossed == n_ref and r_min < CROSS_TOL


def test_the_affine_step_moves_spine_distances_by_at_most_its_relative_step(states):
    # Scaling positions by s = 1 - d translates particle j rigidly relative to i by -d r_ij,
    # which changes a spine distance by at most d |r_ij| (triangle inequality): the bound the
    # compression step 0.5 r_min / (reach + r_min) relies on. Brute force on every close pair.
    system, pos, _ = states["cross1"]
    area = float(system.areas.sum())
    lower = System(system.shape, system.mixture, N=N, phi=0.8)
    smaller = System(system.shape, system.mixture, N=N, phi=area / (0.99 * lower.L)**2)
    d = 1.0 - smaller.L / lower.L  # 0.01 to round-off
    start = preparation.rescale(pos, system.L, lower.L)
    after = preparation.rescale(start, lower.L, smaller.L)
    before = {k[:4]: k[4] for k in ref.spine_distances(lower, start, 0.0, cut=3.0)}
    shifts = ref.images(lower.L, 0.0, lower.L)
    moved = 0
    for i, j, a, b, r in ref.spine_distances(smaller, after, 0.0, cut=2.0):
        r0 = before[(i, j, a, b)]
        rij = min(np.linalg.norm(start[j, :2] + s - start[i, :2]) for s in shifts)
        assert abs(r - r0) <= d * rij * (1 + 1e-9) + 1e-12
        moved += r < r0
    assert moved > 0


def test_rescale_stays_in_the_box():
    # x = L_old - ulp times L_new / L_old rounds up to L_new for about 1 box in 500; the
    # periodic image of that point is x = 0 (an ulp away)
    L_old, L_new = 15.927835241912044, 15.609278537073804
    x = np.nextafter(L_old, 0.0)
    assert x * (L_new / L_old) >= L_new
    pos = np.array([[x, 1.0, 0.3], [0.5 * L_old, x, -2.0], [0.0, 0.0, 3.0]])
    out = preparation.rescale(pos, L_old, L_new)
    assert (out[:, :2] >= 0.0).all() and (out[:, :2] < L_new).all()
    np.testing.assert_array_equal(out[:, 2], pos[:, 2])
    np.testing.assert_allclose(out[:, :2], np.where(pos[:, :2] == x, 0.0,
                                                    pos[:, :2] * (L_new / L_old)), atol=1e-14)


def test_random_placement_when_it_succeeds():
    # the paper's rule first: where random sequential addition places every particle, the
    # state is random_state's, bit for bit (and so Simulation(system, seed=...)'s)
    system = scene("rod", phi=0.9)
    np.testing.assert_array_equal(preparation.prepare_state(system, 3),
                                  initial.random_state(system, 3))


def test_staples_beyond_random_placement(warm):
    # random placement stalls for staples at phi = 0.9 (about 56 of 64 placed); prepare_state
    # then compresses from PHI0 and reaches phi exactly with no crossed spines
    system = scene("staple")
    with pytest.raises(PlacementError):
        initial.random_state(system, SEED)
    pos = preparation.prepare_state(system, SEED)
    np.testing.assert_array_equal(pos, compressed(system, SEED)[0])
    assert crossed_pairs(system, pos) == []


def test_same_seed_same_state_other_seed_other_state(states):
    system, pos, _ = states["cross0.5"]
    again = compressed(system, SEED)[0]
    assert again.tobytes() == pos.tobytes()
    assert not np.array_equal(compressed(system, SEED + 1)[0], pos)


def on_threads(n, f, *args):
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(n)
        return f(*args)
    finally:
        numba.set_num_threads(old)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two threads")
def test_a_thinned_relaxation_does_not_depend_on_the_thread_count(states):
    # the dynamics gives the same bits on any thread count, and the rest of the compression
    # is serial: 200 more steps of the dense staples' last relaxation (at its thinned width)
    # on one and on two threads
    system, pos, stats = states["staple"]
    assert stats["width"] < 1.0
    one = on_threads(1, preparation._relax, system, pos, stats["width"], 200)
    two = on_threads(2, preparation._relax, system, pos, stats["width"], 200)
    assert one is not None and two is not None
    assert one[0].tobytes() == two[0].tobytes() and one[1] == two[1]
    assert not np.array_equal(one[0], pos)


@pytest.mark.slow
@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two threads")
def test_the_state_does_not_depend_on_the_thread_count():
    # the whole compression of 32 staples to phi = 0.8, thinned relaxations included
    system = scene("staple", phi=0.8, n=32)
    one, stats = on_threads(1, compressed, system, SEED)
    assert stats["width"] < 1.0
    assert on_threads(2, compressed, system, SEED)[0].tobytes() == one.tobytes()


@pytest.mark.parametrize("shape", SCENES)
def test_runs_from_the_state_are_stable(states, shape):
    system, pos, _ = states[shape]
    # at gamma_dot = 0 Eqs. (13)-(14) are a gradient flow, dU/dt = -sum F.M F <= 0: the energy
    # goes down from the prepared state. Up to chatter: where parallel arms switch the point
    # their contact acts at (geometry.BRANCH_PARALLEL) the torque jumps and the explicit step
    # oscillates by O(dt) in U (measured at most 7e-6 U for crosses beta = 1 at dt = 0.02)
    relax = Simulation(system, gamma_dot=0.0, dt=0.02, pos=pos)
    energy = [relax.energy()]
    for _ in range(10):
        relax.run(40, check_every=1)
        energy.append(relax.energy())
    energy = np.array(energy)
    assert np.isfinite(energy).all() and energy[-1] < energy[0]
    assert (energy <= np.minimum.accumulate(energy) + 1e-4 * energy[0]).all()
    # a sheared run: no runaway step (Unstable is raised on a non-finite value or a step
    # of more than half a width), finite state and stress
    sheared = Simulation(system, gamma_dot=1e-3, dt=0.02, pos=pos)
    try:
        sheared.run(500, check_every=1)
    except Unstable as e:
        pytest.fail(str(e))
    m = sheared.measure()
    assert np.isfinite(sheared.pos).all() and np.isfinite(m["stress"]).all()


def test_a_compression_that_cannot_proceed_says_where_it_stopped(monkeypatch, warm):
    # no smaller step or width to retry with: the first crossing ends the compression, with
    # an error the run driver already turns into a message about phi (a PlacementError)
    monkeypatch.setattr(preparation, "STEP_MIN", 1.0)
    monkeypatch.setattr(preparation, "WIDTH_MIN", 1.0)
    system = scene("staple")
    with pytest.raises(preparation.CompressionError) as info:
        compressed(system, SEED)
    e = info.value
    assert isinstance(e, PlacementError)
    assert e.phi0 == pytest.approx(preparation.PHI0, rel=1e-12) and e.phi == PHI
    assert preparation.PHI0 < e.reached < PHI
    assert f"stopped at phi = {e.reached:.4g}" in e.reason and "phi = 0.9:" in str(e)


def test_thinned_arms_keep_spines_box_and_mobilities():
    system = scene("staple")
    for w in (0.5, 0.25, 1.0 / 64.0):
        thin = preparation._thinned(system, w)
        assert thin.L == system.L
        np.testing.assert_array_equal(thin.body, system.body)
        np.testing.assert_array_equal(thin.pdata[:, 2:], system.pdata[:, 2:])  # mobilities...
        np.testing.assert_array_equal(thin.D, w * system.D)                      # ...width
        # bounding radius: spine extent plus half the new width
        np.testing.assert_allclose(thin.pdata[:, 1], system.pdata[:, 1] - (1 - w) * system.D / 2,
                                   rtol=1e-14)


@pytest.mark.slow
@pytest.mark.parametrize("shape, phi", [("cross1", 1.3), ("cross0.5", 1.8),
                                        ("cross0.25", 2.1), ("staple", 0.95)])
def test_beyond_random_placement_for_every_non_convex_shape(shape, phi, warm):
    # the lowest phi (steps of 0.1) where random placement of 64 particles stalls for seed 1;
    # rods and disks do not stall below phi = 4, where 64 particles no longer fit the box
    system = scene(shape, phi=phi)
    with pytest.raises(PlacementError):
        initial.random_state(system, SEED)
    pos, stats = compressed(system, SEED)
    assert stats["L"] == system.L
    np.testing.assert_array_equal(preparation.prepare_state(system, SEED), pos)
    assert crossed_pairs(system, pos) == []


@pytest.mark.slow
@pytest.mark.parametrize("shape, n, phi", [("cross0.25", 512, 0.85), ("cross0.5", 512, 0.85),
                                           ("cross1", 512, 0.85), ("rod", 1024, 0.92),
                                           ("staple", 1024, 0.85)])
def test_large_systems(shape, n, phi, warm):
    system = scene(shape, phi=phi, n=n)
    pos, stats = compressed(system, SEED)
    assert stats["L"] == System(SHAPES[shape](), SCENES[shape], N=n, phi=phi).L
    assert (pos[:, :2] >= 0.0).all() and (pos[:, :2] < system.L).all()
    assert crossed_pairs(system, pos) == []
