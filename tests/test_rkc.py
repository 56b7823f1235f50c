"""the RKC2 scheme: its recurrence (order, stability interval), its spectral-radius estimate,
and the integrator on a sheared packing (accuracy, clock, stability at loose tolerance)."""

import numpy as np
import pytest
from conftest import jacobian_eigenvalues, make_sim
from numpy.polynomial import chebyshev

from sheargear.kernels import layout, rkc, spectral
from sheargear.kernels.contacts import pair_forces
from sheargear.kernels.dynamics import stage_euler
from sheargear.model.limits import rkc_stage_bound, spectral_bound
from sheargear.model.simulation import Simulation

STAGES = (2, 3, 5, 10, 20, layout.RKC_STAGES_MAX)
# dampings: none, the default, and stronger ones (rkc_damping)
DAMPINGS = (0.0, layout.RKC_DAMPING, 1.0, 5.0, 10.0)


def rkc_step(f, t, y0, h, s, eps=layout.RKC_DAMPING):
    """One RKC2 step of y' = f(t, y) with the kernel's coefficients at damping eps, in NumPy
    (the kernel's recurrence: rkc._stages)."""
    coef = np.zeros((s + 1, 5))
    rkc.coefficients(s, coef, eps)
    f0 = f(t, y0)
    prev, prev2 = y0 + h * coef[1, 2] * f0, y0
    for j in range(2, s + 1):
        mu, nu, mus, gam = coef[j, :4]
        out = ((1.0 - mu - nu) * y0 + mu * prev + nu * prev2
               + h * mus * f(t + coef[j - 1, 4] * h, prev) + h * gam * f0)
        prev2, prev = prev, out
    return prev


def amplification(s, z, eps=layout.RKC_DAMPING):
    """Analytic R_s(z) = a_s + b_s T_s(w0 + w1 z), b_s = T_s''(w0) / T_s'(w0)^2,
    a_s = 1 - b_s T_s(w0), w0 = 1 + eps/s^2, w1 = T_s'(w0)/T_s''(w0) (Verwer, Sommeijer and
    Hundsdorfer 2004, Eq. 2.4)."""
    T = chebyshev.Chebyshev.basis(s)
    w0 = 1.0 + eps / s**2
    w1 = T.deriv(1)(w0) / T.deriv(2)(w0)
    b = T.deriv(2)(w0) / T.deriv(1)(w0) ** 2
    return 1.0 - b * T(w0) + b * T(w0 + w1 * z)


def real_axis_bound(s, eps):
    """Where w0 + w1 z = -1, z = -(1 + w0)/w1, with w1 = T_s'(w0)/T_s''(w0) from numpy's
    Chebyshev series (independent of the kernel's arithmetic)."""
    T = chebyshev.Chebyshev.basis(s)
    w0 = 1.0 + eps / s**2
    return (1.0 + w0) * T.deriv(2)(w0) / T.deriv(1)(w0)


@pytest.mark.parametrize("eps", DAMPINGS)
def test_stage_bound_is_where_the_chebyshev_argument_reaches_minus_one(eps):
    for s in STAGES:
        beta = rkc.stage_bound(s, eps)
        assert beta == pytest.approx(real_axis_bound(s, eps), rel=1e-11)
        assert beta == pytest.approx(rkc_stage_bound(s, eps), rel=1e-12)
        assert rkc.stages_for(beta, eps) == s and rkc.stages_for(beta * (1 + 1e-9), eps) \
            == s + 1 or s == layout.RKC_STAGES_MAX
        # the stage times end at c_s = 1 (the step's end)
        coef = np.zeros((s + 1, 5))
        rkc.coefficients(s, coef, eps)
        assert coef[s, 4] == pytest.approx(1.0, abs=1e-12)


def test_stage_bound_at_small_damping():
    """The closed form (2/3)(s^2 - 1)(1 - 2 eps / 15) to 0.3 % at the default damping, and
    (2/3)(s^2 - 1) exactly at eps = 0 (T_s'(1) = s^2, T_s''(1) = s^2 (s^2 - 1)/3); either
    side of RKC_CLOSED_FORM, where chebyshev_w changes its arithmetic, the bounds agree."""
    eps = layout.RKC_DAMPING
    cut = layout.RKC_CLOSED_FORM
    for s in STAGES:
        assert rkc.stage_bound(s, eps) == pytest.approx(
            2.0 / 3.0 * (s * s - 1) * (1.0 - 2.0 * eps / 15.0), rel=3e-3)
        assert rkc.stage_bound(s, 0.0) == pytest.approx(2.0 / 3.0 * (s * s - 1), rel=1e-13)
        assert rkc.stage_bound(s, np.nextafter(cut, 0.0)) == pytest.approx(
            rkc.stage_bound(s, cut), rel=1e-12)
        assert rkc.stage_bound(s, 1e-12) == pytest.approx(2.0 / 3.0 * (s * s - 1), rel=1e-11)


def test_the_stage_search_starts_below_its_answer_at_any_damping():
    """stages_for counts up from sqrt(1.5 h rho + 1): a lower bound on the answer if beta(s)
    <= (2/3)(s^2 - 1) and beta grows with s, at every damping of the allowed range; then the
    search finds the smallest s, as a scan from s = 2 does."""
    for eps in np.concatenate([[0.0], np.geomspace(1e-6, layout.RKC_DAMPING_MAX, 60)]):
        beta = np.array([real_axis_bound(s, eps) for s in range(2, layout.RKC_STAGES_MAX + 1)])
        s = np.arange(2, layout.RKC_STAGES_MAX + 1)
        assert np.all(beta <= 2.0 / 3.0 * (s * s - 1) * (1 + 1e-12)), eps
        assert np.all(np.diff(beta) > 0.0), eps
        for h_rho in np.geomspace(0.5, 0.999 * beta[-1], 40):
            assert rkc.stages_for(h_rho, eps) == 2 + int(np.argmax(beta >= h_rho)), (eps, h_rho)


@pytest.mark.parametrize("eps", DAMPINGS)
@pytest.mark.parametrize("s", STAGES)
def test_stable_up_to_the_stage_bound_and_unstable_beyond(s, eps):
    beta = rkc.stage_bound(s, eps)
    x = np.linspace(0.0, beta, 2001)
    R = np.array([rkc_step(lambda t, y, xi=xi: -xi * y, 0.0, 1.0, 1.0, s, eps) for xi in x])
    assert np.allclose(R, amplification(s, -x, eps), rtol=1e-9, atol=1e-12)
    assert np.abs(R).max() <= 1.0 + 1e-12
    # beyond, w0 + w1 z < -1, where |T_s| grows like cosh: amplified, and a run blows up
    # (the polynomial's own boundary lies a little past beta: with few stages and strong
    # damping most, 1.56 beta at s = 2, eps = 10; beta is the conservative end)
    assert abs(amplification(s, -1.6 * beta, eps)) > 1.0
    y = 1.0
    for _ in range(200):
        y = rkc_step(lambda t, y: -1.6 * beta * y, 0.0, y, 1.0, s, eps)
        if abs(y) > 1e3:
            break
    assert abs(y) > 1e3


@pytest.mark.parametrize("s", (10, 20, layout.RKC_STAGES_MAX))
def test_stronger_damping_damps_the_stiff_part_of_the_interval(s):
    """On the stiff part [-beta, -0.1 beta] the default damping leaves |R| above 0.9, eps = 5
    below 0.40 (the analytic polynomial; at 10 stages or more), on an interval 0.67 times as
    long (beta(s) ~ 0.43 s^2 against 0.65 s^2)."""
    def stiff_max(eps):
        beta = rkc.stage_bound(s, eps)
        return np.abs(amplification(s, np.linspace(-beta, -0.1 * beta, 20001), eps)).max()

    assert stiff_max(layout.RKC_DAMPING) > 0.9
    assert stiff_max(5.0) <= 0.40
    ratio = rkc.stage_bound(s, 5.0) / rkc.stage_bound(s, layout.RKC_DAMPING)
    assert 0.6 < ratio < 0.7


@pytest.mark.parametrize("eps", DAMPINGS)
def test_second_order_on_a_stiff_linear_problem(eps):
    """y' = -L (y - cos t) - sin t, L = diag(1, 30, 1000): y = cos t + (y0 - 1) e^(-L t);
    the stage count covers h 1000, and the error at t = 2 falls like h^2 (also through the
    stage times: the forcing depends on t). The stiff component starts on its slow solution
    (an initial transient at h lambda near beta(s), where |R| is close to 1, would decay
    over many steps instead: damping, not order). The stage count falls as h does, and the
    error constant moves with it, the more so the stronger the damping: the order is the
    slope over the whole sequence, each halving's within 0.3 of it."""
    lam = np.array([1.0, 30.0, 1000.0])
    y0 = np.array([2.0, -1.0, 1.0])

    def f(t, y):
        return -lam * (y - np.cos(t)) - np.sin(t)

    T = 2.0
    exact = np.cos(T) + (y0 - 1.0) * np.exp(-lam * T)
    errs = []
    for n in (20, 40, 80, 160):
        h = T / n
        s = rkc.stages_for(h * lam.max(), eps)
        assert rkc.stage_bound(s, eps) >= h * lam.max()
        y = y0.copy()
        for k in range(n):
            y = rkc_step(f, k * h, y, h, s, eps)
        errs.append(np.abs(y - exact).max())
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    slope = np.log2(errs[0] / errs[-1]) / (len(errs) - 1)
    assert 1.8 < slope < 2.3 and np.all(np.abs(order - slope) < 0.3), (errs, order)


def test_a_simulation_takes_its_damping_from_the_allowed_range():
    """None: the default; the range's ends are allowed; anything else a ValueError naming
    the argument, its value and the range."""
    from sheargear.model.shapes import rod
    from sheargear.model.system import Species, System
    system = System(rod(4.0), (Species(),), N=16, phi=0.3)
    assert Simulation(system, gamma_dot=1e-3, dt=1.0, integrator="rkc").rkc_damping == \
        layout.RKC_DAMPING
    for eps in (0, 5, layout.RKC_DAMPING_MAX):
        sim = Simulation(system, gamma_dot=1e-3, dt=1.0, integrator="rkc", rkc_damping=eps)
        assert sim.rkc_damping == eps and isinstance(sim.rkc_damping, float)
    for eps in (-0.5, 50.5, float("nan"), float("inf"), True, "5"):
        with pytest.raises(ValueError, match=r"^rkc_damping = .*: must be a number in \[0, 50\]$"):
            Simulation(system, gamma_dot=1e-3, dt=1.0, integrator="rkc", rkc_damping=eps)
    # another scheme's setting is refused, not ignored
    for integrator in ("heun", "adaptive"):
        with pytest.raises(ValueError, match="rkc_damping = 5: only applies to integrator='rkc'"):
            Simulation(system, gamma_dot=1e-3, dt=0.02, integrator=integrator, rkc_damping=5)
    with pytest.raises(ValueError, match="stability = 'measured': only applies to integrator="):
        Simulation(system, gamma_dot=1e-3, dt=1.0, integrator="rkc", stability="measured")


def test_the_controller_word_holds_its_fields():
    for k, n, since, m in [(1, 0, 0, 0), ((1 << 24) - 1, 4095, 255, 4095), (937, 89, 16, 1902)]:
        word = rkc.pack(k, n, since, m)
        assert word >= 0 and tuple(rkc.unpack(word)) == (k, n, since, m)


# ----------------------------------------------------------------------------------------------
# On a sheared packing
# ----------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def dense_state(warm):
    base = make_sim("cross0.5", N=60, phi=0.72, gamma_dot=1e-2)
    base.run(1500)
    return base.system, base.pos.copy()


def test_spectral_radius_against_the_eigenvalues_of_a_finite_difference_jacobian(warm):
    """24 sheared crosses in contact: the power-iteration estimate (times SAFETY_RHO, what
    the stage count uses) covers the largest |eigenvalue| of the central-difference Jacobian
    of Eqs. (13)-(14), and the estimate alone is a lower bound close to it."""
    sim = make_sim("cross0.5", N=24, phi=0.8, gamma_dot=1e-2)
    sim.run(800)
    pos = sim.pos.copy()
    assert sim.measure()["n_contacts"] >= 24
    lam = jacobian_eigenvalues(sim, pos)
    rho_true = np.abs(lam).max()
    assert np.abs(lam.imag).max() < 1e-3 * rho_true   # real spectrum (limits.stability_bound)
    assert rho_true < spectral_bound(sim.system.shape, sim.system.mixture)

    sim.set_positions(pos)
    sim._ensure_list()
    s = sim.system
    N = s.N
    f0, ev, jv, y = (np.zeros((N, 3)) for _ in range(4))
    world_s = np.zeros_like(sim.world)
    pair_forces(sim.pos, sim.world, s.pdata, sim._lists, s.L, sim.offset, sim._slots.pslot,
                sim._kind)
    stage_euler(sim.pos, s.pdata, sim._slots.pslot, sim._lists.nbr_start, sim._lists.rev_start,
                sim._lists.rev_k, sim.gamma_dot, s.L, f0, sim._work.trig)
    est, evals = spectral.spectral_radius(sim.pos, world_s, s.body, s.pdata, s.n_arms,
                                          sim._lists, sim._slots.pslot, s.L, sim.gamma_dot,
                                          sim.offset, sim._work.trig, f0, ev, jv, y,
                                          sim._kind)
    assert spectral.POWER_MIN <= evals <= spectral.POWER_MAX
    assert est <= rho_true * 1.001
    assert rkc.SAFETY_RHO * est >= rho_true, (est, rho_true)


def test_accuracy_falls_with_tolerance_against_fine_heun(dense_state):
    system, pos = dense_state
    T = 2.0

    ref = Simulation(system, gamma_dot=1e-2, dt=0.0005, pos=pos)
    ref.run(round(T / 0.0005))
    errs, evals = [], []
    for tol in (1e-2, 1e-4, 1e-6):
        sim = Simulation(system, gamma_dot=1e-2, dt=2.0, integrator="rkc", pos=pos, tol=tol)
        sim.run(round(T / sim.dt))
        assert sim.step_count * sim.dt == pytest.approx(T, rel=1e-12)
        errs.append(np.abs(sim.pos - ref.pos).max())
        evals.append(sim.force_evaluations)
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-4
    assert evals[0] < evals[1] < evals[2]


@pytest.mark.parametrize("eps", [0.0, layout.RKC_DAMPING_MAX])
def test_the_ends_of_the_damping_range_converge_against_fine_heun(dense_state, eps):
    """Undamped (eps = 0: the recurrence's w1, no closed form) and at RKC_DAMPING_MAX, as the
    default above: the error against a fine Heun falls with tol, to within ten times it at
    tol = 1e-4 (local errors held at tol, summed over a few steps), the cost rises."""
    system, pos = dense_state
    T = 2.0
    ref = Simulation(system, gamma_dot=1e-2, dt=0.0005, pos=pos)
    ref.run(round(T / 0.0005))
    errs, evals = [], []
    for tol in (1e-2, 1e-4):
        sim = Simulation(system, gamma_dot=1e-2, dt=2.0, integrator="rkc", pos=pos, tol=tol,
                         rkc_damping=eps)
        sim.run(round(T / sim.dt))
        errs.append(np.abs(sim.pos - ref.pos).max())
        evals.append(sim.force_evaluations)
    assert errs[0] > errs[1] and errs[1] < 10 * 1e-4
    assert evals[0] < evals[1]


def test_clock_is_exact_integer_ticks(dense_state):
    system, pos = dense_state
    sim = Simulation(system, gamma_dot=1e-3, dt=4.0, integrator="rkc", pos=pos)
    assert sim.dt == 4.0 / layout.TICKED["rkc"] and sim.max_ticks == layout.TICKED["rkc"]
    sim.run(1234567)
    sim.run(1)
    assert sim.step_count == 1234568
    assert sim.strain == 1234568 * 1e-3 * sim.dt
    assert sim.steps_taken >= 1 and sim.force_evaluations > sim.steps_taken


def test_loose_tolerance_runs_at_the_stability_limit_without_blowing_up(dense_state):
    """tol = 1e9: only the stage count keeps the steps stable; many stages per step, finite
    state, momentum conserved by the forces."""
    system, pos = dense_state
    sim = Simulation(system, gamma_dot=1e-4, dt=50.0, integrator="rkc", pos=pos, tol=1e9)
    sim.run(20 * sim.max_ticks)   # 1000 t0
    m = sim.measure()
    assert np.all(np.isfinite(sim.pos)) and np.isfinite(m["energy"])
    assert np.abs(m["forces"][:, :2].sum(0)).max() < 1e-10
    per_step = sim.force_evaluations / sim.steps_taken
    assert per_step > 5   # long steps: many stages each
    # the energy relaxes rather than grows (an unstable mode would grow without bound)
    assert m["energy"] < 10.0 * Simulation(system, gamma_dot=1e-4, pos=pos).energy() + 1e-12


def test_a_stronger_damping_takes_more_stages_at_the_stability_limit(dense_state):
    """tol = 1e9, so stability alone sets the steps: where h rho is the same, the shorter
    interval of eps = 5 (beta ~ 0.43 s^2 against 0.65 s^2) takes sqrt(0.65 / 0.43) = 1.23
    times the stages; the power iterations and the evaluations at a step's start, alike for
    both, bring the ratio of force evaluations per step below that, but above 1. The state
    stays finite and the trajectory is another."""
    system, pos = dense_state
    runs = {}
    for eps in (layout.RKC_DAMPING, 5.0):
        sim = Simulation(system, gamma_dot=1e-4, dt=50.0, integrator="rkc", pos=pos, tol=1e9,
                         rkc_damping=eps)
        sim.run(4 * sim.max_ticks)
        assert np.all(np.isfinite(sim.pos))
        runs[eps] = sim
    default, damped = runs[layout.RKC_DAMPING], runs[5.0]
    ratio = ((damped.force_evaluations / damped.steps_taken)
             / (default.force_evaluations / default.steps_taken))
    assert 1.05 < ratio < 1.5, ratio
    assert not np.array_equal(default.pos, damped.pos)


# ----------------------------------------------------------------------------------------------
# Cost accounting in the run file and the summary CSV
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("integrator", ["heun", "rkc"])
def test_a_run_records_its_cost(warm, tmp_path, integrator):
    """Steps, force evaluations, rejected steps and wall seconds in the summary CSV and the
    file's /summary: Heun takes n_steps steps of two evaluations and rejects none; RKC at
    least two evaluations per step."""
    import csv

    from sheargear.config import load_config
    from sheargear.runs import driver, output
    cfg = load_config({"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16,
                       "phi": 0.5, "gamma_dot": 0.01, "integrator": integrator,
                       "dt": 0.02 if integrator == "heun" else None, "strain": 0.2,
                       "transient": 0.05, "sample_interval": 0.01, "snapshot_interval": None,
                       "output": str(tmp_path / "run.h5")})
    driver.run(cfg, quiet=True)
    with open(driver.summary_path(tmp_path / "run.h5"), newline="") as fh:
        (row,) = csv.DictReader(fh)
    with output.open_run(tmp_path / "run.h5") as f:
        attrs = dict(f["summary"].attrs)
    steps, evals, rejected = (int(row[k]) for k in ("integration_steps", "force_evaluations",
                                                    "rejected_steps"))
    assert (steps, evals, rejected) == (attrs["integration_steps"], attrs["force_evaluations"],
                                        attrs["rejected_steps"])
    assert float(row["wall_seconds"]) > 0.0
    if integrator == "heun":
        assert steps == cfg.n_steps and evals == 2 * steps and rejected == 0
    else:
        assert steps >= 1 and evals >= 2 * (steps + rejected)


def test_a_run_in_chunks_costs_what_its_landings_cost(warm, tmp_path):
    """The run's step loop cuts the clock into chunks of wall time; a chunk that ends inside a
    step is reached by a branch of extra steps (Simulation.run). A run whose steps are all at
    the largest, 1 t0 (a dilute packing: the error never limits it), and much longer than the
    2^20-tick floor of a chunk, needs branches only where it lands on its samples: its force
    evaluations are those of one Simulation advanced from sample to sample (the reference),
    up to the few short chunks at the start (within 10 %)."""
    from sheargear.config import load_config
    from sheargear.runs import driver
    from sheargear.runs.reader import RunFile
    cfg = load_config({"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16,
                       "phi": 0.3, "gamma_dot": 1e-3, "integrator": "rkc", "dt": 1.0,
                       "strain": 1.0, "transient": 0.05, "sample_interval": 0.01,
                       "snapshot_interval": None, "output": str(tmp_path / "run.h5")})
    result = driver.run(cfg, quiet=True)
    system = cfg.system()
    ref = driver._simulation(cfg, system, None, None)
    per_sample = round(0.01 / (cfg.gamma_dot * cfg.tick))
    for _ in range(100):
        ref.run(per_sample)
    evals = int(result.summary["force_evaluations"])
    assert ref.force_evaluations <= evals <= 1.1 * ref.force_evaluations
    np.testing.assert_array_equal(RunFile(tmp_path / "run.h5").last_state[0], ref.pos)


def test_a_chunk_is_a_quarter_second_within_its_floor_and_cap():
    """_chunk_after scales the last chunk to 0.25 s of work; never below 16 ticks; never above
    CHUNK_STEPS largest steps, nor, for the one-tick steps of heun and euler, below CHUNK_TICKS
    as a cap: a fast rkc run (2^20 ticks a step) may take 1024 whole steps in one chunk, where
    a cap of CHUNK_TICKS would end every chunk inside a step."""
    from sheargear.runs import driver
    rkc_step = layout.TICKED["rkc"]
    assert driver._chunk_after(1000, 0.5, 1) == 500                     # 0.25 s of 0.5 s
    assert driver._chunk_after(1000, 0.0, 1) == 1000                    # no time: unchanged
    assert driver._chunk_after(20, 10.0, 1) == 16                       # the floor
    assert driver._chunk_after(1 << 40, 1e-3, 1) == driver.CHUNK_TICKS  # heun: 2^20 steps
    assert driver._chunk_after(1 << 40, 1e-3, rkc_step) == driver.CHUNK_STEPS * rkc_step
    assert driver.CHUNK_STEPS * rkc_step > driver.CHUNK_TICKS
