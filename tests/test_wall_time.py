"""A run's wall time is summed over its starts: a resumed or extended run's summary row (and each
checkpoint) adds the wall seconds every earlier start stored with its last checkpoint, so a
sweep's cost columns say what a point cost, however often it was stopped."""

import csv
import os
import signal
import subprocess
import sys
import time

import h5py
import yaml
from click.testing import CliRunner
from conftest import wait_for_checkpoint

from sheargear.cli import main
from sheargear.runs import output, superblock

TINY = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16, "phi": 0.5,
        "gamma_dot": 0.01, "dt": 0.02, "integrator": "heun", "strain": 0.2, "transient": 0.05,
        "sample_interval": 0.002, "snapshot_interval": 0.05, "seed": 4}
HOUR = 3600.0   # [s] added to a stored wall time: far more than any start here takes
ROUNDING = 0.002   # [s] the checkpoint stores whole milliseconds


def _config(tmp_path, **changes):
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump({**TINY, "output": str(tmp_path / "run.h5"), **changes}))
    return path


def _cli(*args):
    """Run the command line in this process: (its result, its wall seconds)."""
    tic = time.monotonic()
    res = CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
    return res, time.monotonic() - tic


def _summary_wall(path):
    with open(f"{path}.summary.csv") as f:
        return float(next(csv.DictReader(f))["wall_seconds"])


def _edit_stored_wall(path, change):
    """Apply change to the current checkpoint slot's meta (its wall ms is meta[9]); a killed
    writer's consistency flags cleared first, as h5clear -s does."""
    superblock.clear(path)
    with h5py.File(path, "r+") as f:
        slot = f[f"checkpoint/slot{int(f['checkpoint/current'][0])}"]
        meta = change(slot["meta"][...])
        if meta.shape != slot["meta"].shape:     # an older sheargear's slot: 9 entries
            del slot["meta"]
            slot.create_dataset("meta", data=meta, fletcher32=True)
        else:
            slot["meta"][...] = meta


def _add_an_hour(meta):
    meta[9] += int(HOUR * 1000)
    return meta


def test_an_extended_run_adds_the_wall_time_of_its_first_start(warm, tmp_path):
    cfg = _config(tmp_path)
    run = tmp_path / "run.h5"
    res, first = _cli("run", cfg, "-q")
    assert res.exit_code == 0, res.output
    stored = output.read_checkpoint(run)["wall"]
    # the last checkpoint comes before the summary, both within the command's own time
    assert 0 < stored <= _summary_wall(run) + ROUNDING <= first + 2 * ROUNDING
    _edit_stored_wall(run, _add_an_hour)
    res, second = _cli("run", cfg, "-q", "--extend-to", 0.4)
    assert res.exit_code == 0, res.output
    total = _summary_wall(run)
    assert stored + HOUR <= total <= stored + HOUR + second + ROUNDING
    assert output.read_checkpoint(run)["wall"] <= total + ROUNDING


def test_a_file_of_an_older_sheargear_counts_from_its_next_start(warm, tmp_path):
    """Its slots hold 9 meta entries, no wall time: it reads as 0 and the run goes on."""
    cfg = _config(tmp_path)
    run = tmp_path / "run.h5"
    assert _cli("run", cfg, "-q")[0].exit_code == 0
    _edit_stored_wall(run, lambda meta: meta[:9])
    assert output.read_checkpoint(run)["wall"] == 0.0
    res, second = _cli("run", cfg, "-q", "--extend-to", 0.4)
    assert res.exit_code == 0, res.output
    assert 0 < _summary_wall(run) <= second + ROUNDING


def test_a_killed_run_keeps_the_wall_time_of_its_last_checkpoint(warm, tmp_path):
    """SIGKILL mid-run (the default scheme), then --resume: the summary adds the wall time the
    killed start stored with its last checkpoint to the resumed start's."""
    cfg = _config(tmp_path, shape={"name": "rod", "alpha": 4.0}, N=48, phi=0.8,
                  integrator="adaptive", dt=None, strain=3.0, transient=1.0, seed=3,
                  sample_interval=0.01, snapshot_interval=0.5, checkpoint={"strain": 0.05})
    run = tmp_path / "run.h5"
    env = dict(os.environ, PYTHONUNBUFFERED="1", NUMBA_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-m", "sheargear.cli", "run", str(cfg), "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        wait_for_checkpoint(run, 1, proc)
        time.sleep(0.2)
    finally:
        proc.kill()
        proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    stored = output.read_checkpoint(run)["wall"]
    assert stored > 0
    _edit_stored_wall(run, _add_an_hour)
    res, second = _cli("run", cfg, "-q", "--resume")
    assert res.exit_code == 0, res.output
    total = _summary_wall(run)
    assert stored + HOUR <= total <= stored + HOUR + second + ROUNDING
