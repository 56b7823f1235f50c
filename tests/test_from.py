"""`sheargear run NEW.yaml --from OLD.h5 [--frame K] [--rescale]`: a new run that starts from
another run's state.

Expected values come from the source file itself (the new run's step-0 snapshot is OLD's last
checkpoint or its snapshot K, bit for bit), from the box the config asks for (System(phi).L,
which a rescaled start must reach exactly), from the O(N^2) reference over all Lees-Edwards
images (no crossed spines after a rescale), and from running the same command twice
(identical files: the start is a function of the source and the config).
"""

import os

import h5py
import numpy as np
import pytest
import reference as ref
import yaml
from click.testing import CliRunner

import sheargear
from sheargear import sweep
from sheargear.cli import main
from sheargear.config import ConfigError, load_config
from sheargear.kernels.placement import CROSS_TOL
from sheargear.model import initial
from sheargear.runs import output, start

# strain 1 at 0.001 per step: the last checkpoint is at an integer strain (box strain 0), as
# are snapshots 0 and 4
TINY = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16, "phi": 0.5,
        "gamma_dot": 0.05, "dt": 0.02, "integrator": "heun", "strain": 1.0, "transient": 0.1,
        "sample_interval": 0.01, "snapshot_interval": 0.25, "seed": 4}


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def write_config(path, **changes):
    path.write_text(yaml.safe_dump({**TINY, **changes}))
    return path


@pytest.fixture(scope="module")
def old(tmp_path_factory, warm):
    """A complete run of TINY (the state other runs start from) and its config file."""
    d = tmp_path_factory.mktemp("old")
    cfg = write_config(d / "old.yaml", output=str(d / "old.h5"))
    res = cli("run", cfg, "-q")
    assert res.exit_code == 0, res.output
    return d / "old.h5", cfg


def _contents(path):
    with h5py.File(path, "r") as f:
        out = {f"timeseries/{k}": f[f"timeseries/{k}"][...] for k in f["timeseries"]}
        out.update({f"snapshots/{k}": f[f"snapshots/{k}"][...] for k in ("pos", "step")})
        slot = f"checkpoint/slot{int(f['checkpoint/current'][0])}"
        out["checkpoint/pos"] = f[f"{slot}/pos"][...]
    return out


def _first_snapshot(path):
    with h5py.File(path, "r") as f:
        return f["snapshots/pos"][0]


def test_a_run_from_the_last_checkpoint_starts_at_its_state_and_is_deterministic(old, tmp_path):
    """OLD's own config: the new run's step-0 state is OLD's final checkpoint to the bit. Its
    clock starts at 0, not at OLD's step 1000 (the box strain of step n is computed from n,
    and theta's whole turns start at 0), so it is not OLD continued bit for bit by
    construction; two such runs are identical."""
    src, cfg = old
    files = [tmp_path / "a.h5", tmp_path / "b.h5"]
    for f in files:
        res = cli("run", cfg, "-q", "-o", f, "--from", src)
        assert res.exit_code == 0, res.output
        assert "box strain" not in res.output   # an integer strain: nothing moved
    assert np.array_equal(_first_snapshot(files[0]), output.read_checkpoint(src)["pos"])
    a, b = _contents(files[0]), _contents(files[1])
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k
    assert not np.array_equal(a["snapshots/pos"][-1], a["snapshots/pos"][0])   # it ran
    run = sheargear.open(files[0])
    assert run.config.result_key() == sheargear.open(src).config.result_key()
    assert run.origin == {"path": str(src), "frame": "checkpoint", "step": 1000,
                          "strain": 1.0, "box_strain": run.origin["box_strain"], "phi": 0.5,
                          "sheargear_version": sheargear.__version__}
    assert abs(run.origin["box_strain"]) < 1e-12


@pytest.mark.parametrize("frame, index", [(2, 2), (-1, 4)])
def test_frame_k_starts_at_snapshot_k(old, tmp_path, frame, index):
    """--frame 2 and --frame -1 (the last of 5 snapshots): snapshot K, bit for bit; a frame at a
    non-integer strain (0.5) says that its box strain is reset."""
    src, cfg = old
    out = tmp_path / "k.h5"
    res = cli("run", cfg, "-q", "--strain", 0.1, "--set", "transient=0.02",
              "--set", "snapshot_interval=0.05", "-o", out,
              "--from", src, "--frame", frame)
    assert res.exit_code == 0, res.output
    with h5py.File(src, "r") as f:
        want, strain = f["snapshots/pos"][index], float(f["snapshots/strain"][index])
    assert np.array_equal(_first_snapshot(out), want)
    assert ("box strain -0.5" in res.output) == (index == 2)
    origin = sheargear.open(out).origin
    assert origin["frame"] == index and origin["strain"] == strain


def _crossed(system, pos):
    return ref.spine_distances(system, pos, 0.0, cut=CROSS_TOL)


@pytest.mark.parametrize("phi", [0.6, 0.4])
def test_rescale_reaches_the_new_phi_exactly_without_crossed_spines(old, tmp_path, phi):
    """--rescale to a higher and a lower phi: the new run's box is System(phi)'s to the bit,
    its start has every particle in it and no crossed spines (brute force over all images)."""
    src, cfg = old
    out = tmp_path / "r.h5"
    res = cli("run", cfg, "-q", "--strain", 0.05, "--set", "transient=0.01",
              "--set", "snapshot_interval=0.01", "--phi", phi,
              "-o", out, "--from", src, "--rescale")
    assert res.exit_code == 0, res.output
    run = sheargear.open(out)
    system = run.config.system()
    assert run.config.phi == phi and run.L == system.L
    assert float(system.areas.sum()) / system.L**2 == pytest.approx(phi, rel=1e-15)
    start = _first_snapshot(out)
    assert np.all((start[:, :2] >= 0.0) & (start[:, :2] < system.L))
    assert _crossed(system, start) == []
    assert run.origin["phi"] == 0.5


def _refused(res, text, out):
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.splitlines() if line]
    assert len(lines) == 1 and lines[0].startswith("error: ") and text in lines[0], res.output
    assert not os.path.exists(out)


def test_another_phi_is_refused_without_rescale(old, tmp_path):
    src, cfg = old
    out = tmp_path / "x.h5"
    _refused(cli("run", cfg, "-q", "--phi", 0.6, "-o", out, "--from", src),
             "is at phi = 0.5, this run at phi = 0.6; give --rescale", out)


@pytest.mark.parametrize("change, text", [
    (("--set", "N=20"), "N: 16 there, 20 here"),
    (("--set", "shape.beta=0.25"), "beta: 0.25} here"),
    (("--set", "mixture=[{D: 1, fraction: 0.5}, {D: 1.4, fraction: 0.5}]"), "mixture: "),
])
def test_other_particles_are_refused(old, tmp_path, change, text):
    src, cfg = old
    out = tmp_path / "x.h5"
    _refused(cli("run", cfg, "-q", *change, "-o", out, "--from", src), text, out)


def test_bad_sources_and_frames_are_refused(old, tmp_path):
    src, cfg = old
    out = tmp_path / "x.h5"
    _refused(cli("run", cfg, "-o", out, "--from", cfg), "not a sheargear run file", out)
    _refused(cli("run", cfg, "-o", out, "--from", tmp_path / "none.h5"), "no such file", out)
    _refused(cli("run", cfg, "-o", out, "--from", src, "--frame", 5),
             "--frame = 5: out of range: ", out)
    _refused(cli("run", cfg, "-o", out, "--from", src, "--frame", -6),
             "--frame = -6: out of range: ", out)
    _refused(cli("run", cfg, "-o", out, "--frame", 1), "--frame = given without --from", out)
    _refused(cli("run", cfg, "-o", out, "--rescale"),
             "--rescale = given without --from: it rescales the state", out)
    _refused(cli("run", cfg, "-o", out, "--from", src, "--resume"), "not with --resume", out)
    _refused(cli("run", cfg, "-o", out, "--from", src, "--extend-to", 2), "not with --extend",
             out)


@pytest.mark.parametrize("config", ["{shape: [", yaml.safe_dump(TINY)])
def test_a_corrupted_source_is_refused(tmp_path, config):
    """A file with sheargear's root attributes but a config that is not YAML, or a config and
    none of the datasets: one line, nothing written."""
    bad = tmp_path / "bad.h5"
    with h5py.File(bad, "w") as f:
        f.attrs["sheargear_version"] = "0"
        f.attrs["config"] = config
    cfg = write_config(tmp_path / "c.yaml", output=str(tmp_path / "x.h5"))
    _refused(cli("run", cfg, "--from", bad), "cannot be read as a run to start from",
             tmp_path / "x.h5")


def test_frame_of_a_run_without_snapshots_is_refused(tmp_path, warm):
    cfg = write_config(tmp_path / "n.yaml", output=str(tmp_path / "n.h5"), strain=0.02,
                       transient=0.01, snapshot_interval=None)
    assert cli("run", cfg, "-q").exit_code == 0
    out = tmp_path / "x.h5"
    _refused(cli("run", cfg, "-o", out, "--from", tmp_path / "n.h5", "--frame", 0),
             "holds no snapshots", out)


def test_the_source_is_never_the_output(old):
    src, cfg = old
    before = os.path.getmtime(src)
    res = cli("run", cfg, "--force", "--from", src)
    assert res.exit_code == 2 and "is this run's output" in res.output
    assert os.path.getmtime(src) == before


def test_a_state_with_crossed_spines_is_not_rescaled(tmp_path, warm):
    """Particle 1 put on particle 0, turned by 0.3 rad: their spines cross, as many arm pairs as
    the brute force counts, and --rescale refuses to carry them into the new box."""
    cfg = load_config({**TINY, "output": str(tmp_path / "old.h5")})
    system = cfg.system()
    pos = initial.random_state(system, 1)
    pos[1] = pos[0] + [0.0, 0.0, 0.3]
    n = len(_crossed(system, pos))
    assert n > 0
    src = start.Source(str(tmp_path / "old.h5"), None, pos, 0, 0.0, 0.0, cfg, "0")
    new = cfg.with_overrides([("phi", 0.6)]).system()
    with pytest.raises(ConfigError, match=f"has {n} crossed arm pairs"):
        start.Start(src).positions(new, log=lambda msg: None)


def test_a_ladder_point_records_its_predecessor(old, tmp_path, monkeypatch):
    """A sweep's ladder point (execute_point, as a worker runs it) starts from its
    predecessor's final checkpoint through the same start and records it in from.*."""
    from sheargear.sweep import executor
    monkeypatch.setattr(executor, "_STOP", False)   # a worker's stop flag, set by signal tests
    src, _ = old
    cfg = load_config({**TINY, "gamma_dot": 0.02, "strain": 0.2, "snapshot_interval": 0.05,
                       "output": str(tmp_path / "next.h5")})
    spec = {"index": 1, "name": "next", "config": cfg.to_dict(), "mode": "new", "attempt": 1,
            "threads": 1, "log": str(tmp_path / "sweep.log"), "initial_from": str(src),
            "scale": 1.0}
    assert sweep.execute_point(spec)["status"] == "complete"
    assert np.array_equal(_first_snapshot(tmp_path / "next.h5"),
                          output.read_checkpoint(src)["pos"])
    origin = sheargear.open(tmp_path / "next.h5").origin
    assert origin["path"] == str(src) and origin["frame"] == "checkpoint"


def test_the_reader_gives_the_last_checkpoint_as_written(old):
    """RunFile.last_state: the current checkpoint slot's positions and its step (meta[0]),
    as h5py reads them."""
    src, _ = old
    with h5py.File(src, "r") as f:
        slot = f[f"checkpoint/slot{int(f['checkpoint/current'][0])}"]
        want_pos, want_step = slot["pos"][...], int(slot["meta"][0])
    pos, step = sheargear.open(src).last_state
    assert np.array_equal(pos, want_pos) and step == want_step == 1000
