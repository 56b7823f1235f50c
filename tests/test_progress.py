"""What a run shows while it goes: the bar in strain (or time), batch lines off a terminal."""

import io
import os
import re
import subprocess
import sys
from types import SimpleNamespace

import pytest
import yaml

from sheargear.config import load_config
from sheargear.runs.progress import Progress

BASE = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16, "phi": 0.5,
        "dt": 0.02, "integrator": "heun", "transient": 0.5, "sample_interval": 0.01,
        "snapshot_interval": None}


def _bar_text(config, step, taken):
    """The bar's text after the clock moves from 0 to tick `step` (the fake simulation holds
    only the two counters Progress reads)."""
    sim = SimpleNamespace(step_count=0, steps_taken=0)
    out = io.StringIO()
    shown = Progress(config, sim, quiet=False, log=print, every=float("inf"), tty=True, file=out)
    sim.step_count, sim.steps_taken = step, taken
    shown.advanced(sim)
    shown.close()
    return out.getvalue().split("\r")[-1]


def test_the_bar_counts_strain_of_the_total():
    # heun at gamma_dot 1e-3, dt 0.02: a step is 2e-5 of strain, 168500 steps are 3.37
    cfg = load_config(dict(BASE, gamma_dot=1e-3, strain=8.0))
    text = _bar_text(cfg, 168500, 168500)
    assert re.search(r"γ 3\.37/8\.00 ", text), text
    assert "γ/min" in text and "steps/s" in text and "tick" not in text


def test_a_relaxation_bar_counts_time():
    # gamma_dot = 0: the clock is time, a heun step is dt = 0.02 t0; 75 steps are 1.5 t0
    cfg = load_config(dict(BASE, gamma_dot=0.0, time=4.0, transient=0.0, sample_interval=0.1))
    text = _bar_text(cfg, 75, 75)
    assert re.search(r"t 1\.50/4\.00 ", text), text
    assert "t/min" in text


def test_the_bar_of_an_adaptive_run_shows_strain_not_ticks():
    # adaptive: the clock counts ticks of 1e-8 strain (gamma_dot dt_max / 4096 = 4.9e-8);
    # 3.37e8 of them are strain 3.37, whatever the number of steps taken
    cfg = load_config(dict(BASE, gamma_dot=1e-3, strain=8.0, integrator="adaptive", dt=0.2))
    assert cfg.per_step == 1e-8
    text = _bar_text(cfg, 337_000_000, 5000)
    assert re.search(r"γ 3\.37/8\.00 ", text), text
    assert "337000000" not in text


def test_log_lines_say_where_in_strain():
    """position: the clock at the tick, of the total (3.37e8 adaptive ticks of 1e-8 strain are
    strain 3.37), never the tick itself."""
    from sheargear.runs.progress import position
    cfg = load_config(dict(BASE, gamma_dot=1e-3, strain=8.0, integrator="adaptive", dt=0.2))
    assert position(cfg, SimpleNamespace(step_count=337_000_000)) == "strain 3.37 of 8"
    relax = load_config(dict(BASE, gamma_dot=0.0, time=4.0, transient=0.0, sample_interval=0.1))
    assert position(relax, SimpleNamespace(step_count=75)) == "time 1.5 of 4"


LINE = re.compile(r"^checkpoint strain=(\S+)/(\S+) p=(\S+) Z=(\S+) strain_per_min=(\S+) "
                  r"steps_per_s=(\S+) eta=(\S+)$", re.MULTILINE)


def test_off_a_terminal_a_line_per_checkpoint(warm, tmp_path):
    """stderr is a pipe here: no bar, one parseable line at each clock checkpoint (every 0.05
    of strain over 0.2: at 0.05, 0.1, 0.15 and 0.2)."""
    cfg = dict(BASE, gamma_dot=0.01, strain=0.2, transient=0.05, sample_interval=0.002,
               seed=4, output=str(tmp_path / "run.h5"), checkpoint={"strain": 0.05})
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(cfg))
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.run([sys.executable, "-m", "sheargear.cli", "run", str(path),
                           "--log-every", "never"], check=False, capture_output=True, text=True, env=env,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = LINE.findall(proc.stderr)
    assert [float(s) for s, *_ in lines] == pytest.approx([0.05, 0.1, 0.15, 0.2])
    for _, total, p, z, per_min, steps_s, eta in lines:
        assert float(total) == 0.2
        assert float(p) >= 0 and float(z) >= 0 and float(steps_s) > 0
        assert re.fullmatch(r"\d+:\d\d:\d\d", eta)
    assert "|" not in proc.stderr   # no bar


def test_log_every_takes_durations():
    """--log-every reads s, min and h; a duration it cannot read: one line, exit 2."""
    from click.testing import CliRunner

    from sheargear.cli import main
    from sheargear.cli.run import wall_seconds
    assert wall_seconds("--log-every", "30s") == 30.0
    assert wall_seconds("--log-every", "5min") == 300.0
    assert wall_seconds("--log-every", "1.5h") == 5400.0
    res = CliRunner().invoke(main, ["run", "x.yaml", "--log-every", "soon"])
    assert res.exit_code == 2 and "--log-every = 'soon'" in res.output
    assert "Traceback" not in res.output


def _lines_after_one_advance(cfg, tty):
    said = []
    sim = SimpleNamespace(step_count=0, steps_taken=0)
    shown = Progress(cfg, sim, quiet=False, log=said.append, every=0.0, tty=tty,
                     file=io.StringIO())
    shown.sampled({"pressure": 0.25, "Z": 3.5})
    sim.step_count = sim.steps_taken = 200000   # heun, 2e-5 strain a step: strain 4 of 8
    shown.advanced(sim)
    shown.close()
    return said


def test_off_a_terminal_a_line_at_each_wall_interval():
    """every = 0 s: an advance off a terminal writes a progress line with the latest
    sample's p and Z; on a terminal, none (the bar shows it)."""
    cfg = load_config(dict(BASE, gamma_dot=1e-3, strain=8.0))
    said = _lines_after_one_advance(cfg, tty=False)
    assert len(said) == 1
    assert re.fullmatch(r"progress strain=4/8 p=0\.25 Z=3\.5 strain_per_min=\S+ "
                        r"steps_per_s=\S+ eta=\S+", said[0]), said
    assert _lines_after_one_advance(cfg, tty=True) == []
