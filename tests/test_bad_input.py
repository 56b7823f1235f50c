"""bad input through the real `sheargear run`: exit 2, one line, nothing written.

Every case asserts, through click's CliRunner on sheargear.cli.main (and a real subprocess for
a few, where stderr, exit status and file permissions are the operating system's): exit code
2; exactly one non-empty line of output, ``error: <key> = <value>: <what is allowed>``, that
names the key, the value and what is allowed; no traceback; and the directory that holds the
config and the output byte for byte as before (listing, modes, contents, mtimes). Valid
neighbours of the refused values (N = 1, the largest dt, the smallest N) are run to show that
the line is drawn in the right place.
"""

import os
import shutil
import stat
import subprocess
import sys

import h5py
import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from sheargear.cli import main
from sheargear.config import load_config
from sheargear.model import shapes
from sheargear.model.limits import min_particles, stability_bound
from sheargear.model.system import Species
from sheargear.runs import output

TINY = {
    "shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16, "phi": 0.5,
    "gamma_dot": 0.01, "dt": 0.02, "integrator": "heun", "strain": 0.2, "transient": 0.05,
    "sample_interval": 0.002, "snapshot_interval": 0.05, "seed": 4,
}
CROSS = shapes.cross(4.0, beta=0.5)


def write_config(d, name="run.yaml", **changes):
    """TINY with changes (value None deletes the key), writing to d/run.h5."""
    cfg = dict(TINY, output=str(d / "run.h5"))
    for k, v in changes.items():
        if v is None:
            cfg.pop(k, None)
        else:
            cfg[k] = v
    path = d / name
    path.write_text(yaml.safe_dump(cfg))
    return path


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def snapshot(d):
    """Everything below d that a run could change: names, kinds, modes, bytes, mtimes."""
    out = {}
    for p in sorted(d.rglob("*")):
        st = p.lstat()
        body = None if p.is_dir() else p.read_bytes()
        out[str(p.relative_to(d))] = (stat.S_IFMT(st.st_mode), stat.S_IMODE(st.st_mode), body,
                                      None if p.is_dir() else st.st_mtime_ns)
    return out


def assert_one_line(text, key, value, allowed):
    assert "Traceback" not in text, text
    lines = [line for line in text.splitlines() if line.strip()]
    assert len(lines) == 1, text
    line = lines[0]
    assert line.startswith("error: "), line
    assert f"{key} = " in line, line
    assert value in line, line
    for phrase in [allowed] if isinstance(allowed, str) else allowed:
        assert phrase in line, line
    return line


def refuse(tmp_path, args, key, value, allowed):
    """Run `sheargear run *args -q` and check exit 2, the one line, and nothing changed."""
    before = snapshot(tmp_path)
    res = cli("run", *args, "-q")
    assert res.exit_code == 2, res.output
    line = assert_one_line(res.output, key, value, allowed)
    assert snapshot(tmp_path) == before
    return line


def refuse_subprocess(tmp_path, args, key, value, allowed, **kw):
    before = snapshot(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "sheargear.cli", "run", *map(str, args), "-q"],
                          capture_output=True, text=True, timeout=120, check=False, **kw)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert proc.stdout == ""
    line = assert_one_line(proc.stderr, key, value, allowed)
    assert snapshot(tmp_path) == before
    return line


# ----------------------------------------------------------------------------------------------
# The config file and its keys
# ----------------------------------------------------------------------------------------------

def _yaml_text(tmp_path, text):
    path = tmp_path / "run.yaml"
    path.write_text(text)
    return path


# (id, changes to TINY, key, value as printed, what is allowed)
CONFIG_CASES = [
    ("unknown-key", {"gamma_dt": 1}, "gamma_dt", "1", "did you mean 'gamma_dot'?"),
    ("wrong-type-phi", {"phi": "dense"}, "phi", "'dense'", "a number in (0, 1)"),
    ("wrong-type-shape", {"shape": "cross"}, "shape", "'cross'", "must be a mapping"),
    ("unknown-shape", {"shape": {"name": "star"}}, "shape.name", "'star'",
     "one of disk, rod, cross, staple, custom"),
    ("phi-zero", {"phi": 0}, "phi", "0", "a number in (0, 1)"),
    ("phi-negative", {"phi": -0.1}, "phi", "-0.1", "a number in (0, 1)"),
    ("phi-one", {"phi": 1.0}, "phi", "1.0", "a number in (0, 1)"),
    ("gamma-dot-negative", {"gamma_dot": -0.01}, "gamma_dot", "-0.01", "a number >= 0"),
    ("gamma-dot-zero-with-strain", {"gamma_dot": 0}, "strain", "0.2", "`time`"),
    ("time-while-shearing", {"time": 10.0}, "time", "10.0", "only for gamma_dot = 0"),
    ("dt-zero", {"dt": 0}, "dt", "0", "a number > 0"),
    ("dt-negative", {"dt": -0.02}, "dt", "-0.02", "a number > 0"),
    ("dt-above-stability-bound", {"dt": 1.0}, "dt", "1.0",
     [f"<= {stability_bound(CROSS):.4g}", "stability bound"]),
    ("N-zero", {"N": 0}, "N", "0", "an integer >= 1"),
    ("N-negative", {"N": -16}, "N", "-16", "an integer >= 1"),
    ("N-not-integer", {"N": 16.5}, "N", "16.5", "an integer >= 1"),
    ("N-text", {"N": "16"}, "N", "'16'", "an integer >= 1"),
    ("N-bool", {"N": True}, "N", "True", "an integer >= 1"),
    ("beta-zero", {"shape": {"name": "cross", "beta": 0.0}}, "shape.beta", "0.0", "(0, 1]"),
    ("beta-above-one", {"shape": {"name": "cross", "beta": 1.5}}, "shape.beta", "1.5", "(0, 1]"),
    ("beta-missing", {"shape": {"name": "cross"}}, "shape.beta", "<missing>", "must be given"),
    ("alpha-negative-rod", {"shape": {"name": "rod", "alpha": -1.0}}, "shape.alpha", "-1.0",
     ">= 0"),
    ("alpha-negative-cross", {"shape": {"name": "cross", "alpha": -1.0, "beta": 0.5}},
     "shape.alpha", "-1.0", "> 0"),
    ("shape-extra-parameter", {"shape": {"name": "rod", "beta": 0.5}}, "shape.beta", "0.5",
     "not a key of a rod shape"),
    ("custom-arms-empty", {"shape": {"name": "custom", "arms": []}}, "shape.arms", "[]",
     "at least one arm"),
    ("custom-arms-duplicate", {"shape": {"name": "custom", "arms": [[0, 0, 2, 0], [2, 0, 0, 0]]}},
     "shape.arms[1]", "(2.0, 0.0, 0.0, 0.0)", "must not duplicate arms[0]"),
    ("custom-arm-on-spine", {"shape": {"name": "custom",
                                       "arms": [[0, 0, 3, 0], [1, 0, 2, 0]]}},
     "shape.arms[1]", "(1.0, 0.0, 2.0, 0.0)", "must not lie on the spine of arms[0]"),
    ("custom-arm-malformed", {"shape": {"name": "custom", "arms": [[0, 0, 1]]}},
     "shape.arms[0]", "[0, 0, 1]", "4 numbers"),
    ("mixture-fractions-sum", {"mixture": [{"D": 1.0, "fraction": 0.5},
                                           {"D": 1.4, "fraction": 0.4}]},
     "mixture", "[0.5, 0.4]", ["must sum to 1", "sum to 0.9"]),
    ("mixture-D-zero", {"mixture": [{"D": 0.0, "fraction": 1.0}]}, "mixture[0].D", "0.0",
     "a number > 0"),
    ("box-too-small", {"N": 2}, "N", "2",
     [f"use N >= {min_particles(CROSS, (Species(),), 0.5)} at phi = 0.5", "4 R_max"]),
    ("transient-equals-strain", {"transient": 0.2}, "transient", "0.2", "[0, 0.2)"),
    ("transient-beyond-strain", {"transient": 5.0}, "transient", "5.0", "[0, 0.2)"),
    ("sample-interval-below-a-step", {"sample_interval": 1e-5}, "sample_interval", "1e-05",
     "one step's strain (gamma_dot*dt = 0.0002)"),
    ("snapshot-interval-beyond-total", {"snapshot_interval": 1.0}, "snapshot_interval", "1.0",
     "the total strain (0.2)"),
    ("unknown-integrator", {"integrator": "rk4"}, "integrator", "'rk4'", "one of 'euler', 'heun'"),
    # a percentile that is not offered: the line lists the ones that are
    ("error-norm-unlisted-percentile", {"integrator": "rkc", "dt": None, "error_norm": "p98"},
     "error_norm", "'p98'", "one of 'rms', 'max', 'p90', 'p95', 'p99'"),
    # a key of one scheme given to another, and beyond its range
    ("rkc-damping-on-heun", {"rkc_damping": 5}, "rkc_damping", "5",
     "only applies to integrator: rkc"),
    ("rkc-damping-above-range", {"integrator": "rkc", "dt": None, "rkc_damping": 60},
     "rkc_damping", "60", "a number in [0, 50]"),
    # the damping sets rkc's bound: beta(RKC_STAGES_MAX) at eps = 5 over the spectral bound
    ("dt-above-the-damped-rkc-bound", {"integrator": "rkc", "dt": 300.0, "rkc_damping": 5},
     "dt", "300.0", [f"<= {stability_bound(CROSS, (Species(),), 'rkc', 5.0):.4g}",
                     "rkc stability bound for this shape and mixture at rkc_damping = 5 "]),
    # beyond the adaptive bound: the line says what stability: measured allows
    ("dt-above-the-adaptive-bound", {"integrator": "adaptive", "dt": 0.5}, "dt", "0.5",
     [f"<= {stability_bound(CROSS, (Species(),), 'adaptive'):.4g}",
      "stability: measured lets the measured spectral radius limit the steps"]),
    ("stability-on-heun", {"stability": "measured"}, "stability", "'measured'",
     "only applies to integrator: adaptive"),
    ("seed-negative", {"seed": -1}, "seed", "-1", "an integer in [0, 2^63)"),
    ("threads-negative", {"threads": -2}, "threads", "-2", "an integer >= 0"),
    ("checkpoint-minutes-zero", {"checkpoint": {"minutes": 0}}, "checkpoint.minutes", "0",
     "a number > 0"),
    ("output-empty", {"output": " "}, "output", "' '", "a non-empty path"),
    ("custom-arms-overlapping-collinear",
     {"shape": {"name": "custom", "arms": [[0, 0, 2, 0], [1, 0, 3, 0]]}},
     "shape.arms[1]", "(1.0, 0.0, 3.0, 0.0)",
     ["must not overlap arms[0] along one line", "the single arm [0, 0, 3, 0]"]),
    # ~1.3 PB of arrays: no machine running these tests holds them
    ("N-beyond-memory", {"N": 10**12}, "N", "1000000000000",
     ["PiB for the simulation's arrays", "more than this machine's", "use N <= "]),
    ("n-steps-beyond-int64", {"gamma_dot": 1e-18}, "gamma_dot", "1e-18",
     ["n_steps = strain / (gamma_dot*dt) = 0.2 / 2e-20 = 1e+19", "64-bit step counter"]),
    ("strain-per-step", {"gamma_dot": 1e3}, "dt", "0.02",
     ["strain per step gamma_dot*dt = 20, more than the 0.04 allowed", "use dt <= 4e-05"]),
]

# the cases whose refusal `sheargear validate` must repeat word for word
VALIDATE_CASES = ("custom-arms-overlapping-collinear", "N-beyond-memory",
                  "n-steps-beyond-int64", "strain-per-step", "dt-above-stability-bound",
                  "box-too-small")


@pytest.mark.parametrize("changes, key, value, allowed",
                         [pytest.param(*c[1:], id=c[0]) for c in CONFIG_CASES])
def test_bad_config_value(tmp_path, changes, key, value, allowed):
    refuse(tmp_path, [write_config(tmp_path, **changes)], key, value, allowed)


@pytest.mark.parametrize("changes, key, value, allowed",
                         [pytest.param(*c[1:], id=c[0]) for c in CONFIG_CASES
                          if c[0] in VALIDATE_CASES])
def test_validate_refuses_what_run_refuses(tmp_path, changes, key, value, allowed):
    cfg = write_config(tmp_path, **changes)
    line = refuse(tmp_path, [cfg], key, value, allowed)
    before = snapshot(tmp_path)
    res = cli("validate", cfg)
    assert res.exit_code == 2, res.output
    assert assert_one_line(res.output, key, value, allowed) == line
    assert snapshot(tmp_path) == before


def test_alias_bomb_in_the_config(tmp_path):
    # "billion laughs": 10 levels of 10 aliases, 10^10 leaves in < 1 kB of YAML; the error
    # shows a bounded repr, which the whole repr (~70 GB) would never reach
    nested = ["&a0 [" + ", ".join(["lol"] * 10) + "]"]
    nested += [f"&a{k} [" + ", ".join([f"*a{k - 1}"] * 10) + "]" for k in range(1, 10)]
    text = yaml.safe_dump(dict(TINY, output=str(tmp_path / "run.h5"), N=0)).replace(
        "N: 0", "N: [" + ", ".join(nested) + "]")
    path = _yaml_text(tmp_path, text)
    assert path.stat().st_size < 1000
    line = refuse(tmp_path, [path], "N", "[['lol', 'lol'", "must be an integer >= 1")
    assert len(line) < 250
    res = cli("validate", path)
    assert res.exit_code == 2 and res.output.strip() == line


@pytest.mark.parametrize("text, allowed", [
    pytest.param("shape: {name: cross, beta: 0.5\nN: 16\n", "is not valid YAML", id="syntax"),
    pytest.param("shape: {name: cross, beta: 0.5}\nN: 16\nN: 32\n", "duplicate key 'N'",
                 id="duplicate-key"),
    pytest.param("\tN: 16\n", "is not valid YAML", id="tab-indent"),
])
def test_yaml_that_does_not_parse(tmp_path, text, allowed):
    path = _yaml_text(tmp_path, text)
    refuse(tmp_path, [path], "<file>", str(path), [allowed, "line "])


def test_yaml_that_is_not_a_mapping(tmp_path):
    refuse(tmp_path, [_yaml_text(tmp_path, "- 1\n- 2\n")], "<top level>", "[1, 2]",
           "must be a mapping")


def test_a_sweep_file_given_as_a_run_config_points_to_sweep(tmp_path):
    text = "base: {shape: {name: disk}, N: 16, phi: 0.5, gamma_dot: 0.01, strain: 1}\n" \
           "axes: {phi: [0.5, 0.6]}\n"
    line = refuse(tmp_path, [_yaml_text(tmp_path, text)], "<top level>", "['axes', 'base']",
                  "keys of a sweep file")
    assert "sheargear sweep FILE" in line


def test_missing_config_file(tmp_path):
    path = tmp_path / "nope.yaml"
    refuse(tmp_path, [path], "<file>", str(path), "no such file")


def test_binary_config_file(tmp_path):
    """A run's HDF5 file given as the config: said in words, not as a codec error."""
    path = tmp_path / "run.h5"
    path.write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(range(256)))
    refuse(tmp_path, [path], "<file>", str(path), "is not a YAML file (not text")


def test_missing_required_key(tmp_path):
    refuse(tmp_path, [write_config(tmp_path, N=None)], "N", "<missing>", "is required")


@pytest.mark.parametrize("option, allowed", [
    pytest.param("phi", "must be KEY=VALUE", id="no-equals"),
    pytest.param("=0.5", "KEY must be a dotted key", id="no-key"),
    pytest.param("shape..beta=1", "KEY must be a dotted key", id="empty-part"),
    pytest.param("phi=[0.5", "VALUE is not valid YAML", id="bad-yaml-value"),
])
def test_bad_set_option(tmp_path, option, allowed):
    refuse(tmp_path, [write_config(tmp_path), "--set", option], "--set", repr(option), allowed)


def test_set_option_reaching_into_a_number(tmp_path):
    refuse(tmp_path, [write_config(tmp_path), "--set", "phi.x=1"], "phi.x", "1",
           "not a mapping")


def test_threads_above_the_core_count(tmp_path):
    import numba
    n = numba.config.NUMBA_NUM_THREADS
    refuse(tmp_path, [write_config(tmp_path), "--threads", n + 1], "threads", str(n + 1),
           f"at most {n} on this machine")


def test_phi_beyond_random_placement_is_reached_by_compression(warm, tmp_path):
    # Staples at phi = 0.85: random sequential addition without crossing spines stalls near
    # 0.8 (N = 64); the run starts instead from a placement at low phi compressed to 0.85
    # (preparation.prepare_state), whose spines a brute-force search finds uncrossed
    from reference import spine_distances
    cfg = write_config(tmp_path, shape={"name": "staple", "alpha": 4.0}, N=64, phi=0.85,
                       strain=0.002, transient=0.0, sample_interval=0.001,
                       snapshot_interval=0.001)
    res = cli("run", cfg, "-q")
    assert res.exit_code == 0, res.output
    pos = output.read_snapshots(tmp_path / "run.h5")[0][0]
    system = load_config(str(cfg)).system()
    assert not [p for p in spine_distances(system, pos, 0.0, 1e-9) if p[4] == 0.0]


def test_phi_that_cannot_be_reached_is_refused(warm, tmp_path, monkeypatch):
    # a compression that runs out of box steps stops with its reason; nothing is written
    from sheargear.model import preparation
    monkeypatch.setattr(preparation, "MAX_STEPS", 2)
    cfg = write_config(tmp_path, shape={"name": "staple", "alpha": 4.0}, N=64, phi=0.9)
    line = refuse(tmp_path, [cfg], "phi", "0.9", ["cannot be reached without crossing spines",
                                                  "compression from phi", "lower it"])
    assert line.count("phi = 0.9") == 1


# ----------------------------------------------------------------------------------------------
# The output path
# ----------------------------------------------------------------------------------------------

def test_output_directory_missing(tmp_path):
    out = tmp_path / "no" / "such" / "run.h5"
    refuse(tmp_path, [write_config(tmp_path, output=str(out))], "output", str(out),
           "does not exist")


def test_output_is_a_directory(tmp_path):
    (tmp_path / "out.h5").mkdir()
    refuse(tmp_path, [write_config(tmp_path, output=str(tmp_path / "out.h5"))], "output",
           str(tmp_path / "out.h5"), "is a directory")


def test_summary_path_is_a_directory(tmp_path):
    # the CSV beside the file is written at the very end: refuse before running, not after
    (tmp_path / "run.h5.summary.csv").mkdir()
    refuse(tmp_path, [write_config(tmp_path)], "output", str(tmp_path / "run.h5"),
           "run.h5.summary.csv")


def _make_unwritable(d):
    """chmod a-w, and as root (whom modes do not stop) the immutable attribute; returns an
    undo function, or None when the directory cannot be made unwritable for this user."""
    d.chmod(0o555)
    if os.geteuid() != 0:
        return lambda: d.chmod(0o755)
    chattr = shutil.which("chattr")
    if chattr and subprocess.run([chattr, "+i", str(d)], capture_output=True,
                                 check=False).returncode == 0:
        def undo():
            subprocess.run([chattr, "-i", str(d)], check=True)
            d.chmod(0o755)
        return undo
    d.chmod(0o755)
    return None


def test_output_directory_read_only(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    cfg = write_config(tmp_path, output=str(ro / "run.h5"))
    undo = _make_unwritable(ro)
    if undo is None:
        pytest.skip("running as root where chattr +i is not supported: see the /proc case")
    try:
        # os.access says "writable" to root even here: the driver must try it
        refuse_subprocess(tmp_path, [cfg], "output", str(ro / "run.h5"), "not writable")
    finally:
        undo()


def test_output_directory_where_files_cannot_be_created(tmp_path):
    # /proc: os.access(W_OK) is True for root, yet no file can be created in it
    assert not os.path.exists("/proc/run.h5")
    cfg = write_config(tmp_path, output="/proc/run.h5")
    refuse(tmp_path, [cfg], "output", "/proc/run.h5", "not writable")
    assert not os.path.exists("/proc/run.h5")


def test_output_not_written_by_sheargear(tmp_path):
    (tmp_path / "run.h5").write_bytes(b"precious")
    refuse(tmp_path, [write_config(tmp_path), "--force"], "output", str(tmp_path / "run.h5"),
           "never overwritten")


@pytest.fixture
def finished(warm, tmp_path):
    """A complete tiny run in tmp_path/run.h5 and its config."""
    cfg = write_config(tmp_path)
    assert cli("run", cfg, "-q").exit_code == 0
    return cfg, tmp_path / "run.h5"


@pytest.fixture
def interrupted(finished):
    """The tiny run marked as interrupted at its last checkpoint (what SIGTERM leaves)."""
    cfg, path = finished
    output.set_status(path, "interrupted")
    return cfg, path


def test_output_exists_complete(tmp_path, finished):
    cfg, path = finished
    refuse(tmp_path, [cfg], "output", str(path), ["complete run", "--force"])
    refuse(tmp_path, [cfg, "--resume"], "output", str(path), ["complete run", "--force"])


def test_output_exists_interrupted(tmp_path, interrupted):
    cfg, path = interrupted
    refuse(tmp_path, [cfg], "output", str(path), ["unfinished run", "--resume", "--force"])


def test_resume_and_force_together(tmp_path, interrupted):
    # --force would discard the checkpoint that --resume asks to continue: neither happens
    cfg, path = interrupted
    refuse(tmp_path, [cfg, "--resume", "--force"], "--force", "given with --resume",
           ["use one of them", "--resume continues", "--force discards"])
    refuse(tmp_path, [cfg, "--force", "--resume"], "--force", "given with --resume",
           "use one of them")
    assert output.read_checkpoint(path)["step"] > 0


def test_resume_with_another_config(tmp_path, interrupted):
    cfg, path = interrupted
    refuse(tmp_path, [cfg, "--resume", "--phi", "0.51"], "output", str(path),
           ["another config", "phi: 0.5 there, 0.51 here"])


def test_resume_with_another_rkc_damping(warm, tmp_path):
    """The damping changes the trajectory: a checkpoint of the default one is not resumed
    with another (nor one of 5 without it)."""
    cfg = write_config(tmp_path, integrator="rkc", dt=None)
    assert cli("run", cfg, "-q").exit_code == 0
    output.set_status(tmp_path / "run.h5", "interrupted")
    refuse(tmp_path, [cfg, "--resume", "--set", "rkc_damping=5"], "output",
           str(tmp_path / "run.h5"), ["another config", "rkc_damping: None there, 5.0 here"])


def test_resume_with_another_stability(warm, tmp_path):
    """The measured limit changes the steps: a checkpoint of the bound's run is not resumed
    with it."""
    cfg = write_config(tmp_path, integrator="adaptive", dt=None)
    assert cli("run", cfg, "-q").exit_code == 0
    output.set_status(tmp_path / "run.h5", "interrupted")
    refuse(tmp_path, [cfg, "--resume", "--set", "stability=measured"], "output",
           str(tmp_path / "run.h5"), ["another config", "stability: None there, 'measured' here"])


def _corrupt_bytes(path, where, data):
    with open(path, "r+b") as fh:
        fh.seek(where)
        fh.write(data)


def _checkpoint_slot(path):
    with h5py.File(path, "r") as f:
        return int(f["checkpoint/current"][0])


def _dataset_offset(path, name):
    with h5py.File(path, "r") as f:
        ds = f[name]
        if ds.chunks is None:
            return ds.id.get_offset()
        return ds.id.get_chunk_info(0).byte_offset


def _edit(path, fn):
    with h5py.File(path, "a", libver="latest") as f:
        fn(f, f"checkpoint/slot{int(f['checkpoint/current'][0])}")


CORRUPTIONS = {
    # bytes of the file
    "superblock": lambda p: _corrupt_bytes(p, 0, b"\0" * 16),
    "truncated": lambda p: os.truncate(p, os.path.getsize(p) // 2),
    # plausible values where the checkpoint's positions are stored: only a checksum sees it
    "pos-bytes": lambda p: _corrupt_bytes(
        p, _dataset_offset(p, f"checkpoint/slot{_checkpoint_slot(p)}/pos"),
        np.full(3, 0.5).tobytes()),
    # the checkpoint datasets
    "pos-nan": lambda p: _edit(p, lambda f, s: f[f"{s}/pos"].__setitem__((0, 0), np.nan)),
    "pos-outside-box": lambda p: _edit(p, lambda f, s: f[f"{s}/pos"].__setitem__((3, 1), -1e6)),
    "pos-wrong-shape": lambda p: _edit(p, lambda f, s: (
        f.__delitem__(f"{s}/pos"), f.create_dataset(f"{s}/pos", data=np.zeros((15, 3))))),
    "pos-missing": lambda p: _edit(p, lambda f, s: f.__delitem__(f"{s}/pos")),
    "meta-negative": lambda p: _edit(p, lambda f, s: f[f"{s}/meta"].__setitem__(0, -5)),
    "meta-beyond-run": lambda p: _edit(p, lambda f, s: f[f"{s}/meta"].__setitem__(0, 10**9)),
    "meta-more-samples-than-stored": lambda p: _edit(
        p, lambda f, s: f[f"{s}/meta"].__setitem__(1, 10**6)),
    "pointer": lambda p: _edit(p, lambda f, s: f["checkpoint/current"].__setitem__(0, 7)),
    "config-attribute": lambda p: _edit(p, lambda f, s: f.attrs.__setitem__("config", "{: [")),
}


@pytest.mark.parametrize("how", sorted(CORRUPTIONS))
def test_resume_from_a_corrupted_checkpoint(tmp_path, interrupted, how):
    cfg, path = interrupted
    CORRUPTIONS[how](path)
    refuse(tmp_path, [cfg, "--resume"], "output", str(path),
           "corrupted" if how not in ("superblock", "truncated") else "cannot be read")


def test_corrupted_checkpoint_in_a_real_process(tmp_path, interrupted):
    cfg, path = interrupted
    CORRUPTIONS["pos-bytes"](path)
    refuse_subprocess(tmp_path, [cfg, "--resume"], "output", str(path), "corrupted")


# ----------------------------------------------------------------------------------------------
# The valid neighbours of the refused values
# ----------------------------------------------------------------------------------------------

def test_one_particle_is_accepted(warm, tmp_path):
    # N = 1 needs a box larger than 4 R_max = 10 D: phi = 0.05 gives L = 11.5 D
    cfg = write_config(tmp_path, N=1, phi=0.05)
    res = cli("run", cfg, "-q")
    assert res.exit_code == 0, res.output
    with h5py.File(tmp_path / "run.h5", "r") as f:
        assert f.attrs["status"] == "complete"
        assert f["timeseries/energy"].shape == (101,)
        assert np.all(f["timeseries/energy"][...] == 0.0)


def test_smallest_N_and_largest_dt_are_accepted(warm, tmp_path):
    N = min_particles(CROSS, (Species(),), 0.5)
    dt = stability_bound(CROSS)
    cfg = write_config(tmp_path, N=N, dt=dt, strain=10 * 0.01 * dt, transient=0.0,
                       sample_interval=0.01 * dt, snapshot_interval=None)
    res = cli("run", cfg, "-q")
    assert res.exit_code == 0, res.output
    ck = output.read_checkpoint(tmp_path / "run.h5")
    assert ck["step"] == 10 and np.all(np.isfinite(ck["pos"]))
