"""per-sample observables: Z with side-to-side contacts, stress invariants, the dilute limit."""

import numpy as np
import pytest
from conftest import MONO, make_sim
from reference import energy_forces_stress

from sheargear.analysis.order import deviatoric_stress, pressure
from sheargear.model import shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import System


def rods(pos, alpha=4.0):
    system = System(shapes.rod(alpha), MONO, N=len(pos), phi=0.01)
    L = system.L
    p = np.array(pos, dtype=float)
    p[:, :2] += L / 2
    return Simulation(system, gamma_dot=0.0, pos=p)


@pytest.mark.parametrize("pos,side", [
    ([[0, 0, 0], [1.0, 0.8, 0]], True),            # stacked, exactly parallel, overlap 3
    ([[0, 0, 0], [3.9, 0.8, 0]], True),            # parallel, common stretch 0.1 long
    ([[0, 0, 0], [1.0, 0.8, 0.02]], True),         # tilted: ends of the common stretch 0.78..0.82 apart
    ([[0, 0, 0], [1.0, 0.8, 0.3]], False),         # tilted more: one end of the stretch is 1.06 away
    ([[0, 0, 0], [0, 1.5, np.pi / 2]], False),     # T: end cap on the flat side
    ([[0, 0, 0], [4.6, 0, 0]], False),             # collinear, end to end
    ([[0, 0, 0], [4.3, 0.5, 0]], False),           # parallel but not facing: caps touch
])
def test_side_to_side_criterion(warm, pos, side):
    sim = rods(pos)
    con = sim.contacts()
    assert len(con) == 1
    assert bool(con.side[0]) is side
    m = sim.measure()
    assert m["n_side"] == int(side)
    # Z counts a side-to-side contact twice (Sec. 5.1)
    assert m["Z"] == pytest.approx(2 * (1 + int(side)) / 2)


def test_Z_of_a_constructed_cluster(warm):
    # rods 0 and 1 stacked side to side, rod 2 touching rod 0's end cap head on (T)
    sim = rods([[0, 0, 0], [0.5, 0.9, 0], [3.0, -0.3, np.pi / 2]])
    m = sim.measure()
    assert m["n_contacts"] == 2 and m["n_side"] == 1
    assert m["Z"] == pytest.approx(2 * (2 + 1) / 3)


def test_crosses_touch_at_two_arm_pairs_not_side_to_side(warm):
    system = System(shapes.cross(4.0, beta=1.0), MONO, N=2, phi=0.02)
    L = system.L
    pos = np.array([[L / 2, L / 2, 0.0], [L / 2 + 2.0, L / 2 + 2.0, np.pi / 4]])
    m = Simulation(system, gamma_dot=0.0, pos=pos).measure()
    assert m["n_contacts"] == 2 and m["n_side"] == 0 and m["Z"] == pytest.approx(2.0)


def test_pressure_and_deviatoric_stress_against_brute_force(warm):
    sim = make_sim("cross0.25", N=40, phi=0.75, gamma_dot=1e-2)
    sim.run(500)
    m = sim.measure()
    _, _, P = energy_forces_stress(sim.system, sim.pos, sim.box_strain)
    assert m["pressure"] == pytest.approx(0.5 * np.trace(P), rel=1e-10)
    sym = 0.5 * (P + P.T)
    lam = np.linalg.eigvalsh(sym)
    sd = deviatoric_stress(m["stress"][0, 0], 0.5 * (m["stress"][0, 1] + m["stress"][1, 0]),
                           m["stress"][1, 1])
    assert sd == pytest.approx(0.5 * (lam[1] - lam[0]), rel=1e-10)
    assert pressure(m["stress"][0, 0], m["stress"][1, 1]) == pytest.approx(0.5 * lam.sum())


def test_dilute_run_reproduces_the_isolated_particle(warm, tmp_path):
    # 32 rods at phi = 0.002 hardly ever touch: -<theta_dot>/gamma_dot and S2 of the run must
    # agree with Eqs. (21)-(22) within the run's own error bars
    from sheargear.config import load_config
    from sheargear.runs.driver import run
    cfg = load_config(dict(shape={"name": "rod", "alpha": 4.0}, N=32, phi=0.002,
                           gamma_dot=0.01, dt=0.1, strain=40.0, transient=8.0,
                           sample_interval=0.05, snapshot_interval=None, seed=2,
                           output=str(tmp_path / "dilute.h5")))
    row = run(cfg, quiet=True).summary
    C = shapes.rod(4.0).C
    assert row["Z"] < 0.05
    assert abs(row["rotation"] - shapes.isolated_rotation(C)) < 2 * row["rotation_err"]
    assert abs(row["S2"] - shapes.isolated_order(C)) < 2 * row["S2_err"]
    assert row["rotation_err"] < 0.1 and row["S2_err"] < 0.2
