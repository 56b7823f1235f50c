"""Runs of another length from the command line: --strain, --time, and --extend-to, which
continues a complete run as if it had been asked for the longer total from the start."""

import csv

import h5py
import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from sheargear.cli import main

TINY = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16, "phi": 0.5,
        "gamma_dot": 0.01, "dt": 0.02, "integrator": "heun", "strain": 0.2, "transient": 0.05,
        "sample_interval": 0.002, "snapshot_interval": 0.05, "seed": 4}


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def write_config(tmp_path, **changes):
    cfg = {**TINY, "output": str(tmp_path / "run.h5"), **changes}
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def _contents(path):
    """Every time series, every snapshot and the final checkpoint's state of a run file."""
    with h5py.File(path, "r") as f:
        out = {f"timeseries/{k}": f[f"timeseries/{k}"][...] for k in f["timeseries"]}
        out.update({f"snapshots/{k}": f[f"snapshots/{k}"][...] for k in ("pos", "step")})
        slot = f"checkpoint/slot{int(f['checkpoint/current'][0])}"
        out.update({f"checkpoint/{k}": f[f"{slot}/{k}"][...] for k in ("pos", "turns")})
        # the integrator's state (step, sample and snapshot counts, trajectory step,
        # controller, rejected steps) but for two costs: the neighbour-list rebuilds (meta[3]),
        # which a resumed run counts anew, and the force evaluations (meta[6]), which include
        # the exact branch to each call's last tick (Simulation.run: a step or two per call),
        # and so the integration steps (meta[8]) taken; and the wall time (meta[9])
        out["checkpoint/meta"] = np.delete(f[f"{slot}/meta"][...], [3, 6, 8, 9])
        return out, f.attrs["status"], int(f.attrs["n_steps"]), f.attrs["config.strain"]


def _summary(path):
    with open(f"{path}.summary.csv") as f:
        row = next(csv.DictReader(f))
    # the costs that depend on where calls end (see _contents), the output and the wall time
    skip = ("output", "output_path", "wall_seconds", "force_evaluations", "integration_steps")
    return {k: v for k, v in row.items() if k not in skip}


@pytest.mark.parametrize("integrator", ["heun", "adaptive"])
def test_an_extended_run_is_the_long_run_bit_for_bit(warm, tmp_path, integrator):
    """strain 0.2, then --extend-to 0.4, against one run asked for 0.4 from the start (the
    adaptive one with dt_max 0.3, below the crosses' stability bound): the same samples,
    snapshots and final state to the bit, the same summary."""
    cfg = write_config(tmp_path, integrator=integrator,
                       dt=0.3 if integrator == "adaptive" else 0.02)
    assert cli("run", cfg, "-q").exit_code == 0
    res = cli("run", cfg, "-q", "--extend-to", 0.4)
    assert res.exit_code == 0, res.output
    long = tmp_path / "long.h5"
    assert cli("run", cfg, "-q", "--strain", 0.4, "-o", long).exit_code == 0
    got, status, n_steps, strain = _contents(tmp_path / "run.h5")
    want, _, n_long, _ = _contents(long)
    assert status == "complete" and n_steps == n_long and strain == 0.4
    assert got.keys() == want.keys()
    for k in want:
        assert np.array_equal(got[k], want[k], equal_nan=True), k
    # 0.4 of strain at one sample every 0.002, the step-0 sample included
    assert len(got["timeseries/strain"]) == 201
    assert _summary(tmp_path / "run.h5") == _summary(long)


def test_extend_to_must_be_longer_and_the_same_run(warm, tmp_path):
    cfg = write_config(tmp_path)
    assert cli("run", cfg, "-q").exit_code == 0
    res = cli("run", cfg, "-q", "--extend-to", 0.1)
    assert res.exit_code == 2 and "--extend-to = 0.1: must be larger" in res.output
    res = cli("run", cfg, "-q", "--extend-to", 0.4, "--phi", 0.55)
    assert res.exit_code == 2 and "phi: 0.5 there, 0.55 here" in res.output
    assert "--set phi=0.5" in res.output
    res = cli("run", cfg, "-q", "--extend-to", 0.4, "--force")
    assert res.exit_code == 2 and "not with --force" in res.output
    assert "Traceback" not in res.output
    res = cli("run", write_config(tmp_path, output=str(tmp_path / "none.h5")), "-q",
              "--extend-to", 0.4)
    assert res.exit_code == 2 and "nothing to extend there" in res.output
    assert "--resume" not in res.output


def test_extend_names_the_default_of_a_key_the_run_left_out(warm, tmp_path):
    """A run with the default rkc_damping (left out of its stored config) extended with
    another: the refusal gives back the default as --set rkc_damping=null, and with it the
    extension runs."""
    cfg = write_config(tmp_path, integrator="rkc", dt=None)
    assert cli("run", cfg, "-q").exit_code == 0
    res = cli("run", cfg, "-q", "--extend-to", 0.4, "--set", "rkc_damping=5")
    assert res.exit_code == 2 and "rkc_damping: None there, 5.0 here" in res.output
    assert res.output.rstrip().endswith("to extend it, give its values: --set rkc_damping=null")
    res = cli("run", cfg, "-q", "--extend-to", 0.4, "--set", "rkc_damping=null")
    assert res.exit_code == 0, res.output


def test_a_total_shorter_than_the_transient_says_how_to_fix_it(tmp_path):
    res = cli("run", write_config(tmp_path), "-q", "--strain", 0.04)
    assert res.exit_code == 2
    out = res.output.strip()
    assert "\n" not in out and "Traceback" not in out
    assert out.startswith("error: transient = 0.05") and "--set transient=0.004" in out
    assert not (tmp_path / "run.h5").exists()
    res = cli("run", write_config(tmp_path), "-q", "--set", "strain=0.04")
    out = res.output.strip()
    assert res.exit_code == 2 and "\n" not in out
    assert "with --set strain=0.04, give a shorter transient, e.g. --set transient=0.004" in out
    assert not (tmp_path / "run.h5").exists()
    res = cli("validate", write_config(tmp_path), "--set", "strain=0.04")
    assert res.exit_code == 2 and "e.g. --set transient=0.004" in res.output


def test_time_sets_the_length_of_a_relaxation(warm, tmp_path):
    """gamma_dot = 0: --time 0.4 at dt 0.02 is 20 steps, the last sample at t = 0.4."""
    cfg = write_config(tmp_path, gamma_dot=0.0, strain=None, time=1.0, transient=0.0,
                       sample_interval=0.02, snapshot_interval=None)
    res = cli("run", cfg, "-q", "--time", 0.4)
    assert res.exit_code == 0, res.output
    with h5py.File(tmp_path / "run.h5", "r") as f:
        assert int(f.attrs["n_steps"]) == 20
        assert f["timeseries/time"][-1] == pytest.approx(0.4)
