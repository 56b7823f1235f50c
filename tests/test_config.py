"""config: round trips, defaults, overrides, one test per rejected input, derived values, dt bound.

Expected values come from: the config reference, docs/config.md (defaults), Eq. (15) for L, the
shapes module's Eqs. (21)-(22) for the isolated values, system.System and
simulation.min_box_length for the box rule (independent of config's own arithmetic), and a
brute-force eigenvalue computation for the dt bound's inequality.
"""

import dataclasses
import math
import time

import numpy as np
import pytest
import yaml

from sheargear import config
from sheargear.config import ConfigError, load_config, parse_set_option
from sheargear.kernels import layout
from sheargear.model import limits, shapes
from sheargear.model.limits import Z_MAX, min_particles, stability_bound
from sheargear.model.shapes import MISSING
from sheargear.model.simulation import min_box_length
from sheargear.model.system import Species, System

FULL_YAML = """\
shape: {name: cross, alpha: 4.0, beta: 0.5}
mixture: [{D: 1.0, fraction: 0.5}, {D: 1.4, fraction: 0.5}]
N: 512
phi: 0.72
gamma_dot: 1.0e-4
dt: 0.02
integrator: heun
strain: 100.0
transient: 10.0
sample_interval: 0.01
snapshot_interval: 1.0
seed: 1
output: run.h5
threads: 0
skin: null
checkpoint: {strain: 1.0, minutes: 10.0}
"""

# integrator heun: most tests below count fixed steps of the default dt = 0.02
BASE = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 512, "phi": 0.72,
        "gamma_dot": 1e-4, "strain": 100.0, "integrator": "heun"}
BIDISPERSE = [{"D": 1.0, "fraction": 0.5}, {"D": 1.4, "fraction": 0.5}]

# The paper's scenes (Sec. 3 and Fig. 5): crosses N = 512, staples and bidisperse rods N = 1024.
PAPER_SCENES = {
    "cross0.25": ({"name": "cross", "alpha": 4.0, "beta": 0.25}, None, 512),
    "cross0.5": ({"name": "cross", "alpha": 4.0, "beta": 0.5}, None, 512),
    "cross1": ({"name": "cross", "alpha": 4.0, "beta": 1.0}, None, 512),
    "rod-bidisperse": ({"name": "rod", "alpha": 4.0}, BIDISPERSE, 1024),
    "rod": ({"name": "rod", "alpha": 4.0}, None, 1024),
    "staple": ({"name": "staple", "alpha": 4.0}, None, 1024),
    "disk-bidisperse": ({"name": "disk"}, BIDISPERSE, 1024),
    "disk": ({"name": "disk"}, None, 1024),
}


def with_(**changes):
    """BASE with top-level keys replaced; the value DROP deletes the key."""
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    for k, v in changes.items():
        if v is DROP:
            raw.pop(k, None)
        else:
            raw[k] = v
    return raw


DROP = object()


# ----------------------------------------------------------------------------------------------
# Round trips, defaults, overrides
# ----------------------------------------------------------------------------------------------

def test_full_yaml_round_trips(tmp_path):
    path = tmp_path / "run.yaml"
    path.write_text(FULL_YAML)
    cfg = load_config(path)
    assert cfg.shape == {"name": "cross", "alpha": 4.0, "beta": 0.5}
    assert cfg.mixture == (Species(1.0, 0.5), Species(1.4, 0.5))
    assert (cfg.N, cfg.phi, cfg.gamma_dot, cfg.strain, cfg.time) == (512, 0.72, 1e-4, 100.0, None)
    assert (cfg.transient, cfg.sample_interval, cfg.snapshot_interval) == (10.0, 0.01, 1.0)
    assert (cfg.checkpoint_strain, cfg.checkpoint_minutes) == (1.0, 10.0)
    again = tmp_path / "again.yaml"
    again.write_text(cfg.to_yaml())
    assert load_config(again) == cfg
    assert load_config(cfg.to_dict()) == cfg
    assert load_config(str(path)) == cfg
    assert yaml.safe_load(cfg.to_yaml()) == cfg.to_dict()
    assert hash(load_config(again)) == hash(cfg)


def test_round_trip_is_bit_exact_for_awkward_floats():
    raw = with_(phi=0.1 + 0.2 + 0.4, gamma_dot=1.0 / 3.0 * 1e-4, strain=math.pi * 10)
    cfg = load_config(raw)
    assert load_config(yaml.safe_load(cfg.to_yaml())) == cfg


def test_defaults_filled():
    cfg = load_config({"shape": {"name": "cross", "beta": 0.5}, "N": 512, "phi": 0.72,
                       "gamma_dot": 1e-4, "strain": 100.0})
    assert cfg.shape == {"name": "cross", "alpha": 4.0, "beta": 0.5}
    assert cfg.mixture == (Species(1.0, 1.0),)
    # the recommended scheme: adaptive, its largest step at the stability bound
    bound = stability_bound(shapes.cross(4.0, beta=0.5), (Species(),), "adaptive")
    assert (cfg.dt, cfg.integrator, cfg.seed, cfg.output, cfg.threads, cfg.skin, cfg.tol) == \
        (bound, "adaptive", 1, "run.h5", 0, None, None)
    assert cfg.transient == pytest.approx(10.0)           # 10 % of the strain
    assert cfg.sample_interval == 0.01                     # min(0.01, strain / 100)
    assert cfg.snapshot_interval == pytest.approx(1.0)     # strain / 100
    assert (cfg.checkpoint_strain, cfg.checkpoint_minutes) == (1.0, 10.0)
    # A single species may leave out its fraction.
    assert load_config(with_(mixture=[{"D": 1.0}])).mixture == (Species(1.0, 1.0),)


def test_fixed_step_schemes_default_to_the_papers_step():
    for integrator in ("heun", "euler"):
        assert load_config(with_(integrator=integrator, dt=DROP)).dt == 0.02


def test_short_run_defaults_never_go_below_one_step():
    cfg = load_config(with_(strain=1e-4, gamma_dot=1e-4))     # one step = 2e-6 strain
    assert cfg.sample_interval == pytest.approx(2e-6)
    assert cfg.snapshot_interval == pytest.approx(2e-6)
    assert cfg.sample_steps == 1 and cfg.n_steps == 50


def test_types_are_normalised():
    cfg = load_config(with_(N=512.0, shape={"name": "rod", "alpha": 4}, phi=1 / 2, seed=3.0))
    assert type(cfg.N) is int and cfg.N == 512
    assert type(cfg.shape["alpha"]) is float
    assert type(cfg.seed) is int


def test_runconfig_is_immutable_and_hashable():
    cfg = load_config(BASE)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.N = 3
    with pytest.raises(TypeError):
        cfg.shape["beta"] = 0.25
    assert {cfg: 1}[load_config(BASE)] == 1


def test_overrides_apply_before_validation():
    bad_beta = with_(shape={"name": "cross", "alpha": 4.0, "beta": 1.5})
    cfg = load_config(bad_beta, [("shape.beta", 0.25), ("phi", 0.6),
                                 ("mixture", BIDISPERSE), ("checkpoint.minutes", 5.0)])
    assert cfg.shape["beta"] == 0.25 and cfg.phi == 0.6 and cfg.checkpoint_minutes == 5.0
    assert cfg.mixture == (Species(1.0, 0.5), Species(1.4, 0.5))
    assert bad_beta["shape"]["beta"] == 1.5          # the source is not modified
    cfg = load_config(cfg, [("mixture[1].D", 1.2)])
    assert cfg.mixture[1] == Species(1.2, 0.5)
    assert cfg.with_overrides([("seed", 7)]).seed == 7


def test_override_to_a_bad_value_names_the_dotted_key():
    with pytest.raises(ConfigError) as err:
        load_config(BASE, [("shape.beta", 2.0)])
    assert err.value.key == "shape.beta"
    with pytest.raises(ConfigError) as err:
        load_config(BASE, [("mixture[3].D", 2.0)])
    assert err.value.key == "mixture[3].D"
    with pytest.raises(ConfigError) as err:
        load_config(BASE, [("phi.x", 2.0)])
    assert err.value.key == "phi.x" and "not a mapping" in str(err.value)


def test_overrides_from_set_options(tmp_path):
    path = tmp_path / "run.yaml"
    path.write_text(FULL_YAML)
    sets = ["shape.beta=0.25", "mixture=[{D: 1.0, fraction: 1.0}]", "gamma_dot=1e-5"]
    cfg = load_config(path, [parse_set_option(s) for s in sets])
    assert cfg.shape["beta"] == 0.25 and cfg.mixture == (Species(1.0, 1.0),)
    assert cfg.gamma_dot == 1e-5


@pytest.mark.parametrize("text, key, value", [
    ("shape.beta=0.25", "shape.beta", 0.25),
    ("N=512", "N", 512),
    ("output=runs/a b.h5", "output", "runs/a b.h5"),
    ("skin=null", "skin", None),
    ("skin=", "skin", None),
    ("snapshot_interval=.inf", "snapshot_interval", math.inf),
    ("gamma_dot=1e-4", "gamma_dot", 1e-4),           # YAML 1.2 float, text in YAML 1.1
    ("dt=2.5e-2", "dt", 0.025),
    ("mixture=[{D: 1.0, fraction: 0.5}, {D: 1.4, fraction: 0.5}]", "mixture", BIDISPERSE),
    ("mixture[1].D=1.4", "mixture[1].D", 1.4),
    ("shape.name = rod", "shape.name", "rod"),
])
def test_parse_set_option(text, key, value):
    assert parse_set_option(text) == (key, value)


@pytest.mark.parametrize("text", ["shape.beta", "=0.25", "shape..beta=1", "1x=2", "x=[1",
                                  "x=a: b: c"])
def test_parse_set_option_rejects_bad_form(text):
    with pytest.raises(ConfigError) as err:
        parse_set_option(text)
    assert err.value.key == "--set" and repr(text) in str(err.value)
    assert "\n" not in str(err.value)


def test_exponent_floats_read_as_numbers(tmp_path):
    path = tmp_path / "run.yaml"
    path.write_text(FULL_YAML.replace("1.0e-4", "1e-4").replace("100.0", "1E2"))
    cfg = load_config(path)
    assert cfg.gamma_dot == 1e-4 and cfg.strain == 100.0


def test_pair_kernel_default_is_stored_as_null():
    # auto is the default: stored as null and left out of to_dict, so that configs and sweep
    # point keys written before the key existed compare equal; a choice is part of the result
    base = load_config(BASE)
    auto = load_config(BASE, [("pair_kernel", "auto")])
    assert auto == base and auto.pair_kernel is None and "pair_kernel" not in base.to_dict()
    chosen = load_config(BASE, [("pair_kernel", "unbranched")])
    assert chosen.to_dict()["pair_kernel"] == "unbranched"
    assert load_config(chosen.to_dict()) == chosen
    assert chosen.result_key() != base.result_key()


def test_result_key():
    cfg = load_config(BASE)
    key = cfg.result_key()
    assert set(key) == set(cfg.to_dict()) - {"output", "threads", "checkpoint"}
    same = load_config(BASE, [("output", "b.h5"), ("threads", 4), ("checkpoint.strain", 2.0)])
    assert same.result_key() == key
    for change in [("seed", 2), ("dt", 0.01), ("skin", 0.3), ("shape.beta", 0.25)]:
        assert load_config(BASE, [change]).result_key() != key


def test_relaxation_uses_time():
    cfg = load_config(with_(gamma_dot=0.0, strain=DROP, time=10.0))
    assert (cfg.clock, cfg.strain, cfg.time, cfg.total) == ("time", None, 10.0, 10.0)
    assert cfg.n_steps == 500                    # time / dt
    assert cfg.transient == pytest.approx(1.0)   # [t0]
    assert cfg.sample_interval >= cfg.dt         # intervals are times, >= one step
    assert "strain" not in cfg.to_dict() and cfg.to_dict()["time"] == 10.0
    assert load_config(cfg.to_dict()) == cfg
    # Intervals are time [t0]: a 0.01 interval is shorter than one step dt = 0.02.
    with pytest.raises(ConfigError) as err:
        load_config(with_(gamma_dot=0.0, strain=DROP, time=10.0, sample_interval=0.01))
    assert err.value.key == "sample_interval"


def test_a_null_run_length_counts_as_absent():
    # `--set strain=` turns a sheared config into a relaxation; a null time is no time
    relaxed = load_config(BASE, [("gamma_dot", 0.0), ("strain", None), ("time", 10.0)])
    assert (relaxed.clock, relaxed.strain, relaxed.time) == ("time", None, 10.0)
    assert load_config(BASE, [("time", None)]) == load_config(BASE)


def test_new_integrators_are_allowed_automatically(monkeypatch):
    monkeypatch.setitem(layout.INTEGRATORS, "rk9", 99)
    cfg = load_config(with_(integrator="rk9"))
    assert cfg.integrator == "rk9"
    assert stability_bound(cfg.shape_obj(), cfg.mixture, "rk9") == \
        pytest.approx(stability_bound(cfg.shape_obj(), cfg.mixture, "euler"))


@pytest.mark.parametrize("integrator", ["adaptive", "rkc"])
@pytest.mark.parametrize("norm", list(layout.NORMS))
def test_every_error_norm_is_accepted_by_both_controlled_schemes(integrator, norm):
    assert load_config(with_(integrator=integrator, dt=None, error_norm=norm)).error_norm == norm


def test_rkc_damping_resolves_and_sets_the_stability_bound():
    """Absent or null: None in the config (the engine's layout.RKC_DAMPING), not written by
    to_dict, so configs without the key read back equal. Given: kept, read back, part of the
    result key (a resume or a sweep point compares it), and rkc's stability bound is its
    largest stage count's interval at that damping over the a-priori spectral bound (the dt
    default: below the strain-step bound at gamma_dot = 1e-4)."""
    default = load_config(with_(integrator="rkc", dt=DROP))
    assert default == load_config(with_(integrator="rkc", dt=DROP, rkc_damping=None))
    assert default.rkc_damping is None and "rkc_damping" not in default.to_dict()
    damped = load_config(with_(integrator="rkc", dt=DROP, rkc_damping=5))
    assert damped.rkc_damping == 5.0 and isinstance(damped.rkc_damping, float)
    assert load_config(yaml.safe_load(damped.to_yaml())) == damped
    assert damped.result_key() == dict(default.result_key(), rkc_damping=5.0,
                                       dt=damped.dt)
    lam = limits.spectral_bound(damped.shape_obj(), damped.mixture)
    strain_dt = limits.strain_step_bound(damped.shape_obj(), damped.mixture) / 1e-4
    for cfg, eps in ((default, layout.RKC_DAMPING), (damped, 5.0)):
        dt_max = limits.rkc_stage_bound(layout.RKC_STAGES_MAX, eps) / lam
        assert cfg.derived()["dt_max"] == pytest.approx(dt_max, rel=1e-14)
        assert cfg.dt == pytest.approx(min(dt_max, strain_dt), rel=1e-14)
    assert damped.dt < default.dt   # a stronger damping, a shorter interval
    for eps in (0, 0.0, layout.RKC_DAMPING_MAX):   # the range's closed ends
        assert load_config(with_(integrator="rkc", dt=DROP, rkc_damping=eps)).rkc_damping \
            == eps


def test_measured_stability_resolves_and_sets_the_step_cap():
    """stability: absent or null is None (the engine's "bound"), not written by to_dict; given,
    kept and part of the result key. With measured the default dt is MEASURED_DT x the
    a-priori bound and dt may reach MEASURED_DT_MAX x it; the derived dt_max stays the
    a-priori bound."""
    base = load_config(with_(integrator="adaptive", dt=DROP, gamma_dot=1e-5))
    assert base.stability is None and "stability" not in base.to_dict()
    assert base == load_config(with_(integrator="adaptive", dt=DROP, gamma_dot=1e-5,
                                     stability=None))
    bound = limits.stability_bound(base.shape_obj(), base.mixture, "adaptive")
    assert base.dt == pytest.approx(bound, rel=1e-14)
    m = load_config(with_(integrator="adaptive", dt=DROP, gamma_dot=1e-5, stability="measured"))
    assert m.stability == "measured" and load_config(yaml.safe_load(m.to_yaml())) == m
    assert m.dt == pytest.approx(limits.MEASURED_DT * bound, rel=1e-14)
    assert m.derived()["dt_max"] == pytest.approx(bound, rel=1e-14)
    assert m.result_key() == dict(base.result_key(), stability="measured", dt=m.dt)
    top = limits.MEASURED_DT_MAX * bound
    assert load_config(with_(integrator="adaptive", dt=top, gamma_dot=1e-5,
                             stability="measured")).dt == top
    with pytest.raises(ConfigError) as e:
        load_config(with_(integrator="adaptive", dt=1.01 * top, gamma_dot=1e-5,
                          stability="measured"))
    assert e.value.key == "dt" and "with stability: measured" in str(e.value)
    # at a fast rate the strain-step bound lowers the default, as for the bound
    fast = load_config(with_(integrator="adaptive", dt=DROP, gamma_dot=0.1,
                             stability="measured"))
    assert fast.dt == pytest.approx(limits.strain_step_bound(fast.shape_obj(), fast.mixture)
                                    / 0.1, rel=1e-14)


# ----------------------------------------------------------------------------------------------
# One test per rejected input
# ----------------------------------------------------------------------------------------------

SHAPE_CROSS = {"name": "cross", "alpha": 4.0, "beta": 0.5}

# (id, raw config, key, the value's repr as it must appear in the message)
BAD = [
    ("top-level-list", [1, 2], "<top level>", "[1, 2]"),
    ("top-level-none", None, "<top level>", "None"),
    ("unknown-top", with_(gama_dot=1e-4), "gama_dot", "0.0001"),
    ("unknown-shape-key", with_(shape={"name": "cross", "bta": 0.5}), "shape.bta", "0.5"),
    ("unknown-shape-key-disk", with_(shape={"name": "disk", "alpha": 4.0}), "shape.alpha",
     "4.0"),
    ("unknown-mixture-key", with_(mixture=[{"D": 1.0, "fraction": 0.5},
                                           {"D": 1.4, "frac": 0.5}]),
     "mixture[1].frac", "0.5"),
    ("unknown-checkpoint-key", with_(checkpoint={"minuts": 5.0}), "checkpoint.minuts", "5.0"),
    ("missing-shape", with_(shape=DROP), "shape", "<missing>"),
    ("missing-N", with_(N=DROP), "N", "<missing>"),
    ("missing-phi", with_(phi=DROP), "phi", "<missing>"),
    ("missing-gamma_dot", with_(gamma_dot=DROP), "gamma_dot", "<missing>"),
    ("missing-strain", with_(strain=DROP), "strain", "<missing>"),
    ("missing-time", with_(gamma_dot=0.0, strain=DROP), "time", "<missing>"),
    ("time-with-shear", with_(time=5.0), "time", "5.0"),
    ("strain-without-shear", with_(gamma_dot=0.0, time=5.0), "strain", "100.0"),
    ("missing-shape-name", with_(shape={"alpha": 4.0}), "shape.name", "<missing>"),
    ("shape-not-mapping", with_(shape="cross"), "shape", "'cross'"),
    ("N-text", with_(N="many"), "N", "'many'"),
    ("N-bool", with_(N=True), "N", "True"),
    ("N-fractional", with_(N=3.5), "N", "3.5"),
    ("N-zero", with_(N=0), "N", "0"),
    ("phi-list", with_(phi=[1]), "phi", "[1]"),
    ("phi-bool", with_(phi=True), "phi", "True"),
    ("phi-zero", with_(phi=0.0), "phi", "0.0"),
    ("phi-negative", with_(phi=-0.1), "phi", "-0.1"),
    ("phi-one", with_(phi=1.0), "phi", "1.0"),
    ("phi-nan", with_(phi=math.nan), "phi", "nan"),
    ("shape-name", with_(shape={"name": "crosss", "beta": 0.5}), "shape.name", "'crosss'"),
    ("beta-above-1", with_(shape={"name": "cross", "beta": 1.5}), "shape.beta", "1.5"),
    ("beta-zero", with_(shape={"name": "cross", "beta": 0.0}), "shape.beta", "0.0"),
    ("beta-missing", with_(shape={"name": "cross"}), "shape.beta", "<missing>"),
    ("beta-text", with_(shape={"name": "cross", "beta": "half"}), "shape.beta", "'half'"),
    ("alpha-negative", with_(shape={"name": "rod", "alpha": -1.0}), "shape.alpha", "-1.0"),
    ("custom-empty", with_(shape={"name": "custom", "arms": []}), "shape.arms", "[]"),
    ("custom-duplicate-arm",
     with_(shape={"name": "custom", "arms": [[0, 0, 2, 0], [2, 0, 0, 0]]}),
     "shape.arms[1]", "(2.0, 0.0, 0.0, 0.0)"),
    ("custom-short-arm", with_(shape={"name": "custom", "arms": [[0, 0, 2]]}),
     "shape.arms[0]", "[0, 0, 2]"),
    ("mixture-sum", with_(mixture=[{"D": 1.0, "fraction": 0.5}, {"D": 1.4, "fraction": 0.4}]),
     "mixture", "[0.5, 0.4]"),
    ("mixture-D-zero", with_(mixture=[{"D": 0.0, "fraction": 1.0}]), "mixture[0].D", "0.0"),
    ("mixture-D-negative", with_(mixture=[{"D": 1.0, "fraction": 0.5},
                                          {"D": -1.4, "fraction": 0.5}]),
     "mixture[1].D", "-1.4"),
    ("mixture-fraction-missing", with_(mixture=[{"D": 1.0, "fraction": 0.5}, {"D": 1.4}]),
     "mixture[1].fraction", "<missing>"),
    ("mixture-fraction-zero", with_(mixture=[{"D": 1.0, "fraction": 1.0},
                                             {"D": 1.4, "fraction": 0.0}]),
     "mixture[1].fraction", "0.0"),
    ("mixture-empty", with_(mixture=[]), "mixture", "[]"),
    ("mixture-entry-not-mapping", with_(mixture=[1.0]), "mixture[0]", "1.0"),
    ("gamma_dot-negative", with_(gamma_dot=-1e-4), "gamma_dot", "-0.0001"),
    ("strain-zero", with_(strain=0.0), "strain", "0.0"),
    ("dt-zero", with_(dt=0.0), "dt", "0.0"),
    ("dt-negative", with_(dt=-0.02), "dt", "-0.02"),
    ("dt-above-bound", with_(dt=10.0), "dt", "10.0"),
    ("integrator", with_(integrator="rk4"), "integrator", "'rk4'"),
    ("error-norm-unknown", with_(integrator="adaptive", dt=0.1, error_norm="l2"), "error_norm",
     "'l2'"),
    ("error-norm-on-heun", with_(error_norm="max"), "error_norm", "'max'"),
    ("error-norm-percentile-unlisted", with_(integrator="rkc", dt=None, error_norm="p98"),
     "error_norm", "'p98'"),
    ("error-norm-percentile-not-a-string", with_(integrator="rkc", dt=None, error_norm=99),
     "error_norm", "99"),
    ("rkc-damping-on-heun", with_(rkc_damping=5.0), "rkc_damping", "5.0"),
    ("stability-on-rkc", with_(integrator="rkc", dt=DROP, stability="measured"), "stability",
     "'measured'"),
    ("stability-unknown", with_(integrator="adaptive", dt=DROP, stability="spectral"),
     "stability", "'spectral'"),
    ("rkc-damping-negative", with_(integrator="rkc", dt=DROP, rkc_damping=-0.1), "rkc_damping",
     "-0.1"),
    ("rkc-damping-above-range", with_(integrator="rkc", dt=DROP, rkc_damping=50.5),
     "rkc_damping", "50.5"),
    ("rkc-damping-nan", with_(integrator="rkc", dt=DROP, rkc_damping=math.nan), "rkc_damping",
     "nan"),
    ("rkc-damping-text", with_(integrator="rkc", dt=DROP, rkc_damping="strong"), "rkc_damping",
     "'strong'"),
    ("pair-kernel-unknown", with_(pair_kernel="fast"), "pair_kernel", "'fast'"),
    ("pair-kernel-not-a-string", with_(pair_kernel=1), "pair_kernel", "1"),
    ("box-too-small", with_(N=5), "N", "5"),
    ("transient-at-strain", with_(transient=100.0), "transient", "100.0"),
    ("transient-negative", with_(transient=-1.0), "transient", "-1.0"),
    ("sample-below-step", with_(sample_interval=1e-7), "sample_interval", "1e-07"),
    ("sample-above-strain", with_(sample_interval=200.0), "sample_interval", "200.0"),
    ("snapshot-below-step", with_(snapshot_interval=1e-7), "snapshot_interval", "1e-07"),
    ("snapshot-above-strain", with_(snapshot_interval=101.0), "snapshot_interval", "101.0"),
    ("snapshot-negative", with_(snapshot_interval=-1.0), "snapshot_interval", "-1.0"),
    ("seed-negative", with_(seed=-1), "seed", "-1"),
    ("seed-fractional", with_(seed=1.5), "seed", "1.5"),
    ("seed-huge", with_(seed=2**64), "seed", str(2**64)),
    ("threads-negative", with_(threads=-1), "threads", "-1"),
    ("threads-fractional", with_(threads=2.5), "threads", "2.5"),
    ("skin-zero", with_(skin=0.0), "skin", "0.0"),
    ("skin-negative", with_(skin=-0.4), "skin", "-0.4"),
    ("output-empty", with_(output=""), "output", "''"),
    ("output-not-string", with_(output=5), "output", "5"),
    ("checkpoint-strain-zero", with_(checkpoint={"strain": 0.0}), "checkpoint.strain", "0.0"),
    ("checkpoint-minutes-negative", with_(checkpoint={"minutes": -1.0}), "checkpoint.minutes",
     "-1.0"),
    ("checkpoint-not-mapping", with_(checkpoint=5), "checkpoint", "5"),
]


@pytest.mark.parametrize("raw, key, value", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_rejected(raw, key, value):
    with pytest.raises(ConfigError) as err:
        load_config(raw)
    message = str(err.value)
    assert err.value.key == key, message
    assert value in message
    assert message.startswith(f"{key} = ")
    assert "\n" not in message


BAD_FILES = [
    ("yaml-syntax", "N: 512\nphi: [0.72\ngamma_dot: 1.0e-4\n", "line 3"),
    ("yaml-mapping-value", "N: 512\nphi: 0.7: 2\n", "line 2"),
    ("yaml-duplicate-key", FULL_YAML + "phi: 0.8\n", "duplicate key 'phi' (line 17"),
    ("yaml-tab", "N: 512\n\tphi: 0.7\n", "line 2"),
]


@pytest.mark.parametrize("text, where", [b[1:] for b in BAD_FILES], ids=[b[0] for b in BAD_FILES])
def test_rejected_yaml_file(tmp_path, text, where):
    path = tmp_path / "run.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(path)
    message = str(err.value)
    assert err.value.key == "<file>" and repr(str(path)) in message
    assert where in message and "\n" not in message


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError) as err:
        load_config(path)
    assert err.value.key == "<file>" and repr(str(path)) in str(err.value)
    assert "no such file" in str(err.value)


def test_file_top_level_not_mapping(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- N: 512\n- phi: 0.7\n")
    with pytest.raises(ConfigError) as err:
        load_config(path)
    assert err.value.key == "<top level>"
    assert "must be a mapping" in str(err.value)


def test_unknown_keys_suggest_the_closest():
    cases = [(with_(gama_dot=1e-4), "'gamma_dot'"), (with_(Phi=0.7), "'phi'"),
             (with_(shape={"name": "cross", "bta": 0.5}), "'beta'"),
             (with_(checkpoint={"minuts": 5.0}), "'minutes'"),
             (with_(shape={"name": "cros", "beta": 0.5}), "'cross'")]
    for raw, suggestion in cases:
        with pytest.raises(ConfigError) as err:
            load_config(raw)
        assert f"did you mean {suggestion}?" in str(err.value)


def test_error_attributes():
    with pytest.raises(ConfigError) as err:
        load_config(with_(phi=-0.1))
    e = err.value
    assert (e.key, e.value) == ("phi", -0.1) and isinstance(e, ValueError)
    assert str(e) == "phi = -0.1: must be a number in (0, 1)"
    with pytest.raises(ConfigError) as err:
        load_config(with_(N=DROP))
    assert err.value.value is MISSING


def test_box_error_suggests_a_working_N():
    with pytest.raises(ConfigError) as err:
        load_config(with_(N=5))
    n_min = min_particles(shapes.cross(4.0, beta=0.5), (Species(),), 0.72)
    assert f"use N >= {n_min}" in str(err.value)
    assert load_config(with_(N=n_min)).N == n_min


# ----------------------------------------------------------------------------------------------
# Derived values
# ----------------------------------------------------------------------------------------------

def test_derived_monodisperse():
    cfg = load_config(with_(strain=1.0, gamma_dot=1e-3, dt=0.03))
    d = cfg.derived()
    shape = shapes.cross(4.0, beta=0.5)
    assert d["L"] == pytest.approx(math.sqrt(512 * shape.area / 0.72), rel=1e-14)   # Eq. (15)
    assert d["L"] == cfg.system().L
    assert d["area"] == shape.area and d["C"] == shape.C
    assert d["convexity"] == shape.convexity
    # heun: every step dt, two force evaluations (predictor and corrector)
    assert d["integration_steps"] == math.ceil(1.0 / (1e-3 * 0.03)) == 33334
    assert d["force_evaluations"] == 2 * 33334
    assert d["isolated_rotation"] == pytest.approx(float(shapes.isolated_rotation(shape.C)))
    assert d["isolated_rotation"] == pytest.approx(0.5 * math.sqrt(1 - shape.C**2))
    assert d["isolated_S2"] == pytest.approx(float(shapes.isolated_order(shape.C)))
    assert d["dt_max"] == stability_bound(shape, cfg.mixture, "heun")
    # one sample every round(0.01 / 3e-5) = 333 steps after the transient of 3333 steps
    assert d["n_samples"] == (33334 - 3333) // 333


@pytest.mark.parametrize("integrator", ["adaptive", "rkc"])
def test_derived_steps_of_a_step_controller_are_the_fewest(integrator):
    """A controller chooses its steps: derived() gives the fewest, every step the largest dt,
    ceil(1.0 / (1e-3 x 0.3)) = ceil(3333.3) = 3334, and the fewest force evaluations, two a
    step (adaptive's state and predictor; rkc's s >= 2 stages)."""
    cfg = load_config(with_(strain=1.0, gamma_dot=1e-3, dt=0.3, integrator=integrator))
    d = cfg.derived()
    assert d["integration_steps"] == 3334 and d["force_evaluations"] == 2 * 3334
    assert "norm_rank" not in d   # the default norm, max, is no percentile


@pytest.mark.parametrize("norm", sorted(layout.PERCENTILES))
@pytest.mark.parametrize("N", [11, 16, 99, 100, 101, 512, 1000, 1023])
def test_percentile_norm_rank_is_numpys_inverted_cdf(N, norm):
    """On the errors 1, 2, ..., N the pQ of numpy.percentile(method="inverted_cdf") is the
    value of the order statistic the norm selects, so it is its rank; derived() gives it, and
    validate's words name it."""
    q = int(norm[1:])
    cfg = load_config(with_(N=N, phi=0.5, integrator="adaptive", error_norm=norm))
    rank = cfg.derived()["norm_rank"]
    expect = np.percentile(np.arange(1, N + 1), q, method="inverted_cdf")
    assert rank == expect
    words = config.derived.norm_text(cfg)
    assert words.startswith(f"{norm} at N = {N}: the {rank}")
    assert words.endswith(f" smallest of the {N} per-particle errors")


def test_derived_bidisperse():
    cfg = load_config(with_(shape={"name": "rod"}, mixture=BIDISPERSE, N=1024, phi=0.8))
    d = cfg.derived()
    rod = shapes.rod(4.0)
    mean_area = rod.area * (0.5 * 1.0**2 + 0.5 * 1.4**2)
    assert d["L"] == pytest.approx(math.sqrt(1024 * mean_area / 0.8), rel=1e-14)
    assert d["L"] == cfg.system().L
    assert d["mean_area"] == pytest.approx(mean_area, rel=1e-14)
    assert d["counts"] == [512, 512]
    assert d["min_L"] == min_box_length(cfg.system())


def test_n_steps_tolerates_round_off():
    # 1e-4 * 0.02 = 2.0000000000000003e-06, so 100 / it = 49999999.99999999
    assert load_config(with_(strain=100.0, gamma_dot=1e-4, dt=0.02)).n_steps == 50_000_000
    # 0.1 / (1e-6 * 0.05) = 2000000.0000000002: a plain ceil would add a step
    assert 0.1 / (1e-6 * 0.05) > 2_000_000
    assert load_config(with_(strain=0.1, gamma_dot=1e-6, dt=0.05)).n_steps == 2_000_000


@pytest.mark.parametrize("shape, mixture, phi", [
    ({"name": "cross", "beta": 0.5}, None, 0.72),
    ({"name": "staple"}, None, 0.5),
    ({"name": "rod"}, BIDISPERSE, 0.85),
    ({"name": "disk"}, [{"D": 1.0, "fraction": 0.3}, {"D": 2.0, "fraction": 0.7}], 0.8),
])
def test_min_N_is_where_the_engine_box_check_starts_to_pass(shape, mixture, phi):
    """System + simulation.min_box_length (the engine's BoxTooSmall rule) decide, not config."""
    raw = {"shape": shape, "N": 4096, "phi": phi, "gamma_dot": 1e-4, "strain": 1.0}
    if mixture:
        raw["mixture"] = mixture
    cfg = load_config(raw)
    n_min = cfg.derived()["min_N"]
    shape_obj = cfg.shape_obj()
    for N in range(n_min, n_min + 30):
        system = System(shape_obj, cfg.mixture, N, phi)
        assert system.L > min_box_length(system)
        load_config(raw, [("N", N)])
    system = System(shape_obj, cfg.mixture, n_min - 1, phi)
    if len(cfg.mixture) == 1 or len(set(system.D)) == len(cfg.mixture):
        assert system.L <= min_box_length(system)
    with pytest.raises(ConfigError):
        load_config(raw, [("N", n_min - 1)])
    # the estimate floor(phi (4 R_max)^2 / mean area) + 1, within rounding of counts
    mean_area = sum(s.fraction * s.D**2 for s in cfg.mixture) * shape_obj.area
    full = System(shape_obj, cfg.mixture, 4096, phi)   # every species present
    estimate = math.floor(phi * min_box_length(full) ** 2 / mean_area) + 1
    assert abs(n_min - estimate) <= len(cfg.mixture)


def test_huge_N_is_checked_without_building_it(monkeypatch):
    # a machine with 2^50 B = 1 PiB, which holds 1e9 crosses (memory_estimate: ~1.2 TiB)
    monkeypatch.setattr(config, "physical_memory", lambda: 2**50)
    cfg = load_config(with_(N=10**9, strain=1.0))
    start = time.perf_counter()
    d = cfg.derived()
    assert time.perf_counter() - start < 0.5
    assert d["L"] == pytest.approx(math.sqrt(10**9 * shapes.cross(4.0, beta=0.5).area / 0.72),
                                   rel=1e-12)


def test_derived_is_cheap():
    cfg = load_config(with_(N=200_000, phi=0.8, mixture=BIDISPERSE))
    cfg.derived()
    start = time.perf_counter()
    cfg.derived()
    assert time.perf_counter() - start < 0.5


# ----------------------------------------------------------------------------------------------
# The dt bound
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("integrator", ["heun", "euler"])
@pytest.mark.parametrize("scene", list(PAPER_SCENES))
def test_paper_dt_passes_for_every_paper_scene(scene, integrator):
    shape, mixture, N = PAPER_SCENES[scene]
    raw = {"shape": shape, "N": N, "phi": 0.8, "gamma_dot": 1e-5, "strain": 100.0,
           "dt": 0.02, "integrator": integrator}
    if mixture:
        raw["mixture"] = mixture
    cfg = load_config(raw)
    assert cfg.derived()["dt_max"] > 0.1 > cfg.dt      # a margin of > 5 at the paper's dt


def test_dt_10_fails_for_crosses_and_names_the_bound():
    for beta in (0.25, 0.5, 1.0):
        with pytest.raises(ConfigError) as err:
            load_config(with_(shape={"name": "cross", "beta": beta}, dt=10.0))
        bound = stability_bound(shapes.cross(4.0, beta=beta), (Species(),), "heun")
        assert err.value.key == "dt" and f"{bound:.4g}" in str(err.value)


def test_bound_closed_form_and_scaling():
    # Disks have no moment arm: lambda_1 = 1/A, dt_max = 2 / (2 Z_MAX / A) = (pi/4) / 6.
    assert stability_bound(shapes.disk()) == pytest.approx(math.pi / 24, rel=1e-12)
    cross = shapes.cross(4.0, beta=0.5)
    base = stability_bound(cross, (Species(1.0, 1.0),))
    # lambda ~ 1/D^4 of the smallest species; the large species does not matter.
    assert stability_bound(cross, (Species(0.5, 0.5), Species(1.0, 0.5))) == \
        pytest.approx(base / 16)
    assert stability_bound(cross, (Species(1.0, 0.5), Species(3.0, 0.5))) == base
    with pytest.raises(ValueError):
        stability_bound(cross, (Species(),), "leapfrog")


@pytest.mark.parametrize("shape_key", ["disk", "rod", "cross", "staple"])
def test_bound_dominates_brute_force_eigenvalues(shape_key):
    """The inequality behind stability_bound, checked on random contact networks.

    For N particles with at most Z_MAX contacts each, random normals n and contact points p
    within radius rho of each centre, build H = sum_c k_c g_c g_c^T with g_ci = (n, p_i x n),
    g_cj = -(n, p_j x n), k_c = 1/D_ij^2, and check max eig(M^1/2 H M^1/2) <= 2/dt_max (the
    bound for c = 2), for a bidisperse mixture.
    """
    shape = {"disk": shapes.disk(), "rod": shapes.rod(4.0),
             "cross": shapes.cross(4.0, beta=0.5), "staple": shapes.staple(4.0)}[shape_key]
    mixture = (Species(1.0, 0.5), Species(1.4, 0.5))
    lam_bound = 2.0 / stability_bound(shape, mixture, "euler")
    rng = np.random.default_rng(7)
    worst = 0.0
    for trial in range(30):
        N = 24
        D = rng.choice([1.0, 1.4], size=N)
        z = np.zeros(N, int)
        H = np.zeros((3 * N, 3 * N))
        for _ in range(4 * N):
            i, j = rng.choice(N, size=2, replace=False)
            if z[i] == Z_MAX or z[j] == Z_MAX:
                continue
            z[i] += 1
            z[j] += 1
            t = rng.uniform(0, 2 * np.pi)
            n = np.array([np.cos(t), np.sin(t)])
            # worst-case moment arms (|p| = rho D) half of the time
            arm = (lambda d: shape.radius * d * (1.0 if rng.random() < 0.5 else rng.random()))
            pi, pj = (arm(D[k]) * np.array([np.cos(a), np.sin(a)])
                      for k, a in ((i, rng.uniform(0, 7)), (j, rng.uniform(0, 7))))
            g = np.zeros(3 * N)
            g[3 * i: 3 * i + 3] = [n[0], n[1], pi[0] * n[1] - pi[1] * n[0]]
            g[3 * j: 3 * j + 3] = [-n[0], -n[1], -(pj[0] * n[1] - pj[1] * n[0])]
            Dij = 0.5 * (D[i] + D[j])
            H += np.outer(g, g) / Dij**2
        area = D**2 * shape.area
        inertia = D**2 * shape.inertia
        m = np.repeat(area, 3)
        m[2::3] *= inertia
        S = H / np.sqrt(np.outer(m, m))
        worst = max(worst, np.linalg.eigvalsh(S).max())
    assert worst <= lam_bound * (1 + 1e-12)
    assert worst > 0.2 * lam_bound   # and it is not absurdly loose


# ----------------------------------------------------------------------------------------------
# Memory: N is bounded by what this machine can hold
# ----------------------------------------------------------------------------------------------

def _held_bytes(sim):
    """Bytes of every distinct numpy array a Simulation and its System hold."""
    seen, total = set(), 0

    def walk(x):
        nonlocal total
        if id(x) in seen:
            return
        seen.add(id(x))
        if isinstance(x, np.ndarray):
            total += x.nbytes
        elif isinstance(x, (tuple, list)):
            for y in x:
                walk(y)

    for obj in (sim, sim.system):
        for value in vars(obj).values():
            walk(value)
    return total


@pytest.mark.parametrize("shape_key, phi, integrator", [
    ("disk", 0.85, "heun"), ("cross0.5", 0.8, "heun"), ("staple", 0.7, "heun"),
    ("star9", 0.6, "heun"), ("cross0.5", 0.8, "rkc")])
def test_memory_estimate_against_the_arrays_of_a_simulation(warm, shape_key, phi, integrator):
    # The estimate is the fresh allocation plus a list build's and a measurement's temporary
    # arrays: at least what a Simulation holds, fresh and after the lists have grown to a
    # dense sheared state's need (staples and nine-arm stars need more arm pairs than the
    # starting capacity), and within a factor 1.3 of it.
    from conftest import make_sim
    N = 256
    sim = make_sim(shape_key, N=N, phi=phi, gamma_dot=1e-2, integrator=integrator,
                   dt=1.0 if integrator == "rkc" else 0.02)
    estimate = limits.memory_estimate(N, sim.system.body.shape[1], integrator)
    held = [_held_bytes(sim)]
    sim.run(200)
    held.append(_held_bytes(sim))
    for h in held:
        assert h <= estimate <= 1.3 * h, (h / N, estimate / N)


def test_memory_estimate_is_linear_in_N_and_arms():
    per = [limits.memory_estimate(N, 2) / N for N in (1 << 12, 1 << 16, 1 << 20)]
    assert max(per) - min(per) < 0.01 * min(per)
    # every arm adds its world (twice: state and predictor) and body frames, 13 words
    assert limits.memory_estimate(1 << 20, 3) - limits.memory_estimate(1 << 20, 2) == \
        13 * 8 * (1 << 20)


def test_N_beyond_this_machines_memory_is_refused():
    with pytest.raises(ConfigError) as err:
        load_config(with_(N=10**12))
    e = err.value
    memory = limits.physical_memory()
    assert e.key == "N" and e.value == 10**12
    assert "PiB for the simulation's arrays" in str(e)          # ~1.3e15 B
    assert f"more than this machine's {limits.bytes_text(memory)}" in str(e)
    fits = int(str(e).rsplit("use N <= ", 1)[1])
    assert limits.memory_estimate(fits, 2) <= memory < limits.memory_estimate(fits + 1, 2)


def test_memory_bound_follows_the_machine(monkeypatch):
    # a machine of 64 MiB: the suggested N is the largest whose estimate fits, and it passes
    monkeypatch.setattr(config, "physical_memory", lambda: 64 << 20)
    with pytest.raises(ConfigError) as err:
        load_config(with_(N=10**6))
    message = str(err.value)
    assert "more than this machine's 64 MiB of memory" in message
    fits = int(message.rsplit("use N <= ", 1)[1])
    assert limits.memory_estimate(fits, 2) <= 64 << 20 < limits.memory_estimate(fits + 1, 2)
    cfg = load_config(with_(N=fits))
    assert cfg.derived()["memory_MiB"] <= 64
    with pytest.raises(ConfigError):
        load_config(with_(N=fits + 1))
    # memory that cannot be read: no bound
    monkeypatch.setattr(config, "physical_memory", lambda: None)
    assert load_config(with_(N=10**12)).N == 10**12


def test_physical_memory_agrees_with_proc_meminfo():
    try:
        with open("/proc/meminfo") as fh:
            kb = next(int(line.split()[1]) for line in fh if line.startswith("MemTotal:"))
    except OSError:
        pytest.skip("no /proc/meminfo")
    # sysconf counts the pages the kernel manages; MemTotal the same, less a reserve
    assert limits.physical_memory() == pytest.approx(kb * 1024, rel=0.05)


def test_derived_memory_is_the_estimate_in_MiB():
    cfg = load_config(BASE)
    assert cfg.derived()["memory_MiB"] == limits.memory_estimate(512, 2) / 2**20


# ----------------------------------------------------------------------------------------------
# Step counts: n_steps fits the int64 step counter
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("changes, key, value", [
    ({"gamma_dot": 1e-18}, "gamma_dot", "1e-18"),          # 100 / 2e-20 = 5e21 steps
    ({"gamma_dot": 5e-324}, "gamma_dot", "5e-324"),        # gamma_dot*dt underflows to 0
    ({"dt": 1e-22}, "dt", "1e-22"),
    ({"strain": 1e20}, "strain", "1e+20"),
    ({"gamma_dot": 0.0, "strain": DROP, "time": 1e20, "dt": 0.02}, "time", "1e+20"),
    ({"integrator": "adaptive", "gamma_dot": 1e-14}, "gamma_dot", "1e-14"),   # in ticks
])
def test_run_longer_than_an_int64_of_steps_is_refused(changes, key, value):
    with pytest.raises(ConfigError) as err:
        load_config(with_(**changes))
    message = str(err.value)
    assert err.value.key == key and message.startswith(f"{key} = {value}: gives n_steps = ")
    assert "more than a 64-bit step counter holds" in message


def test_run_just_within_an_int64_of_steps_passes():
    # 100 / (1.25e-15 * 0.02) = 4e18 steps < 2^63 - 1 = 9.2e18
    cfg = load_config(with_(gamma_dot=1.25e-15))
    assert cfg.n_steps == 4 * 10**18 and np.int64(cfg.n_steps) == cfg.n_steps


def test_checkpoint_period_beyond_any_float_number_of_steps():
    # 1e308 / 2e-6 is not a finite float: the period is longer than any run
    cfg = load_config(with_(checkpoint={"strain": 1e308}))
    assert cfg.checkpoint_steps == config.STEP_LIMIT > cfg.n_steps


# ----------------------------------------------------------------------------------------------
# Strain per step
# ----------------------------------------------------------------------------------------------

def test_strain_step_bound_closed_form():
    # min(0.05, skin / (4 R_max)), R_max = D_max (radius + 1/2): a cross alpha = 4 reaches
    # 2 + 1/2 from its centre, a disk 1/2
    cross = shapes.cross(4.0, beta=0.5)
    assert limits.strain_step_bound(cross) == pytest.approx(0.4 / (4 * 2.5), rel=1e-12)
    assert limits.strain_step_bound(cross, skin=0.1) == pytest.approx(0.01, rel=1e-12)
    big = (Species(1.0, 0.5), Species(1.4, 0.5))
    assert limits.strain_step_bound(cross, big) == pytest.approx(0.4 / (4 * 3.5), rel=1e-12)
    assert limits.strain_step_bound(shapes.disk()) == limits.STRAIN_STEP_MAX == 0.05
    # the shipped scenes' steps are far below it
    for path in ("configs/demo.yaml", "configs/cross_beta0.5.yaml", "configs/staples.yaml"):
        cfg = load_config(path)
        assert cfg.gamma_dot * cfg.dt < 0.1 * cfg.derived()["strain_step_max"]


def test_strain_per_step_above_the_bound_is_refused():
    # the paper's Heun step at gamma_dot = 1e3: 20 strain units per step
    with pytest.raises(ConfigError) as err:
        load_config(with_(gamma_dot=1e3))
    message = str(err.value)
    assert err.value.key == "dt" and message.startswith("dt = 0.02: with gamma_dot = 1000 ")
    assert "gamma_dot*dt = 20, more than the 0.04 allowed" in message
    assert "use dt <= 4e-05" in message
    assert load_config(with_(gamma_dot=1e3, dt=4e-5)).dt == 4e-5
    # a relaxation has no strain per step
    assert load_config(with_(gamma_dot=0.0, strain=DROP, time=10.0, dt=0.3)).dt == 0.3


def test_adaptive_default_dt_respects_the_strain_bound():
    cross = shapes.cross(4.0, beta=0.5)
    stable = stability_bound(cross, (Species(),), "adaptive")
    cfg = load_config(with_(integrator="adaptive", gamma_dot=1.0))
    assert cfg.dt == pytest.approx(0.04, rel=1e-12) and cfg.dt < stable
    assert load_config(with_(integrator="adaptive")).dt == stable   # gamma_dot = 1e-4
    with pytest.raises(ConfigError) as err:
        load_config(with_(integrator="adaptive", gamma_dot=1.0, dt=0.1))
    assert err.value.key == "dt" and "gamma_dot*dt = 0.1, more than the 0.04" in str(err.value)


def _half_turns_rate(h, half_turns):
    """-<theta_dot>/gamma_dot of one isolated beta = 0.5 cross stepped by Heun at
    gamma_dot*dt = h: the strain it takes to turn by half_turns * pi (f has period pi),
    the crossing found by linear interpolation between steps."""
    from sheargear.model.simulation import Simulation
    shape = shapes.cross(4.0, beta=0.5)
    system = System(shape, (Species(),), N=1, phi=0.01)          # L = 25.6 D: no image
    sim = Simulation(system, gamma_dot=1.0, dt=h, pos=[[system.L / 2, system.L / 2, 0.3]])
    target = half_turns * math.pi
    turned, prev, theta = 0.0, 0.0, sim.pos[0, 2]
    while True:
        sim.run(1)
        # theta may wrap: a step turns by less than pi
        turned += -((sim.pos[0, 2] - theta + math.pi) % (2 * math.pi) - math.pi)
        theta = sim.pos[0, 2]
        if turned >= target:
            strain = sim.strain - h * (turned - target) / (turned - prev)
            return target / strain
        prev = turned


def test_isolated_rotation_at_the_strain_bound(warm):
    # Eq. (21): -<theta_dot>/gamma_dot = sqrt(1 - C^2)/2 = 0.3893 for the beta = 0.5 cross. At
    # the bound (0.04 for this cross) Heun's error is below the 0.044 h^2 that the
    # strain_step_bound docstring states for every C (7e-5; interpolating the crossing adds
    # ~1e-6); at 20 times the bound the rate is off by more than 1 %.
    shape = shapes.cross(4.0, beta=0.5)
    exact = float(shapes.isolated_rotation(shape.C))
    h = limits.strain_step_bound(shape)
    near = _half_turns_rate(h, 10) / exact - 1
    assert abs(near) <= 0.044 * h**2
    far = _half_turns_rate(20 * h, 10) / exact - 1
    assert abs(far) > 1e-2


# ----------------------------------------------------------------------------------------------
# A YAML alias bomb in the error path
# ----------------------------------------------------------------------------------------------

def alias_bomb(levels=10, width=10):
    """YAML text whose N is a list of `levels` nested lists of `width` aliases each: the last
    holds width^levels leaves (10^10: ~70 GB as a repr) in ~700 bytes of text."""
    nested = ["&a0 [" + ", ".join(["lol"] * width) + "]"]
    for k in range(1, levels):
        nested.append(f"&a{k} [" + ", ".join([f"*a{k - 1}"] * width) + "]")
    return ("shape: {name: cross, beta: 0.5}\nphi: 0.72\ngamma_dot: 1.0e-4\nstrain: 1.0\n"
            "N: [" + ", ".join(nested) + "]\n")


def test_alias_bomb_error_is_short(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(alias_bomb())
    assert path.stat().st_size < 1000
    with pytest.raises(ConfigError) as err:
        load_config(path)
    message = str(err.value)
    assert err.value.key == "N" and message.endswith(": must be an integer >= 1")
    assert message.startswith("N = [['lol', 'lol'") and len(message) < 250
