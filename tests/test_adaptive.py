"""the adaptive embedded Heun-Euler scheme: exact clock, error control, determinism."""

import numpy as np
import pytest
from conftest import jacobian_eigenvalues, make_sim

from sheargear.kernels import adaptive, layout, rkc
from sheargear.model.limits import stability_bound
from sheargear.model.simulation import Simulation


@pytest.fixture(scope="module")
def dense_state(warm):
    base = make_sim("cross0.5", N=60, phi=0.72, gamma_dot=1e-2)
    base.run(1500)
    return base.system, base.pos.copy()


def test_clock_is_exact_integer_ticks(dense_state):
    system, pos = dense_state
    sim = Simulation(system, gamma_dot=1e-3, dt=0.3, integrator="adaptive", pos=pos, tol=1e-3)
    assert sim.dt == 0.3 / layout.TICKS
    sim.run(12345)
    sim.run(1)
    assert sim.step_count == 12346
    assert sim.strain == 12346 * 1e-3 * (0.3 / layout.TICKS)
    assert sim.force_evaluations >= 2


@pytest.mark.parametrize("norm", list(layout.NORMS))
def test_error_falls_with_tolerance_and_matches_heun(dense_state, norm):
    system, pos = dense_state
    T = 2.0  # [t0]

    def final(integrator, dt, tol=None):
        kw = dict(tol=tol, error_norm=norm) if integrator == "adaptive" else {}
        sim = Simulation(system, gamma_dot=1e-2, dt=dt, integrator=integrator, pos=pos, **kw)
        sim.run(int(round(T / sim.dt)))
        return sim

    ref = final("heun", 0.0005).pos
    errs, evals = [], []
    for tol in (1e-2, 1e-4, 1e-6):
        sim = final("adaptive", 0.25, tol)
        d = np.abs(sim.pos - ref).max(axis=1)   # per particle
        # a percentile norm bounds the errors of all but its top particles: measured so
        errs.append(np.percentile(d, layout.PERCENTILES[norm] / 10, method="inverted_cdf")
                    if norm in layout.PERCENTILES else d.max())
        evals.append(sim.force_evaluations)
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-4
    assert evals[0] < evals[1] < evals[2]


def test_an_accepted_step_of_dt_max_is_the_heun_step(dense_state):
    # the embedded pair's solution is the Heun step, whose velocities at the predictor the
    # corrector takes from the error stage: bit for bit the Heun scheme at dt = dt_max (the
    # clocks agree exactly: dt_max is a whole power-of-two multiple of a tick)
    system, pos = dense_state
    dt = 0.02
    heun = Simulation(system, gamma_dot=1e-2, dt=dt, pos=pos)
    ada = Simulation(system, gamma_dot=1e-2, dt=dt, integrator="adaptive", pos=pos, tol=1e9)
    ada._actl[0] = layout.TICKS  # start at dt_max: never rejected, never grown beyond
    heun.run(20)
    ada.run(20 * layout.TICKS)
    assert ada.steps_taken == 20 and ada.rejected_steps == 0
    assert np.array_equal(ada.pos, heun.pos)
    assert ada.strain == heun.strain


def test_loose_tolerance_reaches_the_stability_limit_without_blowing_up(dense_state):
    system, pos = dense_state
    sim = Simulation(system, gamma_dot=1e-4, dt=0.5, integrator="adaptive", pos=pos, tol=1e-1)
    sim.run(50 * layout.TICKS)  # 50 largest steps worth of time
    m = sim.measure()
    assert np.all(np.isfinite(sim.pos)) and np.isfinite(m["energy"])
    assert np.abs(m["forces"][:, :2].sum(0)).max() < 1e-10


def test_adaptive_run_through_the_cli(warm, tmp_path):
    import yaml
    from click.testing import CliRunner

    from sheargear.cli import main
    from sheargear.runs import output
    cfg = dict(shape={"name": "cross", "alpha": 4.0, "beta": 0.5}, N=16, phi=0.5,
               gamma_dot=0.01, dt=0.2, integrator="adaptive", tol=1e-3, strain=0.2,
               transient=0.05, sample_interval=0.002, snapshot_interval=None, seed=4,
               output=str(tmp_path / "a.h5"))
    (tmp_path / "a.yaml").write_text(yaml.safe_dump(cfg))
    res = CliRunner().invoke(main, ["run", str(tmp_path / "a.yaml"), "-q"])
    assert res.exit_code == 0, res.output
    ts = output.read_timeseries(tmp_path / "a.h5")
    # samples land exactly on the requested strains, whatever steps the controller took
    assert np.allclose(ts["strain"], np.arange(101) * 0.002, rtol=0, atol=1e-15)


def test_rms_norm_takes_longer_steps_than_max_at_the_same_tol(dense_state):
    # rms <= max for any error vector: from any state the rms controller accepts every step
    # the max controller would, and proposes longer ones; over a stretch with 60 particles of
    # unequal errors it needs fewer force evaluations
    system, pos = dense_state
    evals = {}
    for norm in layout.NORMS:
        sim = Simulation(system, gamma_dot=1e-2, dt=0.25, integrator="adaptive", pos=pos,
                         tol=1e-4, error_norm=norm)
        sim.run(int(round(2.0 / sim.dt)))
        evals[norm] = sim.force_evaluations
    assert evals["rms"] < evals["max"]


# ----------------------------------------------------------------------------------------------
# stability: measured, steps limited by the spectral radius measured along the run
# ----------------------------------------------------------------------------------------------

def test_measured_steps_stay_within_heuns_interval_of_the_true_jacobian(dense_state):
    """tol = 1e9, so only the stability limit shortens steps, with dt at 4x the a-priori
    bound: the steps go well beyond that bound, the radius the controller holds (the
    estimate times SAFETY_RHO, rounded up) covers the largest |eigenvalue| of the
    finite-difference Jacobian at the state, so every step keeps h rho <= 2 (Heun's
    interval), and the relaxed energy is the one a fine Heun run reaches."""
    system, pos = dense_state
    bound = stability_bound(system.shape, system.mixture, "adaptive")
    sim = Simulation(system, gamma_dot=1e-4, dt=4 * bound, integrator="adaptive", pos=pos,
                     tol=1e9, stability="measured")
    T = 200 * sim.dt_max
    sim.run(200 * sim.max_ticks)
    assert np.all(np.isfinite(sim.pos))
    assert T / sim.steps_taken > 2 * bound      # the mean step
    _, n, since, _ = rkc.unpack(sim.state().controller)
    assert n > 0 and since < adaptive.REFRESH    # estimated, below the a-priori bound
    rho_held = sim._rho_bound * 2.0 ** (-n / rkc.RHO_GRID)
    end = sim.pos.copy()
    rho_true = np.abs(jacobian_eigenvalues(sim, end)).max()
    assert rho_held >= rho_true
    assert 2.0 / rho_held > 2 * bound             # the limit itself is above the bound
    heun = Simulation(system, gamma_dot=1e-4, dt=0.02, pos=pos)
    heun.run(round(T / 0.02))
    assert sim.measure()["energy"] == pytest.approx(heun.measure()["energy"], rel=0.05)


def test_measured_stability_converges_against_fine_heun(dense_state):
    """With the measured limit and dt = 4x the bound, over 20 t0 at gamma_dot = 1e-3, the
    radius is estimated at every tolerance (steps grow beyond the bound at first) and the
    error against a fine Heun falls with tol, to below tol at 1e-3 (the limit only shortens
    steps)."""
    system, pos = dense_state
    bound = stability_bound(system.shape, system.mixture, "adaptive")
    T = 20.0
    ref = Simulation(system, gamma_dot=1e-3, dt=0.0005, pos=pos)
    ref.run(round(T / 0.0005))
    errs = []
    for tol in (1e-1, 1e-2, 1e-3):
        sim = Simulation(system, gamma_dot=1e-3, dt=4 * bound, integrator="adaptive", pos=pos,
                         tol=tol, stability="measured")
        sim.run(round(T / sim.dt))
        assert rkc.unpack(sim.state().controller)[1] > 0   # estimated
        errs.append(np.abs(sim.pos - ref.pos).max())
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-3


def test_measured_stability_without_contacts_runs_at_its_cap(warm):
    """A relaxation (gamma_dot = 0) of particles that do not touch: the estimated radius is 0,
    which must leave the steps at dt (the cap), not shorten them to a tick."""
    from sheargear.model import shapes
    from sheargear.model.system import Species, System
    system = System(shapes.rod(4.0), (Species(),), N=16, phi=0.02)
    bound = stability_bound(system.shape, system.mixture, "adaptive")
    sim = Simulation(system, gamma_dot=0.0, dt=4 * bound, integrator="adaptive", seed=2,
                     stability="measured")
    assert sim.measure()["n_contacts"] == 0
    sim.run(100 * sim.max_ticks)
    # from dt / 16, doubling: four steps to reach dt, then one per dt
    assert sim.steps_taken <= 100 + 4 and sim.rejected_steps == 0
    assert rkc.unpack(sim.state().controller)[0] == sim.max_ticks


def test_the_bound_and_the_measured_limit_agree_where_steps_are_short(dense_state):
    """Where the steps stay below the a-priori bound (tight tol), no estimate is made and the
    measured run is the bound run, bit for bit."""
    system, pos = dense_state
    bound = stability_bound(system.shape, system.mixture, "adaptive")
    runs = [Simulation(system, gamma_dot=1e-2, dt=bound, integrator="adaptive", pos=pos,
                       tol=1e-4, stability=s) for s in layout.STABILITY]
    for sim in runs:
        sim.run(50 * sim.max_ticks)
    assert np.array_equal(runs[0].pos, runs[1].pos)
    assert runs[0].force_evaluations == runs[1].force_evaluations


def test_stability_takes_its_values_from_the_allowed_ones(dense_state):
    system, pos = dense_state
    with pytest.raises(ValueError, match="stability = 'spectral'"):
        Simulation(system, gamma_dot=1e-2, dt=0.3, integrator="adaptive", pos=pos,
                   stability="spectral")


def test_a_rejected_step_at_the_measured_limit_estimates_again(dense_state):
    """A controller that holds half the radius takes steps beyond Heun's interval at its
    limit (dt 8x the bound here, so that the limit, not dt, sets them); the first such step to
    be rejected makes it estimate again (not REFRESH steps later), after which it holds the
    radius it had before and the run stays finite."""
    import dataclasses
    system, pos = dense_state
    bound = stability_bound(system.shape, system.mixture, "adaptive")
    kw = dict(gamma_dot=1e-4, dt=8 * bound, integrator="adaptive", tol=0.3,
              stability="measured")
    sim = Simulation(system, pos=pos, **kw)
    sim.run(10 * sim.max_ticks)
    k, n, since, _ = rkc.unpack(sim.state().controller)
    assert n > 0 and since < adaptive.REFRESH
    low = n + int(rkc.RHO_GRID)    # rho / 2
    # held since one step (an estimate at this very state is not repeated)
    state = dataclasses.replace(sim.state(), controller=int(rkc.pack(k, low, 1, 0)))
    wrong = Simulation(system, state=state, **kw)
    wrong.run(10 * wrong.max_ticks)
    k2, n2, since2, _ = rkc.unpack(wrong.state().controller)
    assert wrong.rejected_steps > sim.rejected_steps
    # estimated again, early: within 10 % of the radius held before, far from the half
    assert n2 <= n + 8 and since2 < 100
    assert np.all(np.isfinite(wrong.pos))
